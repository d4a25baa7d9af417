/**
 * @file
 * @brief The Cartesian servo phases of a pick in frame A (thesis chapter 5, steps
 * 8–13): probe, slice, move down, slide the notch in, grasp.
 *
 * Each phase is a constant twist in frame A (A_y along the belt, A_z down, A_x = A_y ×
 * A_z; see frame_a_rotation()) held for a duration, ready for a velocity servo after
 * TwistSegment::base_twist() (V_base = Ad(base_T_A)·V_A). The slice and the notch slide
 * travel along slice_sign · A_x (−A_x in the reference cell).
 *
 * | phase (step)     | v_x (A)               | v_y (A)             | v_z (A)        | duration                         |
 * |------------------|-----------------------|---------------------|----------------|----------------------------------|
 * | probe (9)        | 0                     | v_belt + Δv_probe   | 0              | (standoff + d_def) / Δv_probe    |
 * | slice (10)       | ±d_x1 / t_slice       | v_belt              | d_z1 / t_slice | t_slice, d_x1 = width/2 − l_notch|
 * | move down (11)   | 0                     | v_belt              | d_z2 / t_down2 | t_move_down                      |
 * | slide notch (12) | ±l_notch / t_slide    | v_belt + Δv_slide   | 0              | t_notch_sliding                  |
 * | grasp (13)       | 0                     | v_belt              | 0              | t_grasp (close the gripper)      |
 */
#pragma once

#include <array>
#include <cmath>

#include "stackpick/core/scalar.hpp"
#include "stackpick/core/error.hpp"
#include "stackpick/packing/envelope.hpp"
#include "stackpick/pick/types.hpp"

namespace stackpick {

/// The five servo phases, in execution order.
enum class ServoPhase { Probe = 0, Slice = 1, MoveDown = 2, SlideNotch = 3, Grasp = 4 };

/// A short name for logs ("probe", "slice", ...).
inline const char* to_string(ServoPhase ph) noexcept {
  switch (ph) {
    case ServoPhase::Probe: return "probe";
    case ServoPhase::Slice: return "slice";
    case ServoPhase::MoveDown: return "move down";
    case ServoPhase::SlideNotch: return "slide notch";
    case ServoPhase::Grasp: return "grasp";
  }
  return "unknown";
}

/// Servo phase parameters. Where the thesis gives no number the default is ours and
/// the comment says so.
template <typename Scalar_>
struct ServoPhaseParams {
  using Scalar = Scalar_;
  /// m, d_def (step 9): how far ahead of the belt-moving notch the gripping face ends.
  /// Ours: 10 mm bends the notch enough to open a gap for the jaw.
  Scalar deformation = Scalar(0.010);
  /// m/s, probe speed above the belt's (step 9: "at a higher speed"). Ours.
  Scalar probe_extra_speed = Scalar(0.010);
  /// s, t_slice (step 10). Ours: 2 s → 0.053 m/s across the belt for d_x1 = 0.1055 m.
  Scalar slice_time = Scalar(2.0);
  /// m, d_z1 (step 10: "a few millimeters"). Ours: 5 mm.
  Scalar slice_descent = Scalar(0.005);
  /// s, t_move_down (step 11). Ours.
  Scalar move_down_time = Scalar(1.5);
  /// m, d_z2 (step 11). Ours: 45 mm, so the TCP ends 0.02 + 0.005 + 0.045 = 0.07 m below
  /// the stack top: the 7 cm × 7 cm jaw contact square of section 3.3.
  Scalar move_down_distance = Scalar(0.045);
  /// s, t_notch_sliding (step 12). Ours: 1 s → 0.015 m/s across the belt.
  Scalar slide_time = Scalar(1.0);
  /// m/s, step 12's "slightly higher than the conveyor speed". Ours: 5 mm/s.
  Scalar slide_extra_speed = Scalar(0.005);
  /// s, grasp dwell matching the belt while the jaw closes (step 13: "about 2 seconds";
  /// chapter 5 intro: the gripper needs 1–2 s for full pressure).
  Scalar grasp_time = Scalar(2.0);
};

STACKPICK_DOUBLE_ALIAS(ServoPhaseParams);

/**
 * @brief Checks the servo parameters.
 * @throws InvalidArgument naming the field ("servo.slice_time", ...): times and the
 * probe speed must be finite and > 0, distances and extra speeds finite and ≥ 0.
 */
template <typename Scalar>
void validate(const ServoPhaseParams<Scalar>& p) {
  auto positive = [](Scalar x) { return std::isfinite(x) && x > Scalar(0); };
  auto non_negative = [](Scalar x) { return std::isfinite(x) && x >= Scalar(0); };
  STACKPICK_CHECK(non_negative(p.deformation), "servo.deformation", "must be finite and >= 0");
  STACKPICK_CHECK(positive(p.probe_extra_speed), "servo.probe_extra_speed", "must be finite and > 0");
  STACKPICK_CHECK(positive(p.slice_time), "servo.slice_time", "must be finite and > 0");
  STACKPICK_CHECK(non_negative(p.slice_descent), "servo.slice_descent", "must be finite and >= 0");
  STACKPICK_CHECK(positive(p.move_down_time), "servo.move_down_time", "must be finite and > 0");
  STACKPICK_CHECK(non_negative(p.move_down_distance), "servo.move_down_distance", "must be finite and >= 0");
  STACKPICK_CHECK(positive(p.slide_time), "servo.slide_time", "must be finite and > 0");
  STACKPICK_CHECK(non_negative(p.slide_extra_speed), "servo.slide_extra_speed", "must be finite and >= 0");
  STACKPICK_CHECK(positive(p.grasp_time), "servo.grasp_time", "must be finite and > 0");
}

/// The five phases and where they leave the tool point.
template <typename Scalar_>
struct ServoPlan {
  using Scalar = Scalar_;
  /// Indexed by ServoPhase; each frame A pose has its origin at the (predicted) TCP at the
  /// start of the phase and frame A's axes.
  std::array<TwistSegment<Scalar>, 5> phases;
  std::array<Scalar, 5> start_times{};               ///< s, relative to the start of the probe
  Pose<Scalar> end_tool = Pose<Scalar>::Identity();  ///< predicted world_T_tool after the grasp
  Scalar total_duration = Scalar(0);                 ///< s, sum of the phase durations
  Scalar slice_distance = Scalar(0);                 ///< m, d_x1 = width/2 − l_notch

