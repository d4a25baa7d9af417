/**
 * @file
 * @brief The hardware notch pipeline of thesis section 4.2 (five steps), made
 * illumination- and colour-adaptive, tilt-tolerant and sub-pixel accurate.
 *
 * 1. Envelope segmentation: depth → height above W's z = 0 on a stride grid, Otsu's split
 *    into support and stack tops (the thesis's "minimum depth"), Suzuki contours
 *    (cv::findContours), bounding box of the largest.
 * 2. Isolation: the box extended on the notch side by a top offset (derived here from the
 *    projected notch length l_notch instead of the thesis's trial and error) and clipped
 *    at the sides (holder brackets).
 * 3. Filtering: Gaussian → bilateral → box, as in the thesis, but only on the pixels the
 *    colour scan reads (each filter's input region grown by the next filters' radii,
 *    borders reflected at the isolation rectangle exactly like filtering all of it: the
 *    output is bit-identical, see tests/detect). The colour scan covers the whole isolated
 *    line: depth isolates the line and gives the stack tops; a notch's face shows in depth
 *    only on some sensors, and there it is a candidate of its own or a check, never required.
 * 4. Colour threshold: instead of one fixed HSV range, the distance in BGR from the local
 *    belt colour (a running median along each scan row, which also removes broad glare)
 *    against a threshold that is a fraction of the local envelope/belt contrast, floored
 *    by the row's own noise. 42 lux and 418 lux, white, manila or blue envelopes, dark or
 *    bright belts: only the contrast ratio matters.
 * 5. Row scan: several rows parallel to the line's notch-side edge (the thesis used one
 *    image row, which misses notches once the camera rolls); transitions give runs,
 *    the columns where the rows' runs coincide are one notch (the thesis's notch pairs
 *    are a run's two ends); a run wider than the notch face can project to (from the
 *    camera geometry, the derived form of the thesis's fixed 50 px) is not a notch.
 *    The true notch is the outer edge (thesis 4.1): decided from the camera position,
 *    not the image centre, so it stays right under tilt.
 *
 * Sub-pixel localisation (beyond the thesis, whose errors were 0–6 mm, Table 6.1): for a
 * notch found in depth, each row's raw linear colour around the face's outer end in depth
 * is fitted by the area-sampling model belt | top sliver | face in all three channels
 * (the face's colour measured inside it, the sliver's on the notch's own stack top), with
 * the face's y_W from depth as the check and fallback. For a notch found in colour,
 * each image row through the notch's strip gives the outer edge from the
 * excess intensity across it (the integral of a blurred step is exact for any symmetric
 * blur), with the top-edge sliver (one envelope thickness, projected) weighted by the
 * line's top brightness and the side face by its own; a line fitted through those edge
 * points over the rows is evaluated at the middle of the protrusion. The point is then
 * intersected with the stack-top plane (height from depth, thesis 4.3 step 1) and moved
 * half an envelope thickness inward (docs/cell-model.md).
 *
 * Over 500 lines: the filter stage is detail/band_filter.hpp (its scratch images in
 * detail::BandFilterScratch); the other stages (isolation, colour scan, candidates,
 * sub-pixel fit, depth evidence) are still private members of one class sharing its
 * scratch buffers, to be split the same way (docs/detection.md).
 */
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "stackpick/core/scalar.hpp"
#include "stackpick/vision/depth_uncertainty.hpp"
#include "stackpick/vision/detection_types.hpp"
#include "stackpick/vision/detail/band_filter.hpp"
#include "stackpick/vision/detail/detection_core.hpp"
#include "stackpick/vision/notch_cell_geometry.hpp"
#include "stackpick/vision/stack_dimensions.hpp"

namespace stackpick {

/**
 * @brief Parameters of the hardware pipeline. The thesis (section 4.2) names the filters
 * but no sizes; the defaults here are the usual OpenCV values and are documented in
 * docs/detection.md.
 */
struct HardwareNotchParams {
  cv::Rect roi{};                  ///< region where envelopes can be (thesis 4.2); empty = whole image
  int side_clip_px = 12;           ///< clip at both ends of the box against holder brackets (4.2 step 2)
  double top_offset_factor = 2.0;  ///< top offset = this × the projected l_notch (4.2 step 2: "a few pixels")
  int gaussian_ksize = 3;          ///< Gaussian blur kernel (4.2 step 3a), odd
  double gaussian_sigma = 0;       ///< 0: OpenCV derives σ from the kernel size
  int bilateral_d = 9;             ///< bilateral neighbourhood diameter (4.2 step 3b)
  double bilateral_sigma_color = 75;  ///< σ_r of the bilateral filter (grey levels)
  double bilateral_sigma_space = 75;  ///< σ_s of the bilateral filter (pixels)
  int box_ksize = 3;                  ///< normalised box filter (4.2 step 3c), odd
  /// Scan rows, as fractions of the projected protrusion measured from the line edge
  /// (the thesis scanned one row "a small pixel distance from the top").
  std::array<double, 3> scan_fractions{{0.2, 0.35, 0.5}};
  int min_scan_hits = 2;            ///< a notch must show in this many scan rows
  double threshold_fraction = 0.1;  ///< threshold as a fraction of the local envelope/belt contrast
  double noise_factor = 6;          ///< ... but at least this many noise σ of the scan row
  double min_contrast = 8;          ///< below this envelope/belt distance (grey levels) nothing is detected
  double width_margin_px = 4;       ///< slack on the geometric maximum width of a notch's strip
  double fit_row_min = 0.1;         ///< sub-pixel rows from this fraction of the protrusion ...
  double fit_row_max = 0.6;         ///< ... to this one (near the tip the strip is too thin)
  bool filter_whole_roi =
      false;  ///< filter the whole isolation rectangle (the thesis's way; same output, slower)
  /// Pixels at each end of a notch face's segment on a row that the depth sensor smears
  /// with what lies beyond that depth edge (stereo matching windows: a D4xx's depth edges
  /// spread about 2 px); the face's along-belt position is taken from the pixels between.
  int depth_edge_px = 2;
  /// The depth sensor's noise model (σ_z = z²·s/(f·B)): how far the pixels of a notch face
  /// seen in depth may scatter along the belt before the face is not trusted. Default: a
  /// D455-class sensor at the reference focal length (depth_uncertainty.hpp).
  StereoNoiseModel<double> depth_noise{};
  /// Transfer curve of the colour stream, v = x^(1/γ): the sub-pixel fit linearises with
  /// it, since only linear intensity mixes in proportion to pixel coverage. 2.2 for
  /// sRGB-like streams (RealSense RGB), 1 for linear raw data.
  double gamma = 2.2;
};

/// Checks the parameters; throws InvalidArgument naming the field.
inline void validate(const HardwareNotchParams& p) {
  STACKPICK_CHECK(p.roi.width >= 0 && p.roi.height >= 0, "params.roi", "negative size");
  STACKPICK_CHECK(p.side_clip_px >= 0, "params.side_clip_px", "must be >= 0");
  STACKPICK_CHECK(std::isfinite(p.top_offset_factor) && p.top_offset_factor >= 1.2,
                  "params.top_offset_factor", "must be >= 1.2 (the isolation must contain the notch)");
  STACKPICK_CHECK(p.gaussian_ksize >= 1 && p.gaussian_ksize % 2 == 1 && p.gaussian_ksize <= 31,
                  "params.gaussian_ksize", "must be odd, 1..31");
  STACKPICK_CHECK(std::isfinite(p.gaussian_sigma) && p.gaussian_sigma >= 0, "params.gaussian_sigma",
                  "must be >= 0");
  STACKPICK_CHECK(p.bilateral_d >= 1 && p.bilateral_d <= 31, "params.bilateral_d", "must be 1..31");
  STACKPICK_CHECK(std::isfinite(p.bilateral_sigma_color) && p.bilateral_sigma_color > 0,
                  "params.bilateral_sigma_color", "must be positive");
  STACKPICK_CHECK(std::isfinite(p.bilateral_sigma_space) && p.bilateral_sigma_space > 0,
                  "params.bilateral_sigma_space", "must be positive");
  STACKPICK_CHECK(p.box_ksize >= 1 && p.box_ksize % 2 == 1 && p.box_ksize <= 31, "params.box_ksize",
                  "must be odd, 1..31");
  for (double f : p.scan_fractions)
    STACKPICK_CHECK(std::isfinite(f) && f > 0 && f < 1, "params.scan_fractions", "must lie in (0, 1)");
  STACKPICK_CHECK(p.min_scan_hits >= 1 && p.min_scan_hits <= 3, "params.min_scan_hits", "must be 1..3");
  STACKPICK_CHECK(std::isfinite(p.threshold_fraction) && p.threshold_fraction > 0 && p.threshold_fraction < 1,
                  "params.threshold_fraction", "must lie in (0, 1)");
  STACKPICK_CHECK(std::isfinite(p.noise_factor) && p.noise_factor >= 0, "params.noise_factor",
                  "must be >= 0");
  STACKPICK_CHECK(std::isfinite(p.min_contrast) && p.min_contrast > 0, "params.min_contrast",
                  "must be positive");
  STACKPICK_CHECK(p.depth_edge_px >= 0 && p.depth_edge_px <= 16, "params.depth_edge_px", "must be 0..16");
  validate_noise_model(p.depth_noise);
  STACKPICK_CHECK(std::isfinite(p.gamma) && p.gamma >= 0.5 && p.gamma <= 4, "params.gamma",
                  "must be in [0.5, 4]");
  STACKPICK_CHECK(std::isfinite(p.width_margin_px) && p.width_margin_px >= 0, "params.width_margin_px",
                  "must be >= 0");
  STACKPICK_CHECK(std::isfinite(p.fit_row_min) && std::isfinite(p.fit_row_max) && p.fit_row_min > 0 &&
                      p.fit_row_max < 1 && p.fit_row_min < p.fit_row_max,
                  "params.fit_row_min", "need 0 < fit_row_min < fit_row_max < 1");
}

/**
 * @brief The hardware notch detector (thesis 4.2 + 4.3). Holds its buffers; one
 * instance per camera stream, not shared between threads.
 *
 * detect() throws InvalidArgument only for images of the wrong kind (empty, wrong type,
 * wrong size, no depth at all in the ROI); everything that depends on the scene content
 * is reported in NotchDetection::status.
 */
template <typename Scalar_ = double>
class HardwareNotchDetector {
 public:
  using Scalar = Scalar_;

