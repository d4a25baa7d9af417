/**
 * @file
 * @brief Plain data exchanged by the pick planners: what perception provides (a notch
 * observation, a conveyor estimate) and what the planners produce (linear moves and
 * twist segments), plus servo frame A (thesis chapter 5, step 8).
 *
 * `pick` takes no vision types: any perception source (the stackpick detectors, a
 * laser gate, a PLC encoder) fills these structs.
 */
#pragma once

#include <cmath>
#include <optional>

#include "stackpick/core/scalar.hpp"
#include "stackpick/geometry/adjoint.hpp"
#include "stackpick/geometry/twist.hpp"
#include "stackpick/geometry/types.hpp"

namespace stackpick {

/**
 * @brief One observation of a notch (docs/cell-model.md: the top edge of the notch
 * envelope at stack-top height; along the belt its mid-plane, across the belt the
 * middle of the part that sticks out).
 */
template <typename Scalar_>
struct NotchObservation {
  using Scalar = Scalar_;
  Vector3<Scalar> position = Vector3<Scalar>::Zero();  ///< m, in W
  /// s, when the position was true (the frame timestamp), on the integrator's clock. With
  /// float, count from a recent epoch (e.g. the cycle's start): float keeps ~0.1 ms only
  /// up to ~1000 s, and a 1 ms timing error is 0.02 mm of belt travel at 0.019 m/s.
  Scalar time = Scalar(0);
  Scalar position_std = Scalar(0);  ///< m, 1-σ of each coordinate (isotropic)
};

/**
 * @brief The conveyor's velocity as estimated (or measured: the thesis fed the speed
 * in by hand, section 6.2.2).
 */
template <typename Scalar_>
struct ConveyorEstimate {
  using Scalar = Scalar_;
  Vector3<Scalar> velocity = Vector3<Scalar>::Zero();  ///< m/s, in W (cell: +y_W)
  Scalar velocity_std = Scalar(0);                     ///< m/s, 1-σ of each component (isotropic)
};

/**
 * @brief A straight-line move of the tool point for position control (the thesis's
 * linear trajectories, chapter 5: P(t) = P_start + (P_end − P_start)·t/T with slerp).
 * The time law is the integrator's (stackpick motion/ or its own planner).
 */
template <typename Scalar_>
struct LinearMove {
  using Scalar = Scalar_;
  Pose<Scalar> start = Pose<Scalar>::Identity();  ///< world_T_tool at the start
  Pose<Scalar> end = Pose<Scalar>::Identity();    ///< world_T_tool at the end
  Scalar duration = Scalar(0);                    ///< s, T

  /// m, straight-line distance of the tool point.
  Scalar distance() const { return (end.translation() - start.translation()).norm(); }
};

/**
 * @brief A constant twist held for a duration, expressed in a frame (frame A for the
 * pick phases, the retract frame for the zig-zag).
 *
 * base_twist() is the thesis's step 1 of Cartesian velocity control,
 * V_base = Ad(base_T_frame)·V_frame. All twists the pick planners emit are pure
 * translations (ω = 0), so their base-frame linear part is simply base_R_frame·v:
 * the same for every body point, whichever the servo's reference point is.
 */
template <typename Scalar_>
struct TwistSegment {
  using Scalar = Scalar_;
  Pose<Scalar> base_T_frame = Pose<Scalar>::Identity();  ///< the frame the twist is expressed in
  Twist<Scalar> twist;                                   ///< (m/s, rad/s) in that frame
  Scalar duration = Scalar(0);                           ///< s

  /// The twist in the base frame, Ad(base_T_frame)·twist (geometry/adjoint.hpp).
  Twist<Scalar> base_twist() const noexcept { return transform_twist(base_T_frame, twist); }
  /// m, the displacement of the tool point over the segment, in W (exact for ω = 0).
  Vector3<Scalar> base_displacement() const noexcept {
    return base_T_frame.linear() * twist.linear() * duration;
  }
};

STACKPICK_DOUBLE_ALIAS(NotchObservation);
STACKPICK_DOUBLE_ALIAS(ConveyorEstimate);
STACKPICK_DOUBLE_ALIAS(LinearMove);
STACKPICK_DOUBLE_ALIAS(TwistSegment);

/**
 * @brief The axes of servo frame A in W (thesis chapter 5, step 8): A_y along the
 * belt's horizontal velocity, A_z vertically down, A_x = A_y × A_z.
 *
 * The thesis names A_x "the direction the robot would slice", but with A_y along the
 * belt and A_z down a right-handed A_x is fixed: in this cell (belt +y_W) it is −x_W,
 * toward the robot, while the slice goes +x_W into the line. We keep the frame
 * right-handed and carry the slicing direction as a sign (slice_sign()).
 * @param[in] belt_velocity conveyor velocity in W (m/s)
 * @param[in] min_speed     below this horizontal speed (m/s) the direction is undefined
 * @return world_R_A, or empty when the belt is (nearly) still or the input non-finite.
 */
template <typename Derived>
std::optional<Matrix3<typename Derived::Scalar>> frame_a_rotation(
    const Eigen::MatrixBase<Derived>& belt_velocity,
    typename Derived::Scalar min_speed = typename Derived::Scalar(1e-6)) {
  using Scalar = typename Derived::Scalar;
  if (!detail::all_finite(belt_velocity)) return std::nullopt;
  const Vector3<Scalar> h(belt_velocity.x(), belt_velocity.y(), Scalar(0));
  const Scalar n = h.norm();
  if (!(n > min_speed)) return std::nullopt;
  Matrix3<Scalar> R;
  R.col(1) = h / n;
  R.col(2) = Vector3<Scalar>(Scalar(0), Scalar(0), Scalar(-1));
  R.col(0) = R.col(1).cross(R.col(2));
  return R;
}

/**
 * @brief +1 when the slicing direction (into the line, opposite to where the notch
 * sticks out) is +A_x, −1 when it is −A_x (the reference cell: −1).
 * @param[in] world_R_A                 frame A's axes (frame_a_rotation())
 * @param[in] protrusion_direction_world horizontal direction the notch sticks out to
 */
template <typename Scalar, typename Derived>
Scalar slice_sign(const Matrix3<Scalar>& world_R_A,
                  const Eigen::MatrixBase<Derived>& protrusion_direction_world) {
  return world_R_A.col(0).dot(protrusion_direction_world) > Scalar(0) ? Scalar(-1) : Scalar(1);
}

}  // namespace stackpick