  /// The segment of phase @p ph.
  const TwistSegment<Scalar>& operator[](ServoPhase ph) const noexcept {
    return phases[static_cast<int>(ph)];
  }
};

STACKPICK_DOUBLE_ALIAS(ServoPlan);

/**
 * @brief Plans steps 9–13 from the touchdown pose.
 * @param[in] touchdown  world_T_tool at touchdown; its rotation is frame A's (the
 *                       intercept's down_move.end)
 * @param[in] belt_speed m/s, the belt's speed along A_y (> 0)
 * @param[in] slice_sign ±1: the slice goes along slice_sign · A_x
 * @param[in] standoff   m, how far the gripping face is behind the notch position at
 *                       touchdown (the intercept's standoff); the probe closes it and
 *                       then gains d_def on the belt-moving notch
 * @param[in] p          phase parameters
 * @param[in] env        envelope dimensions (d_x1 = width/2 − l_notch)
 * @throws InvalidArgument naming "belt_speed", "slice_sign", "standoff", "touchdown" or
 * the invalid field of @p p / @p env.
 */
template <typename Scalar>
ServoPlan<Scalar> plan_servo_phases(const Pose<Scalar>& touchdown, Scalar belt_speed, Scalar slice_sign,
                                    Scalar standoff, const ServoPhaseParams<Scalar>& p = {},
                                    const EnvelopeGeometry<Scalar>& env = {}) {
  validate(p);
  validate(env);
  STACKPICK_CHECK(detail::all_finite(touchdown.matrix()), "touchdown", "must be finite");
  STACKPICK_CHECK(std::isfinite(belt_speed) && belt_speed > Scalar(0), "belt_speed",
                  "must be finite and > 0");
  STACKPICK_CHECK(slice_sign == Scalar(1) || slice_sign == Scalar(-1), "slice_sign", "must be +1 or -1");
  STACKPICK_CHECK(std::isfinite(standoff) && standoff >= Scalar(0), "standoff", "must be finite and >= 0");

  ServoPlan<Scalar> plan;
  plan.slice_distance = env.width / Scalar(2) - env.notch_offset;
  const Scalar v = belt_speed;
  const Vector3<Scalar> lin[5] = {
      {Scalar(0), v + p.probe_extra_speed, Scalar(0)},
      {slice_sign * plan.slice_distance / p.slice_time, v, p.slice_descent / p.slice_time},
      {Scalar(0), v, p.move_down_distance / p.move_down_time},
      {slice_sign * env.notch_offset / p.slide_time, v + p.slide_extra_speed, Scalar(0)},
      {Scalar(0), v, Scalar(0)},
  };
  const Scalar dur[5] = {(standoff + p.deformation) / p.probe_extra_speed, p.slice_time, p.move_down_time,
                         p.slide_time, p.grasp_time};
  Pose<Scalar> tool = touchdown;
  Scalar t = Scalar(0);
  for (int i = 0; i < 5; ++i) {
    TwistSegment<Scalar>& seg = plan.phases[static_cast<std::size_t>(i)];
    seg.base_T_frame = tool;
    seg.twist = Twist<Scalar>(lin[i], Vector3<Scalar>::Zero());
    seg.duration = dur[i];
    plan.start_times[static_cast<std::size_t>(i)] = t;
    tool.translation() += seg.base_displacement();
    t += dur[i];
  }
  plan.end_tool = tool;
  plan.total_duration = t;
  return plan;
}

}  // namespace stackpick