  /**
   * @param[in] camera         colour camera model (depth aligned to it)
   * @param[in] world_T_camera camera mounting pose, checked
   * @param[in] depth_scale    metres per depth unit
   * @param[in] params         pipeline parameters, checked
   * @param[in] cell           cell geometry (envelope thickness, l_notch)
   * @throws InvalidArgument naming the field when anything is unusable
   */
  HardwareNotchDetector(const CameraModel<Scalar>& camera, const Pose<Scalar>& world_T_camera,
                        Scalar depth_scale, const HardwareNotchParams& params = {},
                        const NotchCellGeometry& cell = {})
      : p_((validate(params), params)), core_(camera, world_T_camera, depth_scale, params.roi, cell) {
    const cv::Size sz(camera.width(), camera.height());
    filt_.create(sz);
    chain_ = {params.gaussian_ksize,        params.gaussian_sigma,        params.bilateral_d,
              params.bilateral_sigma_color, params.bilateral_sigma_space, params.box_ksize};
    for (int i = 0; i < 256; ++i) lut_[std::size_t(i)] = float(255.0 * std::pow(i / 255.0, params.gamma));
    noise_.subpixel = Scalar(params.depth_noise.subpixel);
    noise_.baseline = Scalar(params.depth_noise.baseline);
    noise_.focal_px = Scalar(params.depth_noise.focal_px);
    noise_.pixel_sigma = Scalar(params.depth_noise.pixel_sigma);
    cands_.reserve(256);
    dcands_.reserve(256);
    druns_.reserve(1024);
  }

  const HardwareNotchParams& params() const noexcept { return p_; }
  const detail::DetectionCore<Scalar>& core() const noexcept { return core_; }

  /// The filtered image (thesis 4.2 step 3) as the last detect() left it: valid on the
  /// scan rows (and the whole isolation rectangle with filter_whole_roi).
  const cv::Mat& filtered() const noexcept { return filt_.filtered; }
  /// The isolation rectangle of the last frame (thesis 4.2 step 2, Fig. 4.11a).
  const cv::Rect& isolation() const noexcept { return iso_; }

  /**
   * @brief Detects the notches of one aligned RGB-D frame.
   * @param[in]  color 8-bit BGR image (CV_8UC3) of the camera's size
   * @param[in]  depth 16-bit depth (CV_16UC1), aligned to @p color, 0 = no data
   * @param[out] out   cleared and filled; reuse it between frames (no allocation)
   * @return out.status
   * @throws InvalidArgument for images of the wrong kind (see the class comment)
   */
  DetectionStatus detect(const cv::Mat& color, const cv::Mat& depth, NotchDetection<Scalar>& out) {
    core_.check_images(color, depth);
    if (out.notches.capacity() < std::size_t(core_.cell().max_notches))
      reserve_detection(out, std::size_t(core_.cell().max_notches));  // first frame only
    out.clear();
    out.status = run(color, depth, out);
    if (out.status != DetectionStatus::Ok) {
      out.notches.clear();
      out.stacks.clear();
      out.stack_pixel_boxes.clear();
    }
    return out.status;
  }

 private:
  struct Run {
    int u0, u1, row;
  };
  struct Candidate {
    int u0, u1;
    unsigned rows;            // bit mask of scan rows
    bool from_depth = false;  // a face found in depth (colour only refines it)
    unsigned blind = 0;       // scan rows covered there by something wider than a notch
  };

  static int popcount3(unsigned m) noexcept { return int(m & 1u) + int((m >> 1) & 1u) + int((m >> 2) & 1u); }

  static int radius(int k) { return k / 2; }

