/**
 * @file
 * @brief The motion executor: the seam between PickCycle's commands ("move there by
 * then, straight", "servo this twist in frame A") and a joint setpoint every control
 * period (UR RTDE servoj at 125 Hz on a CB-series arm, 500 Hz on an e-Series).
 *
 * It owns what lies between the two: plan_transfer() and plan_blended_transfer()
 * (planning/), the blending of the chains the cycle publishes (MotionChain: the moves of
 * a chain are planned as one sequence when the first is commanded; the later commands of
 * the chain continue it), the servo phases through Servo::step (servo/), the gripper
 * action attached to a command, and when a command counts as done. The integrator's loop
 * per control period:
 *
 *     state  = robot.read();                       // JointState (+ safety)
 *     cycle_out = cycle.step({t, perception, exec_out.robot});
 *     exec_out  = executor.step({t, state, gripper.read()}, cycle_out);
 *     robot.send(exec_out.command);  gripper.command(exec_out.gripper);
 *
 * Timing: a command starts at the step() that first sees its id. A trajectory's samples
 * are sample_period apart from its start (the last one at each leg's end); step() at time
 * t returns the setpoint for t + control_period (interpolated between samples), or, with
 * ExecutorParams::event_aligned, for the next sample or event within that period (a
 * simulation that steps to ExecutorOutput::next_time then reproduces the plan sample by
 * sample). Completion is reported at the first step() at or after the command's end;
 * ExecutorOutput::completed_at has the exact end (a blended leg: its hand-over).
 *
 * Planning happens when a command starts and allocates; every other step() is
 * allocation free and never throws. A robot stop (RobotSafety other than Normal) drops
 * the active command, holds at the measured joints and reports stopped to the cycle;
 * after the stop clears the executor waits for a new command (docs/execution.md:
 * stop-then-move).
 *
 * One header above the usual size: the executor's command start (planning), its
 * per-period step and its completion rules share the active command's state and are
 * read together; the types and interfaces are in their own headers.
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/LU>

#include "stackpick/core/check.hpp"
#include "stackpick/core/scalar.hpp"
#include "stackpick/execution/types.hpp"
#include "stackpick/kinematics/ur_ik.hpp"
#include "stackpick/motion/velocity_ramp.hpp"
#include "stackpick/pick/cycle.hpp"
#include "stackpick/planning/blended_transfer.hpp"
#include "stackpick/planning/transfer.hpp"
#include "stackpick/servo/servo.hpp"

namespace stackpick {

/// Executor parameters. Defaults: a UR e-Series at 500 Hz, moves timed as the cycle times them.
template <typename Scalar_>
struct ExecutorParams {
  using Scalar = Scalar_;
  /// s, the robot's control period: 0.002 (e-Series, 500 Hz) or 0.008 (CB-series, 125 Hz).
  /// Trajectories are sampled and the servo is stepped at this period.
  Scalar control_period = Scalar(0.002);
  /// Transfer planning (planning/transfer_types.hpp); its sample_period is replaced by
  /// control_period, its start_time by each command's start, joint_space_first and
  /// allow_joint_fallback come from each move. Its obstacle_check (default none) makes
  /// every planned move collision-checked and repaired (rule 5 of planning/transfer.hpp);
  /// the check must outlive the executor.
  TransferParams<Scalar> transfer;
  /// Timing of every move without an exact deadline: Duration (the cycle's distance /
  /// speed, the thesis's timing) or JointLimits (as fast as the joint limits allow).
  TransferTiming timing = TransferTiming::Duration;
  /// Free-space transfers (MotionKind::Transfer) as joint-space moves (UR movej) from the
  /// start, instead of lines with a joint-space fallback. The caller must know the
  /// joint-space sweep is clear of the cell.
  bool joint_space_transfers = false;
  /// Honour the blend allowances of the cycle's chains (plan_blended_transfer()).
  bool blend = true;
  /// s, the setpoint sent at time t is the trajectory's at t + control_period +
  /// command_lead: set it to the robot's tracking delay (UR servoj with lookahead_time
  /// lags its setpoints, docs/execution.md), so the arm is where the plan says at the
  /// plan's time. 0: no compensation.
  Scalar command_lead = Scalar(0);
  /// Setpoints for the next trajectory sample or event within the period instead of
  /// exactly one period ahead (for simulations that step to ExecutorOutput::next_time).
  bool event_aligned = false;
  /// Acceleration-limited velocity transitions: every servo phase is entered from the
  /// velocity the arm has (the previous phase's, or rest) with a linear ramp that keeps
  /// the phase's duration and displacement (motion/velocity_ramp.hpp), and a move commanded
  /// while the arm still moves (the lift after the belt-following grasp, the move out of
  /// the box after the zig-zag) first brakes it to rest along its joint velocity. false:
  /// the constant twists and moves from rest as commanded (velocity steps at every change).
  bool limit_acceleration = true;
  /// m/s², the tool point's acceleration in those ramps. Ours: 2.5. The zig-zag of Table
  /// 6.3's best trial (X 0.05 m/s, amplitude 5 mm, legs of 0.2 s) needs at least 2 m/s² to
  /// keep its amplitude at its period (docs/execution.md "Velocity transitions"); the other
  /// servo phases change by ≤ 0.06 m/s and would fit UR's movel default of 1.2 m/s².
  Scalar ramp_linear_acceleration = Scalar(2.5);
  /// rad/s², the tool's angular acceleration in those ramps (the pick's phases do not
  /// rotate). Ours: 5.
  Scalar ramp_angular_acceleration = Scalar(5);
  /// The fraction of transfer.joint_acceleration (the table's joint limit) the ramps may
  /// use on each joint, in (0, 1]: the joint-speed change is J⁻¹·ΔV at the ramp's start,
  /// and the margin covers J changing over the ramp. Ours: 0.9.
  Scalar ramp_joint_fraction = Scalar(0.9);
};

STACKPICK_DOUBLE_ALIAS(ExecutorParams);

/**
 * @brief Checks the executor parameters.
 * @throws InvalidArgument naming the field ("executor.control_period", ...; the transfer
 * parameters as validate(TransferParams)).
 */
