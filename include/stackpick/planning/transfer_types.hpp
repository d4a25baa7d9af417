/**
 * @file
 * @brief The transfer planner's plain types: timing modes, kinds, statuses, parameters
 * with their checks, the sampled plan, and the via point rule (planning/transfer.hpp).
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include "stackpick/core/check.hpp"
#include "stackpick/core/error.hpp"
#include "stackpick/core/scalar.hpp"
#include "stackpick/geometry/types.hpp"
#include "stackpick/motion/timed_segment.hpp"
#include "stackpick/planning/obstacle_check.hpp"

namespace stackpick {

/// How a transfer is timed.
enum class TransferTiming {
  Duration,     ///< the commanded duration (the cycle's distance / speed), joint speed limits enforced
  JointLimits,  ///< as fast as the joint speed and acceleration limits allow
};

/// The path a transfer took.
enum class TransferKind {
  Line,        ///< one Cartesian line (the thesis's linear trajectory)
  ViaPoint,    ///< two Cartesian lines through a via point beside the base column
  JointSpace,  ///< a joint-space move (UR movej) to the IK solution nearest the start
  Lift,        ///< up a vertical line, across (rules 1–3), down a vertical line: a collision repair
};

/// How a colliding transfer was repaired (TransferParams::obstacle_check).
enum class TransferRepair {
  None,         ///< the first path was clear (or nothing was checked)
  JointSpace,   ///< the line collided; the joint-space move to the nearest solution is clear
  Lift,         ///< a higher path: up, across, down (TransferKind::Lift)
  OtherBranch,  ///< a joint-space move to another IK solution of the goal
};

/// Why a transfer went joint-space or was lifted (TransferReason::None for Line and ViaPoint).
enum class TransferReason {
  None,          ///< it did not
  NoSolution,    ///< a sample of the line has no IK solution within the joint limits
  BranchSwitch,  ///< the line jumps by more than max_joint_step between samples (a singularity)
  NearSingular,  ///< the line needs more than max_speed_ratio × the joint speed limits
  Preferred,     ///< TransferParams::joint_space_first
  Collision,     ///< the first path met an obstacle (TransferParams::obstacle_check): a repair
};

/// Whether a plan exists.
enum class TransferStatus {
  Ok,            ///< TransferPlan::q holds the trajectory
  InvalidInput,  ///< a non-finite or non-rigid goal, non-finite start joints, a negative duration or one of more than 10⁷ samples
  Unreachable,   ///< the goal has no IK solution within the joint limits
  NotALine,      ///< the line cannot be followed and allow_joint_fallback is false (reason says why)
  Collision,     ///< every candidate path meets an obstacle (TransferPlan::clearance names the first contact)
};

/// A short name for logs.
inline const char* to_string(TransferKind k) noexcept {
  switch (k) {
    case TransferKind::Line: return "line";
    case TransferKind::ViaPoint: return "via point";
    case TransferKind::JointSpace: return "joint space";
    case TransferKind::Lift: return "lift";
  }
  return "unknown";
}

/// A short name for logs.
inline const char* to_string(TransferReason r) noexcept {
  switch (r) {
    case TransferReason::None: return "none";
    case TransferReason::NoSolution: return "no IK solution along the line";
    case TransferReason::BranchSwitch: return "branch switch along the line";
    case TransferReason::NearSingular: return "near-singular line";
    case TransferReason::Preferred: return "joint space preferred";
    case TransferReason::Collision: return "collision repair";
  }
  return "unknown";
}

/// A short name for logs.
inline const char* to_string(TransferStatus s) noexcept {
  switch (s) {
    case TransferStatus::Ok: return "ok";
    case TransferStatus::InvalidInput: return "invalid input";
    case TransferStatus::Unreachable: return "unreachable";
    case TransferStatus::NotALine: return "the line cannot be followed";
    case TransferStatus::Collision: return "collision";
  }
  return "unknown";
}

/// A short name for logs.
inline const char* to_string(TransferRepair r) noexcept {
  switch (r) {
    case TransferRepair::None: return "none";
    case TransferRepair::JointSpace: return "joint space";
    case TransferRepair::Lift: return "lift";
    case TransferRepair::OtherBranch: return "other IK branch";
  }
  return "unknown";
}

/// Transfer parameters. The thesis gives none of these numbers: all are ours, chosen for
/// the reference cell (docs/cell-model.md) and explained in docs/pick.md.
template <typename Scalar_>
struct TransferParams {
  using Scalar = Scalar_;
  /// s, sampling period of the trajectory: the UR controller's 500 Hz (URScript's
  /// RTMachine rate, servoj's default t = 0.002 s).
  Scalar sample_period = Scalar(0.002);
  /// rad/s², joint acceleration limit, all joints (the UR10 datasheet gives joint speeds
  /// only; URScript's movej default is 1.4, ours a moderate 3 for a ~2 kg payload).
  Scalar joint_acceleration = Scalar(3.0);
  /// m, a line closer than this to the base axis (xy plane) goes through a via point:
  /// the wrist centre must stay more than d4 = 0.164 m (UR10) from the axis, plus the jaw.
  Scalar via_radius = Scalar(0.35);
  /// m, smallest radius of the via point (the reference cell's box and belt are 0.65–0.9 m out).
  Scalar via_min_radius = Scalar(0.65);
  /// rad, a via point only when the ends are more than this apart in azimuth (a short
  /// line near the axis, e.g. straight up, stays a line).
  Scalar via_min_azimuth = pi<Scalar> / Scalar(2);
  /// rad, ends more than this apart in azimuth the positive way round go the negative way
  /// (so nearly opposite ends, belt and box, take the negative way, which on the
  /// reference cell sweeps the open side of the base).
  Scalar via_opposite = Scalar(0.8) * pi<Scalar>;
  /// rad, a larger joint step between two samples is a branch switch (UR IK's wrist or
  /// shoulder flip), not motion: at 500 Hz, 0.25 rad is 60× the fastest joint's step.
  Scalar max_joint_step = Scalar(0.25);
  /// A line needing more than this × the joint speed limits (at its timing) goes
  /// joint-space instead of being stretched (it passes close to a singularity).
  Scalar max_speed_ratio = Scalar(20);
  /// IK samples per line used to find the joints' path derivatives |dq/ds| (JointLimits timing).
  int probe_samples = 64;
  /// Plan joint-space directly (free space at the joint limits; the caller must know the
  /// joint-space sweep is clear of the cell's obstacles).
  bool joint_space_first = false;
  /// Joint-space moves go to the goal's IK solution with the shortest movej (the slowest
  /// joint decides) instead of the nearest one (Euclidean joint distance). The arm may end
  /// in another shoulder/elbow/wrist branch: only for free space where the next move does
  /// not depend on it.
  bool fastest_solution = false;
  /// Joint-space moves go to the goal's IK solution nearest branch_reference instead of
  /// the one nearest the start joints (fastest_solution is then not used). A pose then
  /// maps to the same joints whatever the arm did before: a cell whose far moves would
  /// leave the arm wound (the base a turn round, a wrist on the other branch) comes back
  /// to P_start in the configuration it started from. Default false.
  bool use_branch_reference = false;
  /// rad, the joints the goal solutions are chosen nearest to (use_branch_reference).
  Eigen::Matrix<Scalar, 6, 1> branch_reference = Eigen::Matrix<Scalar, 6, 1>::Zero();
  /// When a line cannot be followed, go joint-space (true) or report NotALine (false: for
  /// moves that must stay straight, e.g. into a box or down between two stacks).
  bool allow_joint_fallback = true;
  /// Cartesian limits of the Duration-timed lines: they only bound the commanded
  /// duration from below (a short line with a long duration is unaffected).
  CartesianLimits<Scalar> cartesian = [] {
    CartesianLimits<Scalar> c;
    c.linear_velocity = Scalar(1.0);
    c.linear_acceleration = Scalar(0.5);
    c.angular_velocity = Scalar(1.5);
    c.angular_acceleration = Scalar(1.5);
    return c;
  }();
  /// Collision check of every candidate path (not owned; nullptr: none, the paths of
  /// rules 1–3 unchecked). A colliding path is repaired (rule 5 of planning/transfer.hpp)
  /// or the plan is status Collision.
  const TransferObstacleCheck<Scalar>* obstacle_check = nullptr;
  /// s, absolute time of the transfer's start on the obstacles' clock (places the objects
  /// riding the belt); plan_blended_transfer() advances it per step.
  Scalar start_time = Scalar(0);
  /// m, the lift repair's first height above the higher end; each further try adds as much
  /// (ours: 0.10 m, about the stack height of 0.105 m).
  Scalar lift_step = Scalar(0.10);
  /// Lift heights tried (lift_step, 2·lift_step, ...); 0: no lift repair.
  int lift_tries = 3;
  /// Try joint-space moves to the goal's other IK solutions (the arm may end in another
  /// shoulder/elbow/wrist branch) when neither the nearest one nor a lift is clear.
  bool try_other_branches = true;
};

STACKPICK_DOUBLE_ALIAS(TransferParams);

/**
 * @brief Checks the transfer parameters.
 * @throws InvalidArgument naming the field ("transfer.sample_period", ...): periods,
 * accelerations, radii, steps and ratios must be finite and > 0 (max_speed_ratio ≥ 1,
 * probe_samples ≥ 2, via_opposite in (0, π], via_min_azimuth in [0, π)), and the
 * Cartesian limits' velocities and accelerations finite and > 0, start_time finite,
 * lift_step > 0, lift_tries in [0, 100].
 */
