/**
 * @file
 * @brief The shared depth front end of both notch pipelines (detail::DetectionCore): the
 * input checks, the depth segmentation of thesis section 4.2 step 1 (minimum depth →
 * height above the belt, Otsu-split, Suzuki contours, bounding box), the notch-side edge
 * of the line, the line's leading end, and the ray–plane deprojection at the stack-top
 * height (section 4.3). Everything per frame works in preallocated buffers.
 *
 * Over 500 lines because DetectionCore is one class whose members share its grid
 * buffers; its pieces (segmentation, edge fit, leading end, length) are each short.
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

#include "stackpick/core/error.hpp"
#include "stackpick/geometry/pose.hpp"
#include "stackpick/vision/camera_model.hpp"
#include "stackpick/vision/deprojection.hpp"
#include "stackpick/vision/detail/image_utils.hpp"
#include "stackpick/vision/detection_types.hpp"
#include "stackpick/vision/notch_cell_geometry.hpp"

namespace stackpick {
namespace detail {

/**
 * @brief The shared front end of both detectors: checked configuration, the depth
 * segmentation (thesis 4.2 step 1), the notch-side edge, the leading end, stack heights.
 */
template <typename Scalar_>
class DetectionCore {
 public:
  using Scalar = Scalar_;

  DetectionCore(const CameraModel<Scalar>& camera, const Pose<Scalar>& world_T_camera, Scalar depth_scale,
                const cv::Rect& roi, const NotchCellGeometry& cell)
      : cam_(camera),
        T_(world_T_camera),
        depth_scale_(depth_scale),
        cell_(cell),
        deproj_(camera, world_T_camera, depth_scale, plane_params()) {
    validate_pose(T_, "world_T_camera");
    STACKPICK_CHECK(std::isfinite(depth_scale) && depth_scale > Scalar(0), "depth_scale",
                    "must be finite and positive");
    STACKPICK_CHECK(std::isfinite(cell.envelope_thickness) && cell.envelope_thickness >= 0,
                    "cell.envelope_thickness", "must be finite and non-negative");
    STACKPICK_CHECK(std::isfinite(cell.notch_offset) && cell.notch_offset > 0, "cell.notch_offset",
                    "must be finite and positive");
    STACKPICK_CHECK(std::isfinite(cell.min_stack_height) && cell.min_stack_height > 0,
                    "cell.min_stack_height", "must be finite and positive");
    STACKPICK_CHECK(std::isfinite(cell.max_stack_height) && cell.max_stack_height > cell.min_stack_height,
                    "cell.max_stack_height", "must be finite and above cell.min_stack_height");
    STACKPICK_CHECK(cell.max_notches > 0 && cell.max_notches <= 1000, "cell.max_notches",
                    "must be in 1..1000");
    const cv::Rect image(0, 0, camera.width(), camera.height());
    roi_ = roi.area() == 0 ? image : roi;
    STACKPICK_CHECK(roi.width >= 0 && roi.height >= 0, "roi", "negative size");
    STACKPICK_CHECK((roi_ & image) == roi_, "roi", "lies (partly) outside the image");
    STACKPICK_CHECK(roi_.width >= 32 && roi_.height >= 32, "roi", "must be at least 32x32 pixels");
    // Height coefficients: z_W = t_z + depth · (R·ray(u, v)).z on a stride grid.
    gw_ = (roi_.width + kStride - 1) / kStride;
    gh_ = (roi_.height + kStride - 1) / kStride;
    coeff_.assign(std::size_t(gw_) * std::size_t(gh_), std::numeric_limits<float>::quiet_NaN());
    coeff_y_.assign(coeff_.size(), std::numeric_limits<float>::quiet_NaN());
    for (int j = 0; j < gh_; ++j)
      for (int i = 0; i < gw_; ++i) {
        const auto ray = cam_.pixel_to_ray(
            Eigen::Matrix<Scalar, 2, 1>(Scalar(roi_.x + i * kStride), Scalar(roi_.y + j * kStride)));
        if (!ray) continue;
        const Vector3<Scalar> d = T_.linear() * *ray;
        coeff_[std::size_t(j) * std::size_t(gw_) + std::size_t(i)] = float(d.z());
        coeff_y_[std::size_t(j) * std::size_t(gw_) + std::size_t(i)] = float(d.y());
      }
    mask_ = cv::Mat::zeros(gh_ + 2, gw_ + 2, CV_8UC1);
    heights_.assign(coeff_.size(), 0.0f);
    hist_.assign(kBins, 0);
    hsum_.assign(kBins, 0.0);
    contours_.reserve(64);
    // The belt must run along the image rows (as in the reference cell) for the row scan.
    const auto centre = pixel_on_plane(cam_, T_, Scalar(roi_.x + roi_.width / 2),
                                       Scalar(roi_.y + roi_.height / 2), Scalar(0.1));
    STACKPICK_CHECK(bool(centre), "world_T_camera", "the camera does not look down at the belt plane");
    const auto p0 = world_to_pixel(cam_, T_, *centre);
    const auto py = world_to_pixel(cam_, T_, Vector3<Scalar>(*centre + Vector3<Scalar>(0, Scalar(0.05), 0)));
    const auto px = world_to_pixel(cam_, T_, Vector3<Scalar>(*centre - Vector3<Scalar>(Scalar(0.05), 0, 0)));
    STACKPICK_CHECK(p0 && py && px, "world_T_camera", "the belt is not in view");
    const Eigen::Matrix<Scalar, 2, 1> dy = *py - *p0, dx = *px - *p0;
    STACKPICK_CHECK(std::abs(dy.x()) > Scalar(2) * std::abs(dy.y()), "world_T_camera",
                    "the belt (+y_W) must run along the image rows (within about 25 degrees)");
    downstream_u_ = dy.x() > 0 ? 1 : -1;
    notch_v_ = dx.y() > 0 ? 1 : -1;  // image-v direction in which notches stick out (−x_W)
  }