template <typename Scalar>
void validate(const ExecutorParams<Scalar>& p) {
  check_positive(p.control_period, "executor.control_period");
  check_non_negative(p.command_lead, "executor.command_lead");
  check_positive(p.ramp_linear_acceleration, "executor.ramp_linear_acceleration");
  check_positive(p.ramp_angular_acceleration, "executor.ramp_angular_acceleration");
  check_positive(p.ramp_joint_fraction, "executor.ramp_joint_fraction");
  STACKPICK_CHECK(p.ramp_joint_fraction <= Scalar(1), "executor.ramp_joint_fraction", "must be <= 1");
  TransferParams<Scalar> tp = p.transfer;
  tp.sample_period = p.control_period;
  validate(tp);
}

/// Why the executor reported a command as failed.
enum class ExecutionFailure {
  None,          ///< nothing failed
  Unreachable,   ///< the goal has no IK solution within the joint limits
  NotALine,      ///< a move that must stay straight cannot be followed as a line
  InvalidInput,  ///< a non-finite goal or command, or a planner refusal
  ServoHalted,   ///< Servo::step halted (singularity, joint limit) or rejected its input
  RobotStopped,  ///< the robot stopped (protective or emergency stop) during the command
  Collision,  ///< the move's path meets an obstacle and no repair clears it (TransferParams::obstacle_check)
};

/// A short name for logs.
inline const char* to_string(ExecutionFailure f) noexcept {
  switch (f) {
    case ExecutionFailure::None: return "none";
    case ExecutionFailure::Unreachable: return "unreachable";
    case ExecutionFailure::NotALine: return "the line cannot be followed";
    case ExecutionFailure::InvalidInput: return "invalid input";
    case ExecutionFailure::ServoHalted: return "servo halted";
    case ExecutionFailure::RobotStopped: return "robot stopped";
    case ExecutionFailure::Collision: return "collision";
  }
  return "unknown";
}

/// What the executor reads every period.
template <typename Scalar_>
struct ExecutorInput {
  using Scalar = Scalar_;
  Scalar time = Scalar(0);       ///< s, now, on the cycle's clock
  JointState<Scalar> joints;     ///< the robot's measured state
  GripperState<Scalar> gripper;  ///< the gripper's state
};

/// Counts and extremes over the moves planned so far (for reports).
template <typename Scalar_>
struct ExecutionStats {
  using Scalar = Scalar_;
  int moves = 0;                   ///< moves planned (a blended sequence counts each leg)
  int joint_space_fallbacks = 0;   ///< moves that went joint-space because the line could not be followed
  int via_point_moves = 0;         ///< moves through a via point beside the base column
  int blended_sequences = 0;       ///< chains executed as one blended sequence
  int blended_waypoints = 0;       ///< waypoints passed without stopping
  Scalar blend_saved = Scalar(0);  ///< s, time the blends saved against stopping at their waypoints
  Scalar max_blend_distance = Scalar(0);      ///< m, farthest a blended sample's tool came from its waypoint
  Scalar max_speed_ratio = Scalar(0);         ///< largest planned |q̇_i| / limit_i (moves and servo)
  Scalar max_acceleration_ratio = Scalar(0);  ///< largest planned |q̈_i| / joint_acceleration of the moves
  int collision_repairs = 0;   ///< moves whose first path collided and was repaired (obstacle_check)
  int collision_refusals = 0;  ///< moves refused because every candidate path collided
  /// m, smallest checked clearance over the executed moves (the checks' minima; infinity
  /// without an obstacle_check)
  Scalar min_clearance = std::numeric_limits<Scalar>::infinity();
  /// "body / obstacle" at min_clearance
  std::string min_clearance_pair;
  int servo_ramps = 0;  ///< servo phases entered with a velocity ramp (limit_acceleration)
  /// servo phases too short for their ramp to keep the displacement (the acceleration
  /// limit kept, the phase falls short by its displacement error)
  int servo_ramp_shortfalls = 0;
  Scalar max_servo_shortfall = Scalar(0);  ///< m, largest such displacement error of the tool point
  int brakes = 0;                 ///< moves that started by braking a moving arm (limit_acceleration)
  Scalar brake_time = Scalar(0);  ///< s, total time spent braking before moves
  /// largest |Δq̇_i / Δt| / transfer.joint_acceleration between consecutive servo commands
  /// (and from the velocity the servo phase started at)
  Scalar max_servo_acceleration_ratio = Scalar(0);
};

