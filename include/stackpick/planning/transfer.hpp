/**
 * @file
 * @brief Transfer moves of the cell (to P_start, to the hover pose, belt ↔ box, into and
 * out of the box) as sampled joint trajectories for a UR arm, with joint limits respected
 * along the whole path.
 *
 * The thesis (chapter 5) moves the tool along straight lines (linear interpolation +
 * slerp) solved by IK per waypoint, timed by the Pilz planner within the joint limits.
 * On the reference cell a straight belt ↔ box line passes through the column around the
 * base axis, where the UR's shoulder is singular (the wrist centre would come within d4
 * of the axis: no IK), and some lines need a wrist flip on the way. The thesis does not
 * say how it handled either; a MoveIt LIN request would simply fail. What plan_transfer()
 * does:
 *
 * 1. **Via point.** A line whose closest approach to the base axis (in the xy plane) is
 *    below `via_radius` and whose ends are more than `via_min_azimuth` apart in azimuth
 *    is replaced by two rest-to-rest lines through a via point at the middle azimuth,
 *    radius max(via_min_radius, mean end radius), height max(end heights), orientation
 *    the slerp midpoint (via_point()).
 * 2. **Cartesian line(s).** Each line is timed by a trapezoid on the path parameter and
 *    sampled at `sample_period` through UrInverseKinematics::nearest(), each sample seeded
 *    with the previous one (no 2π flips, no branch switches away from singularities).
 *    TransferTiming::Duration: the commanded duration (split over the legs by length), at
 *    least the Cartesian limits' minimum, stretched until every joint speed and
 *    acceleration is within its limit. TransferTiming::JointLimits: the fastest trapezoid whose peak joint speeds and
 *    accelerations (finite differences of the samples) are within the limits.
 * 3. **Joint-space fallback** (a UR movej: one synchronised trapezoid in joint space to
 *    the IK solution nearest the start joints, or the fastest one with
 *    `fastest_solution`; every joint reaches the goal together, the leading joint at its
 *    speed or acceleration limit), taken when a line
 *    - has a sample with no IK solution within the joint limits (outside the workspace,
 *      through the base column, or a joint that would have to leave its ±2π range),
 *    - jumps by more than `max_joint_step` between two samples (a wrist or shoulder branch
 *      switch: the line passes a singularity), or
 *    - would need more than `max_speed_ratio` times the joint speed limits (so close to a
 *      singularity that stretching the line is not worth it).
 *    With `joint_space_first` the move is planned joint-space directly (free space at the
 *    joint limits: a movej is faster than a line between the same poses). With
 *    `allow_joint_fallback` false the plan is status NotALine instead (a move that must
 *    stay straight).
 *
 * 4. **Blended sequences** (plan_blended_transfer(), planning/blended_transfer.hpp): consecutive transfers, each planned by
 *    rules 1–3 from the previous one's end, are overlapped at their waypoints by
 *    blend_moves() (motion/blended_move.hpp) so the arm does not stop there: outside the
 *    sphere of `blend_radius` around a waypoint each move's path is unchanged (a line stays
 *    the same line), inside it the tool stays within the sphere, and the joint speed and
 *    acceleration limits hold on every 500 Hz sample.
 *
 * 5. **Collision check and repair** (TransferParams::obstacle_check, e.g.
 *    CheckerObstacleCheck in planning/checker_obstacle_check.hpp): the path of rules 1–3
 *    is checked over its samples, joint-linear between them (the check certifies the
 *    path between samples, not only at them). A colliding path is replaced by the first
 *    clear one of: the joint-space move to the nearest solution (when the path was a
 *    line); a lift, up a vertical line to `lift_step`, 2·`lift_step`, ... above the
 *    higher end, across by rules 1–3, down a vertical line; a joint-space move to each
 *    other IK solution of the goal (`try_other_branches`). A move that must stay straight
 *    (allow_joint_fallback false) is not repaired. None clear: status Collision, with the
 *    first path's first contact in TransferPlan::clearance. Every result reports its
 *    checked clearance (minimum, certified lower bound, closest pair).
 *    plan_joint_move() alone is unchecked.
 *
 * Joint *position* limits hold along every result: IK only returns solutions within the
 * limits and the joint-space segment between two such points stays in the (box-shaped)
 * limits. Joint speed and acceleration limits hold on every sample (both ratios ≤ 1 in the plan).
 * Planning allocates (the samples); call it at planning time, not in the servo loop.
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include "stackpick/core/error.hpp"
#include "stackpick/core/scalar.hpp"
#include "stackpick/geometry/types.hpp"
#include "stackpick/kinematics/ur_ik.hpp"
#include "stackpick/motion/linear_segment.hpp"
#include "stackpick/motion/timed_segment.hpp"
#include "stackpick/motion/trapezoidal_profile.hpp"
#include "stackpick/planning/joint_sampling.hpp"
#include "stackpick/planning/transfer_types.hpp"

namespace stackpick {

namespace detail::transfer {

/// The synchronised joint-space trapezoid from @p q_start to @p qe (plan_joint_move()'s
/// motion once its goal solution is chosen): fills plan's samples, duration, ratios, status Ok.
template <typename Scalar>
void joint_trapezoid(const UrInverseKinematics<Scalar>& ik, const Joints<Scalar>& q_start,
                     const Joints<Scalar>& qe, Scalar duration, TransferTiming timing,
                     const TransferParams<Scalar>& p, TransferPlan<Scalar>& plan) {
  using J = Joints<Scalar>;
  const J& vmax = ik.chain().limits().max_velocity;
  const J dq = qe - q_start;
  const Scalar dt = p.sample_period;
  plan.status = TransferStatus::Ok;
  if (dq.cwiseAbs().maxCoeff() <= Scalar(1e-12)) {  // already there: hold for the duration (if any)
    const Scalar T = timing == TransferTiming::Duration ? duration : Scalar(0);
    const int n = std::max(1, static_cast<int>(std::ceil(T / dt - Scalar(1e-9))));
    for (int k = 1; k <= n; ++k) {
      plan.time.push_back(k == n ? T : Scalar(k) * dt);
      plan.q.push_back(qe);
    }
    plan.duration = T;
    return;
  }
  // Normalised limits of s ∈ [0, 1]: joint i moves dq_i·s, so ṡ ≤ vmax_i/|dq_i|, s̈ ≤ a/|dq_i|.
  const J g = dq.cwiseAbs().cwiseMax(J::Constant(Scalar(1e-12)));
  const Scalar vs = (vmax.array() / g.array()).minCoeff();
  const Scalar as = (p.joint_acceleration / g.array()).minCoeff();
  TrapezoidalProfile<Scalar> prof(vs, as);
  if (timing == TransferTiming::Duration && prof.duration() < duration)
    prof = TrapezoidalProfile<Scalar>(vs, as, duration);
  const Scalar T = prof.duration();
  const int n = std::max(1, static_cast<int>(std::ceil(T / dt - Scalar(1e-9))));
  plan.time.reserve(static_cast<std::size_t>(n));
  plan.q.reserve(static_cast<std::size_t>(n));
  for (int k = 1; k <= n; ++k) {
    const Scalar t = k == n ? T : Scalar(k) * dt;
    plan.time.push_back(t);
    plan.q.push_back(k == n ? qe : J(q_start + dq * prof.evaluate(t).s));
  }
  plan.duration = T;
  detail::transfer::ratios(q_start, plan.q, plan.time, vmax, p.joint_acceleration, dt, plan.max_speed_ratio,
                           plan.max_acceleration_ratio);
}

}  // namespace detail::transfer

/**
 * @brief A joint-space move (UR movej) from @p q_start to the IK solution of @p goal
 * nearest it (or the fastest to reach, TransferParams::fastest_solution, or the one nearest
 * TransferParams::branch_reference with use_branch_reference): one trapezoid on the joint-space segment, at the joint limits (the leading
 * joint at its speed or acceleration limit) or stretched to @p duration.
 * @param[in] ik       the arm's closed-form IK (its chain gives the limits and the tool)
 * @param[in] q_start  rad, joints at the start (within the limits)
 * @param[in] goal     base_T_tool at the end
 * @param[in] duration s, Duration timing: at least this long (the limits may need longer)
 * @param[in] timing   Duration or JointLimits
 * @param[in] p        parameters (sample_period, joint_acceleration)
 * @return the plan (kind JointSpace, reason Preferred), status Unreachable when the goal
 *   has no solution within the limits, InvalidInput for non-finite input.
 * @throws InvalidArgument naming the invalid field of @p p.
 */
