/**
 * @file
 * @brief Stack dimensions from the detected notches (thesis section 4.3).
 *
 * docs/cell-model.md: the notch marks the upstream end of its stack. Stack 0 runs from
 * the line's leading (downstream) end back to notch 0, stack i from notch i−1 back to
 * notch i; a stack includes its notch envelope. With y_n the notch mid-plane and e the
 * envelope thickness, the boundary behind stack i is the notch's upstream face
 * y_n − e/2, so thickness_0 = y_lead − (y_n0 − e/2) and thickness_i = y_n(i−1) − y_n(i).
 * The thesis measured stack 0 from the bounding-box corner and the others notch to
 * notch; it did not say which face; this is the convention that makes 200 envelopes
 * 200·e thick. Length is the across-belt extent of the line top, height the stack top
 * above the support surface (the thesis took one depth pixel each; we take the medians
 * of the depth classes).
 */
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include "stackpick/vision/camera_model.hpp"
#include "stackpick/vision/detection_types.hpp"

namespace stackpick {

/**
 * @brief Fills @p d.stacks and @p d.stack_pixel_boxes from @p d.notches (most downstream
 * first) and @p d.envelope_box.
 * @param[in,out] d                   a frame result whose notches and box are filled
 * @param[in]     camera, world_T_camera  the colour camera (for the pixel boxes)
 * @param[in]     envelope_thickness  e (m)
 * @param[in]     length              across-belt extent of the line (m)
 * @param[in]     leading_end_y       world y of the line's leading face, when in view
 * @param[in]     downstream_u        +1 when +y_W points to larger image u, −1 otherwise
 * @note Never allocates beyond the reserved capacity and never throws.
 */
template <typename Scalar>
void fill_stack_dimensions(NotchDetection<Scalar>& d, const CameraModel<Scalar>& camera,
                           const Pose<Scalar>& world_T_camera, Scalar envelope_thickness, Scalar length,
                           const std::optional<Scalar>& leading_end_y, int downstream_u) noexcept {
  d.stacks.clear();
  d.stack_pixel_boxes.clear();
  d.leading_end_visible = bool(leading_end_y);
  d.leading_end_y = leading_end_y ? *leading_end_y : Scalar(0);
  const auto& bb = d.envelope_box.pixel_bbox;
  const Scalar height = d.envelope_box.top_height - d.envelope_box.support_height;
  const int u_lead_box = downstream_u > 0 ? bb[0] + bb[2] - 1 : bb[0];
  Scalar prev_y = 0;
  int prev_u = u_lead_box;
  for (std::size_t i = 0; i < d.notches.size(); ++i) {
    const Notch<Scalar>& n = d.notches[i];
    StackDimensions<Scalar> s;
    s.length = length;
    s.height = height;
    if (i == 0) {
      if (leading_end_y) {
        s.thickness = *leading_end_y - (n.world.y() - envelope_thickness / 2);
        const Pose<Scalar> camera_T_world = world_T_camera.inverse();
        const auto px =
            camera.project(camera_T_world * Vector3<Scalar>(n.world.x(), *leading_end_y, n.world.z()));
        if (px) prev_u = int(std::lround(double(px->x())));
      } else {
        // Only the part in view: from the box's downstream end.
        const Scalar du = Scalar(u_lead_box) - n.pixel.x();
        s.thickness = std::abs(du) * std::abs(n.camera.z()) / camera.intrinsics().fx;
        s.truncated = true;
      }
    } else {
      s.thickness = prev_y - n.world.y();
    }
    prev_y = n.world.y();
    const int un = int(std::lround(double(n.pixel.x())));
    const int x0 = std::min(prev_u, un), x1 = std::max(prev_u, un);
    if (d.stacks.size() < d.stacks.capacity()) d.stacks.push_back(s);
    if (d.stack_pixel_boxes.size() < d.stack_pixel_boxes.capacity())
      d.stack_pixel_boxes.push_back({{x0, bb[1], x1 - x0 + 1, bb[3]}});
    prev_u = un;
  }
}

}  // namespace stackpick