  /// A 1024-point plane fit: the top height to ~0.05 mm at a quarter of the default cost.
  static DeprojectionParams<Scalar> plane_params() {
    DeprojectionParams<Scalar> p;
    p.plane_max_points = 1024;
    return p;
  }

  const cv::Rect& roi() const noexcept { return roi_; }
  const CameraModel<Scalar>& camera() const noexcept { return cam_; }
  const Pose<Scalar>& world_T_camera() const noexcept { return T_; }
  const NotchCellGeometry& cell() const noexcept { return cell_; }
  int downstream_u() const noexcept { return downstream_u_; }
  int notch_v() const noexcept { return notch_v_; }

  /// Image-type checks (configuration-like errors: the wrong kind of image, not bad data).
  void check_images(const cv::Mat& color, const cv::Mat& depth) const {
    STACKPICK_CHECK(!color.empty(), "color", "image is empty");
    STACKPICK_CHECK(!depth.empty(), "depth", "image is empty");
    STACKPICK_CHECK(color.type() == CV_8UC3, "color", "must be 8-bit 3-channel BGR (CV_8UC3)");
    STACKPICK_CHECK(depth.type() == CV_16UC1, "depth", "must be 16-bit single-channel (CV_16UC1)");
    STACKPICK_CHECK(color.size() == depth.size(), "depth", "size differs from the colour image");
    STACKPICK_CHECK(color.cols == cam_.width() && color.rows == cam_.height(), "color",
                    "size differs from the camera intrinsics");
    STACKPICK_CHECK(any_depth(depth), "depth", "has no valid (non-zero) pixel in the ROI");
  }

  /// Whether the ROI of @p depth holds any reading (stops at the first one: a frame
  /// with depth costs a few rows, not a count over the whole ROI).
  bool any_depth(const cv::Mat& depth) const noexcept {
    for (int v = roi_.y; v < roi_.y + roi_.height; ++v) {
      const auto* row = depth.ptr<std::uint16_t>(v) + roi_.x;
      std::uint16_t acc = 0;
      for (int u = 0; u < roi_.width; ++u) acc = std::uint16_t(acc | row[u]);
      if (acc != 0) return true;
    }
    return false;
  }