/// What step() returns.
template <typename Scalar_>
struct ExecutorOutput {
  using Scalar = Scalar_;
  JointCommand<Scalar> command;                 ///< the setpoint for this period
  GripperAction gripper = GripperAction::None;  ///< send to the gripper now (once per command)
  /// For the cycle's next step(): tool pose (FK of the measured joints), the last
  /// completed and failed command, blending, stopped.
  RobotState<Scalar> robot;
  ExecutionFailure failure = ExecutionFailure::None;  ///< why robot.failed_command was set
  Scalar completed_at = Scalar(-1);  ///< s, exact end of robot.completed_command (-1: none yet)
  /// s, when the active command's motion starts (a sequence that must end at a deadline
  /// holds until then)
  Scalar motion_start = Scalar(0);
  /// s, when the executor wants its next step(): the next sample or event, at most one
  /// period ahead (event_aligned with limit_acceleration: two, a sample less than a
  /// period before the next is stepped over); equal to the input time when a command
  /// just completed (step the cycle again at once to get the next)
  Scalar next_time = Scalar(0);
};

STACKPICK_DOUBLE_ALIAS(ExecutorInput);
STACKPICK_DOUBLE_ALIAS(ExecutionStats);
STACKPICK_DOUBLE_ALIAS(ExecutorOutput);

/**
 * @brief Executes PickCycle commands on a six-joint UR arm (see the file comment).
 *
 * Invariants: the setpoints of a trajectory are its plan's samples (interpolated between
 * them), so the plan's joint speed and acceleration limits hold; a command is completed
 * or failed exactly once; after a stop nothing moves until a new command id arrives.
 */
template <typename Scalar_>
class MotionExecutor {
 public:
  using Scalar = Scalar_;                           ///< float or double
  using JointVector = Eigen::Matrix<Scalar, 6, 1>;  ///< joint positions / speeds (rad, rad/s)

  /**
   * @param[in] ik    the arm's closed-form IK with its tool (its chain gives the limits)
   * @param[in] p     executor parameters
   * @param[in] servo the servo's parameters (Servo::step for the servo phases)
   * @throws InvalidArgument naming the invalid field of @p p or @p servo.
   */
  explicit MotionExecutor(const UrInverseKinematics<Scalar>& ik, const ExecutorParams<Scalar>& p = {},
                          const ServoParams<Scalar>& servo = {})
      : ik_(ik), p_(p), servo_(ik.chain(), servo) {
    validate(p_);
    tp_ = p_.transfer;
    tp_.sample_period = p_.control_period;
  }

  /**
   * @brief One control period: starts a new command (planning it), advances the active
   * one and returns the setpoint. Never throws; allocates only when a command starts.
   * @param[in] in    time, measured joints, gripper state
   * @param[in] cycle the cycle's latest output (its command and chain)
   */
  ExecutorOutput<Scalar> step(const ExecutorInput<Scalar>& in, const CycleOutput<Scalar>& cycle) noexcept {
    ExecutorOutput<Scalar> out;
    const Scalar t = in.time;
    const JointVector& qm = in.joints.q;
    out.next_time = t + p_.control_period;
    out.completed_at = completed_at_;
    if (!std::isfinite(t) || !detail::all_finite(qm)) {
      out.command = hold_command(t, hold_q_);
      out.robot = robot_state(hold_q_);
      return out;
    }
    if (in.joints.safety != RobotSafety::Normal) {
      if (mode_ != Mode::Idle && active_id_ != 0 && !stopped_) failure_ = ExecutionFailure::RobotStopped;
      stopped_ = true;
      have_sent_ = false;
      have_motion_ = false;
      mode_ = Mode::Idle;
      chain_legs_ = 0;
      hold_q_ = qm;
      out.command = hold_command(t, qm);
      out.robot = robot_state(qm);
      out.robot.stopped = true;
      out.failure = failure_;
      return out;
    }
    if (stopped_) {  // the stop cleared: hold where the arm is until a new command arrives
      stopped_ = false;
      hold_q_ = qm;
      stop_id_ = cycle.command.id;
    }
    const CycleCommand<Scalar>& cmd = cycle.command;
    // a new command starts where the arm was last sent (a lagging arm is still on its way there)
    if (cmd.id != 0 && cmd.id != active_id_ && cmd.id != stop_id_)
      start(cmd, cycle.chain, t, have_sent_ ? sent_q_ : qm);
    advance(in, out);
    sent_q_ = out.command.q;
    have_sent_ = true;
    if (!out.command.hold) {
      motion_qdot_ = out.command.qdot;
      motion_time_ = out.command.time;
      have_motion_ = true;
    }
    out.robot = robot_state(qm);
    out.failure = failure_;
    out.completed_at = completed_at_;
    out.motion_start = motion_start_;
    return out;
  }

  const ExecutionStats<Scalar>& stats() const noexcept { return stats_; }  ///< counts over the moves so far

