/**
 * @file
 * @brief Plain result types of the notch detectors (thesis chapter 4): the envelope
 * box, the notches, the stack dimensions and the per-frame status.
 *
 * Positions follow docs/cell-model.md: a notch is its top edge at the stack-top height;
 * along the belt the mid-plane of the notch envelope, across the belt the middle of the
 * part that sticks out. Metres; `camera` in the OpenCV camera frame, `world` in W.
 * The detectors fill a NotchDetection that the caller keeps between frames: its vectors
 * are reserved once (reserve_detection()), so the steady state does not allocate.
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "stackpick/core/scalar.hpp"
#include "stackpick/geometry/types.hpp"

namespace stackpick {

/**
 * @brief Outcome of one detection call. Anything but Ok means the frame carries no
 * notches; the data-dependent failures are not errors (no exception, no NaN).
 */
enum class DetectionStatus : std::uint8_t {
  Ok,                  ///< the frame was analysed; notches may still be empty (none in view)
  NoEnvelopes,         ///< no surface above the support plane was found in the ROI
  LowContrast,         ///< envelopes and belt cannot be told apart in colour (too dark, same colour)
  NotchSideOutOfView,  ///< the line's notch-side edge lies outside the image or ROI
  TooManyNotches       ///< more candidates than the capacity: the frame is refused, not truncated
};

/// A short name of the status ("ok", "no_envelopes", ...), for logs and JSON.
inline const char* to_string(DetectionStatus s) noexcept {
  switch (s) {
    case DetectionStatus::Ok: return "ok";
    case DetectionStatus::NoEnvelopes: return "no_envelopes";
    case DetectionStatus::LowContrast: return "low_contrast";
    case DetectionStatus::NotchSideOutOfView: return "notch_side_out_of_view";
    case DetectionStatus::TooManyNotches: return "too_many_notches";
  }
  return "ok";
}

/**
 * @brief The envelope line as seen in one frame (thesis section 4.2 step 1, Fig. 4.10).
 */
template <typename Scalar_ = double>
struct EnvelopeBox {
  using Scalar = Scalar_;
  /// Pixel bounding box of the depth-segmented stack tops: x, y, width, height (pixels).
  std::array<int, 4> pixel_bbox{{0, 0, 0, 0}};
  /// Height of the stack tops above the world plane z = 0 (m), from depth.
  Scalar top_height = 0;
  /// Stack-top plane in W, n·p = top_offset (deprojection's robust plane fit of the box's
  /// depth; the horizontal plane z = top_height when that fit fails).
  Vector3<Scalar> top_normal = Vector3<Scalar>::UnitZ();
  Scalar top_offset = 0;  ///< see top_normal (m)
  /// Height of the support surface (belt) around the line (m), from depth.
  Scalar support_height = 0;
  /// Notch-side edge of the line in the image: v = edge_v0 + edge_slope · u (pixels).
  Scalar edge_v0 = 0;
  Scalar edge_slope = 0;  ///< see edge_v0
  /// The same edge in W on the stack-top plane: x_W = edge_x0 + edge_dxdy · y_W (m). Fitted
  /// from the undistorted rays of the edge's pixels: a straight world edge is curved in a
  /// distorted image, so the image line above is only a scan guide, this is the geometry.
  Scalar edge_x0 = 0;
  Scalar edge_dxdy = 0;  ///< see edge_x0
  /// +1 or −1: the x_W direction in which the notches stick out of the line.
  int notch_dir_x = -1;
};

/**
 * @brief One detected notch.
 */
template <typename Scalar_ = double>
struct Notch {
  using Scalar = Scalar_;
  Eigen::Matrix<Scalar, 2, 1> pixel =
      Eigen::Matrix<Scalar, 2, 1>::Zero();           ///< projection of `camera` (u, v), px
  Vector3<Scalar> camera = Vector3<Scalar>::Zero();  ///< notch position in the camera frame (m)
  Vector3<Scalar> world = Vector3<Scalar>::Zero();   ///< notch position in W (m)
  /// Sub-pixel outer (top) edge of the notch strip at the middle of the protruding part (px).
  Eigen::Matrix<Scalar, 2, 1> outer_edge_pixel = Eigen::Matrix<Scalar, 2, 1>::Zero();
  /// +1 when the outer edge is the strip's larger-u side, −1 the smaller-u side.
  int outer_side = 1;
  /// Image rows that contributed an edge point to the sub-pixel line fit.
  int edge_rows = 0;
  /// RMS distance of those edge points from the fitted line (px): the fit's own quality.
  Scalar edge_rms = 0;
};

/**
 * @brief Dimensions of one stack (thesis section 4.3), metres.
 */
template <typename Scalar_ = double>
struct StackDimensions {
  using Scalar = Scalar_;
  Scalar thickness = 0;  ///< along the belt: from the previous boundary to this stack's notch
  Scalar length = 0;     ///< across the belt: the envelope width as seen on the stack top
  Scalar height = 0;     ///< stack top above the support surface
  /// True for stack 0 when the line's leading end is cut by the image or ROI border, so
  /// thickness is only the visible part.
  bool truncated = false;
};

/**
 * @brief Everything one frame yields. Keep one instance per detector and pass it to
 * every detect() call: the vectors keep their capacity.
 */
template <typename Scalar_ = double>
struct NotchDetection {
  using Scalar = Scalar_;
  DetectionStatus status = DetectionStatus::NoEnvelopes;  ///< see DetectionStatus
  EnvelopeBox<Scalar> envelope_box{};                     ///< valid unless status is NoEnvelopes
  std::vector<Notch<Scalar>> notches;                     ///< most downstream (+y_W) first
  std::vector<StackDimensions<Scalar>> stacks;            ///< stacks[i] is the stack notch i ends
  /// Pixel box (x, y, w, h) of each stack, as thesis Fig. 4.8 draws them; same order as stacks.
  std::vector<std::array<int, 4>> stack_pixel_boxes;
  /// Image rows the scan used, as (u0, v0, u1, v1) segments (thesis Fig. 4.13), for overlays.
  std::vector<std::array<int, 4>> scan_segments;
  /// Leading (most downstream) end of the line along the belt, world y (m), when seen.
  Scalar leading_end_y = 0;
  bool leading_end_visible = false;  ///< false when the line runs out of the view downstream

  /// Empties the lists, keeping their capacity.
  void clear() noexcept {
    status = DetectionStatus::NoEnvelopes;
    envelope_box = EnvelopeBox<Scalar>{};
    notches.clear();
    stacks.clear();
    stack_pixel_boxes.clear();
    scan_segments.clear();
    leading_end_y = 0;
    leading_end_visible = false;
  }
};

STACKPICK_DOUBLE_ALIAS(NotchDetection);
STACKPICK_DOUBLE_ALIAS(Notch);
STACKPICK_DOUBLE_ALIAS(StackDimensions);

/// Reserves room for @p max_notches notches and stacks, so detection never grows them.
template <typename Scalar>
void reserve_detection(NotchDetection<Scalar>& d, std::size_t max_notches) {
  d.notches.reserve(max_notches);
  d.stacks.reserve(max_notches);
  d.stack_pixel_boxes.reserve(max_notches);
  d.scan_segments.reserve(256);
}

}  // namespace stackpick
