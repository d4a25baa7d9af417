/**
 * @file
 * @brief Intercepting a moving notch (thesis chapter 5, steps 5–7): t1 = now + t_d,
 * the hover pose above where the notch will be at t1, the downward linear move and the
 * wait before it.
 *
 * Tool point (TCP) convention used by every pick planner: the point on the fixed jaw's
 * gripping face (the face toward the moving jaw) at the jaw's lower tip and at its
 * leading edge in the slicing direction. During the pick the tool axes are frame A's:
 * tool z along the jaw, down; tool y from the fixed jaw toward the moving jaw, i.e.
 * downstream along the belt; tool x = y × z. The fixed jaw goes *behind* (upstream of)
 * the notch, so the stack to pick lies between the two jaws.
 *
 * At touchdown (end of the down move, time t1) the TCP is
 *  - along the belt: standoff = thickness/2 + behind_clearance upstream of the notch
 *    position (the notch's mid-plane), so the gripping face is behind its rear face
 *    (plus clearance_sigmas · predicted_std and, with descent_lead, v̂·t_down/8);
 *  - across the belt: l_notch/2 from the notch position toward the line, i.e. the
 *    jaw's leading edge at the line's near face: it touches only the notch. The slice
 *    (width/2 − l_notch) and the notch slide (l_notch) then bring the edge to the
 *    envelopes' centre line, which is our reading of the thesis's d_x1;
 *  - vertically: touchdown_depth below the notch's top edge.
 */
#pragma once

#include <algorithm>
#include <cmath>

#include "stackpick/core/error.hpp"
#include "stackpick/core/scalar.hpp"
#include "stackpick/packing/envelope.hpp"
#include "stackpick/pick/types.hpp"

namespace stackpick {

/**
 * @brief Where the arm can put its tool point: a spherical shell around the shoulder.
 *
 * UR10: 1.3 m reach (datasheet) around the shoulder joint, which sits d1 = 0.1273 m
 * above the base. The inner radius keeps the tool out of the column around the base
 * axis where the wrist folds onto the shoulder (ours: 0.2 m). This is a coarse model
 * for refusing plans early; inverse kinematics has the last word.
 */
template <typename Scalar_>
struct ReachModel {
  using Scalar = Scalar_;
  Vector3<Scalar> shoulder = Vector3<Scalar>(Scalar(0), Scalar(0), Scalar(0.1273));  ///< m, in W (UR10 d1)
  Scalar max_radius = Scalar(1.3);                                                   ///< m, UR10 reach
  Scalar min_radius = Scalar(0.2);                                                   ///< m, ours

