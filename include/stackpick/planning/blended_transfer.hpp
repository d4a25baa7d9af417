/**
 * @file
 * @brief Blended sequences of transfers (rule 4 of planning/transfer.hpp): consecutive
 * transfers, each planned by plan_transfer() from the previous one's end, overlapped at
 * their waypoints by blend_moves() (motion/blended_move.hpp) so the arm does not stop
 * there; joint speed and acceleration limits hold on every sample.
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "stackpick/core/scalar.hpp"
#include "stackpick/motion/blended_move.hpp"
#include "stackpick/planning/transfer.hpp"

namespace stackpick {

/// One move of a blended sequence (plan_blended_transfer()).
template <typename Scalar_>
struct TransferStep {
  using Scalar = Scalar_;
  Pose<Scalar> goal = Pose<Scalar>::Identity();         ///< base_T_tool at the end (rigid)
  Scalar duration = Scalar(0);                          ///< s, Duration timing (ignored by JointLimits)
  TransferTiming timing = TransferTiming::JointLimits;  ///< Duration or JointLimits
  bool joint_space_first = false;                       ///< a movej (TransferParams::joint_space_first)
  bool allow_joint_fallback =
      true;  ///< false: the move must stay a line (TransferParams::allow_joint_fallback)
  /// m, blend into the next move inside this sphere around the goal (0: stop at the goal,
  /// ignored for the last step). Choose it so that the sphere is clear of obstacles: the
  /// blended path leaves both moves' paths only inside it. The sphere bounds the tool
  /// point only: a held object's extent and the tool's rotation inside the window are the
  /// caller's margin (as with UR and Pilz blend radii).
  Scalar blend_radius = Scalar(0);
};

STACKPICK_DOUBLE_ALIAS(TransferStep);

/// A planned blended sequence of transfers.
template <typename Scalar_>
struct BlendedTransferPlan {
  using Scalar = Scalar_;
  using JointVector = Eigen::Matrix<Scalar, 6, 1>;  ///< joint angles (rad)
  TransferStatus status =
      TransferStatus::InvalidInput;  ///< Ok: time/q hold the trajectory; else the failed step's status
  int failed_step = -1;              ///< index of the step that could not be planned (-1: none)
  std::vector<TransferPlan<Scalar>>
      steps;                 ///< each step planned alone (rest to rest), for its kind, reason and ratios
  std::vector<Scalar> time;  ///< s, every sample_period from sample_period; the start is not stored
  std::vector<JointVector>
      q;  ///< rad, the joints at time[k]; q.back() is an exact IK solution of the last goal
  /// s, per step: when it hands over to the next (the middle of the overlap), the last entry
  /// the duration (a stopped step: its own end).
  std::vector<Scalar> step_end;
  std::vector<Scalar> overlap;  ///< s, per waypoint: the time gained there (0: stopped)
  /// s, per waypoint: the overlap the blend sphere allows (both moves' time inside it);
  /// overlap is shorter where a joint limit or the sphere binds first
  std::vector<Scalar> allowed_overlap;
  Scalar duration = Scalar(0);          ///< s
  Scalar stopped_duration = Scalar(0);  ///< s, the same steps stopping at every waypoint
  Scalar max_speed_ratio = Scalar(0);  ///< largest |q̇_i| / max_velocity_i over the samples (≤ 1 + rounding)
  Scalar max_acceleration_ratio =
      Scalar(0);  ///< largest |q̈_i| / joint_acceleration, from rest to rest (≤ 1 + rounding)
  Scalar max_blend_distance =
      Scalar(0);  ///< m, farthest a blended sample's tool came from its waypoint (≤ its blend_radius)
  /// the collision check of the whole sequence as returned (TransferParams::obstacle_check;
  /// checked false without one); for status Collision, the failing path's
  TransferClearance<Scalar> clearance;
  /// the blended sequence met an obstacle inside a blend window, so every step stops at
  /// its waypoint instead (each step checked alone)
  bool blends_dropped = false;

  bool ok() const noexcept { return status == TransferStatus::Ok; }  ///< a plan exists
};

STACKPICK_DOUBLE_ALIAS(BlendedTransferPlan);

/**
 * @brief Plans a sequence of transfers from @p q_start through every step's goal, blended
 * at the goals whose blend_radius is > 0 (rule 4 of the file comment), like a UR program
 * of moves with blend radii or a Pilz MotionSequenceRequest.
 *
 * Each step is planned by plan_transfer() (with its joint_space_first and
 * allow_joint_fallback) from the previous step's end joints. At waypoint k the allowed
 * overlap is the shorter of the time step k spends inside the sphere of blend_radius
 * around its goal before it ends and the time step k + 1 spends inside it after it
 * starts; blend_moves() takes the longest overlap up to that for which every blended
 * sample's tool is inside the sphere and every sample is within the joint speed and
 * acceleration limits.
 * @param[in] ik      the arm's closed-form IK (its chain gives the limits and the tool)
 * @param[in] q_start rad, joints at the start (within the limits, at rest)
 * @param[in] steps   the moves (at least one)
 * @param[in] p       parameters (shared by all steps; joint_space_first and
 *                    allow_joint_fallback come from each step)
 * @return the plan; status the failing step's (Unreachable, NotALine, InvalidInput) with
 *   failed_step set, or InvalidInput for no steps or a negative or non-finite blend radius.
 *   With TransferParams::obstacle_check each step is checked and repaired by
 *   plan_transfer() (its start_time advanced by the steps before it, stopped), and the
 *   blended sequence is checked again as a whole (blending changes the path inside the
 *   windows and the timing): a colliding blend is dropped (blends_dropped, every step
 *   stops), and a stopped sequence that still collides is status Collision with
 *   failed_step the step of the first contact.
 * @throws InvalidArgument naming the invalid field of @p p.
 */