template <typename Scalar>
TransferPlan<Scalar> plan_joint_move(const UrInverseKinematics<Scalar>& ik,
                                     const Eigen::Matrix<Scalar, 6, 1>& q_start, const Pose<Scalar>& goal,
                                     Scalar duration, TransferTiming timing,
                                     const TransferParams<Scalar>& p = {}) {
  using J = detail::transfer::Joints<Scalar>;
  validate(p);
  TransferPlan<Scalar> plan;
  plan.kind = TransferKind::JointSpace;
  plan.reason = TransferReason::Preferred;
  plan.legs = 1;
  if (!detail::all_finite(q_start) || !detail::all_finite(goal.matrix()) || !std::isfinite(duration) ||
      duration < Scalar(0) || duration > detail::transfer::max_samples<Scalar>() * p.sample_period ||
      !detail::transfer::rigid(goal))
    return plan;
  const J& vmax = ik.chain().limits().max_velocity;
  // The goal solution: the nearest (Euclidean) one, or with fastest_solution the one the
  // synchronised trapezoid reaches first (the slowest joint decides a movej's time, not
  // the joint-space distance), or the one nearest the branch reference.
  std::optional<J> qe = ik.nearest(goal, p.use_branch_reference ? p.branch_reference : q_start);
  if (!qe) {
    plan.status = TransferStatus::Unreachable;
    return plan;
  }
  auto movej_time = [&](const J& d) {
    const J g = d.cwiseAbs().cwiseMax(J::Constant(Scalar(1e-12)));
    return TrapezoidalProfile<Scalar>((vmax.array() / g.array()).minCoeff(),
                                      (p.joint_acceleration / g.array()).minCoeff())
        .duration();
  };
  if (p.fastest_solution && !p.use_branch_reference) {
    const auto all = ik.solve_near(goal, q_start, q_start(5));
    Scalar best = movej_time(*qe - q_start);
    for (const J& c : all)
      if (const Scalar tc = movej_time(c - q_start); tc < best) best = tc, qe = c;
  }
  detail::transfer::joint_trapezoid(ik, q_start, *qe, duration, timing, p, plan);
  return plan;
}

