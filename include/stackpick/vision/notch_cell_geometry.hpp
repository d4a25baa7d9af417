/**
 * @file
 * @brief The cell geometry the notch detectors need (docs/cell-model.md): NotchCellGeometry
 * (envelope thickness, nominal l_notch, minimum stack height, result capacity) and the
 * ray–plane and world-to-pixel helpers both detectors use.
 */
#pragma once

#include <cmath>
#include <optional>

#include "stackpick/geometry/pose.hpp"
#include "stackpick/vision/camera_model.hpp"

namespace stackpick {

/**
 * @brief The parts of the cell the detectors need to know (docs/cell-model.md).
 */
struct NotchCellGeometry {
  double envelope_thickness =
      0.000775;  ///< along the belt (m): the notch's mid-plane is half of it inside its outer face
  double notch_offset = 0.015;     ///< l_notch: how far the notch sticks out of the line (m)
  double min_stack_height = 0.05;  ///< a surface this much above the support counts as stack tops (m)
  /// Stack tops lie at most this high above the support (m): anything higher in view is
  /// not the line (the gripper and arm hanging over it). Upright envelopes stand one
  /// envelope height tall (0.105 m in the reference cell).
  double max_stack_height = 0.25;
  int max_notches = 32;  ///< capacity of one frame's result
};

namespace detail {

/// Ray of pixel (u, v) intersected with the world plane n·p = offset. Empty when the ray
/// is parallel to the plane, the plane is behind the camera, or the lens cannot invert it.
template <typename Scalar>
std::optional<Vector3<Scalar>> pixel_on_plane(const CameraModel<Scalar>& cam,
                                              const Pose<Scalar>& world_T_camera, Scalar u, Scalar v,
                                              const Vector3<Scalar>& normal, Scalar offset) noexcept {
  const auto ray = cam.pixel_to_ray(Eigen::Matrix<Scalar, 2, 1>(u, v));
  if (!ray) return std::nullopt;
  const Vector3<Scalar> d = world_T_camera.linear() * *ray;
  const Scalar den = normal.dot(d);
  if (!(std::abs(den) > Scalar(1e-9))) return std::nullopt;
  const Scalar s = (offset - normal.dot(world_T_camera.translation())) / den;
  if (!(s > Scalar(0))) return std::nullopt;
  return Vector3<Scalar>(world_T_camera.translation() + s * d);
}

/// Ray of pixel (u, v) intersected with the horizontal world plane z = h.
template <typename Scalar>
std::optional<Vector3<Scalar>> pixel_on_plane(const CameraModel<Scalar>& cam,
                                              const Pose<Scalar>& world_T_camera, Scalar u, Scalar v,
                                              Scalar h) noexcept {
  return pixel_on_plane(cam, world_T_camera, u, v, Vector3<Scalar>(Vector3<Scalar>::UnitZ()), h);
}

/// World point → pixel through world_T_camera⁻¹ and the lens model.
template <typename Scalar>
std::optional<Eigen::Matrix<Scalar, 2, 1>> world_to_pixel(const CameraModel<Scalar>& cam,
                                                          const Pose<Scalar>& world_T_camera,
                                                          const Vector3<Scalar>& p) noexcept {
  const Vector3<Scalar> pc = world_T_camera.linear().transpose() * (p - world_T_camera.translation());
  return cam.project(pc);
}

}  // namespace detail
}  // namespace stackpick