template <typename Scalar>
void validate(const TransferParams<Scalar>& p) {
  stackpick::check_positive(p.sample_period, "transfer.sample_period");
  stackpick::check_positive(p.joint_acceleration, "transfer.joint_acceleration");
  STACKPICK_CHECK(std::isfinite(p.via_radius) && p.via_radius >= Scalar(0), "transfer.via_radius",
                  "must be finite and >= 0");
  stackpick::check_positive(p.via_min_radius, "transfer.via_min_radius");
  STACKPICK_CHECK(
      std::isfinite(p.via_min_azimuth) && p.via_min_azimuth >= Scalar(0) && p.via_min_azimuth < pi<Scalar>,
      "transfer.via_min_azimuth", "must be in [0, pi)");
  STACKPICK_CHECK(std::isfinite(p.via_opposite) && p.via_opposite > Scalar(0) && p.via_opposite <= pi<Scalar>,
                  "transfer.via_opposite", "must be in (0, pi]");
  stackpick::check_positive(p.max_joint_step, "transfer.max_joint_step");
  STACKPICK_CHECK(!p.use_branch_reference || p.branch_reference.allFinite(), "transfer.branch_reference",
                  "must be finite");
  STACKPICK_CHECK(std::isfinite(p.max_speed_ratio) && p.max_speed_ratio >= Scalar(1),
                  "transfer.max_speed_ratio", "must be finite and >= 1");
  STACKPICK_CHECK(p.probe_samples >= 2, "transfer.probe_samples", "must be >= 2");
  stackpick::check_positive(p.cartesian.linear_velocity, "transfer.cartesian.linear_velocity");
  stackpick::check_positive(p.cartesian.linear_acceleration, "transfer.cartesian.linear_acceleration");
  stackpick::check_positive(p.cartesian.angular_velocity, "transfer.cartesian.angular_velocity");
  stackpick::check_positive(p.cartesian.angular_acceleration, "transfer.cartesian.angular_acceleration");
  STACKPICK_CHECK(std::isfinite(p.start_time), "transfer.start_time", "must be finite");
  stackpick::check_positive(p.lift_step, "transfer.lift_step");
  STACKPICK_CHECK(p.lift_tries >= 0 && p.lift_tries <= 100, "transfer.lift_tries", "must be in [0, 100]");
}