namespace detail::transfer {

/// Rules 1–3 of the file comment, unchecked (plan_transfer() without obstacle_check).
template <typename Scalar>
TransferPlan<Scalar> plan_rules(const UrInverseKinematics<Scalar>& ik, const Joints<Scalar>& q_start,
                                const Pose<Scalar>& goal, Scalar duration, TransferTiming timing,
                                const TransferParams<Scalar>& p) {
  using J = detail::transfer::Joints<Scalar>;
  validate(p);
  TransferPlan<Scalar> plan;
  if (!detail::all_finite(q_start) || !detail::all_finite(goal.matrix()) || !std::isfinite(duration) ||
      duration < Scalar(0) || duration > detail::transfer::max_samples<Scalar>() * p.sample_period ||
      !detail::transfer::rigid(goal))
    return plan;
  if (!ik.nearest(goal, q_start)) {
    plan.status = TransferStatus::Unreachable;
    return plan;
  }
  if (p.joint_space_first) return plan_joint_move(ik, q_start, goal, duration, timing, p);

  const Pose<Scalar> start = ik.chain().forward(q_start);
  const Scalar dist = (goal.translation() - start.translation()).norm();
  const Scalar turn = Quaternion<Scalar>(start.linear()).angularDistance(Quaternion<Scalar>(goal.linear()));
  if (dist <= Scalar(1e-9) && turn <= Scalar(1e-9)) {  // a dwell: nothing for a line to time
    TransferPlan<Scalar> hold = plan_joint_move(ik, q_start, goal, duration, timing, p);
    hold.kind = TransferKind::Line;
    hold.reason = TransferReason::None;
    return hold;
  }

  std::vector<LinearSegment<Scalar>> legs;
  const auto via = via_point(start, goal, p);
  if (via) {
    legs.emplace_back(start, *via);
    legs.emplace_back(*via, goal);
  } else {
    legs.emplace_back(start, goal);
  }
  Scalar total = Scalar(0);
  for (const auto& l : legs) total += std::max(l.translation_length(), Scalar(1e-6));

  using Timed = TimedSegment<LinearSegment<Scalar>, TrapezoidalProfile<Scalar>>;
  const J& vmax = ik.chain().limits().max_velocity;
  const Scalar dt = p.sample_period;
  std::vector<J> qs;
  std::vector<Scalar> ts;
  J q = q_start;
  Scalar t0 = Scalar(0);
  TransferReason why = TransferReason::None;
  bool line_ok = true;
  for (const auto& l : legs) {
    Scalar vr = Scalar(0), ar = Scalar(0);
    bool done = false;
    if (timing == TransferTiming::JointLimits) {
      // |dq_i/ds| along the line from probe samples bounds ṡ and s̈ for every joint; the
      // samples' finite differences then catch the curvature term q''ṡ².
      J g = J::Constant(Scalar(1e-9)), qp = q;
      const Scalar m = Scalar(p.probe_samples);
      for (int k = 1; k <= p.probe_samples && line_ok; ++k) {
        const auto s = ik.nearest(l.pose(Scalar(k) / m), qp);
        if (!s) {
          why = TransferReason::NoSolution;
          line_ok = false;
        } else {
          g = g.cwiseMax((*s - qp).cwiseAbs() * m);
          qp = *s;
        }
      }
      Scalar vs = (vmax.array() / g.array()).minCoeff();
      Scalar as = (p.joint_acceleration / g.array()).minCoeff();
      for (int iter = 0; iter < 12 && line_ok && !done; ++iter) {
        const Timed seg(l, TrapezoidalProfile<Scalar>(vs, as));
        if (!detail::transfer::sample_line(ik, seg, q, dt, p, qs, ts, why)) {
          line_ok = false;
          break;
        }
        detail::transfer::ratios(q, qs, ts, vmax, p.joint_acceleration, dt, vr, ar);
        if (vr <= Scalar(1) && ar <= Scalar(1)) {
          done = true;
        } else if (vr > p.max_speed_ratio) {
          why = TransferReason::NearSingular;
          line_ok = false;
        } else {
          if (vr > Scalar(1)) vs /= vr * Scalar(1.01);
          if (ar > Scalar(1)) as /= ar * Scalar(1.01);
        }
      }
    } else {
      const Scalar len = std::max(l.translation_length(), Scalar(1e-6));
      Scalar T = duration * len / total;
      if (l.translation_length() > Scalar(0) || l.rotation_angle() > Scalar(0)) {
        const auto sl = scaling_limits(l, p.cartesian);
        Scalar acc = sl.acceleration;
        T = std::max(T, TrapezoidalProfile<Scalar>::minimum_duration(sl.velocity, acc));
        for (int iter = 0; iter < 12 && line_ok && !done; ++iter) {
          const Timed seg(l, TrapezoidalProfile<Scalar>(sl.velocity, acc, T));
          if (!detail::transfer::sample_line(ik, seg, q, dt, p, qs, ts, why)) {
            line_ok = false;
            break;
          }
          detail::transfer::ratios(q, qs, ts, vmax, p.joint_acceleration, dt, vr, ar);
          if (vr <= Scalar(1) && ar <= Scalar(1)) {
            done = true;
          } else if (vr > p.max_speed_ratio) {
            why = TransferReason::NearSingular;
            line_ok = false;
          } else {
            // joint limits: a gentler ramp (a stretched trapezoid keeps its ramp
            // acceleration) and a longer line (speeds scale with 1/T)
            if (ar > Scalar(1)) {
              acc /= ar * Scalar(1.02);
              T = std::max(T, TrapezoidalProfile<Scalar>::minimum_duration(sl.velocity, acc));
            }
            if (vr > Scalar(1)) T *= vr * Scalar(1.02);
          }
        }
      } else {
        done = true;  // a zero-length leg (the via point on an end): nothing to add
        qs.clear();
        ts.clear();
      }
    }
    if (!line_ok || !done) {
      if (why == TransferReason::None) why = TransferReason::NearSingular;
      line_ok = false;
      break;
    }
    for (std::size_t k = 0; k < qs.size(); ++k) {
      plan.q.push_back(qs[k]);
      plan.time.push_back(t0 + ts[k]);
    }
    plan.max_speed_ratio = std::max(plan.max_speed_ratio, vr);
    plan.max_acceleration_ratio = std::max(plan.max_acceleration_ratio, ar);
    if (!qs.empty()) {
      q = qs.back();
      t0 += ts.back();
    }
  }
  if (!line_ok && !p.allow_joint_fallback) {
    TransferPlan<Scalar> none;
    none.status = TransferStatus::NotALine;
    none.reason = why;
    return none;
  }
  if (!line_ok) {
    TransferPlan<Scalar> j = plan_joint_move(ik, q_start, goal, duration, timing, p);
    j.reason = why;
    return j;
  }
  plan.status = TransferStatus::Ok;
  plan.kind = via ? TransferKind::ViaPoint : TransferKind::Line;
  plan.legs = static_cast<int>(legs.size());
  if (via) plan.via = *via;
  plan.duration = t0;
  return plan;
}

/// Appends @p leg (planned from the end of @p out) to @p out.
template <typename Scalar>
void append_leg(TransferPlan<Scalar>& out, const TransferPlan<Scalar>& leg) {
  const Scalar t0 = out.duration;
  for (std::size_t k = 0; k < leg.q.size(); ++k) {
    out.q.push_back(leg.q[k]);
    out.time.push_back(t0 + leg.time[k]);
  }
  out.duration = t0 + leg.duration;
  out.legs += leg.legs;
  out.max_speed_ratio = std::max(out.max_speed_ratio, leg.max_speed_ratio);
  out.max_acceleration_ratio = std::max(out.max_acceleration_ratio, leg.max_acceleration_ratio);
}

/// The lift repair at @p h above the higher end: a vertical line up from FK(q_start), the
/// transfer across (rules 1–3) to the point @p h above the goal's height, a vertical line
/// down. Not ok when a vertical line cannot be followed or a leg has no plan.
template <typename Scalar>
TransferPlan<Scalar> lifted(const UrInverseKinematics<Scalar>& ik, const Joints<Scalar>& q_start,
                            const Pose<Scalar>& goal, Scalar duration, TransferTiming timing,
                            const TransferParams<Scalar>& p, Scalar h) {
  TransferPlan<Scalar> out;
  out.status = TransferStatus::NotALine;
  const Pose<Scalar> start = ik.chain().forward(q_start);
  const Scalar top = std::max(start.translation().z(), goal.translation().z()) + h;
  Pose<Scalar> up = start, over = goal;
  up.translation().z() = top;
  over.translation().z() = top;
  TransferParams<Scalar> vertical = p, across = p;
  vertical.obstacle_check = across.obstacle_check = nullptr;
  vertical.allow_joint_fallback = false;  // straight up and down, or no lift
  vertical.joint_space_first = false;
  // the vertical legs at their shortest (Duration 0: the Cartesian limits' minimum)
  const TransferPlan<Scalar> a = plan_rules(ik, q_start, up, Scalar(0), timing, vertical);
  if (!a.ok() || a.q.empty()) return out;
  const TransferPlan<Scalar> b = plan_rules(ik, a.q.back(), over, duration, timing, across);
  if (!b.ok() || b.q.empty()) return out;
  const TransferPlan<Scalar> c = plan_rules(ik, b.q.back(), goal, Scalar(0), timing, vertical);
  if (!c.ok() || c.q.empty()) return out;
  for (const TransferPlan<Scalar>* leg : {&a, &b, &c}) append_leg(out, *leg);
  out.status = TransferStatus::Ok;
  out.kind = TransferKind::Lift;
  out.reason = TransferReason::Collision;
  out.repair = TransferRepair::Lift;
  out.via = up;
  out.lift = h;
  return out;
}

/// Rule 5: checks @p first (a plan of plan_rules()) and, when it collides, the repairs
/// in order (joint space to the nearest solution, lifts, the other IK solutions); the
/// first clear one, or status Collision with the first path's clearance.
template <typename Scalar>
TransferPlan<Scalar> checked(const UrInverseKinematics<Scalar>& ik, const Joints<Scalar>& q_start,
                             const Pose<Scalar>& goal, Scalar duration, TransferTiming timing,
                             const TransferParams<Scalar>& p, TransferPlan<Scalar> first) {
  using J = Joints<Scalar>;
  const TransferObstacleCheck<Scalar>& check = *p.obstacle_check;
  int candidates = 0;
  auto clear = [&](TransferPlan<Scalar>& c) {
    c.clearance = check.check(q_start, c.q, c.time, p.start_time);
    c.clearance.candidates = ++candidates;
    return c.clearance.clear;
  };
  if (clear(first)) return first;
  if (p.allow_joint_fallback) {
    if (first.kind != TransferKind::JointSpace) {
      TransferPlan<Scalar> j = plan_joint_move(ik, q_start, goal, duration, timing, p);
      j.reason = TransferReason::Collision;
      j.repair = TransferRepair::JointSpace;
      if (j.ok() && clear(j)) return j;
    }
    for (int i = 1; i <= p.lift_tries; ++i) {
      TransferPlan<Scalar> l = lifted(ik, q_start, goal, duration, timing, p, p.lift_step * Scalar(i));
      if (l.ok() && clear(l)) return l;
    }
    if (p.try_other_branches) {
      const J tried = first.q.empty() ? q_start : first.q.back();
      const J nearest = ik.nearest(goal, q_start).value_or(tried);
      for (const J& qe : ik.solve_near(goal, q_start, q_start(5))) {
        if ((qe - tried).cwiseAbs().maxCoeff() < Scalar(1e-6) ||
            (qe - nearest).cwiseAbs().maxCoeff() < Scalar(1e-6))
          continue;
        TransferPlan<Scalar> o;
        o.kind = TransferKind::JointSpace;
        o.reason = TransferReason::Collision;
        o.repair = TransferRepair::OtherBranch;
        o.legs = 1;
        joint_trapezoid(ik, q_start, qe, duration, timing, p, o);
        if (clear(o)) return o;
      }
    }
  }
  TransferPlan<Scalar> none;
  none.status = TransferStatus::Collision;
  none.kind = first.kind;
  none.reason = first.reason;
  none.clearance = first.clearance;
  none.clearance.candidates = candidates;
  return none;
}

}  // namespace detail::transfer