  /// True when @p p (m, W) lies in the shell [min_radius, max_radius] around the shoulder.
  template <typename Derived>
  bool contains(const Eigen::MatrixBase<Derived>& p) const noexcept {
    const Scalar r = (p - shoulder).norm();
    return r >= min_radius && r <= max_radius;
  }
};

/// Why an intercept plan was refused (data-dependent, so a value, not an exception).
enum class InterceptStatus {
  Ok,            ///< the plan can be executed
  InvalidInput,  ///< non-finite observation, velocity, time or pose
  BeltStopped,   ///< the belt's horizontal speed is below min_belt_speed: nothing to intercept
  TooUncertain,  ///< the predicted notch position's 1-σ at t1 exceeds max_position_std
  OutOfReach,    ///< the hover or touchdown point is outside the reach model
  TooLate,       ///< t1 − now − t_hover − t_down < 0: the arm cannot be there in time
  /// the swept fixed jaw meets the moving notch plate during the descent (a checked plan:
  /// plan_checked_intercept(), pick/descent_check.hpp)
  JawMeetsLine,
};

/// A short name for logs ("ok", "too late", ...).
inline const char* to_string(InterceptStatus s) noexcept {
  switch (s) {
    case InterceptStatus::Ok: return "ok";
    case InterceptStatus::InvalidInput: return "invalid input";
    case InterceptStatus::BeltStopped: return "belt stopped";
    case InterceptStatus::TooUncertain: return "too uncertain";
    case InterceptStatus::OutOfReach: return "out of reach";
    case InterceptStatus::TooLate: return "too late";
    case InterceptStatus::JawMeetsLine: return "jaw meets line";
  }
  return "unknown";
}

/// Intercept parameters (thesis chapter 5, steps 5–7). The thesis gives no numbers
/// for these; every default is ours and says why.
template <typename Scalar_>
struct InterceptParams {
  using Scalar = Scalar_;
  /// s, t_d (step 5): time from planning to touchdown. 6 s covers a 0.7 m hover move at
  /// 0.25 m/s plus the 2 s descent with margin (the thesis's whole pick took ~18 s).
  Scalar lead_time = Scalar(6.0);
  /// m, hover height of the TCP above its touchdown point (step 6). Clears the
  /// 0.105 m stack and the 0.03 m rails with room to spare.
  Scalar hover_height = Scalar(0.10);
  /// m/s, average tool speed of the move to the hover pose (step 6): t_hover = distance / speed.
  Scalar hover_speed = Scalar(0.25);
  /// s, shortest hover move (covers a pure reorientation).
  Scalar min_move_time = Scalar(0.5);
  /// m/s, speed of the downward move (step 7): t_down = hover_height / down_speed (2 s).
  Scalar down_speed = Scalar(0.05);
  /// s, t_down given directly; when > 0 it overrides down_speed. Default 0: use the speed.
  Scalar down_time = Scalar(0);
  /// m, gap between the gripping face and the notch's rear face at touchdown.
  Scalar behind_clearance = Scalar(0.002);
  /// The standoff grows by this many times the predicted notch position's 1-σ at t1
  /// (InterceptPlan::predicted_std: the observation's position_std and the belt speed's
  /// velocity_std times the time to t1), so the gap covers what perception says it does
  /// not know. Default 0: the thesis's fixed gap. Ours where used: 2 (one-sided 97.7 % of
  /// a Gaussian error as large as the one reported).
  Scalar clearance_sigmas = Scalar(0);
  /// The standoff grows by v̂·t_down/8: along a straight belt-synchronised descent timed
  /// rest to rest by a symmetric trapezoid s(x) (x = time fraction), the tool runs ahead of
  /// the belt by v̂·t_down·(s(x) − x), at most α(1 − α)/2 ≤ 1/8 of v̂·t_down for a ramp of
  /// α·t_down (the triangle, α = 1/2, is the worst), late in the descent when the jaw is
  /// already beside the notch. Default false (the thesis's linear time law has no lead).
  bool descent_lead = false;
  /// m, TCP below the notch's top edge at touchdown: deep enough to push the notch,
  /// 0.085 m above the belt so the jaw tip is clear of the 0.03 m rails.
  Scalar touchdown_depth = Scalar(0.02);
  /// m, refuse when the predicted notch position's 1-σ at t1 exceeds this: probing
  /// fails beyond about half the 10 mm deformation (thesis 6.3.2, "notch probing").
  Scalar max_position_std = Scalar(0.005);
  /// m/s, below this the belt counts as stopped (step 4: "if notch movement is detected").
  Scalar min_belt_speed = Scalar(0.002);
  /// Horizontal direction in W the notch sticks out to (cell model: −x_W, toward the robot).
  Vector3<Scalar> protrusion_direction = Vector3<Scalar>(Scalar(-1), Scalar(0), Scalar(0));
  ReachModel<Scalar> reach;  ///< where the TCP may go
};

/**
 * @brief Checks the intercept parameters.
 * @throws InvalidArgument naming the field ("intercept.lead_time", ...) for non-finite,
 * non-positive durations/speeds/heights, negative clearances, or a protrusion
 * direction that is not horizontal and non-zero.
 */
template <typename Scalar>
void validate(const InterceptParams<Scalar>& p) {
  auto positive = [](Scalar x) { return std::isfinite(x) && x > Scalar(0); };
  auto non_negative = [](Scalar x) { return std::isfinite(x) && x >= Scalar(0); };
  STACKPICK_CHECK(positive(p.lead_time), "intercept.lead_time", "must be finite and > 0");
  STACKPICK_CHECK(positive(p.hover_height), "intercept.hover_height", "must be finite and > 0");
  STACKPICK_CHECK(positive(p.hover_speed), "intercept.hover_speed", "must be finite and > 0");
  STACKPICK_CHECK(non_negative(p.min_move_time), "intercept.min_move_time", "must be finite and >= 0");
  STACKPICK_CHECK(positive(p.down_speed), "intercept.down_speed", "must be finite and > 0");
  STACKPICK_CHECK(non_negative(p.down_time), "intercept.down_time",
                  "must be finite and >= 0 (0: use down_speed)");
  STACKPICK_CHECK(non_negative(p.behind_clearance), "intercept.behind_clearance", "must be finite and >= 0");
  STACKPICK_CHECK(non_negative(p.clearance_sigmas), "intercept.clearance_sigmas", "must be finite and >= 0");
  STACKPICK_CHECK(non_negative(p.touchdown_depth), "intercept.touchdown_depth", "must be finite and >= 0");
  STACKPICK_CHECK(positive(p.max_position_std), "intercept.max_position_std", "must be finite and > 0");
  STACKPICK_CHECK(non_negative(p.min_belt_speed), "intercept.min_belt_speed", "must be finite and >= 0");
  STACKPICK_CHECK(detail::all_finite(p.protrusion_direction) &&
                      std::abs(p.protrusion_direction.z()) < Scalar(1e-6) &&
                      p.protrusion_direction.norm() > Scalar(1e-6),
                  "intercept.protrusion_direction", "must be a finite, non-zero horizontal vector");
  STACKPICK_CHECK(detail::all_finite(p.reach.shoulder), "intercept.reach.shoulder", "must be finite");
  STACKPICK_CHECK(non_negative(p.reach.min_radius) && positive(p.reach.max_radius) &&
                      p.reach.min_radius < p.reach.max_radius,
                  "intercept.reach", "needs 0 <= min_radius < max_radius");
}

/// An intercept plan: always filled in as far as the inputs allow, valid when status == Ok.
template <typename Scalar_>
struct InterceptPlan {
  using Scalar = Scalar_;
  InterceptStatus status = InterceptStatus::InvalidInput;  ///< Ok, or why it was refused
  Scalar now = Scalar(0);                                  ///< s, planning time (the hover move starts now)
  Scalar t1 = Scalar(0);                                   ///< s, touchdown time, now + t_d (step 5)
  Scalar hover_arrival = Scalar(0);                        ///< s, now + t_hover
  Scalar down_start = Scalar(0);  ///< s, t1 − t_down: when the down move must start
  Scalar wait = Scalar(0);        ///< s, t1 − now − t_hover − t_down (step 7, after the hover move)
  Vector3<Scalar> notch_at_t1 = Vector3<Scalar>::Zero();    ///< m, W: predicted notch position at t1
  Scalar predicted_std = Scalar(0);                         ///< m, 1-σ of that prediction
  Matrix3<Scalar> world_R_A = Matrix3<Scalar>::Identity();  ///< frame A (step 8)
  Scalar slice_sign = Scalar(1);                            ///< the slice goes along slice_sign · A_x
  /// m, gripping face behind the notch position at touchdown: thickness/2 +
  /// behind_clearance (+ clearance_sigmas · predicted_std, + v̂·t_down/8 with descent_lead)
  Scalar standoff = Scalar(0);
  Scalar belt_speed = Scalar(0);  ///< m/s, the belt's speed along A_y
  LinearMove<Scalar> hover_move;  ///< current pose → hover pose (step 6)
  LinearMove<Scalar> down_move;   ///< hover pose → touchdown, duration t_down (step 7)
};

STACKPICK_DOUBLE_ALIAS(ReachModel);
STACKPICK_DOUBLE_ALIAS(InterceptParams);
STACKPICK_DOUBLE_ALIAS(InterceptPlan);

/**
 * @brief Plans steps 5–7 for one notch.
 *
 * The notch is extrapolated at constant belt velocity, p(t1) = p_obs + v·(t1 − t_obs),
 * with 1-σ sqrt(σ_p² + (σ_v·|t1 − t_obs|)²). The hover move starts at @p now from
 * @p current_tool; the thesis's "wait t1 − current time − t_down" is measured from the
 * end of that move, so wait = t1 − (now + t_hover) − t_down.
 * @param[in] notch        the notch of the stack to pick
 * @param[in] conveyor     belt velocity in W
 * @param[in] now          s, planning time, same clock as notch.time
 * @param[in] current_tool world_T_tool now (start of the hover move)
 * @param[in] p            parameters
 * @param[in] env          envelope dimensions
 * @return the plan; status says whether it can be executed. Never throws for data.
 * @throws InvalidArgument for invalid @p p or @p env (configuration errors).
 */
template <typename Scalar>
InterceptPlan<Scalar> plan_intercept(const NotchObservation<Scalar>& notch,
                                     const ConveyorEstimate<Scalar>& conveyor, Scalar now,
                                     const Pose<Scalar>& current_tool, const InterceptParams<Scalar>& p = {},
                                     const EnvelopeGeometry<Scalar>& env = {}) {
  validate(p);
  validate(env);
  InterceptPlan<Scalar> r;
  r.now = now;
  if (!detail::all_finite(notch.position) || !std::isfinite(notch.time) ||
      !std::isfinite(notch.position_std) || notch.position_std < Scalar(0) ||
      !detail::all_finite(conveyor.velocity) || !std::isfinite(conveyor.velocity_std) ||
      conveyor.velocity_std < Scalar(0) || !std::isfinite(now) ||
      !detail::all_finite(current_tool.matrix())) {
    r.status = InterceptStatus::InvalidInput;
    return r;
  }
  const auto R_A = frame_a_rotation(conveyor.velocity, p.min_belt_speed);
  if (!R_A) {
    r.status = InterceptStatus::BeltStopped;
    return r;
  }
  r.world_R_A = *R_A;
  r.slice_sign = slice_sign(r.world_R_A, p.protrusion_direction);
  r.belt_speed = conveyor.velocity.dot(r.world_R_A.col(1));
  r.t1 = now + p.lead_time;
  const Scalar dt = r.t1 - notch.time;
  r.notch_at_t1 = notch.position + conveyor.velocity * dt;
  r.predicted_std =
      std::sqrt(detail::square(notch.position_std) + detail::square(conveyor.velocity_std * dt));

  const Vector3<Scalar> up(Scalar(0), Scalar(0), Scalar(1));
  const Scalar t_down = p.down_time > Scalar(0) ? p.down_time : p.hover_height / p.down_speed;
  r.standoff = env.thickness / Scalar(2) + p.behind_clearance + p.clearance_sigmas * r.predicted_std +
               (p.descent_lead ? std::abs(r.belt_speed) * t_down / Scalar(8) : Scalar(0));
  const Vector3<Scalar> touchdown = r.notch_at_t1 - r.standoff * r.world_R_A.col(1) +
                                    (r.slice_sign * env.notch_offset / Scalar(2)) * r.world_R_A.col(0) -
                                    p.touchdown_depth * up;
  const Vector3<Scalar> hover = touchdown + p.hover_height * up;

  r.hover_move.start = current_tool;
  r.hover_move.end.linear() = r.world_R_A;
  r.hover_move.end.translation() = hover;
  r.hover_move.duration = std::max(p.min_move_time, r.hover_move.distance() / p.hover_speed);
  r.down_move.start = r.hover_move.end;
  r.down_move.end.linear() = r.world_R_A;
  r.down_move.end.translation() = touchdown;
  r.down_move.duration = t_down;

  r.hover_arrival = now + r.hover_move.duration;
  r.down_start = r.t1 - r.down_move.duration;
  r.wait = r.t1 - now - r.hover_move.duration - r.down_move.duration;

  if (r.predicted_std > p.max_position_std) {
    r.status = InterceptStatus::TooUncertain;
  } else if (!p.reach.contains(hover) || !p.reach.contains(touchdown)) {
    r.status = InterceptStatus::OutOfReach;
  } else if (r.wait < Scalar(0)) {
    r.status = InterceptStatus::TooLate;
  } else {
    r.status = InterceptStatus::Ok;
  }
  return r;
}

}  // namespace stackpick