/// A planned transfer: joint samples at increasing times, from just after the start to
/// the goal.
template <typename Scalar_>
struct TransferPlan {
  using Scalar = Scalar_;
  using JointVector = Eigen::Matrix<Scalar, 6, 1>;       ///< joint angles (rad)
  TransferStatus status = TransferStatus::InvalidInput;  ///< Ok: time/q hold the trajectory
  TransferKind kind = TransferKind::Line;                ///< the path taken
  TransferReason reason = TransferReason::None;          ///< why it went joint-space
  /// s since the start of the transfer, one per sample: every sample_period, the last one
  /// at the end of each leg (so the last entry is the duration); the start itself (t = 0,
  /// the start joints) is not stored.
  std::vector<Scalar> time;
  /// rad, the joints at time[k]; q.back() is an exact IK solution of the goal.
  std::vector<JointVector> q;
  Scalar duration = Scalar(0);  ///< s
  /// Largest |Δq_i / Δt| / max_velocity_i over consecutive samples (≤ 1 + rounding).
  Scalar max_speed_ratio = Scalar(0);
  /// Largest |Δq̇_i / Δt| / joint_acceleration between consecutive sample intervals
  /// (from rest at the start, to rest at the end): ≤ 1 + rounding.
  Scalar max_acceleration_ratio = Scalar(0);
  /// the via point (ViaPoint), the point above the start (Lift); identity otherwise
  Pose<Scalar> via = Pose<Scalar>::Identity();
  int legs = 0;             ///< legs executed (1 or 2; 1 for joint space; 3 or 4 for a lift)
  Scalar lift = Scalar(0);  ///< m, the lift above the higher end (Lift only)
  TransferRepair repair = TransferRepair::None;  ///< how a colliding path was repaired
  /// the collision check of the returned path (of the first contact when status Collision);
  /// clearance.checked is false without TransferParams::obstacle_check
  TransferClearance<Scalar> clearance;