  /**
   * @brief Collision-checks the moves planned from now on (ExecutorParams::transfer.obstacle_check).
   * @param[in] check the check (not owned, must outlive its use); nullptr: none
   */
  void set_obstacle_check(const TransferObstacleCheck<Scalar>* check) noexcept {
    p_.transfer.obstacle_check = check;
    tp_.obstacle_check = check;
  }
  /**
   * @brief The joint-space moves planned from now on go to the goal's IK solution nearest
   * @p q (ExecutorParams::transfer.use_branch_reference), e.g. P_start given as the joints
   * the cell started in, so the arm comes back there unwound after a far pick.
   * @param[in] q rad, the reference joints; nullptr: the solution nearest the current joints
   */
  void set_branch_reference(const JointVector* q) noexcept {
    const bool use = q != nullptr && q->allFinite();
    p_.transfer.use_branch_reference = use;
    tp_.use_branch_reference = use;
    if (use) p_.transfer.branch_reference = tp_.branch_reference = *q;
  }
  /// The plans of the legs of the trajectory being executed (one for a single move).
  const std::vector<TransferPlan<Scalar>>& leg_plans() const noexcept { return legs_; }
  /// The leg of leg_plans() the active command is (0 for a single move).
  int active_leg() const noexcept { return leg_; }
  /// The joints where the active trajectory started.
  const JointVector& trajectory_start() const noexcept { return q_start_; }
  const ExecutorParams<Scalar>& params() const noexcept { return p_; }    ///< the parameters
  const UrInverseKinematics<Scalar>& ik() const noexcept { return ik_; }  ///< the arm

 private:
  enum class Mode { Idle, Trajectory, Servo, Gripper, Wait };

  JointCommand<Scalar> hold_command(Scalar t, const JointVector& q) const noexcept {
    JointCommand<Scalar> c;
    c.time = t + p_.control_period;
    c.q = q;
    c.qdot.setZero();
    c.hold = true;
    return c;
  }

  RobotState<Scalar> robot_state(const JointVector& q) const noexcept {
    RobotState<Scalar> r;
    r.tool = ik_.chain().forward(q);
    r.completed_command = completed_id_;
    r.failed_command = failed_id_;
    r.blending = completed_id_ != 0 && completed_id_ == blending_id_;
    r.stopped = stopped_;
    return r;
  }

  void fail(ExecutionFailure f, const JointVector& q) noexcept {
    failed_id_ = active_id_;
    failure_ = f;
    mode_ = Mode::Idle;
    chain_legs_ = 0;
    hold_q_ = q;
  }

  void complete(Scalar at) noexcept {
    completed_id_ = active_id_;
    completed_at_ = at;
  }

  TransferStep<Scalar> make_step(MotionKind kind, const Pose<Scalar>& goal, Scalar duration, bool exact,
                                 Scalar blend_radius) const {
    TransferStep<Scalar> s;
    s.goal = goal;
    s.duration = duration;
    s.timing = exact ? TransferTiming::Duration : p_.timing;
    s.joint_space_first = p_.joint_space_transfers && kind == MotionKind::Transfer;
    s.allow_joint_fallback = kind == MotionKind::Transfer;
    s.blend_radius = p_.blend ? blend_radius : Scalar(0);
    return s;
  }

  static ExecutionFailure failure_of(TransferStatus s) noexcept {
    switch (s) {
      case TransferStatus::Unreachable: return ExecutionFailure::Unreachable;
      case TransferStatus::NotALine: return ExecutionFailure::NotALine;
      case TransferStatus::Collision: return ExecutionFailure::Collision;
      default: return ExecutionFailure::InvalidInput;
    }
  }

  /// Counts a planned move; @p ratios: take its limit ratios (a blended leg's are the sequence's).
  void count(const TransferPlan<Scalar>& plan, bool ratios = true) noexcept {
    ++stats_.moves;
    if (plan.kind == TransferKind::JointSpace && plan.reason != TransferReason::Preferred)
      ++stats_.joint_space_fallbacks;
    if (plan.kind == TransferKind::ViaPoint) ++stats_.via_point_moves;
    if (plan.repair != TransferRepair::None) ++stats_.collision_repairs;
    if (!ratios) return;
    clearance(plan.clearance);
    stats_.max_speed_ratio = std::max(stats_.max_speed_ratio, plan.max_speed_ratio);
    stats_.max_acceleration_ratio = std::max(stats_.max_acceleration_ratio, plan.max_acceleration_ratio);
  }

  /// Takes a checked clearance into the stats.
  void clearance(const TransferClearance<Scalar>& c) {
    if (c.checked && c.min_clearance < stats_.min_clearance) {
      stats_.min_clearance = c.min_clearance;
      stats_.min_clearance_pair = c.closest_pair;
    }
  }