  DetectionStatus run(const cv::Mat& color, const cv::Mat& depth, NotchDetection<Scalar>& out) noexcept {
    auto& box = out.envelope_box;
    if (!core_.segment(depth, box)) return DetectionStatus::NoEnvelopes;
    if (!core_.fit_notch_edge(color, box, p_.side_clip_px)) return DetectionStatus::NotchSideOutOfView;
    const auto& bb = box.pixel_bbox;
    const Scalar uc = Scalar(bb[0]) + Scalar(bb[2]) / 2;
    const Scalar prot = core_.protrusion_px(box, uc);
    if (!(prot > Scalar(2))) return DetectionStatus::NotchSideOutOfView;
    const int nv = core_.notch_v();
    // Step 2: isolation = box ∪ the notch band up to the top offset, sides clipped.
    const int off = int(std::ceil(p_.top_offset_factor * double(prot)));
    int v_lo = bb[1], v_hi = bb[1] + bb[3];
    const auto edge_v = [&](Scalar u) { return box.edge_v0 + box.edge_slope * u; };
    const Scalar e0 = edge_v(Scalar(bb[0])), e1 = edge_v(Scalar(bb[0] + bb[2]));
    if (nv < 0)
      v_lo = std::min(v_lo, int(std::floor(std::min(e0, e1))) - off);
    else
      v_hi = std::max(v_hi, int(std::ceil(std::max(e0, e1))) + off);
    // The clip is against the holder brackets at the line's ends: an end of the box on the
    // ROI's border is the line running out of view, not an end with a bracket, and is
    // not clipped (a notch there is whole up to the border).
    const cv::Rect& roi = core_.roi();
    const int clip_lo = bb[0] > roi.x ? p_.side_clip_px : 0;
    const int clip_hi = bb[0] + bb[2] < roi.x + roi.width ? p_.side_clip_px : 0;
    iso_ = cv::Rect(bb[0] + clip_lo, v_lo, bb[2] - clip_lo - clip_hi, v_hi - v_lo) & roi;
    if (iso_.width < 16 || iso_.height < 4) return DetectionStatus::NotchSideOutOfView;

    const int nscan = 3;
    const int rg = radius(p_.gaussian_ksize), rb = radius(p_.bilateral_d), rx = radius(p_.box_ksize);
    const auto scan_row = [&](int k, int u) {
      return int(
          std::lround(double(edge_v(Scalar(u))) + nv * p_.scan_fractions[std::size_t(k)] * double(prot)));
    };
    // Colour finds the notch everywhere: steps 3–5 run on the whole isolated line (depth
    // isolates it and gives the stack tops; a notch's face shows in depth only on some
    // sensors, and then it confirms or refines, never decides).
    const int creach = rg + rb + rx + 2;  // the colour filters' reach (px)
    const int zone_i0 = 0, zone_n = iso_.width;
    // The widest strip a notch can show anywhere on the line (at its ends, in perspective).
    const Scalar widest =
        std::max({max_width_px(box, Scalar(iso_.x)), max_width_px(box, Scalar(iso_.x + iso_.width - 1)),
                  max_width_px(box, uc)});
    // The columns where faces are seen nearly edge-on (near the camera's own y along the
    // belt), relative to iso_.x; empty when the camera is not over the isolated line.
    int edge_on_lo = 1 << 30, edge_on_hi = -(1 << 30);
    {
      const int u_end = iso_.x + iso_.width - 1;
      for (int u = iso_.x;; u = std::min(u + kZoneStep, u_end)) {
        if (face_width_px(box, Scalar(u)) < Scalar(kFaceSeenPx)) {
          edge_on_lo = std::min(edge_on_lo, u - iso_.x);
          edge_on_hi = std::max(edge_on_hi, u - iso_.x);
        }
        if (u == u_end) break;
      }
    }
    // Step 3: filter what the scan reads (or, for the faithful variant, all of iso_).
    if (p_.filter_whole_roi) {
      detail::filter_band(color, iso_, iso_, chain_, filt_);
    } else if (zone_n >= 16) {
      // The band of rows the scan reads, in column chunks where the line edge is slanted
      // (a tilted camera): each chunk's band spans at most about kBandSlopeRows rows more
      // than the scan rows themselves. The scan rows are linear in u, so a chunk's rows
      // range over its two end columns.
      const auto band_rows = [&](int ua, int ub, int& r0, int& r1) {
        r0 = 1 << 30;
        r1 = -(1 << 30);
        for (int k = 0; k < nscan; ++k)
          for (int u : {ua, ub}) {
            r0 = std::min(r0, scan_row(k, u));
            r1 = std::max(r1, scan_row(k, u));
          }
      };
      const double spread = std::abs(double(box.edge_slope)) * double(zone_n);
      const int chunks = 1 + int(spread / kBandSlopeRows);
      const int cw = (zone_n + chunks - 1) / chunks;
      for (int a = 0; a < zone_n; a += cw) {
        const int ua = iso_.x + zone_i0 + a, ub = iso_.x + zone_i0 + std::min(a + cw, zone_n) - 1;
        int r0 = 0, r1 = 0;
        band_rows(ua, ub, r0, r1);
        const cv::Rect r3 = cv::Rect(ua, r0, ub - ua + 1, r1 - r0 + 1) & iso_;
        if (r3.area() > 0) detail::filter_band(color, iso_, r3, chain_, filt_);
      }
    }
    // Steps 4–5: adaptive threshold and row scan.
    float contrast_max = 0;
    // Support in depth: below a fifth of the way up to the stack tops (the depth noise is
    // millimetres, the stack height a decimetre).
    const float belt_max = float(box.support_height + Scalar(0.2) * (box.top_height - box.support_height));
    for (int k = 0; k < nscan; ++k) dstate_[std::size_t(k)].fill(kNoRow);
    std::fill(cover_.begin(), cover_.begin() + std::min(iso_.width, kMaxRow), std::uint8_t(0));
    std::fill(blind_.begin(), blind_.begin() + std::min(iso_.width, kMaxRow), std::uint8_t(0));
    // The outermost scan row first: the strips a notch shows are narrowest there (the
    // face's part near the line top is seen longest), so its belt colour is the cleanest
    // reference for the rows inside it when depth cannot tell faces from belt.
    bool have_outer = false;
    std::array<int, 3> order{{0, 1, 2}};
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      return p_.scan_fractions[std::size_t(a)] > p_.scan_fractions[std::size_t(b)];
    });
    for (int kk = 0; kk < nscan; ++kk) {
      const int k = order[std::size_t(kk)];
      const int nw = iso_.width;
      if (nw > kMaxRow) return DetectionStatus::NotchSideOutOfView;
      int valid = 0;
      for (int i = 0; i < nw; ++i) {
        const int u = iso_.x + i;
        const int r = scan_row(k, u);
        rowv_[std::size_t(i)] = (r >= iso_.y && r < iso_.y + iso_.height) ? r : -1;
        if (rowv_[std::size_t(i)] >= 0) ++valid;
      }
      if (valid < 16) continue;
      // Which scan-row pixels are the support in depth (the belt, glare included): the
      // notches' faces, seen in perspective, stand up to a stack long in the band next to
      // the line and are not belt, whatever their colour.
      for (int i = 0; i < nw; ++i) {
        const int r = rowv_[std::size_t(i)];
        float h = 0;
        const bool ok = r >= 0 && core_.height_at(depth, iso_.x + i, r, h);
        belt_[std::size_t(i)] = ok && h <= belt_max;
        // Kept for the depth candidates below: support, above it, or no reading (a hole).
        dstate_[std::size_t(k)][std::size_t(i)] = r < 0           ? kNoRow
                                                  : !ok           ? kHole
                                                  : h <= belt_max ? kSupport
                                                                  : kAbove;
        dheight_[std::size_t(k)][std::size_t(i)] = ok ? h : 0.0f;
      }
      // The colour scan (steps 4–5) reads only the colour columns (see above).
      if (zone_n < 16) continue;
      const int* rv = rowv_.data() + zone_i0;
      const bool* bl = belt_.data() + zone_i0;
      const int ux = iso_.x + zone_i0;
      const int n = zone_n;
      // Local belt colour: running median every kStep px over a window wider than any notch,
      // of the pixels that are support in depth (all of them where too few are). Where
      // depth cannot tell faces from belt, the strips seen in perspective can fill half a
      // window toward the line's ends and pull a plain median: there only the pixels near
      // the belt colour seen where faces are edge-on (a reference from the columns where
      // they project under kFaceSeenPx) enter the median, when enough of them do.
      const int half = int(std::ceil(double(widest))) + kMedianSlackPx;
      const int nsamp = (n + kStep - 1) / kStep;
      std::array<float, 3> ref{{0, 0, 0}};
      float ref_tol = -1;
      if (edge_on_hi >= edge_on_lo) {
        int m = 0;
        for (int i = std::max(0, edge_on_lo - half); i <= std::min(n - 1, edge_on_hi + half) && m < kMedMax;
             i += 2) {
          const int r = rv[i];
          if (r < 0) continue;
          const cv::Vec3b& px = filt_.filtered.at<cv::Vec3b>(r, ux + i);
          for (int c = 0; c < 3; ++c) med_[std::size_t(c)][std::size_t(m)] = float(px[c]);
          ++m;
        }
        if (m >= kMinBelt) {
          ref = detail::median_colour(med_, std::size_t(m));
          const int uc_i = std::clamp((edge_on_lo + edge_on_hi) / 2, 0, n - 1);
          const int rt = int(std::lround(double(edge_v(Scalar(ux + uc_i))))) - nv * 3;
          if (rt >= 0 && rt < color.rows)
            ref_tol =
                float(kBeltRefTolerance) * detail::colour_distance(detail::bgr(color, rt, ux + uc_i), ref);
        }
      }
      // Whether each scan pixel is near the edge-on reference (the same test for every
      // window that reads it).
      for (int i = 0; i < n; ++i) {
        bool near = false;
        if (ref_tol > 0 && rv[i] >= 0) {
          const cv::Vec3b& px = filt_.filtered.at<cv::Vec3b>(rv[i], ux + i);
          near = detail::colour_distance({{float(px[0]), float(px[1]), float(px[2])}}, ref) <= ref_tol;
        }
        near_ref_[std::size_t(i)] = near;
      }
      for (int s = 0; s < nsamp; ++s) {
        const int ic = std::min(s * kStep, n - 1);
        const int i0 = std::max(0, ic - half), i1 = std::min(n - 1, ic + half);
        int nb = 0, nr = 0, no = 0;
        const auto& oref = outer_bg_[std::size_t(s)];
        const float otol = have_outer ? outer_tol_[std::size_t(s)] : -1.0f;
        for (int i = i0; i <= i1; i += 2) {
          nb += bl[i] ? 1 : 0;
          nr += near_ref_[std::size_t(i)] ? 1 : 0;
          if (otol > 0 && rv[i] >= 0) {
            const cv::Vec3b& px = filt_.filtered.at<cv::Vec3b>(rv[i], ux + i);
            no += detail::colour_distance({{float(px[0]), float(px[1]), float(px[2])}}, oref) <= otol ? 1 : 0;
          }
        }
        const bool only_belt = nb >= kMinBelt && nb < (i1 - i0) / 2 + 1;  // depth told some apart
        const bool near_ref = !only_belt && nr >= kMinBelt;
        // No edge-on reference here: the outer row's belt colour at this sample.
        const bool near_outer = !only_belt && !near_ref && no >= kMinBelt;
        int m = 0;
        for (int i = i0; i <= i1; i += 2) {
          const int r = rv[i];
          if (r < 0 || (only_belt && !bl[i])) continue;
          const cv::Vec3b& px = filt_.filtered.at<cv::Vec3b>(r, ux + i);
          const std::array<float, 3> col{{float(px[0]), float(px[1]), float(px[2])}};
          if (near_ref && !near_ref_[std::size_t(i)]) continue;
          if (near_outer && detail::colour_distance(col, oref) > otol) continue;
          bytes_[std::size_t(m)] = px;
          if (++m >= kMedMax) break;
        }
        bg_[std::size_t(s)] = byte_median_.median(bytes_.data(), m);
      }
      // Envelope colour just inside the line edge, per sample, for the contrast.
      for (int s = 0; s < nsamp; ++s) {
        const int u = ux + std::min(s * kStep, n - 1);
        const int r = int(std::lround(double(edge_v(Scalar(u))))) - nv * 3;
        if (r < 0 || r >= color.rows) {
          contrast_[std::size_t(s)] = 0;
          continue;
        }
        contrast_[std::size_t(s)] = detail::colour_distance(detail::bgr(color, r, u), bg_[std::size_t(s)]);
        contrast_max = std::max(contrast_max, contrast_[std::size_t(s)]);
      }
      if (kk == 0) {
        for (int s = 0; s < nsamp; ++s) {
          outer_bg_[std::size_t(s)] = bg_[std::size_t(s)];
          outer_tol_[std::size_t(s)] = float(kBeltRefTolerance) * contrast_[std::size_t(s)];
        }
        have_outer = true;
      }
      // Score: distance from the local belt colour; noise σ from its median absolute value.
      int m = 0;
      for (int i = 0; i < n; ++i) {
        const int r = rv[i];
        if (r < 0) {
          score_[std::size_t(i)] = 0;
          continue;
        }
        const int s = i / kStep;
        const float t = float(i - s * kStep) / float(kStep);
        const auto& a = bg_[std::size_t(s)];
        const auto& b = bg_[std::size_t(std::min(s + 1, nsamp - 1))];
        const cv::Vec3b& px = filt_.filtered.at<cv::Vec3b>(r, ux + i);
        float d2 = 0;
        for (int c = 0; c < 3; ++c) {
          const float bgc = a[std::size_t(c)] + t * (b[std::size_t(c)] - a[std::size_t(c)]);
          const float d = float(px[c]) - bgc;
          d2 += d * d;
        }
        score_[std::size_t(i)] = std::sqrt(d2);
        if ((i & 3) == 0 && m < kMedMax && bl[i]) med_[0][std::size_t(m++)] = score_[std::size_t(i)];
      }
      // The noise scale from the support pixels only: on a short piece of line the
      // notches' faces can cover most of a scan row, which put the median score (and so
      // the threshold) above the notches themselves. Too few: all pixels (as before).
      if (m < kMinBelt) {
        m = 0;
        for (int i = 0; i < n && m < kMedMax; i += 4)
          if (rv[i] >= 0) med_[0][std::size_t(m++)] = score_[std::size_t(i)];
      }
      if (m == 0) continue;
      std::nth_element(med_[0].begin(), med_[0].begin() + m / 2, med_[0].begin() + m);
      const float sigma = 1.4826f * med_[0][std::size_t(m / 2)];
      int start = -1;
      for (int i = 0; i <= n; ++i) {
        bool on = false;
        if (i < n) {
          const float c = contrast_[std::size_t(i / kStep)];
          const float thr = std::max({float(p_.threshold_fraction) * c, float(p_.noise_factor) * sigma,
                                      0.5f * float(p_.min_contrast)});
          on = c >= float(p_.min_contrast) && score_[std::size_t(i)] > thr;
        }
        if (on && start < 0) start = i;
        if (!on && start >= 0) {
          // A run wider than any strip a notch can show there is something else (a stack
          // shifted across the belt, the gripper, glare): dropped alone, so that it does
          // not swallow a notch's run on another scan row when the rows are grouped.
          const Scalar um = Scalar(ux + (start + i - 1) / 2);
          const bool too_wide = Scalar(i - start) > max_width_px(box, um) + Scalar(2 * (rg + rb + rx));
          // Columns under such a run cannot show a notch on this row (a stack's top covers
          // the row there): the row is blind there, not evidence against a notch.
          for (int j = start; j < i; ++j)
            (too_wide ? blind_ : cover_)[std::size_t(zone_i0 + j)] |= std::uint8_t(1u << k);
          start = -1;
        }
      }
      if (out.scan_segments.size() + 2 <= out.scan_segments.capacity()) {
        const int ua = ux, ub = ux + n - 1;
        out.scan_segments.push_back({{ua, scan_row(k, ua), ub, scan_row(k, ub)}});
      }
    }
    if (zone_n >= 16 && contrast_max < float(p_.min_contrast)) return DetectionStatus::LowContrast;
    // Group the scan rows' runs into candidates (the thesis's pairs). A notch's side face
    // is a plane y_W = const spanning the whole protrusion, so its strip covers the same
    // columns on every scan row: a candidate's core is where the runs of at least
    // min_scan_hits rows coincide (fewer where the other rows are blind there), grown by
    // up to the filters' reach where one of those rows' runs goes on. Chaining runs that merely touch
    // would join a notch's strip to a neighbouring piece on one row only (a stack shifted
    // across the belt, the gripper's edge) into something wider than any notch.
    cands_.clear();
    {
      const int n = std::min(iso_.width, kMaxRow);
      const auto need = [&](int i) {
        const int visible = nscan - popcount3(blind_[std::size_t(i)]);
        return std::max(1, std::min(p_.min_scan_hits, visible));
      };
      for (int i = 0; i < n;) {
        if (popcount3(cover_[std::size_t(i)]) < need(i)) {
          ++i;
          continue;
        }
        int j = i;
        unsigned blind = 0;
        while (j + 1 < n && popcount3(cover_[std::size_t(j + 1)]) >= need(j + 1)) ++j;
        for (int q = i; q <= j; ++q) blind |= blind_[std::size_t(q)];
        int a = i, b = j;
        // Grown only along runs that go on from the core (the same row's run, not a piece
        // of something else starting next to it).
        while (a > 0 && (cover_[std::size_t(a - 1)] & cover_[std::size_t(a)]) != 0 && i - (a - 1) <= creach)
          --a;
        while (b + 1 < n && (cover_[std::size_t(b + 1)] & cover_[std::size_t(b)]) != 0 &&
               (b + 1) - j <= creach)
          ++b;
        unsigned rows = 0;
        for (int q = a; q <= b; ++q) rows |= cover_[std::size_t(q)];
        if (!cands_.empty() && iso_.x + a <= cands_.back().u1) {
          // Grown into the previous core: the same strip, its rows coinciding in two pieces.
          cands_.back().u1 = iso_.x + b;
          cands_.back().rows |= rows;
          cands_.back().blind |= blind;
        } else {
          if (cands_.size() == cands_.capacity()) return DetectionStatus::TooManyNotches;
          cands_.push_back({iso_.x + a, iso_.x + b, rows, false, blind});
        }
        i = j + 1;
      }
    }
    // One notch's strip can break into pieces (texture, a darker band on its face): pieces
    // whose joint span still fits the widest strip a notch can show there are one notch.
    std::size_t nm = 0;
    for (std::size_t i = 0; i < cands_.size(); ++i) {
      if (nm > 0) {
        Candidate& last = cands_[nm - 1];
        const Scalar um = Scalar(last.u0 + cands_[i].u1) / 2;
        const Scalar span = Scalar(cands_[i].u1 - last.u0 + 1);
        // ... and pieces joined by more of the face in depth (no support pixel between
        // them on the middle scan row), within the filters' slack on that width.
        const bool joined =
            span <= max_width_px(box, um) + Scalar(2 * (rg + rb + rx)) &&
            elevated(depth, last.u1 + 1, cands_[i].u0 - 1, scan_row, belt_max) == cands_[i].u0 - last.u1 - 1;
        if (span <= max_width_px(box, um) || joined) {
          last.u1 = std::max(last.u1, cands_[i].u1);
          last.rows |= cands_[i].rows;
          last.blind |= cands_[i].blind;
          continue;
        }
      }
      cands_[nm++] = cands_[i];
    }
    cands_.resize(nm);
    // Depth candidates: where a notch's side face projects wide enough for depth to
    // resolve it, the face is a run of pixels above the support on the scan rows whatever
    // its colour, exposure or glare. Such a run, reaching the stack tops' mid level (the
    // face's top edge crosses every scan row) and no wider than a face can project there,
    // is a notch; colour runs over it (the face's foot end, a run merged with glare-lit
    // belt, a face as bright as the belt) give way to it, and colour only refines it.
    const float mid_level = float(Scalar(0.5) * (box.top_height + box.support_height));
    find_depth_candidates(box, nscan, mid_level);
    // A depth candidate that localises replaces the colour runs over it; one that does not
    // (a face the sensor eroded, smeared or holed) leaves them to colour.
    int faces_in_depth = 0;
    for (const Candidate& d : dcands_) {
      Notch<Scalar> n;
      if (!localise(color, depth, box, d, prot, belt_max, n)) continue;
      ++faces_in_depth;
      std::size_t keep = 0;
      for (std::size_t i = 0; i < cands_.size(); ++i)
        if (cands_[i].u1 < d.u0 - creach || cands_[i].u0 > d.u1 + creach) cands_[keep++] = cands_[i];
      cands_.resize(keep);
      if (out.notches.size() >= std::min(out.notches.capacity(), std::size_t(core_.cell().max_notches)))
        return DetectionStatus::TooManyNotches;
      out.notches.push_back(n);
    }
    for (const Candidate& c : cands_) {
      // Seen on min_scan_hits rows, or on every row not blind there.
      if (popcount3(c.rows) < std::max(1, std::min(p_.min_scan_hits, nscan - popcount3(c.blind)))) continue;
      const Scalar um = Scalar(c.u0 + c.u1) / 2;
      if (Scalar(c.u1 - c.u0 + 1) > max_width_px(box, um) + Scalar(2 * (rg + rb + rx))) continue;
      // Cut by the isolation's ends.
      if (c.u0 <= iso_.x + zone_i0 + 1 || c.u1 >= iso_.x + zone_i0 + zone_n - 2) continue;
      // A sensor that shows this line's faces (it placed some of them) shows a face this
      // wide at least as pixels above the support or as holes at its depth edges: a
      // colour run over which it reads only the support there is not a notch (glare
      // fragments on the belt). Under a sensor blind to the notches this never applies.
      if (faces_in_depth >= kMinFacesSeen && face_width_px(box, um) >= Scalar(2 * kFaceSeenPx) &&
          only_support(c.u0, c.u1))
        continue;
      // Depth evidence, where the sensor shows the face at all (never required): when the
      // face goes on in depth past the run's outer end by more than the filters' reach,
      // the run is only the foot end of a face whose top did not show in colour (low
      // light), and its outer end is not the notch. A miss, not a false notch.
      if (face_width_px(box, um) >= Scalar(kFaceSeenPx) &&
          elevated(depth, c.u0, c.u1, scan_row, belt_max) >= 2) {
        const int side = outer_side(box, um, prot);
        const int reach = rg + rb + rx + 2;
        const int from = side > 0 ? c.u1 + 1 : c.u0 - reach - 1;
        if (side != 0 && elevated(depth, from, from + reach, scan_row, belt_max) > reach) continue;
      }
      Notch<Scalar> n;
      if (!localise(color, depth, box, c, prot, belt_max, n)) continue;
      if (out.notches.size() >= std::min(out.notches.capacity(), std::size_t(core_.cell().max_notches)))
        return DetectionStatus::TooManyNotches;  // the cell's limit, not what a reused result holds
      out.notches.push_back(n);
    }
    std::sort(out.notches.begin(), out.notches.end(),
              [](const Notch<Scalar>& a, const Notch<Scalar>& b) { return a.world.y() > b.world.y(); });
    // Thesis 4.3: stack dimensions.
    const auto lead = core_.leading_end(depth, box);
    const Scalar length = core_.line_length(depth, box);
    fill_stack_dimensions(out, core_.camera(), core_.world_T_camera(),
                          Scalar(core_.cell().envelope_thickness), length, lead, core_.downstream_u());
    return DetectionStatus::Ok;
  }

  /// Runs of scan-row pixels above the support (holes bridged), grouped over the rows
  /// like the colour runs, kept where a face can be resolved in depth (see run()).
  void find_depth_candidates(const EnvelopeBox<Scalar>& box, int nscan, float mid_level) noexcept {
    druns_.clear();
    dcands_.clear();
    const int n = iso_.width;
    for (int k = 0; k < nscan; ++k) {
      const auto& st = dstate_[std::size_t(k)];
      int start = -1, last = -1;
      for (int i = 0; i <= n; ++i) {
        const std::uint8_t q = i < n ? st[std::size_t(i)] : kNoRow;
        if (q == kAbove) {
          if (start < 0) start = i;
          last = i;
        } else if (q != kHole && start >= 0) {  // a hole inside a face is bridged
          if (druns_.size() < druns_.capacity()) druns_.push_back({iso_.x + start, iso_.x + last, k});
          start = -1;
        }
      }
    }
    std::sort(druns_.begin(), druns_.end(), [](const Run& a, const Run& b) { return a.u0 < b.u0; });
    for (const Run& r : druns_) {
      if (!dcands_.empty() && r.u0 <= dcands_.back().u1 + 1) {
        dcands_.back().u1 = std::max(dcands_.back().u1, r.u1);
        dcands_.back().rows |= 1u << r.row;
      } else if (dcands_.size() < dcands_.capacity()) {
        dcands_.push_back({r.u0, r.u1, 1u << r.row, true});
      }
    }
    std::size_t keep = 0;
    for (const Candidate& c : dcands_) {
      int hits = 0;
      for (int k = 0; k < nscan; ++k) hits += (c.rows >> k) & 1u;
      if (hits < p_.min_scan_hits) continue;
      if (c.u0 <= iso_.x + 1 || c.u1 >= iso_.x + iso_.width - 2) continue;  // cut by the isolation
      const Scalar um = Scalar(c.u0 + c.u1) / 2;
      if (Scalar(c.u1 - c.u0 + 1) > max_width_px(box, um) + Scalar(p_.width_margin_px)) continue;
      // The face's top edge: the run reaches the stack tops' mid level on some scan row.
      float hmax = 0;
      for (int k = 0; k < nscan; ++k)
        for (int u = c.u0; u <= c.u1; ++u)
          hmax = std::max(hmax, dheight_[std::size_t(k)][std::size_t(u - iso_.x)]);
      if (hmax < mid_level) continue;
      dcands_[keep++] = c;
    }
    dcands_.resize(keep);
  }

  /// Whether depth reads the support, and nothing else (no hole, nothing above it), on
  /// every pixel u0..u1 of the middle scan row (the states of the last scan).
  bool only_support(int u0, int u1) const noexcept {
    for (int u = u0; u <= u1; ++u) {
      const int i = u - iso_.x;
      if (i < 0 || i >= std::min(iso_.width, kMaxRow)) return false;
      if (dstate_[1][std::size_t(i)] != kSupport) return false;
    }
    return true;
  }

  /// Pixels u0..u1 of the middle scan row that stand above the support in depth.
  template <typename RowFn>
  int elevated(const cv::Mat& depth, int u0, int u1, const RowFn& scan_row, float belt_max) const noexcept {
    int cnt = 0;
    for (int u = u0; u <= u1; ++u) {
      float h = 0;
      if (core_.height_at(depth, u, scan_row(1, u), h) && h > belt_max) ++cnt;
    }
    return cnt;
  }

  /// Image-u direction (±1) of a notch's outer edge at column u: the face turned away
  /// from the camera along the belt (thesis 4.1's true notch); 0 when undecidable.
  int outer_side(const EnvelopeBox<Scalar>& box, Scalar u, Scalar prot) const noexcept {
    const Scalar ve = box.edge_v0 + box.edge_slope * u;
    const auto pm = detail::pixel_on_plane(core_.camera(), core_.world_T_camera(), u,
                                           ve + Scalar(core_.notch_v()) * prot / 2, box.top_height);
    if (!pm) return 0;
    return (pm->y() > core_.world_T_camera().translation().y() ? 1 : -1) * core_.downstream_u();
  }

  /// Width (px along the row) of a notch face's top-to-foot projection at column u.
  Scalar face_width_px(const EnvelopeBox<Scalar>& box, Scalar u) const noexcept {
    return max_width_px(box, u) - Scalar(1) - Scalar(p_.width_margin_px);
  }

  /// The widest strip a notch at column u can show: its side face's top-to-foot projection
  /// plus the top sliver and a margin (the thesis's fixed 50 px, derived from the geometry).
  Scalar max_width_px(const EnvelopeBox<Scalar>& box, Scalar u) const noexcept {
    const Scalar v = box.edge_v0 + box.edge_slope * u;
    const auto p = detail::pixel_on_plane(core_.camera(), core_.world_T_camera(), u, v, box.top_height);
    if (!p) return Scalar(p_.width_margin_px);
    const Vector3<Scalar> foot(p->x(), p->y(), box.support_height);
    const auto a = detail::world_to_pixel(core_.camera(), core_.world_T_camera(), *p);
    const auto b = detail::world_to_pixel(core_.camera(), core_.world_T_camera(), foot);
    if (!a || !b) return Scalar(p_.width_margin_px);
    return std::abs(a->x() - b->x()) + Scalar(1) + Scalar(p_.width_margin_px);
  }

  /// Sub-pixel outer edge over the notch's rows, then the world position.
  bool localise(const cv::Mat& color, const cv::Mat& depth, const EnvelopeBox<Scalar>& line_box,
                const Candidate& c, Scalar prot, float belt_max, Notch<Scalar>& n) noexcept {
    // The notch is at its own stack's top height (stacks differ by millimetres, which
    // off-centre move the ray's along-belt crossing by as much): the line-wide plane,
    // raised or lowered to the depth of the stack top just downstream of the notch.
    EnvelopeBox<Scalar> box = line_box;
    local_top(depth, Scalar(c.u0 + c.u1) / 2, box);
    const auto& cam = core_.camera();
    const auto& T = core_.world_T_camera();
    const int nv = core_.notch_v();
    const Scalar um = Scalar(c.u0 + c.u1) / 2;
    const Scalar ve = box.edge_v0 + box.edge_slope * um;
    // Outer side: the face turned away from the camera centre along the belt.
    const auto pm = detail::pixel_on_plane(cam, T, um, ve + Scalar(nv) * prot / 2, box.top_height);
    if (!pm) return false;
    const int side_y = pm->y() > T.translation().y() ? 1 : -1;
    const int side = side_y * core_.downstream_u();
    // Width of the top sliver (one envelope thickness) in pixels.
    const auto q0 = detail::world_to_pixel(cam, T, *pm);
    const auto q1 = detail::world_to_pixel(
        cam, T, Vector3<Scalar>(*pm + Vector3<Scalar>(0, Scalar(core_.cell().envelope_thickness), 0)));
    if (!q0 || !q1) return false;
    const float wt = float(std::abs(q1->x() - q0->x()));
    // Line-top colour next to the notch (the sliver's brightness).
    const int rtop = int(std::lround(double(ve))) - nv * 3;
    if (rtop < 0 || rtop >= color.rows) return false;
    const auto c_top = lin_mean3(color, rtop, int(std::lround(double(um))));
    const int ra = int(std::ceil(double(ve) + nv * p_.fit_row_min * double(prot)));
    const int rbnd = int(std::floor(double(ve) + nv * p_.fit_row_max * double(prot)));
    const int r_lo = std::min(ra, rbnd), r_hi = std::max(ra, rbnd);
    int npts = 0;
    const int pad = 3;
    int nwide = 0;
    // The belt | sliver | face model, seeded per row by the face's outer end in depth or,
    // from colour alone, by the run's outer end; the strip's own profile model (below) where
    // the face is seen nearly edge-on (narrower than kFaceSeenPx): there the model's face
    // term has no pixels of its own.
    const bool model_fit = c.from_depth || face_width_px(box, um) >= Scalar(kFaceSeenPx);
    if (model_fit) {
      npts = seeded_rows(color, depth, c, side, r_lo, r_hi, wt, rtop, belt_max, c.from_depth);
      nwide = npts;
      for (int i = 0; i < npts; ++i) wide_[std::size_t(i)] = true;
    }
    for (int r = r_lo; r <= r_hi && npts < kMaxFit && !model_fit; ++r) {
      if (r < 0 || r >= color.rows) continue;
      const int a0 = c.u0 - 1, a1 = c.u1 + 1;  // the filtered run, a little wider
      const int outer_end = side > 0 ? a1 : a0;
      // Outer background: median of pixels just beyond the run on the outer side.
      int m = 0;
      for (int k = 2; k <= 8; ++k) {
        const int u = outer_end + side * k;
        if (u < 0 || u >= color.cols) continue;
        const auto px = lin(color, r, u);
        for (int ch = 0; ch < 3; ++ch) med_[std::size_t(ch)][std::size_t(m)] = px[std::size_t(ch)];
        ++m;
      }
      if (m < 3) continue;
      const auto bgo = detail::median_colour(med_, std::size_t(m));
      // Direction of the strip's colour from the background.
      float best = 0;
      std::array<float, 3> cmax{{0, 0, 0}};
      for (int u = a0; u <= a1; ++u) {
        if (u < 0 || u >= color.cols) continue;
        const auto px = lin(color, r, u);
        const float d = detail::colour_distance(px, bgo);
        if (d > best) {
          best = d;
          cmax = px;
        }
      }
      if (best < float(p_.min_contrast) * 0.5f) continue;
      std::array<float, 3> dir{
          {(cmax[0] - bgo[0]) / best, (cmax[1] - bgo[1]) / best, (cmax[2] - bgo[2]) / best}};
      const auto proj = [&](const std::array<float, 3>& px) {
        return (px[0] - bgo[0]) * dir[0] + (px[1] - bgo[1]) * dir[1] + (px[2] - bgo[2]) * dir[2];
      };
      const int w0 = a0 - pad, w1 = a1 + pad;
      if (w0 < 0 || w1 >= color.cols) continue;
      float s[kMaxProfile];
      const int len = w1 - w0 + 1;
      if (len > kMaxProfile) continue;
      float smax = 0;
      int imax = 0;
      for (int i = 0; i < len; ++i) {
        s[i] = proj(lin(color, r, w0 + i));
        if (s[i] > smax) {
          smax = s[i];
          imax = i;
        }
      }
      // Raw run: contiguous pixels around the peak clearly above the belt. Side faces are
      // darker than tops (lit from above), so the bar is a fraction of the top level.
      const float btop = std::max(proj(c_top), 0.0f);
      const float bar = 0.15f * std::max(smax, btop);
      int ia = imax, ib = imax;
      while (ia > 0 && s[ia - 1] > bar) --ia;
      while (ib < len - 1 && s[ib + 1] > bar) ++ib;
      float e = 0;
      // The face's plateau (its interior, without the sliver and the partial pixels).
      float bface = 0;
      if (ib - ia + 1 >= 5) {
        int mm = 0;
        for (int i = ia + 1; i <= ib - 1; ++i) med_[0][std::size_t(mm++)] = s[i];
        std::nth_element(med_[0].begin(), med_[0].begin() + mm / 2, med_[0].begin() + mm);
        bface = med_[0][std::size_t(mm / 2)];
      }
      // A face as bright as the belt (a bright belt) leaves only the sliver: narrow model.
      const bool wide = ib - ia + 1 >= 5 && bface > std::max(bar, 0.2f * btop);
      if (wide) {
        // Wide strip: anchor two pixels inside the outer end.
        // The notch's top is the same paper under the same light as the line top next to it.
        const float bt = btop > 0 ? btop : bface;
        float sum = 0;
        if (side > 0) {
          const int k = ib - 2;
          for (int i = k + 1; i < len; ++i) sum += s[i];
          e = float(w0 + k) + 0.5f + wt + (sum - wt * bt) / bface;
        } else {
          const int k = ia + 2;
          for (int i = 0; i < k; ++i) sum += s[i];
          e = float(w0 + k) - 0.5f - wt - (sum - wt * bt) / bface;
        }
      } else {
        // Narrow strip: its excess and centroid; the outer edge is half its width out.
        const float bref = std::max(smax, btop);
        float sum = 0, mom = 0;
        for (int i = std::max(0, ia - 2); i <= std::min(len - 1, ib + 2); ++i) {
          sum += s[i];
          mom += s[i] * float(w0 + i);
        }
        if (!(sum > 0)) continue;
        const float w = sum / bref;
        e = mom / sum + float(side) * 0.5f * w;
      }
      fx_[std::size_t(npts)] = float(r);
      fy_[std::size_t(npts)] = e;
      fw_[std::size_t(npts)] = 1.0f;
      wide_[std::size_t(npts)] = wide;
      nwide += wide ? 1 : 0;
      ++npts;
    }
    // The wide-row model is exact for a uniform face; the narrow-row centroid assumes one
    // brightness across sliver and face. Use narrow rows only when wide ones are too few.
    if (nwide >= 3)
      for (int i = 0; i < npts; ++i)
        if (!wide_[std::size_t(i)]) fw_[std::size_t(i)] = 0.0f;
    double a = 0, b = 0, rms = 0;
    int used = 0;
    const bool colour_ok =
        detail::robust_line_fit(fx_.data(), fy_.data(), fw_.data(), npts, 3, 0.5f, a, b, rms, used);
    // Middle of the protrusion: halfway between the line edge and the tip, on the top plane.
    const Scalar v_mid = ve + Scalar(nv) * prot / 2;
    const Scalar half_e = Scalar(core_.cell().envelope_thickness) / 2;
    std::optional<Scalar> y_mid;  // the notch envelope's mid-plane, y_W
    if (colour_ok) {
      const auto P = core_.on_top(box, Scalar(a + b * double(v_mid)), v_mid);
      if (P) y_mid = P->y() - Scalar(side_y) * half_e;
    }
    if (c.from_depth) {
      // The face seen in depth: its y_W (the face is the plane y_W = const) and how far
      // that can be trusted. The colour edge refines it only within that reach; beyond it
      // the colour edge is something else (the face's foot, glare-lit belt) and depth wins.
      float y_face = 0, tol = 0;
      int nd = 0;
      if (depth_face_y(depth, box, c, side, um, ve, prot, belt_max, y_face, tol, nd)) {
        const Scalar y_d = Scalar(y_face) + Scalar(side_y) * half_e;
        if (!y_mid || std::abs(*y_mid - y_d) > Scalar(tol)) {
          y_mid = y_d;
          used = nd;
          rms = 0;
        }
      }
    }
    if (!y_mid) return false;
    // Along the belt from the outer edge; across from the world edge (lens-free).
    Vector3<Scalar> w = core_.notch_point(box, *y_mid);
    const Vector3<Scalar> pc = T.linear().transpose() * (w - T.translation());
    const auto px = cam.project(pc);
    if (!px) return false;
    n.world = w;
    n.camera = pc;
    n.pixel = *px;
    {
      // The outer edge's pixel at the middle of the protrusion (from the point found).
      const Vector3<Scalar> edge_w(w.x(), w.y() + Scalar(side_y) * half_e, w.z());
      const auto pe = detail::world_to_pixel(cam, T, edge_w);
      n.outer_edge_pixel = pe ? *pe : *px;
    }
    n.outer_side = side;
    n.edge_rows = used;
    n.edge_rms = Scalar(rms);
    return true;
  }

  /**
   * @brief Per-row outer edges of a notch (see localise()), from the raw colour around
   * the face's outer end, seeded in depth (@p from_depth) or in colour (colour_seed()):
   * each row's linear colour on the 7 px around that end is fitted, in all three channels, by the exact area-sampling model
   * belt | top sliver (one envelope thickness, the notch's stack's top colour) | face
   * (its colour measured inside the depth segment), the edge position being the one
   * unknown. Unlike one projection direction, this holds when the face is darker than
   * the belt and the sliver brighter (a bright belt), or the face as bright as the belt.
   * @return the number of rows written to fx_/fy_/fw_.
   */
  int seeded_rows(const cv::Mat& color, const cv::Mat& depth, const Candidate& c, int side, int r_lo,
                  int r_hi, float wt, int rtop, float belt_max, bool from_depth) noexcept {
    int npts = 0;
    for (int r = r_lo; r <= r_hi && npts < kMaxFit; ++r) {
      if (r < 0 || r >= color.rows) continue;
      // This row's face segment: its outer end and its length, in depth or in colour.
      int o = -1, len = 1;
      if (from_depth) {
        for (int u = c.u0 - 2; u <= c.u1 + 2; ++u) {
          float h = 0;
          if (core_.height_at(depth, u, r, h) && h > belt_max && (side > 0 || o < 0)) o = u;
        }
        if (o < 0) continue;
        for (int u = o - side; std::abs(u - o) <= c.u1 - c.u0 + 4; u -= side) {
          float h = 0;
          const bool ok = core_.height_at(depth, u, r, h);
          if (ok && !(h > belt_max)) break;
          len = std::abs(u - o) + 1;
        }
      } else if (!colour_seed(color, c, side, r, rtop, o, len)) {
        continue;
      }
      constexpr int kHalf =
          3;  // the window: the seed ± 3 px (the depth sensor's smear, the colour seed's pixel)
      if (o - kHalf - 9 < 0 || o + kHalf + 9 >= color.cols) continue;
      // Belt beyond the edge; the face's colour well inside it; the sliver's colour: the
      // line top just downstream of the notch, the notch's own stack (a notch ends its
      // stack; upstream of it the next stack starts, maybe another colour).
      int m = 0;
      for (int k = kHalf + 1; k <= kHalf + 7; ++k) {
        const auto px = lin(color, r, o + side * k);
        for (int ch = 0; ch < 3; ++ch) med_[std::size_t(ch)][std::size_t(m)] = px[std::size_t(ch)];
        ++m;
      }
      const auto bg = detail::median_colour(med_, std::size_t(m));
      m = 0;
      for (int k = kHalf; k <= std::max(kHalf, len - 3); ++k) {
        const int u = o - side * k;
        if (u < 0 || u >= color.cols) break;
        const auto px = lin(color, r, u);
        for (int ch = 0; ch < 3; ++ch) med_[std::size_t(ch)][std::size_t(m)] = px[std::size_t(ch)];
        ++m;
      }
      const auto face = m > 0 ? detail::median_colour(med_, std::size_t(m)) : bg;
      const auto top = lin_mean3(color, rtop, int(std::lround(double(o + 3 * core_.downstream_u()))));
      std::array<float, 3> df{}, dt{};
      for (int ch = 0; ch < 3; ++ch) {
        df[std::size_t(ch)] = face[std::size_t(ch)] - bg[std::size_t(ch)];
        dt[std::size_t(ch)] = top[std::size_t(ch)] - bg[std::size_t(ch)];
      }
      const float ct = std::sqrt(dt[0] * dt[0] + dt[1] * dt[1] + dt[2] * dt[2]);
      if (!(ct >= float(p_.min_contrast) * 0.5f)) continue;
      float prof[2 * kHalf + 1][3];
      for (int i = 0; i <= 2 * kHalf; ++i) {
        const auto px = lin(color, r, o - kHalf + i);
        for (int ch = 0; ch < 3; ++ch) prof[i][ch] = px[std::size_t(ch)] - bg[std::size_t(ch)];
      }
      // Coverage of pixel [x − ½, x + ½] by the interval [a, b].
      const auto cover = [](float x, float a, float b) {
        return std::max(0.0f, std::min(x + 0.5f, b) - std::max(x - 0.5f, a));
      };
      const float x0 = float(o - kHalf), x1 = float(o + kHalf);
      const auto cost = [&](float e) {
        // side > 0: face below e − wt, sliver [e − wt, e], belt beyond; mirrored for side < 0.
        float sum = 0;
        for (int i = 0; i <= 2 * kHalf; ++i) {
          const float x = x0 + float(i);
          const float cf = side > 0 ? cover(x, x0 - 1, e - wt) : cover(x, e + wt, x1 + 1);
          const float cs = side > 0 ? cover(x, e - wt, e) : cover(x, e, e + wt);
          for (int ch = 0; ch < 3; ++ch) {
            const float d = prof[i][ch] - cf * df[std::size_t(ch)] - cs * dt[std::size_t(ch)];
            sum += d * d;
          }
        }
        return sum;
      };
      float best_e = 0, best_c = std::numeric_limits<float>::max();
      for (float e = x0 + 0.5f; e <= x1 - 0.5f; e += 0.125f) {
        const float cc = cost(e);
        if (cc < best_c) {
          best_c = cc;
          best_e = e;
        }
      }
      for (float e = best_e - 0.125f; e <= best_e + 0.125f; e += 0.0125f) {
        const float cc = cost(e);
        if (cc < best_c) {
          best_c = cc;
          best_e = e;
        }
      }
      // Not this row's edge: the edge within a pixel of the window's ends (the depth end
      // is off by more than its smear, as where the sensor mixes rows near the notch's
      // tip), or the model explaining less than three quarters of the window's signal.
      float energy = 0;
      for (int i = 0; i <= 2 * kHalf; ++i)
        for (int ch = 0; ch < 3; ++ch) energy += prof[i][ch] * prof[i][ch];
      if (best_e < x0 + 1.0f || best_e > x1 - 1.0f || !(best_c <= 0.25f * energy)) continue;
      fx_[std::size_t(npts)] = float(r);
      fy_[std::size_t(npts)] = best_e;
      fw_[std::size_t(npts)] = 1.0f;
      ++npts;
    }
    return npts;
  }

  /**
   * @brief The outer end of a notch's strip on image row @p r from colour alone: the
   * outermost pixel, walking in from the belt beyond the candidate's outer end, whose
   * linear colour differs from that belt by more than a third of the line top's contrast
   * (the top sliver, a fraction of a pixel, mixes at least that much into its pixel or
   * the next one), and how far the strip goes on inward (for the face colour).
   * @return false when the row shows no such pixel within the candidate.
   */
  bool colour_seed(const cv::Mat& color, const Candidate& c, int side, int r, int rtop, int& o,
                   int& len) noexcept {
    const int outer_end = side > 0 ? c.u1 : c.u0;
    const int w = c.u1 - c.u0 + 1;
    // The belt beyond the end, as far as the image goes (a notch near its border).
    const int far = std::min(kSeedBeltFar, side > 0 ? color.cols - 1 - outer_end : outer_end);
    if (far < kSeedBeltNear + 2) return false;
    int m = 0;
    for (int k = kSeedBeltNear; k <= far; ++k) {
      const auto px = lin(color, r, outer_end + side * k);
      for (int ch = 0; ch < 3; ++ch) med_[std::size_t(ch)][std::size_t(m)] = px[std::size_t(ch)];
      ++m;
    }
    const auto bg = detail::median_colour(med_, std::size_t(m));
    const auto top = lin_mean3(color, rtop, outer_end - side * 2 + 3 * core_.downstream_u());
    const float thr = std::max(detail::colour_distance(top, bg) / 3.0f, float(p_.min_contrast) * 0.5f);
    o = -1;
    for (int k = -kSeedBeltNear + 1; k <= w + 2; ++k) {
      const int u = outer_end - side * k;
      if (u < 0 || u >= color.cols) return false;
      if (detail::colour_distance(lin(color, r, u), bg) > thr) {
        o = u;
        break;
      }
    }
    if (o < 0) return false;
    len = 1;
    int gap = 0;
    for (int u = o - side; std::abs(u - o) < w + 2 && u >= 0 && u < color.cols; u -= side) {
      if (detail::colour_distance(lin(color, r, u), bg) > 0.5f * thr) {
        len = std::abs(u - o) + 1;
        gap = 0;
      } else if (++gap > 1) {
        break;
      }
    }
    return true;
  }

  /**
   * @brief Moves @p box's stack-top plane to the height of the stack top just downstream
   * of column @p um (the notch's own stack: a notch ends it), from depth: the median
   * height of a patch of the line top there. Unchanged when the patch has too few
   * readings at stack-top height.
   */
  void local_top(const cv::Mat& depth, Scalar um, EnvelopeBox<Scalar>& box) noexcept {
    const float lo = float(box.support_height + Scalar(0.5) * (box.top_height - box.support_height));
    const float hi = float(box.top_height + Scalar(0.5) * (box.top_height - box.support_height));
    const int nv = core_.notch_v();
    int m = 0;
    for (int du = kTopPatchNear; du <= kTopPatchFar; du += 2) {
      const int u = int(std::lround(double(um))) + core_.downstream_u() * du;
      const Scalar ve = box.edge_v0 + box.edge_slope * Scalar(u);
      for (int dv = kTopPatchNear; dv <= kTopPatchFar && m < kMedMax; dv += 3) {
        const int v = int(std::lround(double(ve))) - nv * dv;
        float h = 0;
        if (core_.height_at(depth, u, v, h) && h > lo && h < hi) dy_[std::size_t(m++)] = h;
      }
    }
    if (m < kMinTopPatch) return;
    std::nth_element(dy_.begin(), dy_.begin() + m / 2, dy_.begin() + m);
    const Scalar h = Scalar(dy_[std::size_t(m / 2)]);
    // The line's plane normal (a tilted mount), through the patch's centre at that height:
    // a plane fitted over stacks of different heights can lean, and only its local
    // height near the notch is the notch's.
    const Scalar uc = um + Scalar(core_.downstream_u() * (kTopPatchNear + kTopPatchFar) / 2);
    const Scalar vc = box.edge_v0 + box.edge_slope * uc - Scalar(nv * (kTopPatchNear + kTopPatchFar) / 2);
    const auto pc = detail::pixel_on_plane(core_.camera(), core_.world_T_camera(), uc, vc, h);
    if (!pc) return;
    box.top_offset = box.top_normal.dot(*pc);
    box.top_height = h;
  }

  /**
   * @brief y_W of a notch's side face seen in depth (see localise()): every face pixel of
   * the middle half of the protrusion's rows (away from the line top and the belt beyond
   * the tip, which the sensor's smoothing mixes in), except the two outermost of each row
   * (the occluding top edge, smeared by the sensor), deprojected; the median, then the
   * mean within 3 MAD of it.
   * @param[out] tol how far a colour refinement may move it: three standard errors of that
   *             mean, and at least the along-belt footprint of one pixel there (stereo
   *             depth resolves no finer across a depth edge).
   */
  bool depth_face_y(const cv::Mat& depth, const EnvelopeBox<Scalar>& box, const Candidate& c, int side,
                    Scalar um, Scalar ve, Scalar prot, float belt_max, float& y_face, float& tol,
                    int& count) noexcept {
    const int nv = core_.notch_v();
    const int ra = int(std::ceil(double(ve) + nv * 0.25 * double(prot)));
    const int rbnd = int(std::floor(double(ve) + nv * 0.75 * double(prot)));
    const int r_lo = std::min(ra, rbnd), r_hi = std::max(ra, rbnd);
    int m = 0, rows = 0;
    const int trim = std::max(1, p_.depth_edge_px);
    for (int r = r_lo; r <= r_hi; ++r) {
      // This row's face segment: from the outermost pixel above the support inward while
      // the pixels stay above it (holes bridged); both of its ends are depth edges (the
      // occluding top edge outside, the ray leaving the face past the notch's tip inside).
      int o = -1;
      for (int u = c.u0 - 2; u <= c.u1 + 2; ++u) {
        float h = 0;
        if (core_.height_at(depth, u, r, h) && h > belt_max && (side > 0 || o < 0)) o = u;
      }
      if (o < 0) continue;
      int in = o;
      for (int u = o - side;; u -= side) {
        if (std::abs(u - o) > c.u1 - c.u0 + 4) break;
        float h = 0;
        const bool ok = core_.height_at(depth, u, r, h);
        if (ok && !(h > belt_max)) break;
        if (ok) in = u;
      }
      // Only the outer half: the outer end is the top edge, the same column on every row,
      // so the sensor smears it along the row only; the inner end moves from row to row
      // (the ray leaves the face past the tip at a different height on each), and the
      // sensor's smoothing across rows smears it over several pixels.
      const int len = std::abs(o - in) + 1;
      const int clean = len / 2 - trim;
      if (clean < 2 * trim) continue;  // too short for depth to place it: colour does
      ++rows;
      const int lo = side > 0 ? o - trim - clean + 1 : o + trim, hi = lo + clean - 1;
      for (int u = lo; u <= hi && m < kMedMax; ++u) {
        float y = 0;
        if (core_.along_belt_at(depth, u, r, y)) dy_[std::size_t(m++)] = y;
      }
    }
    // Fewer than 16 values: their shortest half says little about the spread.
    if (rows < 2 || m < 16) return false;
    // The shortest half (the densest cluster): the face's pixels all share its y, while
    // pixels the sensor mixed with the deeper belt beyond either depth edge spread to one
    // side only (away from the camera), which would pull a median or mean.
    std::sort(dy_.begin(), dy_.begin() + m);
    const int hlen = (m + 1) / 2;
    int best = 0;
    for (int i = 1; i + hlen - 1 < m; ++i)
      if (dy_[std::size_t(i + hlen - 1)] - dy_[std::size_t(i)] <
          dy_[std::size_t(best + hlen - 1)] - dy_[std::size_t(best)])
        best = i;
    double sum = 0;
    const int k = hlen;
    for (int i = best; i < best + hlen; ++i) sum += double(dy_[std::size_t(i)]);
    y_face = float(sum / k);
    // The spread from the shortest half's range (1.349 σ for normal scatter), which the
    // smeared pixels widen: few face pixels, all close to a depth edge, give a wide one.
    const float sig = (dy_[std::size_t(best + hlen - 1)] - dy_[std::size_t(best)]) / 1.349f;
    const float se = sig / std::sqrt(float(k));
    // A side face is a plane y_W = const: its pixels scatter in y_W only by the depth
    // noise, σ_y = σ_z·|(R·ray).y| (the stereo model of depth_uncertainty.hpp at this
    // depth). A wider scatter is not a face seen in depth (a flat strip, a slanted
    // surface): no position from depth.
    {
      const auto pc = core_.on_top(box, um, ve + Scalar(nv) * prot / 2);
      if (!pc) return false;
      const Vector3<Scalar> d = pc->matrix() - core_.world_T_camera().translation();
      const Scalar z = (core_.world_T_camera().linear().transpose() * d).z();
      const Scalar sz = depth_sigma(noise_, z);
      const Scalar ay = std::abs(d.y()) / std::max(z, Scalar(1e-6));
      const float sy = float(sz * ay) + float(core_.depth_scale() * ay);  // noise and one depth unit
      if (!(sig <= 3 * sy)) return false;
    }
    // One pixel along the belt at the notch, on the stack-top plane.
    const Scalar v_mid = ve + Scalar(nv) * prot / 2;
    const auto p0 = core_.on_top(box, um, v_mid), p1 = core_.on_top(box, um + Scalar(1), v_mid);
    const float px_m = p0 && p1 ? float(std::abs(p1->y() - p0->y())) : 0.0f;
    tol = std::max(3 * se, px_m);
    count = k;
    return true;
  }

  std::array<float, 3> lin(const cv::Mat& img, int row, int col) const noexcept {
    const cv::Vec3b& p = img.at<cv::Vec3b>(row, col);
    return {lut_[p[0]], lut_[p[1]], lut_[p[2]]};
  }
  std::array<float, 3> lin_mean3(const cv::Mat& img, int row, int col) const noexcept {
    row = std::min(std::max(row, 0), img.rows - 1);
    std::array<float, 3> m{{0, 0, 0}};
    for (int d = -1; d <= 1; ++d) {
      const auto p = lin(img, row, std::min(std::max(col + d, 0), img.cols - 1));
      for (int c = 0; c < 3; ++c) m[std::size_t(c)] += p[std::size_t(c)] / 3.0f;
    }
    return m;
  }

  static constexpr int kStep = 8;
  static constexpr int kMaxRow = 4096;
  static constexpr int kMedMax = 512;
  static constexpr int kMaxFit = 256;
  static constexpr int kMaxProfile = 512;
  static constexpr int kMinBelt = 8;
  static constexpr int kFaceSeenPx =
      6;  // a face this wide (px) shows in depth, and gives the model fit pixels
  static constexpr int kMedianSlackPx = 8;
  static constexpr double kBeltRefTolerance =
      0.15;  // belt pixels: within this share of the top/belt contrast of the reference  // running belt median: half-window beyond the widest strip (px)
  static constexpr int kSeedBeltNear =
      4;  // colour seed: belt sampled this far beyond the run's outer end ...
  static constexpr int kSeedBeltFar = 10;  // ... to this far (px), past the filters' spread
  static constexpr int kTopPatchNear =
      6;  // local stack top: patch from this far from the notch and the edge ...
  static constexpr int kTopPatchFar = 40;  // ... to this far (px)
  static constexpr int kMinTopPatch = 16;
  static constexpr int kMinFacesSeen =
      2;  // faces placed in depth before depth may veto a colour run  // readings needed for a local stack-top height
  static constexpr int kZoneStep = 32;         // column step of the colour-zone search (px)
  static constexpr double kBandSlopeRows = 8;  // rows a filtered chunk may add to the scan band (px)

  HardwareNotchParams p_;
  detail::DetectionCore<Scalar> core_;
  StereoNoiseModel<Scalar> noise_{};  // params().depth_noise in Scalar
  detail::FilterChain chain_{};       // params().gaussian_* / bilateral_* / box_ksize
  detail::BandFilterScratch filt_{};  // the filter stage's images
  cv::Rect iso_{};
  std::array<std::uint8_t, kMaxRow> cover_{};  // per isolation column: scan rows with a notch-wide run
  std::array<std::uint8_t, kMaxRow> blind_{};  // ... and rows under a run wider than any notch
  std::vector<Candidate> cands_, dcands_;
  std::vector<Run> druns_;
  static constexpr std::uint8_t kNoRow = 0, kHole = 1, kSupport = 2, kAbove = 3;
  std::array<std::array<std::uint8_t, kMaxRow>, 3> dstate_{};
  std::array<std::array<float, kMaxRow>, 3> dheight_{};
  std::array<float, kMedMax> dy_{};
  std::array<int, kMaxRow> rowv_{};
  std::array<float, kMaxRow> score_{};
  std::array<bool, kMaxRow> belt_{};
  std::array<bool, kMaxRow> near_ref_{};  // scan pixels near the edge-on belt reference
  std::array<std::array<float, 3>, kMaxRow / kStep + 2> bg_{};
  std::array<float, kMaxRow / kStep + 2> contrast_{};
  std::array<std::array<float, 3>, kMaxRow / kStep + 2> outer_bg_{};  // the outermost scan row's belt colour
  std::array<float, kMaxRow / kStep + 2> outer_tol_{};                // ... and its belt tolerance
  std::array<std::array<float, kMedMax>, 3> med_{};
  std::array<cv::Vec3b, kMedMax> bytes_{};  // 8-bit colours for the running belt median
  detail::ByteMedian byte_median_{};
  std::array<float, kMaxFit> fx_{}, fy_{}, fw_{};
  std::array<bool, kMaxFit> wide_{};
  std::array<float, 256> lut_{};
};

STACKPICK_DOUBLE_ALIAS(HardwareNotchDetector);

}  // namespace stackpick