/**
 * @brief Plans a transfer of the tool from the pose at @p q_start to @p goal (rules 1–3 of
 * the file comment), and with TransferParams::obstacle_check rule 5:
 * every candidate path is checked and a colliding one repaired.
 * @param[in] ik       the arm's closed-form IK (its chain gives the limits and the tool)
 * @param[in] q_start  rad, joints at the start (within the limits); the line starts at
 *                     FK(q_start), so the path is continuous whatever pose the caller
 *                     believes the tool is at
 * @param[in] goal     base_T_tool at the end (rigid)
 * @param[in] duration s, the commanded duration (Duration timing; ignored by JointLimits)
 * @param[in] timing   Duration or JointLimits
 * @param[in] p        parameters
 * @return the plan; status Unreachable when the goal has no IK solution within the
 *   limits, NotALine when the line cannot be followed and allow_joint_fallback is false,
 *   Collision when every candidate path meets an obstacle (clearance names the first
 *   contact of the first path), InvalidInput for non-finite input. Never NaN.
 * @throws InvalidArgument naming the invalid field of @p p.
 */
template <typename Scalar>
TransferPlan<Scalar> plan_transfer(const UrInverseKinematics<Scalar>& ik,
                                   const Eigen::Matrix<Scalar, 6, 1>& q_start, const Pose<Scalar>& goal,
                                   Scalar duration, TransferTiming timing,
                                   const TransferParams<Scalar>& p = {}) {
  TransferPlan<Scalar> plan = detail::transfer::plan_rules(ik, q_start, goal, duration, timing, p);
  if (p.obstacle_check == nullptr || !plan.ok()) return plan;
  return detail::transfer::checked(ik, q_start, goal, duration, timing, p, std::move(plan));
}

}  // namespace stackpick