  /// Starts @p cmd at @p t from the measured joints @p qm (planning: may allocate).
  void start(const CycleCommand<Scalar>& cmd, const MotionChain<Scalar>& chain, Scalar t,
             const JointVector& qm) noexcept {
    active_id_ = cmd.id;
    failure_ = ExecutionFailure::None;
    gripper_pending_ = cmd.gripper;
    motion_start_ = t;
    // a later move of the chain being executed: the trajectory already runs it
    if (mode_ == Mode::Trajectory && cmd.type == CommandType::MoveLinear && chain_legs_ > 0 &&
        cmd.chain_id == chain_id_ && cmd.chain_index == leg_ + 1 && leg_ + 1 < chain_legs_ &&
        cmd.move.end.isApprox(legs_[static_cast<std::size_t>(leg_ + 1)].q.empty()
                                  ? cmd.move.end
                                  : ik_.chain().forward(legs_[static_cast<std::size_t>(leg_ + 1)].q.back()),
                              Scalar(1e-6))) {
      ++leg_;
      motion_start_ = leg_start_[static_cast<std::size_t>(leg_)];
      return;
    }
    chain_legs_ = 0;
    leg_ = 0;
    switch (cmd.type) {
      case CommandType::MoveLinear: start_move(cmd, chain, t, qm); return;
      case CommandType::ServoTwist:
        mode_ = Mode::Servo;
        seg_ = cmd.servo;
        twist_base_ = seg_.base_twist();
        servo_q_ = qm;
        servo_t0_ = t;
        servo_steps_ =
            std::max(1, static_cast<int>(std::ceil(seg_.duration / p_.control_period - Scalar(1e-9))));
        servo_done_ = 0;
        // stepped every period (not event-aligned), a phase whose end falls between two
        // steps would pause until the next one: run whole periods, the displacement kept
        servo_duration_ = p_.limit_acceleration && !p_.event_aligned
                              ? p_.control_period * static_cast<Scalar>(servo_steps_)
                              : seg_.duration;
        if (!(seg_.duration > Scalar(0)) || !std::isfinite(seg_.duration)) {
          fail(ExecutionFailure::InvalidInput, qm);
          return;
        }
        start_ramp(t, qm);
        return;
      case CommandType::Gripper:
        mode_ = Mode::Gripper;
        active_gripper_ = cmd.gripper;
        hold_q_ = qm;
        return;
      case CommandType::Wait:
        mode_ = Mode::Wait;
        hold_q_ = qm;
        wait_until_ = cmd.wait_until;
        return;
      default:
        mode_ = Mode::Idle;
        hold_q_ = qm;
        return;
    }
  }

  /// rad/s, the joint velocity the arm has at @p t: the last moving setpoint's while it
  /// is at most one period old, else rest (always rest without limit_acceleration).
  JointVector moving_velocity(Scalar t) const noexcept {
    if (!p_.limit_acceleration || !have_motion_ ||
        !(t <= motion_time_ + p_.control_period * Scalar(1.000001)))
      return JointVector::Zero();
    return motion_qdot_;
  }

  /// The geometric Jacobian (base axes, tool point) at @p q.
  Eigen::Matrix<Scalar, 6, 6> jacobian(const JointVector& q) const noexcept {
    Pose<Scalar> T;
    typename std::decay_t<decltype(ik_.chain())>::Jacobian J;
    ik_.chain().forward_and_jacobian(q, T, J);
    return J;
  }

  /// s, the shortest ramp within the limits for the twist change @p dv needing @p dq.
  Scalar ramp_time(const Vector6<Scalar>& dv, const JointVector& dq) const noexcept {
    return ramp_time_for(dv, dq, p_.ramp_linear_acceleration, p_.ramp_angular_acceleration,
                         tp_.joint_acceleration * p_.ramp_joint_fraction);
  }

  /// Plans the servo phase's ramp from the arm's velocity at @p t (joints @p q) to its twist.
  void start_ramp(Scalar t, const JointVector& q) noexcept {
    servo_qdot_prev_ = moving_velocity(t);
    // a phase that fell short (too short for its ramp) hands its shortfall to the next
    // one, while the servo phases follow each other: the zig-zag stays centred
    if (!(servo_qdot_prev_.cwiseAbs().maxCoeff() > Scalar(0)) || !p_.limit_acceleration)
      servo_debt_.setZero();
    const Vector6<Scalar> ref =
        twist_base_.coeffs() * (seg_.duration / servo_duration_) + servo_debt_ / servo_duration_;
    if (!p_.limit_acceleration) {
      ramp_ = plan_phase_ramp<Scalar, 6>(ref, ref, servo_duration_, Scalar(0));
      return;
    }
    const Eigen::Matrix<Scalar, 6, 6> J = jacobian(q);
    const Vector6<Scalar> v0 = J * servo_qdot_prev_;
    const Vector6<Scalar> dv = ref - v0;
    const JointVector dq = J.partialPivLu().solve(dv);
    ramp_ = plan_phase_ramp<Scalar, 6>(v0, ref, servo_duration_, ramp_time(dv, dq));
    servo_debt_ = -ramp_.displacement_error();
    if (!servo_debt_.allFinite()) servo_debt_.setZero();
    if (ramp_.ramp_time > Scalar(0)) ++stats_.servo_ramps;
    if (!ramp_.preserves_displacement) {
      ++stats_.servo_ramp_shortfalls;
      stats_.max_servo_shortfall =
          std::max(stats_.max_servo_shortfall, Scalar(ramp_.displacement_error().template head<3>().norm()));
    }
  }

