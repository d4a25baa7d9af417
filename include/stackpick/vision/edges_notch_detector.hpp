/**
 * @file
 * @brief The simulation notch pipeline of thesis section 4.1: ROI, HSV threshold, Canny
 * edges, probabilistic Hough line segments, the near-vertical filter, pairing of the
 * trapezoid's parallel sides within a maximum distance, the true-notch choice (the
 * radially outer side), per-stack bounding boxes (Fig. 4.8).
 *
 * What differs from the thesis, and why:
 * - The ROI is found, not fixed: the depth segmentation and notch-side edge of the
 *   hardware pipeline (shared code), plus the same top offset.
 * - The HSV range (0,0,0)–(0,0,255) only works for perfectly white, unlit blocks; here
 *   V is thresholded with Otsu's method over the ROI (S below max_saturation), so the
 *   threshold follows the illumination.
 * - "x2 − x1 ≈ 0" becomes |x2 − x1| ≤ max_slope·|y2 − y1| (a slightly rolled camera
 *   tilts the edges), and only segments inside the notch band are used.
 * - The outer side is chosen from the camera position, not the image centre.
 * - Positions are the Hough segment's column (pixel resolution, as in the thesis);
 *   use HardwareNotchDetector for sub-pixel accuracy.
 *
 * @note Per frame this pipeline allocates inside OpenCV (Canny, HoughLinesP); it is the
 * thesis's method kept for comparison. detect() throws only for images of the wrong kind.
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "stackpick/core/scalar.hpp"
#include "stackpick/vision/detection_types.hpp"
#include "stackpick/vision/detail/detect_front.hpp"
#include "stackpick/vision/detail/detection_core.hpp"
#include "stackpick/vision/notch_cell_geometry.hpp"
#include "stackpick/vision/stack_dimensions.hpp"

namespace stackpick {

/**
 * @brief Parameters of the edges pipeline (thesis 4.1). Only the 50 px pair distance is
 * the thesis's number; the others are OpenCV's customary values.
 */
struct EdgeNotchParams {
  cv::Rect roi{};                  ///< where envelopes can be; empty = whole image
  int side_clip_px = 12;           ///< clip at both ends of the box (as the hardware pipeline)
  double top_offset_factor = 2.0;  ///< top offset = this × the projected l_notch
  int max_saturation = 255;        ///< HSV S upper bound of "envelope" (thesis: 0, white blocks)
  double canny_low = 50;           ///< Canny hysteresis thresholds (on the binary mask)
  double canny_high = 150;
  double hough_rho = 1;                       ///< HoughLinesP distance resolution (px)
  double hough_theta = 0.017453292519943295;  ///< HoughLinesP angle resolution (1°)
  double min_line_fraction = 0.4;  ///< minimum segment length as a fraction of the projected protrusion
  int max_line_gap = 2;            ///< HoughLinesP gap (px)
  double max_slope = 0.15;         ///< |x2 − x1| ≤ this · |y2 − y1| (thesis: x2 − x1 ≈ 0)
  int max_pair_distance_px =
      50;  ///< the two sides of one notch are at most this far apart (thesis 4.1: 50 px)
};

/// Checks the parameters; throws InvalidArgument naming the field.
inline void validate(const EdgeNotchParams& p) {
  STACKPICK_CHECK(p.roi.width >= 0 && p.roi.height >= 0, "params.roi", "negative size");
  STACKPICK_CHECK(p.side_clip_px >= 0, "params.side_clip_px", "must be >= 0");
  STACKPICK_CHECK(std::isfinite(p.top_offset_factor) && p.top_offset_factor >= 1.2,
                  "params.top_offset_factor", "must be >= 1.2");
  STACKPICK_CHECK(p.max_saturation >= 0 && p.max_saturation <= 255, "params.max_saturation",
                  "must be 0..255");
  STACKPICK_CHECK(std::isfinite(p.canny_low) && std::isfinite(p.canny_high) && p.canny_low > 0 &&
                      p.canny_high >= p.canny_low,
                  "params.canny_low", "need 0 < canny_low <= canny_high");
  STACKPICK_CHECK(std::isfinite(p.hough_rho) && p.hough_rho > 0, "params.hough_rho", "must be positive");
  STACKPICK_CHECK(std::isfinite(p.hough_theta) && p.hough_theta > 0 && p.hough_theta < 0.5,
                  "params.hough_theta", "must be in (0, 0.5) rad");
  STACKPICK_CHECK(std::isfinite(p.min_line_fraction) && p.min_line_fraction > 0 && p.min_line_fraction <= 1,
                  "params.min_line_fraction", "must be in (0, 1]");
  STACKPICK_CHECK(p.max_line_gap >= 0, "params.max_line_gap", "must be >= 0");
  STACKPICK_CHECK(std::isfinite(p.max_slope) && p.max_slope >= 0 && p.max_slope < 1, "params.max_slope",
                  "must be in [0, 1)");
  STACKPICK_CHECK(p.max_pair_distance_px >= 1, "params.max_pair_distance_px", "must be >= 1");
}