template <typename Scalar>
BlendedTransferPlan<Scalar> plan_blended_transfer(const UrInverseKinematics<Scalar>& ik,
                                                  const Eigen::Matrix<Scalar, 6, 1>& q_start,
                                                  const std::vector<TransferStep<Scalar>>& steps,
                                                  const TransferParams<Scalar>& p = {}) {
  using J = detail::transfer::Joints<Scalar>;
  validate(p);
  BlendedTransferPlan<Scalar> out;
  if (steps.empty()) return out;
  for (const auto& s : steps)
    if (!std::isfinite(s.blend_radius) || s.blend_radius < Scalar(0)) return out;
  std::vector<JointSamples<Scalar, 6>> moves;
  moves.reserve(steps.size());
  std::vector<Vector3<Scalar>> waypoint;
  J q = q_start;
  Scalar elapsed = Scalar(0);  // s, the stopped sequence's time at the start of step k
  for (std::size_t k = 0; k < steps.size(); ++k) {
    TransferParams<Scalar> tp = p;
    tp.joint_space_first = steps[k].joint_space_first;
    tp.allow_joint_fallback = steps[k].allow_joint_fallback;
    tp.start_time = p.start_time + elapsed;
    TransferPlan<Scalar> plan = plan_transfer(ik, q, steps[k].goal, steps[k].duration, steps[k].timing, tp);
    if (!plan.ok()) {
      out.status = plan.status;
      out.failed_step = static_cast<int>(k);
      out.steps.push_back(std::move(plan));
      return out;
    }
    JointSamples<Scalar, 6> m;
    m.start = q;
    m.time = plan.time;
    m.q = plan.q;
    if (m.time.back() <= Scalar(0)) {  // already at the goal (JointLimits): hold for one sample
      m.time.assign(1, p.sample_period);
      m.q.assign(1, plan.q.back());
    }
    elapsed += m.time.back();
    moves.push_back(std::move(m));
    waypoint.push_back(ik.chain().forward(plan.q.back()).translation());
    q = plan.q.back();
    out.steps.push_back(std::move(plan));
  }
  // Allowed overlap per waypoint: both moves' time inside the sphere.
  // m, how far the tool is at joints qq from waypoint k (the blend spheres' test).
  auto tool_distance = [&](const J& qq, std::size_t k) {
    return (ik.chain().forward(qq).translation() - waypoint[k]).norm();
  };
  std::vector<Scalar> max_overlap(steps.size() - 1, Scalar(0));
  for (std::size_t k = 0; k + 1 < steps.size(); ++k) {
    const Scalar r = steps[k].blend_radius;
    if (r <= Scalar(0)) continue;
    const auto& a = moves[k];
    const auto& b = moves[k + 1];
    auto outside = [&](const J& qq) { return tool_distance(qq, k) > r; };
    Scalar t_out = Scalar(0);  // a: the last time outside the sphere
    for (std::size_t i = a.q.size(); i-- > 0;)
      if (outside(a.q[i])) {
        t_out = a.time[i];
        break;
      }
    const Scalar tail = a.time.back() - t_out;
    Scalar head = b.time.back();  // b: the first time outside the sphere
    for (std::size_t i = 0; i < b.q.size(); ++i)
      if (outside(b.q[i])) {
        head = i == 0 ? Scalar(0) : b.time[i - 1];
        break;
      }
    max_overlap[k] = std::min(tail, head);
  }
  auto inside = [&](const J& qq, std::size_t k) { return tool_distance(qq, k) <= steps[k].blend_radius; };
  BlendParams<Scalar> bp;
  bp.sample_period = p.sample_period;
  bp.joint_acceleration = p.joint_acceleration;
  BlendedMove<Scalar, 6> b = blend_moves(moves, max_overlap, ik.chain().limits().max_velocity, bp, inside);
  if (!b.ok()) return out;  // cannot happen for plans of plan_transfer(); kept for safety
  if (p.obstacle_check != nullptr) {
    out.clearance = p.obstacle_check->check(q_start, b.q, b.time, p.start_time);
    out.clearance.candidates = 1;
    bool blended = false;
    for (Scalar o : b.overlap) blended = blended || o > Scalar(0);
    if (!out.clearance.clear && blended) {  // stop at every waypoint: each step was checked alone
      std::fill(max_overlap.begin(), max_overlap.end(), Scalar(0));
      b = blend_moves(moves, max_overlap, ik.chain().limits().max_velocity, bp, inside);
      if (!b.ok()) return out;
      out.blends_dropped = true;
      out.clearance = p.obstacle_check->check(q_start, b.q, b.time, p.start_time);
      out.clearance.candidates = 2;
    }
    if (!out.clearance.clear) {
      out.status = TransferStatus::Collision;
      out.failed_step = static_cast<int>(steps.size()) - 1;
      for (std::size_t k = 0; k < b.end_time.size(); ++k)
        if (!(out.clearance.first_contact_time > b.end_time[k])) {
          out.failed_step = static_cast<int>(k);
          break;
        }
      return out;
    }
  }
  Scalar farthest = Scalar(0);
  for (std::size_t k = 0; k + 1 < steps.size(); ++k) {
    if (b.overlap[k] <= Scalar(0)) continue;
    const Scalar t0 = b.start_time[k + 1], t1 = t0 + b.overlap[k];
    for (std::size_t i = 0; i < b.time.size(); ++i)
      if (b.time[i] >= t0 - Scalar(1e-9) && b.time[i] <= t1 + Scalar(1e-9))
        farthest = std::max(farthest, tool_distance(b.q[i], k));
  }
  out.status = TransferStatus::Ok;
  out.time = b.time;
  out.q = b.q;
  out.step_end = b.end_time;
  out.overlap = b.overlap;
  out.allowed_overlap = max_overlap;
  out.duration = b.duration;
  out.stopped_duration = b.stopped_duration;
  out.max_speed_ratio = b.max_speed_ratio;
  out.max_acceleration_ratio = b.max_acceleration_ratio;
  out.max_blend_distance = farthest;
  return out;
}

}  // namespace stackpick