  /// Brakes a moving arm at @p q0 to rest along its joint velocity before a move (joint
  /// accelerations constant, within the ramp limits): fills brake_t_ (s since the start,
  /// one sample per period, the last at the stop) and brake_q_, returns the joints at rest
  /// (@p q0 when the arm is at rest).
  JointVector plan_brake(Scalar t, const JointVector& q0) {
    brake_t_.clear();
    brake_q_.clear();
    const JointVector v = moving_velocity(t);
    if (!(v.cwiseAbs().maxCoeff() > Scalar(1e-9))) return q0;
    const Vector6<Scalar> tw = jacobian(q0) * v;
    const Scalar tau_min = ramp_time(tw, v);
    if (!std::isfinite(tau_min) || !(tau_min > Scalar(0))) return q0;
    // whole periods: a short last interval would make the measured speeds (means over
    // the sample intervals) change abruptly at the stop
    const int n = std::max(1, static_cast<int>(std::ceil(tau_min / p_.control_period - Scalar(1e-9))));
    const Scalar tau = p_.control_period * static_cast<Scalar>(n);
    for (int k = 1; k <= n; ++k) {
      const Scalar s = p_.control_period * static_cast<Scalar>(k);
      brake_t_.push_back(s);
      brake_q_.push_back(q0 + v * (s - s * s / (Scalar(2) * tau)));
    }
    ++stats_.brakes;
    stats_.brake_time += tau;
    return q0 + v * (tau / Scalar(2));
  }

  /// Takes a plan (samples relative to its start) that starts @p offset after @p t, after
  /// the brake (if any) and a hold at its end; returns the plan's absolute start.
  Scalar take_plan(const std::vector<Scalar>& plan_time, const std::vector<JointVector>& plan_q, Scalar t,
                   Scalar offset) {
    if (brake_t_.empty()) {
      time_ = plan_time;
      q_ = plan_q;
      traj_t0_ = t + offset;
      return traj_t0_;
    }
    time_ = brake_t_;
    q_ = brake_q_;
    if (offset > brake_t_.back() + Scalar(1e-12)) {  // hold at rest until the plan starts
      time_.push_back(offset);
      q_.push_back(brake_q_.back());
    }
    for (std::size_t i = 0; i < plan_time.size(); ++i) {
      time_.push_back(offset + plan_time[i]);
      q_.push_back(plan_q[i]);
    }
    traj_t0_ = t;
    return t + offset;
  }

  void start_move(const CycleCommand<Scalar>& cmd, const MotionChain<Scalar>& chain, Scalar t,
                  const JointVector& qm) noexcept {
    q_start_ = qm;
    hold_q_ = qm;
    try {
      const JointVector qb = plan_brake(t, qm);  // the joints the plan starts from, at rest
      const Scalar tb = brake_t_.empty() ? Scalar(0) : brake_t_.back();
      // a chain with a blend allowance: plan the whole chain as one sequence
      bool blendable = p_.blend && cmd.chain_index == 0 && cmd.chain_id == chain.id && chain.count > 1;
      if (blendable) {
        bool any = false;
        for (int k = 0; k + 1 < chain.count; ++k)
          any = any || chain.moves[static_cast<std::size_t>(k)].blend_radius > 0;
        blendable = any;
      }
      if (blendable) {
        steps_.clear();
        for (int k = 0; k < chain.count; ++k) {
          const MotionIntent<Scalar>& m = chain.moves[static_cast<std::size_t>(k)];
          const Scalar d = k == 0 ? cmd.move.duration : m.duration;
          steps_.push_back(make_step(m.kind, m.goal, d, m.exact, m.blend_radius));
        }
        steps_.back().blend_radius = Scalar(0);
        TransferParams<Scalar> tbp = tp_;
        tbp.start_time = t + tb;
        BlendedTransferPlan<Scalar> plan = plan_blended_transfer(ik_, qb, steps_, tbp);
        const MotionIntent<Scalar>& last = chain.moves[static_cast<std::size_t>(chain.count - 1)];
        Scalar t0 = t + tb;
        bool ok = plan.ok();
        if (ok && last.exact && last.deadline >= Scalar(0)) {
          t0 = last.deadline - plan.duration;  // end exactly at the deadline: hold until then
          ok = t0 - (t + tb) >= Scalar(-1e-9);
          // the hold shifts the motion in time against the moving obstacles: check it there
          if (ok && tp_.obstacle_check != nullptr && t0 > t + tb) {
            plan.clearance = tp_.obstacle_check->check(qb, plan.q, plan.time, t0);
            ok = plan.clearance.clear;
          }
        }
        // not ok (a step's plan, the deadline or a collision): the first move alone below
        if (ok) {
          const Scalar plan_t0 = take_plan(plan.time, plan.q, t, std::max(t0, t + tb) - t);
          legs_ = plan.steps;
          for (const auto& s : legs_) count(s, false);
          clearance(plan.clearance);
          ++stats_.blended_sequences;
          for (Scalar o : plan.overlap) stats_.blended_waypoints += o > 0 ? 1 : 0;
          stats_.blend_saved += plan.stopped_duration - plan.duration;
          stats_.max_blend_distance = std::max(stats_.max_blend_distance, plan.max_blend_distance);
          stats_.max_speed_ratio = std::max(stats_.max_speed_ratio, plan.max_speed_ratio);
          stats_.max_acceleration_ratio =
              std::max(stats_.max_acceleration_ratio, plan.max_acceleration_ratio);
          chain_legs_ = chain.count;
          chain_id_ = chain.id;
          leg_end_.assign(static_cast<std::size_t>(chain.count), Scalar(0));
          leg_start_.assign(static_cast<std::size_t>(chain.count), Scalar(0));
          for (int k = 0; k < chain.count; ++k) {
            leg_end_[static_cast<std::size_t>(k)] = plan_t0 + plan.step_end[static_cast<std::size_t>(k)];
            leg_start_[static_cast<std::size_t>(k)] =
                k == 0 ? traj_t0_ : leg_end_[static_cast<std::size_t>(k - 1)];
          }
          motion_start_ = traj_t0_;
          cursor_ = 0;
          mode_ = Mode::Trajectory;
          return;
        }
      }
      const TransferStep<Scalar> s = make_step(cmd.motion == MotionKind::None ? MotionKind::Line : cmd.motion,
                                               cmd.move.end, cmd.move.duration, cmd.exact, Scalar(0));
      TransferParams<Scalar> tp = tp_;
      tp.joint_space_first = s.joint_space_first;
      tp.allow_joint_fallback = s.allow_joint_fallback;
      tp.start_time = t + tb;
      TransferPlan<Scalar> plan = plan_transfer(ik_, qb, s.goal, s.duration, s.timing, tp);
      if (!plan.ok()) {
        if (plan.status == TransferStatus::Collision) ++stats_.collision_refusals;
        fail(failure_of(plan.status), qm);
        legs_.clear();
        legs_.push_back(std::move(plan));
        return;
      }
      count(plan);
      const Scalar plan_t0 = take_plan(plan.time, plan.q, t, tb);
      leg_end_.assign(1, plan_t0 + plan.time.back());
      legs_.clear();
      legs_.push_back(std::move(plan));
      leg_start_.assign(1, t);
      cursor_ = 0;
      mode_ = Mode::Trajectory;
    } catch (...) {  // a planner refusal of its parameters (checked at construction) or out of memory
      fail(ExecutionFailure::InvalidInput, qm);
    }
  }