/**
 * @brief The edges notch detector (thesis 4.1) with the shared depth front end.
 */
template <typename Scalar_ = double>
class EdgeNotchDetector {
 public:
  using Scalar = Scalar_;

  /// @throws InvalidArgument naming the field when anything is unusable.
  EdgeNotchDetector(const CameraModel<Scalar>& camera, const Pose<Scalar>& world_T_camera, Scalar depth_scale,
                    const EdgeNotchParams& params = {}, const NotchCellGeometry& cell = {})
      : p_((validate(params), params)), core_(camera, world_T_camera, depth_scale, params.roi, cell) {
    lines_.reserve(512);
  }

  const EdgeNotchParams& params() const noexcept { return p_; }
  /// The binary envelope mask of the last frame (thesis Fig. 4.5), isolation-sized.
  const cv::Mat& mask() const noexcept { return mask_; }
  /// The isolation rectangle (ROI) of the last frame.
  const cv::Rect& isolation() const noexcept { return iso_; }

  /**
   * @brief Detects the notches of one aligned RGB-D frame (see HardwareNotchDetector::detect).
   * @throws InvalidArgument for images of the wrong kind
   */
  DetectionStatus detect(const cv::Mat& color, const cv::Mat& depth, NotchDetection<Scalar>& out) {
    return detail::detect_front(
        core_, color, depth, out,
        [this](const cv::Mat& c, const cv::Mat& d, NotchDetection<Scalar>& o) { return run(c, d, o); });
  }

 private:
  struct Line {
    double u;  // column at the middle of the notch band
    double v0, v1;
  };