  /**
   * @brief Thesis 4.2 step 1: heights above W's z = 0 from depth on the kStride grid,
   * Otsu's split into support and stack tops, Suzuki contours (cv::findContours) of the
   * top mask, the largest one's bounding box.
   * @return false when no surface at least min_stack_height above the support exists.
   */
  bool segment(const cv::Mat& depth, EnvelopeBox<Scalar>& box) noexcept {
    // Only the bins the last frame filled are non-zero.
    if (hist_hi_ >= hist_lo_) {
      std::fill(hist_.begin() + hist_lo_, hist_.begin() + hist_hi_ + 1, 0);
      std::fill(hsum_.begin() + hist_lo_, hsum_.begin() + hist_hi_ + 1, 0.0);
    }
    int lo = kBins, hi = -1;
    const float tz = float(T_.translation().z());
    const float ds = float(depth_scale_);
    for (int j = 0; j < gh_; ++j) {
      const auto* row = depth.ptr<std::uint16_t>(roi_.y + j * kStride);
      for (int i = 0; i < gw_; ++i) {
        const std::size_t k = std::size_t(j) * std::size_t(gw_) + std::size_t(i);
        const std::uint16_t raw = row[roi_.x + i * kStride];
        const float a = coeff_[k];
        if (raw == 0 || !(std::isfinite(a))) {
          heights_[k] = std::numeric_limits<float>::quiet_NaN();
          continue;
        }
        const float h = tz + a * float(raw) * ds;
        heights_[k] = h;
        // floor() as truncation, on the bins' range only (where the two agree).
        const float x = (h - kHmin) / kBinWidth;
        if (x >= 0.0f && x < float(kBins)) {
          const int bin = int(x);
          ++hist_[std::size_t(bin)];
          hsum_[std::size_t(bin)] += double(h);
          lo = std::min(lo, bin);
          hi = std::max(hi, bin);
        }
      }
    }
    hist_lo_ = lo;
    hist_hi_ = hi;
    const int split = otsu_bin(hist_.data(), kBins);
    if (split < 0) return false;
    // Three height classes can be in view: the support, the stack tops and something
    // higher (the gripper and arm hanging over the line). Otsu's split of the whole
    // histogram may fall between any two, so the split within each side is tried too, and
    // the stack tops are the class whose own surface covers the most of the view (the
    // rails are long but narrow, the gripper short).
    const int s_lo = otsu_bin(hist_.data(), split + 1);
    const int s_hi_rel = otsu_bin(hist_.data() + split + 1, kBins - split - 1);
    const int s_hi = s_hi_rel < 0 ? -1 : split + 1 + s_hi_rel;
    const std::array<std::array<int, 3>, 3> tries{
        {{{split, split + 1, kBins - 1}}, {{s_lo, s_lo + 1, split}}, {{split, split + 1, s_hi}}}};
    // Each try's class heights (empty when its classes are not a stack height apart).
    std::array<float, 3> t_sup{}, t_top{};
    std::array<bool, 3> t_ok{};
    for (int ti = 0; ti < int(tries.size()); ++ti) {
      const auto& t = tries[std::size_t(ti)];
      if (t[0] < 0 || t[2] < t[1]) continue;
      const int sup = median_bin(hist_.data(), 0, t[0]);
      const int top = median_bin(hist_.data(), t[1], t[2]);
      if (sup < 0 || top < 0) continue;
      // Trimmed means around each class median (±8 mm): sub-millimetre from thousands of
      // noisy samples; the top height sets the scale of every notch position.
      const float hs = trimmed_mean(sup, 8), ht = trimmed_mean(top, 8);
      if (!(ht - hs >= float(cell_.min_stack_height)) || !(ht - hs <= float(cell_.max_stack_height)))
        continue;
      t_sup[std::size_t(ti)] = hs;
      t_top[std::size_t(ti)] = ht;
      t_ok[std::size_t(ti)] = true;
    }
    // Each class's own surface: grid cells within a quarter of the stack height of its
    // height (a class straddling two surfaces has few), for all tries in one sweep.
    std::array<float, 3> band{{-1.0f, -1.0f, -1.0f}};
    for (std::size_t ti = 0; ti < 3; ++ti)
      if (t_ok[ti]) band[ti] = 0.25f * (t_top[ti] - t_sup[ti]);
    int c0 = 0, c1 = 0, c2 = 0;
    for (const float h : heights_) {
      c0 += std::abs(h - t_top[0]) <= band[0] ? 1 : 0;
      c1 += std::abs(h - t_top[1]) <= band[1] ? 1 : 0;
      c2 += std::abs(h - t_top[2]) <= band[2] ? 1 : 0;
    }
    const std::array<int, 3> cells{{c0, c1, c2}};
    int chosen = -1;
    for (int ti = 0, best = 0; ti < 3; ++ti)
      if (t_ok[std::size_t(ti)] && cells[std::size_t(ti)] > best) {
        best = cells[std::size_t(ti)];
        chosen = ti;
      }
    if (chosen < 0) return false;
    const float h_sup = t_sup[std::size_t(chosen)], h_top = t_top[std::size_t(chosen)];
    cv::Rect r;
    double area = 0;
    if (!top_mask_box(h_sup, h_top, r, area))
      return false;  // its mask stays in mask_ (the edge search reads it)
    if (r.area() == 0) return false;
    box.pixel_bbox = {{r.x, r.y, r.width, r.height}};
    box.top_height = Scalar(h_top);
    box.support_height = Scalar(h_sup);
    box.top_normal = Vector3<Scalar>::UnitZ();
    box.top_offset = Scalar(h_top);
    // The stack-top plane by the deprojection module's robust fit (tilt-proof); accepted
    // when it is nearly horizontal and agrees with the histogram height.
    const cv::Rect inner(r.x + r.width / 8, r.y + r.height / 4, r.width * 3 / 4, r.height / 2);
    if (deproj_.fit_region_plane(depth, inner, plane_) == DeprojectionStatus::Ok) {
      Vector3<Scalar> nrm = plane_.plane.normal;
      Scalar off = plane_.plane.offset;
      if (nrm.z() < 0) {
        nrm = -nrm;
        off = -off;
      }
      if (nrm.z() > Scalar(0.99)) {
        const auto c =
            pixel_on_plane(cam_, T_, Scalar(r.x + r.width / 2), Scalar(r.y + r.height / 2), nrm, off);
        if (c && std::abs(c->z() - Scalar(h_top)) < Scalar(0.01)) {
          box.top_normal = nrm;
          box.top_offset = off;
          box.top_height = c->z();
        }
      }
    }
    return true;
  }