  /// The trajectory at absolute time @p tau (interpolated), its velocity in @p v.
  JointVector sample(Scalar tau, JointVector& v) noexcept {
    const Scalar s = tau - traj_t0_;
    v.setZero();
    if (s <= Scalar(0) || time_.empty()) return q_start_;
    if (s >= time_.back()) return q_.back();
    while (cursor_ + 1 < time_.size() && time_[cursor_] < s) ++cursor_;
    while (cursor_ > 0 && time_[cursor_ - 1] >= s) --cursor_;
    const Scalar ta = cursor_ == 0 ? Scalar(0) : time_[cursor_ - 1];
    const JointVector& qa = cursor_ == 0 ? q_start_ : q_[cursor_ - 1];
    const Scalar tb = time_[cursor_];
    v = (q_[cursor_] - qa) / std::max(tb - ta, Scalar(1e-12));
    if (s == tb) return q_[cursor_];
    const Scalar w = tb > ta ? (s - ta) / (tb - ta) : Scalar(1);
    return qa + w * (q_[cursor_] - qa);
  }

  /// The next trajectory event after @p t within one period: a sample, a leg end, the start.
  Scalar next_event(Scalar t) const noexcept {
    const Scalar horizon = t + p_.control_period;
    if (!p_.event_aligned) return horizon;
    Scalar next = horizon;
    const Scalar s = t - traj_t0_;
    if (s < Scalar(0)) return std::min(next, traj_t0_);
    auto it = std::upper_bound(time_.begin(), time_.end(), s + Scalar(1e-12));
    if (it == time_.end()) return next;
    // a sample less than a period before the next one (a leg's end off the period grid)
    // is stepped over: after a shorter interval the measured speeds (means over the
    // intervals) change by more than the plan's acceleration times the interval
    if (p_.limit_acceleration && it + 1 != time_.end() &&
        *(it + 1) - *it < p_.control_period * Scalar(1 - 1e-6) &&
        *(it + 1) - s <= Scalar(2) * p_.control_period)
      return traj_t0_ + *(it + 1);
    return std::min(next, traj_t0_ + *it);
  }