  DetectionStatus run(const cv::Mat& color, const cv::Mat& depth, NotchDetection<Scalar>& out) {
    auto& box = out.envelope_box;
    if (!core_.segment(depth, box)) return DetectionStatus::NoEnvelopes;
    if (!core_.fit_notch_edge(color, box, p_.side_clip_px)) return DetectionStatus::NotchSideOutOfView;
    const auto& bb = box.pixel_bbox;
    const Scalar uc = Scalar(bb[0]) + Scalar(bb[2]) / 2;
    const Scalar prot = core_.protrusion_px(box, uc);
    if (!(prot > Scalar(2))) return DetectionStatus::NotchSideOutOfView;
    const int nv = core_.notch_v();
    const int off = int(std::ceil(p_.top_offset_factor * double(prot)));
    int v_lo = bb[1], v_hi = bb[1] + bb[3];
    const auto edge_v = [&](double u) { return double(box.edge_v0) + double(box.edge_slope) * u; };
    const double e0 = edge_v(bb[0]), e1 = edge_v(bb[0] + bb[2]);
    if (nv < 0)
      v_lo = std::min(v_lo, int(std::floor(std::min(e0, e1))) - off);
    else
      v_hi = std::max(v_hi, int(std::ceil(std::max(e0, e1))) + off);
    iso_ = cv::Rect(bb[0] + p_.side_clip_px, v_lo, bb[2] - 2 * p_.side_clip_px, v_hi - v_lo) & core_.roi();
    if (iso_.width < 16 || iso_.height < 4) return DetectionStatus::NotchSideOutOfView;
    // Colour threshold (Fig. 4.5): V above Otsu's threshold, S bounded.
    cv::cvtColor(color(iso_), hsv_, cv::COLOR_BGR2HSV);
    cv::extractChannel(hsv_, v_, 2);
    cv::extractChannel(hsv_, s_, 1);
    const double thr = cv::threshold(v_, mask_, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
    cv::threshold(s_, smask_, p_.max_saturation, 255, cv::THRESH_BINARY_INV);
    cv::bitwise_and(mask_, smask_, mask_);
    // A dark scene has no two classes: Otsu then splits noise.
    const cv::Scalar mean_lo = cv::mean(v_, ~mask_), mean_hi = cv::mean(v_, mask_);
    if (!(mean_hi[0] - mean_lo[0] >= 10.0) || !(thr > 0)) return DetectionStatus::LowContrast;
    // Edges (Fig. 4.6) and line segments (Fig. 4.7).
    cv::Canny(mask_, edges_, p_.canny_low, p_.canny_high);
    const int min_len = std::max(3, int(std::lround(p_.min_line_fraction * double(prot))));
    cv::HoughLinesP(edges_, segs_, p_.hough_rho, p_.hough_theta, std::max(3, min_len / 2), min_len,
                    p_.max_line_gap);
    lines_.clear();
    for (const cv::Vec4i& s : segs_) {
      const double x1 = s[0] + iso_.x, y1 = s[1] + iso_.y, x2 = s[2] + iso_.x, y2 = s[3] + iso_.y;
      if (std::abs(x2 - x1) > p_.max_slope * std::abs(y2 - y1) + 1.0) continue;  // near-vertical only
      // Inside the notch band: between the line edge and the tip.
      const double um = 0.5 * (x1 + x2);
      const double ve = edge_v(um), vt = ve + nv * double(prot);
      const double lo = std::min(ve, vt) - 1.0, hi = std::max(ve, vt) + 1.0;
      const double vm = 0.5 * (y1 + y2);
      if (vm < lo || vm > hi) continue;
      const double v_mid = ve + nv * double(prot) / 2;
      const double u_mid = std::abs(y2 - y1) > 1e-9 ? x1 + (x2 - x1) * (v_mid - y1) / (y2 - y1) : um;
      if (lines_.size() < lines_.capacity()) lines_.push_back({u_mid, std::min(y1, y2), std::max(y1, y2)});
    }
    std::sort(lines_.begin(), lines_.end(), [](const Line& a, const Line& b) { return a.u < b.u; });
    // Notch pairs: consecutive segments within the maximum distance form one notch.
    const auto& cam = core_.camera();
    const auto& T = core_.world_T_camera();
    for (std::size_t i = 0; i < lines_.size();) {
      std::size_t j = i;
      while (j + 1 < lines_.size() && lines_[j + 1].u - lines_[i].u <= double(p_.max_pair_distance_px)) ++j;
      const double umid = 0.5 * (lines_[i].u + lines_[j].u);
      const double ve = edge_v(umid);
      const double v_mid = ve + nv * double(prot) / 2;
      const auto pm = core_.on_top(box, Scalar(umid), Scalar(v_mid));
      if (pm) {
        const int side_y = pm->y() > T.translation().y() ? 1 : -1;
        const int side = side_y * core_.downstream_u();
        // The true notch: the outer side. On a binary step OpenCV's Canny keeps the pixel
        // before the boundary (smaller u) on either polarity, so the boundary is at u + 0.5.
        const double u_out = (side > 0 ? lines_[j].u : lines_[i].u) + 0.5;
        const auto P = core_.on_top(box, Scalar(u_out), Scalar(v_mid));
        if (P) {
          // Along the belt from the outer edge's pixel; across from the world edge (lens-free).
          Vector3<Scalar> w =
              core_.notch_point(box, P->y() - Scalar(side_y) * Scalar(core_.cell().envelope_thickness) / 2);
          const Vector3<Scalar> pc = T.linear().transpose() * (w - T.translation());
          const auto px = cam.project(pc);
          if (px) {
            if (out.notches.size() >= std::min(out.notches.capacity(), std::size_t(core_.cell().max_notches)))
              return DetectionStatus::TooManyNotches;  // the cell's limit, not what a reused result holds
            Notch<Scalar> n;
            n.world = w;
            n.camera = pc;
            n.pixel = *px;
            n.outer_edge_pixel = Eigen::Matrix<Scalar, 2, 1>(Scalar(u_out), Scalar(v_mid));
            n.outer_side = side;
            n.edge_rows = int(j - i + 1);
            out.notches.push_back(n);
          }
        }
      }
      i = j + 1;
    }
    std::sort(out.notches.begin(), out.notches.end(),
              [](const Notch<Scalar>& a, const Notch<Scalar>& b) { return a.world.y() > b.world.y(); });
    const auto lead = core_.leading_end(depth, box);
    const Scalar length = core_.line_length(depth, box);
    fill_stack_dimensions(out, cam, T, Scalar(core_.cell().envelope_thickness), length, lead,
                          core_.downstream_u());
    return DetectionStatus::Ok;
  }

  EdgeNotchParams p_;
  detail::DetectionCore<Scalar> core_;
  cv::Rect iso_{};
  cv::Mat hsv_, v_, s_, mask_, smask_, edges_;
  std::vector<cv::Vec4i> segs_;
  std::vector<Line> lines_;
};

STACKPICK_DOUBLE_ALIAS(EdgeNotchDetector);

}  // namespace stackpick