  bool ok() const noexcept { return status == TransferStatus::Ok; }  ///< a plan exists
};

STACKPICK_DOUBLE_ALIAS(TransferPlan);

/**
 * @brief The via point of a line from @p start to @p goal (tool poses in the base frame),
 * or nullopt when the straight line is fine (rule 1 of the file comment).
 *
 * The via point is at the middle azimuth of the ends (the shorter way round, except ends
 * more than via_opposite apart the positive way go the negative way), radius
 * max(via_min_radius, mean end radius), height the higher end's, orientation the slerp
 * midpoint of the ends'.
 */
template <typename Scalar>
std::optional<Pose<Scalar>> via_point(const Pose<Scalar>& start, const Pose<Scalar>& goal,
                                      const TransferParams<Scalar>& p = {}) {
  using V2 = Eigen::Matrix<Scalar, 2, 1>;
  const V2 pa = start.translation().template head<2>(), pb = goal.translation().template head<2>();
  const V2 d = pb - pa;
  const Scalar s = d.squaredNorm() > Scalar(1e-12)
                       ? std::clamp(-pa.dot(d) / d.squaredNorm(), Scalar(0), Scalar(1))
                       : Scalar(0);
  const Scalar ang_a = std::atan2(pa.y(), pa.x()), ang_b = std::atan2(pb.y(), pb.x());
  Scalar diff = std::remainder(ang_b - ang_a, Scalar(2) * pi<Scalar>);
  if ((pa + s * d).norm() >= p.via_radius || std::abs(diff) <= p.via_min_azimuth) return std::nullopt;
  if (diff > p.via_opposite) diff -= Scalar(2) * pi<Scalar>;
  const Scalar mid = ang_a + Scalar(0.5) * diff;
  const Scalar r = std::max(p.via_min_radius, Scalar(0.5) * (pa.norm() + pb.norm()));
  Pose<Scalar> v = Pose<Scalar>::Identity();
  const Quaternion<Scalar> qa(start.linear()), qb(goal.linear());
  v.linear() = qa.slerp(Scalar(0.5), qb).normalized().toRotationMatrix();
  v.translation() = Vector3<Scalar>(r * std::cos(mid), r * std::sin(mid),
                                    std::max(start.translation().z(), goal.translation().z()));
  return v;
}

}  // namespace stackpick