  /**
   * @brief The stack-top mask between the support height @p hs and the top height @p ht
   * on the grid (into mask_), its Suzuki contours, and the pixel box of the line: the
   * largest contour together with every other one of at least a twentieth of its area in
   * the same image rows (the line cut in pieces by something hanging over it); @p area
   * is those contours' area (grid cells).
   * @return false when no contour of at least 4 grid cells exists.
   */
  bool top_mask_box(float hs, float ht, cv::Rect& r, double& area) {
    const float thr = 0.5f * (hs + ht);
    // Every interior cell is written; the one-cell frame stays zero from construction
    // (findContours reads its input without changing it).
    for (int j = 0; j < gh_; ++j) {
      auto* m = mask_.ptr<std::uint8_t>(j + 1);
      for (int i = 0; i < gw_; ++i) {
        const float h = heights_[std::size_t(j) * std::size_t(gw_) + std::size_t(i)];
        m[i + 1] = (h > thr && h < ht + 0.5f * (ht - hs)) ? 255 : 0;
      }
    }
    contours_.clear();
    cv::findContours(mask_, contours_, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    double best = 0;
    int best_i = -1;
    for (int i = 0; i < int(contours_.size()); ++i) {
      const double a = cv::contourArea(contours_[std::size_t(i)]);
      if (a > best) {
        best = a;
        best_i = i;
      }
    }
    if (best_i < 0 || best < 4) return false;
    cv::Rect g = cv::boundingRect(contours_[std::size_t(best_i)]);
    const cv::Rect g0 = g;
    area = best;
    for (int i = 0; i < int(contours_.size()); ++i) {
      const double a = cv::contourArea(contours_[std::size_t(i)]);
      if (i == best_i || a < best / 20) continue;
      const cv::Rect o = cv::boundingRect(contours_[std::size_t(i)]);
      const int overlap = std::min(o.y + o.height, g0.y + g0.height) - std::max(o.y, g0.y);
      if (overlap >= g0.height / 2) {
        g |= o;
        area += a;
      }
    }
    r = cv::Rect((g.x - 1) * kStride + roi_.x, (g.y - 1) * kStride + roi_.y, (g.width - 1) * kStride + 1,
                 (g.height - 1) * kStride + 1);
    r &= roi_;
    return r.width >= 8 && r.height >= 4;
  }

  /// Mean height of the histogram bins within ±half bins of bin c (bin centres).
  float trimmed_mean(int c, int half) const noexcept {
    double n = 0, sum = 0;
    for (int i = std::max(0, c - half); i <= std::min(kBins - 1, c + half); ++i) {
      n += hist_[std::size_t(i)];
      sum += hsum_[std::size_t(i)];
    }
    return n > 0 ? float(sum / n) : kHmin + (float(c) + 0.5f) * kBinWidth;
  }

  /**
   * @brief Height above W's z = 0 (m) of the surface seen at pixel (u, v), from the raw
   * depth and the ray's height coefficient interpolated bilinearly on the segmentation
   * grid; false for no depth or a pixel outside the ROI's grid.
   */
  bool height_at(const cv::Mat& depth, int u, int v, float& h) const noexcept {
    return grid_deproject(depth, u, v, coeff_, float(T_.translation().z()), h);
  }

  /**
   * @brief World y (m, along the belt) of the surface seen at pixel (u, v): the depth
   * reading deprojected, y_W = t_y + depth·(R·ray).y, the ray's coefficient interpolated
   * bilinearly on the segmentation grid like height_at(); false for no depth or a pixel
   * outside the ROI's grid. On a notch's side face (a plane y_W = const) every pixel gives
   * that face's y, whatever its colour.
   */
  bool along_belt_at(const cv::Mat& depth, int u, int v, float& y) const noexcept {
    return grid_deproject(depth, u, v, coeff_y_, float(T_.translation().y()), y);
  }

  /// Metres per depth unit (the camera file's depth_scale).
  Scalar depth_scale() const noexcept { return depth_scale_; }

  /// Pixel (u, v) on the stack-top plane of @p box.
  std::optional<Vector3<Scalar>> on_top(const EnvelopeBox<Scalar>& box, Scalar u, Scalar v) const noexcept {
    return pixel_on_plane(cam_, T_, u, v, box.top_normal, box.top_offset);
  }

  /// The notch's protrusion in pixels at column u of the line edge (projected l_notch).
  Scalar protrusion_px(const EnvelopeBox<Scalar>& box, Scalar u) const noexcept {
    const Scalar v = box.edge_v0 + box.edge_slope * u;
    const auto p = pixel_on_plane(cam_, T_, u, v, box.top_height);
    if (!p) return 0;
    const auto q =
        world_to_pixel(cam_, T_, Vector3<Scalar>(*p - Vector3<Scalar>(Scalar(cell_.notch_offset), 0, 0)));
    if (!q) return 0;
    return std::abs(q->y() - v);
  }

  /**
   * @brief The line's notch-side edge as a straight image line v = a + b·u, from colour
   * crossings on columns every 8 px (sub-pixel, robustly fitted: notch columns are outliers).
   * @return false when fewer than 4 columns show the edge.
   */
  bool fit_notch_edge(const cv::Mat& color, EnvelopeBox<Scalar>& box, int side_clip) noexcept {
    const auto& b = box.pixel_bbox;
    // Search far enough to step over a notch: its nominal protrusion at the top depth.
    const auto pc =
        pixel_on_plane(cam_, T_, Scalar(b[0] + b[2] / 2), Scalar(b[1] + b[3] / 2), box.top_height);
    if (!pc) return false;
    const Scalar depth = (T_.inverse() * *pc).z();
    const int prot = int(std::ceil(cam_.intrinsics().fy * Scalar(cell_.notch_offset) / depth));
    const int reach = prot + 2 * kStride + 6;
    int n = 0;
    const int u0 = b[0] + side_clip, u1 = b[0] + b[2] - side_clip;
    for (int u = u0; u < u1 && n < 1024; u += 8) {
      const int guess = mask_edge_row(u);  // this column's notch-side end of the depth mask
      if (guess < 0) continue;
      const int v_in = guess - notch_v_ * (2 * kStride + 4);  // inside the line
      const int v_out = guess + notch_v_ * reach;             // on the belt, beyond any notch
      if (v_in < 0 || v_in >= color.rows || v_out < 0 || v_out >= color.rows) continue;
      const auto c_in = mean3(color, v_in - notch_v_, u);
      const auto c_out = mean3(color, v_out + notch_v_, u);
      const float k = crossing_along(color, v_in, u, notch_v_, 0, std::abs(v_out - v_in) + 1, c_in, c_out);
      if (k < 0) continue;
      xs_[std::size_t(n)] = float(u);
      ys_[std::size_t(n)] = float(v_in) + float(notch_v_) * k;
      ws_[std::size_t(n)] = 1.0f;
      ++n;
    }
    // The geometry: the same crossings' rays (lens undistorted) on the stack-top plane, a
    // straight line in W. In a distorted image the straight edge is a curve, and a straight
    // image fit put the notches' cross-belt position 1–1.6 mm off at the line's ends.
    // In mm about the first point (float precision).
    const Scalar mm_per_px = Scalar(1000) * depth / cam_.intrinsics().fy;
    int m = 0;
    Scalar x_ref = 0, y_ref = 0;
    for (int i = 0; i < n; ++i) {
      const auto p = on_top(box, Scalar(xs_[std::size_t(i)]), Scalar(ys_[std::size_t(i)]));
      if (!p) continue;
      if (m == 0) {
        x_ref = p->x();
        y_ref = p->y();
      }
      xs_[std::size_t(m)] = xs_[std::size_t(i)];
      ys_[std::size_t(m)] = ys_[std::size_t(i)];
      wy_[std::size_t(m)] = float(Scalar(1000) * (p->y() - y_ref));
      wx_[std::size_t(m)] = float(Scalar(1000) * (p->x() - x_ref));
      ++m;
    }
    // Which crossings are the edge. Next to each notch the camera sees the notch
    // envelope's end face in perspective, a wedge on the belt up to a stack long, and the
    // crossing moves out onto it; on a short piece of line those columns are the majority,
    // so a least-squares start (even with rejection) follows the wedges. The edge itself is
    // the largest set of crossings on one straight world line nearly along the belt (the
    // rails guide the line): a consensus over slopes |dx/dy| ≤ 0.02, ±0.5 px, the slope
    // nearest 0 on ties. Then both fits below run on that set only.
    const float tol = float(mm_per_px);
    int best_count = 0;
    float best_lo = 0, best_slope = 0;
    for (int k = 0; k <= 16; ++k) {
      // (k + 1) / 2 in integers: the slopes 0, ±1, ±2, … steps of 0.0025 in turn.
      const float sl =
          0.0025f * float((k + 1) / 2) * (k % 2 ? 1.0f : -1.0f);  // NOLINT(bugprone-integer-division)
      // The sorted residuals (finite: every point met the top plane). The order between
      // slopes of opposite sign is far from sorted, so a sort, not insertion from the last.
      for (int i = 0; i < m; ++i) rs_[std::size_t(i)] = wx_[std::size_t(i)] - sl * wy_[std::size_t(i)];
      std::sort(rs_.begin(), rs_.begin() + m);
      for (int i = 0, j = 0; i < m; ++i) {
        while (j < m && rs_[std::size_t(j)] <= rs_[std::size_t(i)] + tol) ++j;
        if (j - i > best_count) {
          best_count = j - i;
          best_lo = rs_[std::size_t(i)];
          best_slope = sl;
        }
      }
    }
    if (best_count < 4) return false;
    for (int i = 0; i < m; ++i) {
      const float r = wx_[std::size_t(i)] - best_slope * wy_[std::size_t(i)];
      ws_[std::size_t(i)] = (r >= best_lo - 0.01f && r <= best_lo + tol + 0.01f) ? 1.0f : 0.0f;
    }
    // The consensus set's line, then every crossing within a pixel of it (as the fits'
    // own tolerance) so the set is not cut narrower than the crossings' scatter.
    double ca = 0, cb = 0, crms = 0;
    int cused = 0;
    if (!robust_line_fit(wy_.data(), wx_.data(), ws_.data(), m, 4, tol, ca, cb, crms, cused)) return false;
    for (int i = 0; i < m; ++i) {
      const double r = double(wx_[std::size_t(i)]) - (ca + cb * double(wy_[std::size_t(i)]));
      ws_[std::size_t(i)] = std::abs(r) <= double(tol) ? 1.0f : 0.0f;
      wsi_[std::size_t(i)] = ws_[std::size_t(i)];
    }
    double a = 0, s = 0, rms = 0;
    int used = 0;
    if (!robust_line_fit(xs_.data(), ys_.data(), wsi_.data(), m, 4, 1.0f, a, s, rms, used)) return false;
    box.edge_v0 = Scalar(a);
    box.edge_slope = Scalar(s);
    double wa = 0, wb = 0;
    if (!robust_line_fit(wy_.data(), wx_.data(), ws_.data(), m, 4, float(mm_per_px), wa, wb, rms, used))
      return false;
    box.edge_dxdy = Scalar(wb);
    box.edge_x0 = x_ref + Scalar(wa) / Scalar(1000) - Scalar(wb) * y_ref;
    // Notch side in W: where the image's notch-side direction leads on the top plane.
    const Scalar uc = Scalar(b[0] + b[2] / 2), vc = box.edge_v0 + box.edge_slope * uc;
    const auto q0 = on_top(box, uc, vc), q1 = on_top(box, uc, vc + Scalar(notch_v_ * prot));
    if (!q0 || !q1) return false;
    box.notch_dir_x = q1->x() > q0->x() ? 1 : -1;
    return true;
  }

  /// x_W of the line's notch-side edge at y_W (the world fit of fit_notch_edge()).
  static Scalar edge_x(const EnvelopeBox<Scalar>& box, Scalar y) noexcept {
    return box.edge_x0 + box.edge_dxdy * y;
  }

  /**
   * @brief A notch's world point from its along-belt position: across the belt the middle
   * of the protrusion (the world edge plus half l_notch toward the notch side, the cell
   * model's definition), on the stack-top plane.
   */
  Vector3<Scalar> notch_point(const EnvelopeBox<Scalar>& box, Scalar y) const noexcept {
    const Scalar x = edge_x(box, y) + Scalar(box.notch_dir_x) * Scalar(cell_.notch_offset) / 2;
    const Scalar nz = box.top_normal.z();
    const Scalar z = std::abs(nz) > Scalar(1e-6)
                         ? (box.top_offset - box.top_normal.x() * x - box.top_normal.y() * y) / nz
                         : box.top_height;
    return Vector3<Scalar>(x, y, z);
  }

  /// Image row of the depth mask's notch-side end in column u (grid resolution), or -1.
  int mask_edge_row(int u) const noexcept {
    const int i = (u - roi_.x + kStride / 2) / kStride;
    if (i < 0 || i >= gw_) return -1;
    if (notch_v_ < 0) {
      for (int j = 0; j < gh_; ++j)
        if (mask_.at<std::uint8_t>(j + 1, i + 1)) return roi_.y + j * kStride;
    } else {
      for (int j = gh_ - 1; j >= 0; --j)
        if (mask_.at<std::uint8_t>(j + 1, i + 1)) return roi_.y + j * kStride;
    }
    return -1;
  }

  /// Mean colour of three pixels along a row (clamped to the image).
  static std::array<float, 3> mean3(const cv::Mat& img, int row, int col) noexcept {
    row = std::min(std::max(row, 0), img.rows - 1);
    std::array<float, 3> m{{0, 0, 0}};
    for (int d = -1; d <= 1; ++d) {
      const auto p = bgr(img, row, std::min(std::max(col + d, 0), img.cols - 1));
      for (int c = 0; c < 3; ++c) m[std::size_t(c)] += p[std::size_t(c)] / 3.0f;
    }
    return m;
  }

  /**
   * @brief World y of the line's leading (downstream) end, found in **depth**; empty when
   * the end is not in view (at or beyond the ROI border: the stack is then `truncated`).
   *
   * On up to 16 rows of the box's middle half, walking downstream out of the line, the
   * height step of the stack top (depth_step()). When the camera is downstream of the end
   * face it sees that face in perspective: the step then lies on the face (any height on
   * it has the face's y), so the crossing's ray meets the horizontal plane at the crossing's
   * own level; otherwise the step is the occluding top edge, on the stack-top plane. The
   * first version took a colour crossing and met the support plane when the face was
   * seen; the colour boundary is the face's top edge whenever the face is as dark as the
   * belt, which placed the end up to 26 mm short (docs/detection.md). Median over rows.
   */
  std::optional<Scalar> leading_end(const cv::Mat& depth, const EnvelopeBox<Scalar>& box) noexcept {
    const auto& b = box.pixel_bbox;
    const int u_end = downstream_u_ > 0 ? b[0] + b[2] - 1 : b[0];
    const int border = downstream_u_ > 0 ? roi_.x + roi_.width - 1 : roi_.x;
    const int reach = 3 * kStride;
    if (std::abs(u_end - border) <= reach + 2) return std::nullopt;
    const int u_in = u_end - downstream_u_ * reach;
    const int u_out = u_end + downstream_u_ * reach;
    if (u_in < 0 || u_in >= depth.cols || u_out < roi_.x || u_out >= roi_.x + roi_.width) return std::nullopt;
    Scalar ys[16];
    int n = 0;
    const int cv0 = b[1] + b[3] / 4, cv1 = b[1] + (3 * b[3]) / 4;
    const int step_v = std::max(1, (cv1 - cv0) / 16);
    for (int v = cv0; v < cv1 && n < 16; v += step_v) {
      float level = 0;
      const float k = depth_step(depth, box, v, u_in, 0, downstream_u_, 2 * reach, level);
      if (k < 0) continue;
      const Scalar u = Scalar(u_in) + Scalar(downstream_u_) * Scalar(k);
      auto p = on_top(box, u, Scalar(v));
      if (!p) continue;
      // End face (normal +y_W downstream) seen when the camera is downstream of it.
      if (T_.translation().y() > p->y()) p = pixel_on_plane(cam_, T_, u, Scalar(v), Scalar(level));
      if (!p) continue;
      ys[n++] = p->y();
    }
    if (n == 0) return std::nullopt;
    std::nth_element(ys, ys + n / 2, ys + n);
    return ys[n / 2];
  }

  /**
   * @brief Sub-pixel index along a pixel walk (v0, u0) + k·(dv, du), k = 0…steps, where the
   * surface height (from depth) steps down from the stack top; -1 when there is none.
   *
   * The first crossing of the global mid level between stack top and support, then again
   * at the middle between the levels seen 4–6 px either side of it: the depth sensor blurs
   * the step, so only the local mid level is unbiased when the surface beyond is not the
   * support (a rail). The sub-pixel crossing is interpolated between the two pixels around
   * the step. @p level receives the height level of the crossing (m).
   */
  float depth_step(const cv::Mat& depth, const EnvelopeBox<Scalar>& box, int v0, int u0, int dv, int du,
                   int steps, float& level_out) const noexcept {
    const int v1 = v0 + dv * steps, u1 = u0 + du * steps;
    if (v0 < 0 || v0 >= depth.rows || v1 < 0 || v1 >= depth.rows || u0 < 0 || u0 >= depth.cols || u1 < 0 ||
        u1 >= depth.cols)
      return -1.0f;
    const float mid = 0.5f * float(box.top_height + box.support_height);
    const float tz = float(T_.translation().z());
    const float ds = float(depth_scale_);
    const Eigen::Matrix<Scalar, 1, 3> rz = T_.linear().row(2);
    // The ray's height coefficient varies smoothly along the short walk: interpolate it
    // between the walk's ends (two lens inversions per walk instead of one per pixel).
    const auto r0 = cam_.pixel_to_ray(Eigen::Matrix<Scalar, 2, 1>(Scalar(u0), Scalar(v0)));
    const auto r1 = cam_.pixel_to_ray(Eigen::Matrix<Scalar, 2, 1>(Scalar(u1), Scalar(v1)));
    if (!r0 || !r1) return -1.0f;
    const float a0 = float(rz.dot(*r0)), a1 = float(rz.dot(*r1));
    auto height = [&](int k, float& h) {
      const std::uint16_t raw = depth.at<std::uint16_t>(v0 + dv * k, u0 + du * k);
      if (raw == 0) return false;
      const float a = a0 + (a1 - a0) * float(k) / float(steps);
      h = tz + a * float(raw) * ds;
      return true;
    };
    auto cross = [&](int k_from, int k_to, float level) {
      float hp = 0;
      int kp = -1;
      for (int k = std::max(0, k_from); k <= std::min(steps, k_to); ++k) {
        float h = 0;
        if (!height(k, h)) continue;  // a hole: bridge it to the next valid pixel
        if (kp >= 0 && hp > level && h <= level) {
          const float f = (hp - level) / (hp - h);
          return float(kp) + float(k - kp) * std::min(std::max(f, 0.0f), 1.0f);
        }
        if (h > level) {
          hp = h;
          kp = k;
        } else if (kp < 0) {
          return -1.0f;  // starts below the level: not the line top
        }
      }
      return -1.0f;
    };
    auto level_median = [&](int k_from, int k_to, float& out_h) {
      float vals[8];
      int m = 0;
      for (int k = std::max(0, k_from); k <= std::min(steps, k_to) && m < 8; ++k) {
        float h = 0;
        if (height(k, h)) vals[m++] = h;
      }
      if (m == 0) return false;
      std::nth_element(vals, vals + m / 2, vals + m);
      out_h = vals[m / 2];
      return true;
    };
    float crossing = cross(0, steps, mid);
    if (crossing < 0) return -1.0f;
    level_out = mid;
    const int kc = int(crossing);
    float h_top = 0, h_beyond = 0;
    if (level_median(kc - 6, kc - 4, h_top) && level_median(kc + 5, kc + 7, h_beyond) && h_top > h_beyond) {
      const float lv = 0.5f * (h_top + h_beyond);
      const float refined = cross(kc - 4, kc + 5, lv);
      if (refined >= 0) {
        crossing = refined;
        level_out = lv;
      }
    }
    return crossing;
  }

  /**
   * @brief Across-belt extent of the line (m): the notch-side edge (fitted in colour) to
   * the far edge, found in **depth**.
   *
   * The far edge is where the surface height crosses the middle between the stack top
   * and the support, walking outward on up to 16 columns of the box's middle half
   * (median). A colour crossing there is pulled outward by whatever lies beyond the line
   * (a holder rail a few millimetres away shifted it by 13 mm in the reference cell); the
   * height step of a stack top is tens of millimetres and does not depend on colours.
   * The sub-pixel crossing is interpolated between the two pixels around the step; its
   * ray meets the stack-top plane when the far face is hidden (the step is then the
   * occluding top edge) and the mid-height plane when the camera sees the far face (the
   * step then lies on the face itself, whose x is the edge's).
   * @return 0 when no column shows the step.
   */
  Scalar line_length(const cv::Mat& depth, const EnvelopeBox<Scalar>& box) noexcept {
    const auto& b = box.pixel_bbox;
    const int v_far_guess = notch_v_ < 0 ? b[1] + b[3] - 1 : b[1];
    const int v_in = v_far_guess + notch_v_ * (3 * kStride);
    const int v_out = v_far_guess - notch_v_ * (3 * kStride);
    if (v_out < 0 || v_out >= depth.rows || v_in < 0 || v_in >= depth.rows) return 0;
    const int steps = std::abs(v_out - v_in);
    const float mid = 0.5f * float(box.top_height + box.support_height);
    Scalar xs[16];
    int n = 0;
    const int cu0 = b[0] + b[2] / 4, cu1 = b[0] + (3 * b[2]) / 4;
    const int step_u = std::max(1, (cu1 - cu0) / 16);
    for (int u = cu0; u < cu1 && n < 16; u += step_u) {
      float level = 0;
      const float crossing = depth_step(depth, box, v_in, u, -notch_v_, 0, steps, level);
      if (crossing < 0) continue;
      const Scalar v = Scalar(v_in) - Scalar(notch_v_) * Scalar(crossing);
      auto p = on_top(box, Scalar(u), v);
      if (!p) continue;
      // Far face (normal +x_W) seen when the camera is beyond it: the step lies on the face.
      if (T_.translation().x() > p->x()) p = pixel_on_plane(cam_, T_, Scalar(u), v, Scalar(mid));
      if (!p) continue;
      xs[n++] = std::abs(p->x() - edge_x(box, p->y()));
    }
    if (n == 0) return 0;
    std::nth_element(xs, xs + n / 2, xs + n);
    return xs[n / 2];
  }

  static constexpr int kStride = 8;  ///< depth segmentation grid step (pixels)

 private:
  static constexpr int kBins = 3000;
  static constexpr float kHmin = -1.0f;       // m
  static constexpr float kBinWidth = 0.001f;  // m

  // offset + coefficient·depth at pixel (u, v), the ray's coefficient for one world axis
  // (coeff_: z, coeff_y_: y) interpolated bilinearly on the segmentation grid.
  bool grid_deproject(const cv::Mat& depth, int u, int v, const std::vector<float>& coeff, float offset,
                      float& out) const noexcept {
    const float gx = float(u - roi_.x) / float(kStride), gy = float(v - roi_.y) / float(kStride);
    const int i = int(gx), j = int(gy);
    if (gx < 0 || gy < 0 || i + 1 >= gw_ || j + 1 >= gh_ || v < 0 || v >= depth.rows || u < 0 ||
        u >= depth.cols)
      return false;
    const std::uint16_t raw = depth.at<std::uint16_t>(v, u);
    if (raw == 0) return false;
    const float fx = gx - float(i), fy = gy - float(j);
    const std::size_t k = std::size_t(j) * std::size_t(gw_) + std::size_t(i), w = std::size_t(gw_);
    const float a = (1 - fy) * ((1 - fx) * coeff[k] + fx * coeff[k + 1]) +
                    fy * ((1 - fx) * coeff[k + w] + fx * coeff[k + w + 1]);
    if (!std::isfinite(a)) return false;
    out = offset + a * float(raw) * float(depth_scale_);
    return true;
  }

  CameraModel<Scalar> cam_;
  Pose<Scalar> T_;
  Scalar depth_scale_;
  NotchCellGeometry cell_;
  cv::Rect roi_;
  int gw_ = 0, gh_ = 0;
  std::vector<float> coeff_, coeff_y_, heights_;
  std::vector<int> hist_;
  std::vector<double> hsum_;
  int hist_lo_ = 0, hist_hi_ = kBins - 1;  // the range of bins segment() filled last
  cv::Mat mask_;
  std::vector<std::vector<cv::Point>> contours_;
  Deprojector<Scalar> deproj_;
  PlaneFitResult<Scalar> plane_{};
  std::array<float, 1024> xs_{}, ys_{}, ws_{}, wsi_{}, wx_{}, wy_{}, rs_{};
  int downstream_u_ = 1;
  int notch_v_ = -1;
};

}  // namespace detail
}  // namespace stackpick