  void advance(const ExecutorInput<Scalar>& in, ExecutorOutput<Scalar>& out) noexcept {
    const Scalar t = in.time;
    const Scalar eps = Scalar(1e-9);
    out.gripper = gripper_pending_;
    gripper_pending_ = GripperAction::None;
    switch (mode_) {
      case Mode::Idle: out.command = hold_command(t, hold_q_); return;
      case Mode::Wait:
        out.command = hold_command(t, hold_q_);
        if (p_.event_aligned && wait_until_ > t) out.next_time = std::min(out.next_time, wait_until_);
        out.command.time = out.next_time;
        return;
      case Mode::Gripper: {
        out.command = hold_command(t, hold_q_);
        const bool done = active_gripper_ == GripperAction::Close ? in.gripper.closed : in.gripper.open;
        if (done && out.gripper == GripperAction::None) {
          complete(t);
          mode_ = Mode::Idle;
          out.next_time = t;
        }
        return;
      }
      case Mode::Servo: {
        if (servo_done_ >= servo_steps_) {
          complete(servo_t0_ + servo_duration_);
          mode_ = Mode::Idle;
          hold_q_ = servo_q_;
          out.command = hold_command(t, servo_q_);
          out.next_time = t;
          return;
        }
        const Scalar dt = servo_done_ + 1 == servo_steps_
                              ? servo_duration_ - p_.control_period * static_cast<Scalar>(servo_steps_ - 1)
                              : p_.control_period;
        const Scalar s0 = p_.control_period * static_cast<Scalar>(servo_done_);
        const auto r = servo_.step(servo_q_, Twist<Scalar>(ramp_.mean_velocity(s0, s0 + dt)), dt);
        if (r.status == ServoStatus::HaltedAtJointLimit || r.status == ServoStatus::HaltedAtSingularity ||
            r.status == ServoStatus::RejectedInput || !(dt > Scalar(0))) {
          fail(ExecutionFailure::ServoHalted, servo_q_);
          out.command = hold_command(t, servo_q_);
          return;
        }
        servo_q_ = r.next_position;
        ++servo_done_;
        const Scalar ratio =
            (r.joint_velocity.cwiseAbs().array() / ik_.chain().limits().max_velocity.array()).maxCoeff();
        stats_.max_speed_ratio = std::max(stats_.max_speed_ratio, ratio);
        stats_.max_servo_acceleration_ratio = std::max(
            stats_.max_servo_acceleration_ratio,
            (r.joint_velocity - servo_qdot_prev_).cwiseAbs().maxCoeff() / dt / tp_.joint_acceleration);
        servo_qdot_prev_ = r.joint_velocity;
        out.command.time = t + dt;
        out.command.q = servo_q_;
        out.command.qdot = r.joint_velocity;
        out.command.hold = false;
        out.next_time = t + dt;
        return;
      }
      case Mode::Trajectory: {
        // completions: the active leg ends (a blended leg at its hand-over)
        const std::size_t leg = static_cast<std::size_t>(leg_);
        const Scalar end = leg_end_[leg];
        const bool last = leg + 1 >= leg_end_.size();
        if (t >= end - eps && completed_id_ != active_id_) {
          complete(end);
          blending_id_ = last ? 0 : active_id_;
          out.next_time = t;
          if (last) {
            mode_ = Mode::Idle;
            chain_legs_ = 0;
            motion_qdot_.setZero();  // plans end at rest
            hold_q_ = q_.back();
            out.command = hold_command(t, hold_q_);
            return;
          }
        }
        const Scalar horizon = p_.event_aligned ? next_event(t) : t + p_.control_period;
        JointVector v;
        out.command.q = sample(horizon + p_.command_lead, v);
        out.command.qdot = v;
        out.command.time = horizon;
        out.command.hold = false;
        if (out.next_time > t) out.next_time = horizon;
        // the last leg's end between samples: step there (its completion time)
        if (p_.event_aligned && !(t >= end - eps) && end < out.next_time) out.next_time = std::max(end, t);
        return;
      }
    }
  }

  UrInverseKinematics<Scalar> ik_;
  ExecutorParams<Scalar> p_;
  TransferParams<Scalar> tp_;
  Servo<6, Scalar> servo_;
  ExecutionStats<Scalar> stats_;
  Mode mode_ = Mode::Idle;
  std::uint32_t active_id_ = 0, completed_id_ = 0, failed_id_ = 0, blending_id_ = 0, stop_id_ = 0;
  ExecutionFailure failure_ = ExecutionFailure::None;
  Scalar completed_at_ = Scalar(-1), motion_start_ = Scalar(0);
  bool stopped_ = false, have_sent_ = false, have_motion_ = false;
  JointVector sent_q_ = JointVector::Zero();
  JointVector motion_qdot_ = JointVector::Zero();  // the last moving setpoint's velocity
  Scalar motion_time_ = Scalar(0);                 // s, its time
  GripperAction gripper_pending_ = GripperAction::None, active_gripper_ = GripperAction::None;
  JointVector hold_q_ = JointVector::Zero();
  // trajectory
  std::vector<TransferStep<Scalar>> steps_;
  std::vector<TransferPlan<Scalar>> legs_;
  std::vector<Scalar> time_, leg_end_, leg_start_;
  std::vector<JointVector> q_;
  std::vector<Scalar> brake_t_;
  std::vector<JointVector> brake_q_;
  JointVector q_start_ = JointVector::Zero();
  Scalar traj_t0_ = Scalar(0);
  std::size_t cursor_ = 0;
  int leg_ = 0, chain_legs_ = 0;
  std::uint32_t chain_id_ = 0;
  // servo
  TwistSegment<Scalar> seg_;
  Twist<Scalar> twist_base_;
  JointVector servo_q_ = JointVector::Zero();
  Scalar servo_t0_ = Scalar(0);
  int servo_steps_ = 0, servo_done_ = 0;
  Scalar servo_duration_ = Scalar(0);  // s, the phase as executed (whole periods when not event-aligned)
  PhaseRamp<Scalar, 6> ramp_;
  Vector6<Scalar> servo_debt_ = Vector6<Scalar>::Zero();  // m, rad: displacement the last phase fell short
  JointVector servo_qdot_prev_ = JointVector::Zero();
  // wait
  Scalar wait_until_ = Scalar(0);
};

STACKPICK_DOUBLE_ALIAS(MotionExecutor);

}  // namespace stackpick
