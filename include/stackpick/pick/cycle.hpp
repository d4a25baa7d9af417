/**
 * @file
 * @brief The pick-and-place cycle (thesis chapter 5, steps 1–17 and Algorithm 1) as a
 * pure state machine.
 *
 * An integrator (ROS node, PLC bridge, simulator) calls PickCycle::step() with the time,
 * the latest perception result and the robot's state; the machine answers with the
 * command to execute: a linear move with its duration, a servo twist held for a
 * duration (optionally closing/opening the gripper as it starts), a gripper action, a
 * wait, or Finished/Fault. It keeps the filled length of the box and retries a failed
 * pick, as the thesis re-ran failed cycles (section 6.3.1). No clock, no I/O, and
 * step() never throws or allocates.
 *
 * Protocol: every new command has a new id. The integrator starts a command when its id
 * changes and reports `completed_command = id` when it has finished it. A Wait finishes
 * only by time (time ≥ wait_until); a completion report for it is ignored. A pick that fails (the notch missed, the stack
 * dropped) is reported as `failed_command = id` of the command during which it was
 * noticed. The state table is in docs/pick.md.
 *
 * Every motion command states its intent (MotionKind: a free-space transfer that may go
 * joint-space, a line that must stay straight, a servo phase in a frame), its deadline
 * and its blend allowance, and the cycle publishes the chain of moves it has planned
 * ahead (MotionChain: lift → pre-place → into the box; out of the box → P_start; hover →
 * descent), so an executor (execution/motion_executor.hpp) can blend them without
 * reconstructing the cycle's next goals. A robot stop (RobotState::stopped) puts the
 * cycle in Fault; resume() recovers from there.
 *
 * One header above the usual size: Algorithm 1 is one state machine; its states, their
 * traits and the transition function are read side by side (the planners it calls live
 * in intercept.hpp, servo_phases.hpp and zigzag.hpp).
 */
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>

#include "stackpick/core/scalar.hpp"
#include "stackpick/core/check.hpp"
#include "stackpick/core/error.hpp"
#include "stackpick/packing/envelope.hpp"
#include "stackpick/packing/inclined_box.hpp"
#include "stackpick/pick/intercept.hpp"
#include "stackpick/pick/servo_phases.hpp"
#include "stackpick/pick/types.hpp"
#include "stackpick/pick/zigzag.hpp"

namespace stackpick {

/// States of the cycle; the thesis step each one executes is in docs/pick.md.
enum class CycleState {
  Idle,              ///< constructed, nothing commanded yet
  MovingToStart,     ///< steps 1 and 17: to P_start, out of the camera's view
  WaitingForStack,   ///< step 3: tracking, waiting for a moving notch and a stack that fits
  MovingToHover,     ///< steps 4 and 6: open the gripper and move to the hover pose
  WaitingToDescend,  ///< step 7: wait t1 − now − t_down
  Descending,        ///< step 7: the down move, touchdown at t1
  Probing,           ///< step 9
  Slicing,           ///< step 10
  MovingDown,        ///< step 11
  SlidingNotch,      ///< step 12
  Grasping,          ///< step 13: close while matching the belt
  Lifting,           ///< step 13: retract vertically
  MovingToPrePlace,  ///< step 14
  MovingToPlace,     ///< step 15
  Releasing,         ///< step 16: open the gripper
  ZigzagRetract,     ///< step 16: zig-zag out of the stack (Figures 5.7, 5.8)
  LeavingBox,        ///< step 16: back to the pre-place pose
  RecoveringOpen,    ///< after a failed pick: open the gripper
  RecoveringLift,    ///< after a failed pick: lift clear, then MovingToStart
  Finished,          ///< the box is full
  Fault,             ///< too many consecutive failed picks
};

/// A short name for logs.
inline const char* to_string(CycleState s) noexcept {
  switch (s) {
    case CycleState::Idle: return "idle";
    case CycleState::MovingToStart: return "moving to start";
    case CycleState::WaitingForStack: return "waiting for stack";
    case CycleState::MovingToHover: return "moving to hover";
    case CycleState::WaitingToDescend: return "waiting to descend";
    case CycleState::Descending: return "descending";
    case CycleState::Probing: return "probing";
    case CycleState::Slicing: return "slicing";
    case CycleState::MovingDown: return "moving down";
    case CycleState::SlidingNotch: return "sliding notch";
    case CycleState::Grasping: return "grasping";
    case CycleState::Lifting: return "lifting";
    case CycleState::MovingToPrePlace: return "moving to pre-place";
    case CycleState::MovingToPlace: return "moving to place";
    case CycleState::Releasing: return "releasing";
    case CycleState::ZigzagRetract: return "zig-zag retract";
    case CycleState::LeavingBox: return "leaving box";
    case CycleState::RecoveringOpen: return "recovering: open";
    case CycleState::RecoveringLift: return "recovering: lift";
    case CycleState::Finished: return "finished";
    case CycleState::Fault: return "fault";
  }
  return "unknown";
}

/// Number of CycleState values (they run from 0 to Fault).
inline constexpr std::size_t kCycleStateCount = static_cast<std::size_t>(CycleState::Fault) + 1;

/// What a motion command asks of the executor.
enum class MotionKind {
  None,      ///< no motion (hold, gripper, wait)
  Transfer,  ///< free-space move to a pose: a joint-space move (UR movej) is allowed
  Line,      ///< a straight line of the tool point that must stay straight (between stacks, in the box)
  Servo,     ///< velocity control: a constant twist in a frame for a duration
};

/// A short name for logs ("transfer", "line", ...).
inline const char* to_string(MotionKind k) noexcept {
  switch (k) {
    case MotionKind::None: return "none";
    case MotionKind::Transfer: return "transfer";
    case MotionKind::Line: return "line";
    case MotionKind::Servo: return "servo";
  }
  return "unknown";
}

/// What is known about a state without running the machine (reports, executors).
struct CycleStateTraits {
  MotionKind motion = MotionKind::None;  ///< the kind of move the state commands
  bool in_pick = false;                  ///< a failure in this state is a failed pick (retried)
  const char* step = "";                 ///< the thesis step(s) it executes (chapter 5), e.g. "1, 17"
};

/// The traits of @p s (the table of docs/pick.md).
inline constexpr CycleStateTraits traits(CycleState s) noexcept {
  switch (s) {
    case CycleState::MovingToStart: return {MotionKind::Transfer, false, "1, 17"};
    case CycleState::WaitingForStack: return {MotionKind::None, false, "2-4"};
    case CycleState::MovingToHover: return {MotionKind::Transfer, true, "6"};
    case CycleState::WaitingToDescend: return {MotionKind::None, true, "7"};
    case CycleState::Descending: return {MotionKind::Line, true, "7"};
    case CycleState::Probing: return {MotionKind::Servo, true, "9"};
    case CycleState::Slicing: return {MotionKind::Servo, true, "10"};
    case CycleState::MovingDown: return {MotionKind::Servo, true, "11"};
    case CycleState::SlidingNotch: return {MotionKind::Servo, true, "12"};
    case CycleState::Grasping: return {MotionKind::Servo, true, "13"};
    case CycleState::Lifting: return {MotionKind::Line, true, "13"};
    case CycleState::MovingToPrePlace: return {MotionKind::Transfer, true, "14"};
    case CycleState::MovingToPlace: return {MotionKind::Line, true, "15"};
    case CycleState::Releasing: return {MotionKind::None, false, "16"};
    case CycleState::ZigzagRetract: return {MotionKind::Servo, false, "16"};
    case CycleState::LeavingBox: return {MotionKind::Line, false, "16"};
    case CycleState::RecoveringLift: return {MotionKind::Line, false, ""};
    case CycleState::Idle:
    case CycleState::RecoveringOpen:
    case CycleState::Finished:
    case CycleState::Fault: return {MotionKind::None, false, ""};
  }
  return {};
}

/// What the integrator is asked to do.
enum class CommandType {
  None,        ///< hold still (waiting for a stack)
  MoveLinear,  ///< position control along CycleCommand::move
  ServoTwist,  ///< velocity control: CycleCommand::servo for its duration
  Gripper,     ///< CycleCommand::gripper only
  Wait,        ///< hold still until CycleCommand::wait_until
  Finished,    ///< the box is full: stop
  Fault,       ///< too many failures: stop and call an operator
};

/// Gripper action attached to a command (applied as the command starts).
enum class GripperAction { None, Open, Close };

/// What happened during one step().
enum class CycleEvent {
  None,              ///< nothing new
  InvalidInput,      ///< a bad input was ignored; CycleOutput::input_fault says which
  NoStack,           ///< waiting: no notch, conveyor estimate or stack thickness yet
  StackTooThick,     ///< waiting: the stack does not fit in the room left (Algorithm 1)
  InterceptRefused,  ///< waiting: the intercept was refused (see CycleOutput::intercept)
  Planned,           ///< a pick was planned and started
  Late,              ///< the hover move ended after the down move had to start: abandoned, re-planned
  PickFailed,        ///< the integrator reported a failed pick; it will be retried
  StackPlaced,       ///< a stack was released in the box; filled length updated
  BoxFull,           ///< the box is completely filled
  RetriesExhausted,  ///< max_consecutive_failures reached: Fault
  RobotStopped,      ///< the robot reported a protective or emergency stop: Fault until resume()
  Resumed,           ///< resume() after a stop: the cycle recovers (see PickCycle::resume())
  /// the probe ended on its guard time without the measured deformation reaching d_def
  /// (ProbeEnd::OnDeformation): nothing pushed back, a failed pick, retried
  NoContact,
};

/// A short name for logs.
inline const char* to_string(CycleEvent e) noexcept {
  switch (e) {
    case CycleEvent::None: return "none";
    case CycleEvent::InvalidInput: return "invalid input";
    case CycleEvent::NoStack: return "no stack";
    case CycleEvent::StackTooThick: return "stack too thick";
    case CycleEvent::InterceptRefused: return "intercept refused";
    case CycleEvent::Planned: return "planned";
    case CycleEvent::Late: return "late";
    case CycleEvent::PickFailed: return "pick failed";
    case CycleEvent::StackPlaced: return "stack placed";
    case CycleEvent::BoxFull: return "box full";
    case CycleEvent::RetriesExhausted: return "retries exhausted";
    case CycleEvent::RobotStopped: return "robot stopped";
    case CycleEvent::Resumed: return "resumed";
    case CycleEvent::NoContact: return "no contact";
  }
  return "unknown";
}

/// Which part of a CycleInput was refused (CycleEvent::InvalidInput); the input is ignored
/// and the state is unchanged.
enum class CycleInputFault {
  None,            ///< the input was used
  Time,            ///< time not finite
  TimeBackwards,   ///< time earlier than the previous step's: inputs are taken in time order
  RobotPose,       ///< the robot's tool pose not finite
  StackThickness,  ///< the perceived stack thickness not finite and > 0
};

/// The message for a refused input, naming the field.
inline const char* to_string(CycleInputFault f) noexcept {
  switch (f) {
    case CycleInputFault::None: return "none";
    case CycleInputFault::Time: return "time must be finite";
    case CycleInputFault::TimeBackwards: return "time must not go backwards";
    case CycleInputFault::RobotPose: return "robot.tool must be finite";
    case CycleInputFault::StackThickness: return "perception.stack_thickness must be finite and > 0";
  }
  return "unknown";
}

/// One move of the chain the cycle has planned ahead (MotionChain).
template <typename Scalar_>
struct MotionIntent {
  using Scalar = Scalar_;
  CycleState state = CycleState::Idle;           ///< the state that will command it
  MotionKind kind = MotionKind::None;            ///< Transfer or Line
  Pose<Scalar> goal = Pose<Scalar>::Identity();  ///< world_T_tool at its end
  Scalar duration = Scalar(0);                   ///< s, the cycle's timing of it (distance / speed)
  /// s, absolute: the move must have ended by then (< 0: no deadline)
  Scalar deadline = Scalar(-1);
  /// the move must end exactly at its deadline (the descent touches down at t1)
  bool exact = false;
  /// m, the executor may blend it into the next move of the chain inside this sphere
  /// around its goal (0: stop at the goal)
  Scalar blend_radius = Scalar(0);
};

/// Maximum moves in a MotionChain (lift → pre-place → into the box).
inline constexpr int kMaxChainMoves = 3;

/**
 * @brief The moves the cycle will command next, in order, as far as they are known when
 * the first is commanded: after the grasp lift → pre-place → into the box, after the
 * zig-zag out of the box → P_start, before the descent hover → down. Every other move
 * is a chain of one. The first move is the command that published it.
 */
template <typename Scalar_>
struct MotionChain {
  using Scalar = Scalar_;
  std::uint32_t id = 0;                                      ///< changes with every new chain (0: none yet)
  int count = 0;                                             ///< moves in use
  std::array<MotionIntent<Scalar>, kMaxChainMoves> moves{};  ///< moves[0 .. count)
};

/// One command. Fields not used by its type keep their defaults.
template <typename Scalar_>
struct CycleCommand {
  using Scalar = Scalar_;
  std::uint32_t id = 0;                  ///< changes with every new command (0: none issued yet)
  CommandType type = CommandType::None;  ///< what to do
  Scalar issued_at = Scalar(0);          ///< s, time of the step() that issued it
  MotionKind motion = MotionKind::None;  ///< MoveLinear: Transfer or Line; ServoTwist: Servo
  LinearMove<Scalar> move;               ///< MoveLinear: start, end, duration
  /// s, absolute: MoveLinear must have ended by then (< 0: none; the descent: t1)
  Scalar deadline = Scalar(-1);
  bool exact = false;               ///< MoveLinear must end exactly at its deadline (the descent)
  Scalar blend_radius = Scalar(0);  ///< m, MoveLinear may blend into the chain's next move (MotionIntent)
  std::uint32_t chain_id = 0;       ///< MoveLinear: the MotionChain it belongs to
  int chain_index = -1;             ///< MoveLinear: its position in that chain (-1: none)
  TwistSegment<Scalar> servo;       ///< ServoTwist: frame, twist in it, duration (base_twist() for the servo)
  GripperAction gripper = GripperAction::None;  ///< applied as the command starts
  Scalar wait_until = Scalar(0);                ///< s, Wait: hold until then
};

/// The perception side of an input (any source). Empty fields mean "not available".
template <typename Scalar_>
struct PerceptionInput {
  using Scalar = Scalar_;
  std::optional<NotchObservation<Scalar>> notch;     ///< the notch of the next stack (most downstream)
  std::optional<ConveyorEstimate<Scalar>> conveyor;  ///< belt velocity
  std::optional<Scalar> stack_thickness;             ///< m, that stack's thickness on the belt
};

/// The robot side of an input.
template <typename Scalar_>
struct RobotState {
  using Scalar = Scalar_;
  Pose<Scalar> tool = Pose<Scalar>::Identity();  ///< world_T_tool now (TCP, see intercept.hpp)
  std::uint32_t completed_command = 0;           ///< id of the last command finished
  std::uint32_t failed_command = 0;              ///< id of a command during which the pick failed (0: none)
  /// the completed command handed over inside a blend: the executor already runs the
  /// chain's next move (the cycle then issues it at once, without the wait before the descent)
  bool blending = false;
  bool stopped = false;  ///< a protective or emergency stop is active (the arm does not move)
  /// the gripper reports full closing force (GripperState::closed). The grasp (step 13)
  /// lasts until it does, the jaw following the belt (thesis chapter 5: the gripper needs
  /// 1–2 s, "the robot has to keep matching the conveyor velocity until it has a stable
  /// grasp"). An integrator without the signal leaves it true: the grasp lasts t_grasp.
  bool gripper_closed = true;
  /// m, the measured deformation of the notch envelope during the probe (step 9): how far
  /// the gripping face has pushed it ahead of its undeformed rear face (a contact or
  /// force sensor: force / stiffness). NaN: not measured. Read only with
  /// ProbeEnd::OnDeformation.
  Scalar probe_deformation = std::numeric_limits<Scalar>::quiet_NaN();
};

/// Everything step() needs.
template <typename Scalar_>
struct CycleInput {
  using Scalar = Scalar_;
  Scalar time = Scalar(0);             ///< s, the integrator's clock
  PerceptionInput<Scalar> perception;  ///< latest perception result
  RobotState<Scalar> robot;            ///< latest robot state
  /// s, > 0: t_d of a plan made at this step instead of intercept.lead_time (a line's
  /// dispatcher that times each intercept for where the touchdown is); otherwise unused.
  Scalar lead_time = Scalar(0);
  /// s, > t_down: how long the executor will take for the descent of the current plan (it
  /// may stretch the line to keep the joints within their limits). The hover move must
  /// then end, and the descent start, that much before t1 instead of t_down before it;
  /// otherwise unused (the plan's t1 − t_down).
  Scalar descent_time = Scalar(0);
};

/// step()'s answer.
template <typename Scalar_>
struct CycleOutput {
  using Scalar = Scalar_;
  CycleCommand<Scalar> command;                         ///< the active command (new when its id changed)
  CycleState state = CycleState::Idle;                  ///< state after this step
  CycleEvent event = CycleEvent::None;                  ///< what happened in this step
  CycleInputFault input_fault = CycleInputFault::None;  ///< with CycleEvent::InvalidInput: what was refused
  InterceptStatus intercept = InterceptStatus::Ok;      ///< the last intercept planning result
  MotionChain<Scalar> chain;  ///< the moves planned ahead (the command is chain.moves[command.chain_index])
};

STACKPICK_DOUBLE_ALIAS(MotionIntent);
STACKPICK_DOUBLE_ALIAS(MotionChain);
STACKPICK_DOUBLE_ALIAS(CycleCommand);
STACKPICK_DOUBLE_ALIAS(PerceptionInput);
STACKPICK_DOUBLE_ALIAS(RobotState);
STACKPICK_DOUBLE_ALIAS(CycleInput);
STACKPICK_DOUBLE_ALIAS(CycleOutput);

/// How the probe (step 9) ends.
enum class ProbeEnd {
  Fixed,          ///< after (standoff + d_def) / Δv_probe, the thesis's timing (servo_phases.hpp)
  OnDeformation,  ///< when RobotState::probe_deformation reaches d_def, or after the guard time
};

/// A short snake_case name ("fixed", "on_deformation").
inline const char* to_string(ProbeEnd e) noexcept {
  return e == ProbeEnd::Fixed ? "fixed" : "on_deformation";
}

/// Cycle parameters: the sub-planners' parameters plus the cycle's own.
template <typename Scalar_>
struct CycleParams {
  using Scalar = Scalar_;
  /// P_start (steps 1, 17): world_T_tool clear of the camera's view. Ours: 0.45 m out,
  /// 0.5 m up, jaws down, off the belt on the robot side.
  Pose<Scalar> start_pose = default_start_pose();
  InterceptParams<Scalar> intercept;   ///< steps 5–7
  ServoPhaseParams<Scalar> servo;      ///< steps 8–13
  ZigzagParams<Scalar> zigzag;         ///< step 16
  PlaceParams<Scalar> place;           ///< steps 14–15
  EnvelopeGeometry<Scalar> envelope;   ///< the envelopes
  InclinedBox<Scalar> box;             ///< the box
  Scalar lift_height = Scalar(0.20);   ///< m, vertical retract after the grasp (step 13). Ours.
  Scalar move_speed = Scalar(0.25);    ///< m/s, average speed of the transfer moves. Ours.
  Scalar place_speed = Scalar(0.05);   ///< m/s, speed of the move into the box (step 15). Ours.
  Scalar min_move_time = Scalar(0.5);  ///< s, shortest linear move (reorientation). Ours.
  int max_consecutive_failures = 3;    ///< failed picks in a row before Fault. Ours.
  /// m, blend allowance at the top of the lift (into the move to the pre-place pose).
  /// 0 (default): stop there, as the thesis's separate linear moves do.
  Scalar lift_blend_radius = Scalar(0);
  /// m, blend allowance at the pre-place pose, into and out of the box. Default 0.
  Scalar box_blend_radius = Scalar(0);
  /// m, blend allowance at the hover pose (the hover move into the descent). Default 0:
  /// stop at the hover pose and wait (step 7).
  Scalar hover_blend_radius = Scalar(0);
  /// s, the grasp's extension while the gripper has not reported closed after t_grasp:
  /// the jaw keeps following the belt in steps of grasp_hold_step; a gripper still open
  /// after grasp_hold_max is a failed pick. Ours: 50 ms steps, 5 s (2.5 × the thesis's 2 s).
  Scalar grasp_hold_step = Scalar(0.05);
  Scalar grasp_hold_max = Scalar(5.0);  ///< s, see grasp_hold_step
  /// How the probe ends: the fixed duration (default) or the measured deformation.
  ProbeEnd probe_end = ProbeEnd::Fixed;
  /// s, with ProbeEnd::OnDeformation the longest probe: if the deformation has not reached
  /// d_def by then, the pick fails (CycleEvent::NoContact). Ours: 2 s, 20 mm of relative
  /// travel at Δv_probe = 10 mm/s, a standoff 7.6 mm longer than planned.
  Scalar probe_guard_time = Scalar(2.0);
  /// The grasp (step 13) ends as soon as the gripper reports closed
  /// (RobotState::gripper_closed), before t_grasp when it closes sooner. false (default):
  /// it lasts at least t_grasp. Only for an integrator that reports the signal.
  bool grasp_on_closed = false;

  /// The default P_start: (0.45, 0, 0.5) m, tool z down, tool y along +y_W.
  static Pose<Scalar> default_start_pose() {
    Pose<Scalar> T = Pose<Scalar>::Identity();
    T.linear() = Vector3<Scalar>(Scalar(-1), Scalar(1), Scalar(-1)).asDiagonal();
    T.translation() = Vector3<Scalar>(Scalar(0.45), Scalar(0), Scalar(0.5));
    return T;
  }
};

STACKPICK_DOUBLE_ALIAS(CycleParams);

/**
 * @brief Algorithm 1 as a state machine. See the file comment for the protocol.
 *
 * Invariants: filled_length() only grows, by the packed length of a released stack;
 * a failed pick never changes it; after max_consecutive_failures failures in a row the
 * machine stays in Fault.
 */
template <typename Scalar_>
class PickCycle {
 public:
  using Scalar = Scalar_;

  /**
   * @brief Checks every parameter once.
   * @throws InvalidArgument naming the field ("intercept.lead_time", "box.length",
   * "start_pose", "lift_height", ...).
   */
  explicit PickCycle(const CycleParams<Scalar>& params = {}) : p_(params), fill_(params.box) {
    validate(p_.intercept);
    validate(p_.servo);
    validate(p_.zigzag);
    validate(p_.envelope);
    validate_pose(p_.start_pose, "start_pose");
    auto positive = [](Scalar x) { return std::isfinite(x) && x > Scalar(0); };
    STACKPICK_CHECK(positive(p_.lift_height), "lift_height", "must be finite and > 0");
    STACKPICK_CHECK(positive(p_.move_speed), "move_speed", "must be finite and > 0");
    STACKPICK_CHECK(positive(p_.place_speed), "place_speed", "must be finite and > 0");
    STACKPICK_CHECK(std::isfinite(p_.min_move_time) && p_.min_move_time >= Scalar(0), "min_move_time",
                    "must be finite and >= 0");
    STACKPICK_CHECK(p_.max_consecutive_failures >= 1, "max_consecutive_failures", "must be >= 1");
    check_non_negative(p_.lift_blend_radius, "lift_blend_radius");
    check_non_negative(p_.box_blend_radius, "box_blend_radius");
    check_non_negative(p_.hover_blend_radius, "hover_blend_radius");
    STACKPICK_CHECK(positive(p_.grasp_hold_step), "grasp_hold_step", "must be finite and > 0");
    check_non_negative(p_.grasp_hold_max, "grasp_hold_max");
    STACKPICK_CHECK(positive(p_.probe_guard_time), "probe_guard_time", "must be finite and > 0");
    (void)place_poses(p_.box, Scalar(0), p_.envelope, p_.place);  // checks place params against the box
  }

  /**
   * @brief Advances the machine by one input. Never throws, never allocates.
   *
   * An input with a non-finite time, a time earlier than the last accepted one or a
   * non-finite tool pose is ignored, and so is a stack thickness that is not finite and
   * > 0 when a stack is about to be planned (the cycle keeps waiting): both give
   * CycleEvent::InvalidInput with CycleOutput::input_fault naming the field.
   * @param[in] in time (s, non-decreasing), perception and robot state
   * @return the active command, the state, and what happened
   */
  CycleOutput<Scalar> step(const CycleInput<Scalar>& in) noexcept {
    CycleOutput<Scalar> out;
    out.event = CycleEvent::None;
    const CycleInputFault fault = !std::isfinite(in.time) ? CycleInputFault::Time
                                  : in.time < last_time_  ? CycleInputFault::TimeBackwards
                                  : !detail::all_finite(in.robot.tool.matrix()) ? CycleInputFault::RobotPose
                                                                                : CycleInputFault::None;
    if (fault != CycleInputFault::None) {
      out.event = CycleEvent::InvalidInput;
      out.input_fault = fault;
      return finish(out);
    }
    last_time_ = in.time;
    if (in.robot.stopped && state_ != CycleState::Finished && !(state_ == CycleState::Fault && stopped_)) {
      // a stop overrides everything: remember where, wait in Fault for resume()
      stopped_from_ = state_ == CycleState::Fault ? stopped_from_ : state_;
      stopped_ = state_ != CycleState::Fault || stopped_;
      resume_requested_ = false;
      state_ = CycleState::Fault;
      issue(in.time, CommandType::Fault);
      out.event = CycleEvent::RobotStopped;
      return finish(out);
    }
    if (state_ == CycleState::Fault && stopped_ && resume_requested_ && !in.robot.stopped) {
      recover(in);
      out.event = CycleEvent::Resumed;
      return finish(out);
    }
    bool done = cmd_.id != 0 && in.robot.completed_command == cmd_.id;
    if (cmd_.id != 0 && in.robot.failed_command == cmd_.id && in_pick(state_)) {
      ++failures_;
      ++consecutive_failures_;
      if (consecutive_failures_ >= p_.max_consecutive_failures) {
        state_ = CycleState::Fault;
        issue(in.time, CommandType::Fault);
        out.event = CycleEvent::RetriesExhausted;
      } else {
        state_ = CycleState::RecoveringOpen;
        issue(in.time, CommandType::Gripper).gripper = GripperAction::Open;
        out.event = CycleEvent::PickFailed;
      }
      return finish(out);
    }

    switch (state_) {
      case CycleState::Idle: move_to(in, p_.start_pose, p_.move_speed, CycleState::MovingToStart); break;
      case CycleState::MovingToStart:
        if (done) {
          if (fill_.full()) {
            state_ = CycleState::Finished;
            issue(in.time, CommandType::Finished);
            out.event = CycleEvent::BoxFull;
          } else {
            state_ = CycleState::WaitingForStack;
            issue(in.time, CommandType::None);
          }
        }
        break;
      case CycleState::WaitingForStack:
        out.event = try_plan(in);
        if (out.event == CycleEvent::InvalidInput) out.input_fault = CycleInputFault::StackThickness;
        break;
      case CycleState::MovingToHover:
        if (done && in.robot.blending) {
          // the executor blended the hover move into the descent: it is already on its way down
          descend(in.time);
        } else if (done) {
          // the descent starts t_down before t1, or as long before it as the executor takes
          const Scalar down_start =
              std::isfinite(in.descent_time) && in.descent_time > plan_.down_move.duration
                  ? plan_.t1 - in.descent_time
                  : plan_.down_start;
          if (in.time > down_start) {
            out.event = CycleEvent::Late;
            move_to(in, p_.start_pose, p_.move_speed, CycleState::MovingToStart);
          } else {
            state_ = CycleState::WaitingToDescend;
            issue(in.time, CommandType::Wait).wait_until = down_start;
          }
        }
        break;
      case CycleState::WaitingToDescend:
        // Only time ends the wait: an integrator that acknowledges every command at once
        // must not make the jaw arrive early.
        if (in.time >= cmd_.wait_until) descend(in.time);
        break;
      case CycleState::Descending:
        if (done) {
          CycleCommand<Scalar>& c = servo(in.time, ServoPhase::Probe, CycleState::Probing);
          if (p_.probe_end == ProbeEnd::OnDeformation) c.servo.duration = p_.probe_guard_time;
        }
        break;
      case CycleState::Probing:
        if (p_.probe_end == ProbeEnd::OnDeformation) {
          // NaN compares false: no measurement never ends the probe, the guard does
          if (in.robot.probe_deformation >= p_.servo.deformation)
            servo(in.time, ServoPhase::Slice, CycleState::Slicing);
          else if (done)
            out.event = fail_probe(in.time);
          break;
        }
        if (done) servo(in.time, ServoPhase::Slice, CycleState::Slicing);
        break;
      case CycleState::Slicing:
        if (done) servo(in.time, ServoPhase::MoveDown, CycleState::MovingDown);
        break;
      case CycleState::MovingDown:
        if (done) servo(in.time, ServoPhase::SlideNotch, CycleState::SlidingNotch);
        break;
      case CycleState::SlidingNotch:
        if (done) {
          servo(in.time, ServoPhase::Grasp, CycleState::Grasping).gripper = GripperAction::Close;
          grasp_held_ = Scalar(0);
        }
        break;
      case CycleState::Grasping:
        if (!done && p_.grasp_on_closed && in.robot.gripper_closed && in.time > cmd_.issued_at)
          done = true;  // the event ends the grasp servo early
        if (done && !in.robot.gripper_closed) {
          if (grasp_held_ >= p_.grasp_hold_max) {
            out.event = fail_grasp(in.time);  // the gripper never reported closed: nothing is held
            break;
          }
          // keep following the belt until the gripper reports full force
          CycleCommand<Scalar>& c = servo(in.time, ServoPhase::Grasp, CycleState::Grasping);
          c.servo.duration = p_.grasp_hold_step;
          grasp_held_ += p_.grasp_hold_step;
          break;
        }
        if (done) {
          // the chain lift → pre-place → into the box is known now (nothing changes the fill before the release)
          place_ = fill_.next_place(p_.envelope, p_.place);
          Pose<Scalar> up = in.robot.tool;
          up.translation().z() += p_.lift_height;
          begin_chain();
          add_intent(CycleState::Lifting, MotionKind::Line, in.robot.tool, up, p_.move_speed,
                     p_.lift_blend_radius);
          add_intent(CycleState::MovingToPrePlace, MotionKind::Transfer, up, place_.pre_place, p_.move_speed,
                     p_.box_blend_radius);
          add_intent(CycleState::MovingToPlace, MotionKind::Line, place_.pre_place, place_.place,
                     p_.place_speed, Scalar(0));
          lift(in, CycleState::Lifting, false);
        }
        break;
      case CycleState::Lifting:
        if (done) move_to(in, place_.pre_place, p_.move_speed, CycleState::MovingToPrePlace, false);
        break;
      case CycleState::MovingToPrePlace:
        if (done) move_to(in, place_.place, p_.place_speed, CycleState::MovingToPlace, false);
        break;
      case CycleState::MovingToPlace:
        if (done) {
          state_ = CycleState::Releasing;
          issue(in.time, CommandType::Gripper).gripper = GripperAction::Open;
        }
        break;
      case CycleState::Releasing:
        if (done) {
          // The stack is in the box: book it (it fitted when the pick was planned, and
          // nothing else changes the filled length).
          if (fill_.fits(stack_thickness_)) fill_.add(stack_thickness_);
          consecutive_failures_ = 0;
          out.event = CycleEvent::StackPlaced;
          retract_frame_ = zigzag_frame(p_.box, place_.place);
          leg_ = 0;
          state_ = CycleState::ZigzagRetract;
          CycleCommand<Scalar>& c = issue(in.time, CommandType::ServoTwist);
          c.motion = MotionKind::Servo;
          c.servo = zigzag_leg(p_.zigzag, leg_, retract_frame_);
        }
        break;
      case CycleState::ZigzagRetract:
        if (done) {
          if (++leg_ < zigzag_leg_count(p_.zigzag)) {
            CycleCommand<Scalar>& c = issue(in.time, CommandType::ServoTwist);
            c.motion = MotionKind::Servo;
            c.servo = zigzag_leg(p_.zigzag, leg_, retract_frame_);
          } else {
            begin_chain();
            add_intent(CycleState::LeavingBox, MotionKind::Line, in.robot.tool, place_.pre_place,
                       p_.move_speed, p_.box_blend_radius);
            add_intent(CycleState::MovingToStart, MotionKind::Transfer, place_.pre_place, p_.start_pose,
                       p_.move_speed, Scalar(0));
            move_to(in, place_.pre_place, p_.move_speed, CycleState::LeavingBox, false);
          }
        }
        break;
      case CycleState::LeavingBox:
        if (done) move_to(in, p_.start_pose, p_.move_speed, CycleState::MovingToStart, false);
        break;
      case CycleState::RecoveringOpen:
        if (done) lift(in, CycleState::RecoveringLift, true);
        break;
      case CycleState::RecoveringLift:
        if (done) move_to(in, p_.start_pose, p_.move_speed, CycleState::MovingToStart);
        break;
      case CycleState::Finished:
      case CycleState::Fault: break;
    }
    return finish(out);
  }

  CycleState state() const noexcept { return state_; }                     ///< current state
  const CycleCommand<Scalar>& command() const noexcept { return cmd_; }    ///< active command
  Scalar filled_length() const noexcept { return fill_.filled_length(); }  ///< m, packed length used
  int stacks_placed() const noexcept { return fill_.stacks(); }            ///< stacks released in the box
  int failures() const noexcept { return failures_; }                      ///< failed picks so far
  const BoxFill<Scalar>& box_fill() const noexcept { return fill_; }       ///< the bookkeeping
  const InterceptPlan<Scalar>& intercept_plan() const noexcept { return plan_; }  ///< last intercept plan
  const ServoPlan<Scalar>& servo_plan() const noexcept { return servo_; }  ///< servo plan of the current pick
  const PlacePoses<Scalar>& place() const noexcept { return place_; }   ///< place poses of the current stack
  const CycleParams<Scalar>& params() const noexcept { return p_; }     ///< the parameters
  const MotionChain<Scalar>& chain() const noexcept { return chain_; }  ///< the moves planned ahead
  /// True while the cycle is in Fault because the robot stopped (resume() can recover).
  bool stopped() const noexcept { return state_ == CycleState::Fault && stopped_; }

  /**
   * @brief Asks the cycle to recover from a robot stop once the robot reports it clear
   * (RobotState::stopped false): the next step() issues the recovery and reports
   * CycleEvent::Resumed. Interrupted during a pick (hover to the move into the box),
   * the pick counts as failed (not towards max_consecutive_failures, a stop is not a
   * bad estimate): open, lift clear, back to P_start. In the box after the release, or
   * during the release: out of the box to the pre-place pose (the release is repeated
   * first), then P_start. Anywhere else: back to P_start.
   * @return false (and nothing changes) unless the cycle is in Fault because of a stop.
   */
  bool resume() noexcept {
    if (!stopped()) return false;
    resume_requested_ = true;
    return true;
  }

 private:
  static bool in_pick(CycleState s) noexcept { return traits(s).in_pick; }

  CycleOutput<Scalar>& finish(CycleOutput<Scalar>& out) const noexcept {
    out.command = cmd_;
    out.state = state_;
    out.intercept = last_status_;
    out.chain = chain_;
    return out;
  }

  /// The recovery after a stop (resume()).
  void recover(const CycleInput<Scalar>& in) noexcept {
    stopped_ = false;
    resume_requested_ = false;
    const CycleState from = stopped_from_;
    if (in_pick(from) || from == CycleState::RecoveringOpen || from == CycleState::RecoveringLift) {
      if (in_pick(from)) ++failures_;
      state_ = CycleState::RecoveringOpen;
      issue(in.time, CommandType::Gripper).gripper = GripperAction::Open;
    } else if (from == CycleState::Releasing) {
      state_ = CycleState::Releasing;
      issue(in.time, CommandType::Gripper).gripper = GripperAction::Open;
    } else if (from == CycleState::ZigzagRetract || from == CycleState::LeavingBox) {
      move_to(in, place_.pre_place, p_.move_speed, CycleState::LeavingBox);
    } else {
      move_to(in, p_.start_pose, p_.move_speed, CycleState::MovingToStart);
    }
  }

  void begin_chain() noexcept {
    const std::uint32_t id = chain_.id + 1;
    chain_ = MotionChain<Scalar>();
    chain_.id = id == 0 ? 1 : id;
  }

  void add_intent(CycleState st, MotionKind kind, const Pose<Scalar>& from, const Pose<Scalar>& goal,
                  Scalar speed, Scalar blend_radius) noexcept {
    if (chain_.count >= kMaxChainMoves) return;
    MotionIntent<Scalar>& m = chain_.moves[static_cast<std::size_t>(chain_.count++)];
    m.state = st;
    m.kind = kind;
    m.goal = goal;
    m.duration = move_time(from, goal, speed);
    m.blend_radius = blend_radius;
  }

  /// The chain's move for @p st (its index), or -1.
  int chain_index(CycleState st) const noexcept {
    for (int k = 0; k < chain_.count; ++k)
      if (chain_.moves[static_cast<std::size_t>(k)].state == st) return k;
    return -1;
  }

  /// Fills the motion fields of the MoveLinear command just issued for @p st.
  void set_motion(CycleCommand<Scalar>& c, CycleState st) noexcept {
    c.motion = traits(st).motion;
    c.chain_id = chain_.id;
    c.chain_index = chain_index(st);
    if (c.chain_index >= 0) {
      const MotionIntent<Scalar>& m = chain_.moves[static_cast<std::size_t>(c.chain_index)];
      c.deadline = m.deadline;
      c.exact = m.exact;
      c.blend_radius = m.blend_radius;
    }
  }

  void descend(Scalar time) noexcept {
    state_ = CycleState::Descending;
    CycleCommand<Scalar>& c = issue(time, CommandType::MoveLinear);
    c.move = plan_.down_move;
    set_motion(c, CycleState::Descending);
  }

  CycleCommand<Scalar>& issue(Scalar time, CommandType type) noexcept {
    const std::uint32_t id = cmd_.id + 1;
    cmd_ = CycleCommand<Scalar>();
    cmd_.id = id == 0 ? 1 : id;
    cmd_.type = type;
    cmd_.issued_at = time;
    return cmd_;
  }

  Scalar move_time(const Pose<Scalar>& a, const Pose<Scalar>& b, Scalar speed) const noexcept {
    return std::max(p_.min_move_time, (b.translation() - a.translation()).norm() / speed);
  }

  /// Commands a move to @p goal; @p alone: it is a chain of one (else the chain is set).
  void move_to(const CycleInput<Scalar>& in, const Pose<Scalar>& goal, Scalar speed, CycleState next,
               bool alone = true) noexcept {
    if (alone) {
      begin_chain();
      add_intent(next, traits(next).motion, in.robot.tool, goal, speed, Scalar(0));
    }
    state_ = next;
    CycleCommand<Scalar>& c = issue(in.time, CommandType::MoveLinear);
    LinearMove<Scalar>& m = c.move;
    m.start = in.robot.tool;
    m.end = goal;
    m.duration = move_time(m.start, m.end, speed);
    set_motion(c, next);
  }

  void lift(const CycleInput<Scalar>& in, CycleState next, bool alone) noexcept {
    Pose<Scalar> up = in.robot.tool;
    up.translation().z() += p_.lift_height;
    move_to(in, up, p_.move_speed, next, alone);
  }

  CycleCommand<Scalar>& servo(Scalar time, ServoPhase ph, CycleState next) noexcept {
    state_ = next;
    CycleCommand<Scalar>& c = issue(time, CommandType::ServoTwist);
    c.motion = MotionKind::Servo;
    c.servo = servo_[ph];
    return c;
  }

  /// A grasp that never closed: a failed pick, as a failure report during it.
  CycleEvent fail_grasp(Scalar time) noexcept {
    ++failures_;
    ++consecutive_failures_;
    if (consecutive_failures_ >= p_.max_consecutive_failures) {
      state_ = CycleState::Fault;
      issue(time, CommandType::Fault);
      return CycleEvent::RetriesExhausted;
    }
    state_ = CycleState::RecoveringOpen;
    issue(time, CommandType::Gripper).gripper = GripperAction::Open;
    return CycleEvent::PickFailed;
  }

  /// A probe that never reached d_def: a failed pick, as fail_grasp().
  CycleEvent fail_probe(Scalar time) noexcept {
    const CycleEvent e = fail_grasp(time);
    return e == CycleEvent::PickFailed ? CycleEvent::NoContact : e;
  }

  CycleEvent try_plan(const CycleInput<Scalar>& in) noexcept {
    if (fill_.full()) {
      state_ = CycleState::Finished;
      issue(in.time, CommandType::Finished);
      return CycleEvent::BoxFull;
    }
    const PerceptionInput<Scalar>& per = in.perception;
    if (!per.notch || !per.conveyor || !per.stack_thickness) return CycleEvent::NoStack;
    // A thickness that is not a length is a perception fault, not a stack too thick.
    if (!(std::isfinite(*per.stack_thickness) && *per.stack_thickness > Scalar(0)))
      return CycleEvent::InvalidInput;
    if (!fill_.fits(*per.stack_thickness)) return CycleEvent::StackTooThick;
    InterceptParams<Scalar> ip = p_.intercept;
    if (std::isfinite(in.lead_time) && in.lead_time > Scalar(0)) ip.lead_time = in.lead_time;
    plan_ = plan_intercept(*per.notch, *per.conveyor, in.time, in.robot.tool, ip, p_.envelope);
    last_status_ = plan_.status;
    if (plan_.status != InterceptStatus::Ok) return CycleEvent::InterceptRefused;
    servo_ = plan_servo_phases(plan_.down_move.end, plan_.belt_speed, plan_.slice_sign, plan_.standoff,
                               p_.servo, p_.envelope);
    Vector3<Scalar> lifted = servo_.end_tool.translation();
    lifted.z() += p_.lift_height;
    if (!p_.intercept.reach.contains(servo_.end_tool.translation()) || !p_.intercept.reach.contains(lifted)) {
      plan_.status = last_status_ = InterceptStatus::OutOfReach;
      return CycleEvent::InterceptRefused;
    }
    stack_thickness_ = *per.stack_thickness;
    state_ = CycleState::MovingToHover;
    // The gripper opens as the hover move starts, so the plan's timing (hover move from
    // now) holds.
    begin_chain();
    add_intent(CycleState::MovingToHover, MotionKind::Transfer, plan_.hover_move.start, plan_.hover_move.end,
               p_.intercept.hover_speed, p_.hover_blend_radius);
    add_intent(CycleState::Descending, MotionKind::Line, plan_.down_move.start, plan_.down_move.end,
               p_.intercept.down_speed, Scalar(0));
    chain_.moves[0].duration = plan_.hover_move.duration;
    chain_.moves[0].deadline = p_.hover_blend_radius > Scalar(0) ? plan_.t1 : plan_.down_start;
    chain_.moves[1].duration = plan_.down_move.duration;
    chain_.moves[1].deadline = plan_.t1;
    chain_.moves[1].exact = true;
    CycleCommand<Scalar>& c = issue(in.time, CommandType::MoveLinear);
    c.move = plan_.hover_move;
    c.gripper = GripperAction::Open;
    set_motion(c, CycleState::MovingToHover);
    return CycleEvent::Planned;
  }

  CycleParams<Scalar> p_;
  BoxFill<Scalar> fill_;
  CycleState state_ = CycleState::Idle;
  CycleCommand<Scalar> cmd_;
  InterceptPlan<Scalar> plan_;
  InterceptStatus last_status_ = InterceptStatus::Ok;
  ServoPlan<Scalar> servo_;
  PlacePoses<Scalar> place_;
  Pose<Scalar> retract_frame_ = Pose<Scalar>::Identity();
  Scalar stack_thickness_ = Scalar(0);
  Scalar last_time_ = -std::numeric_limits<Scalar>::infinity();  // s, the last accepted input's time
  int leg_ = 0;
  int failures_ = 0;
  int consecutive_failures_ = 0;
  MotionChain<Scalar> chain_;
  CycleState stopped_from_ = CycleState::Idle;
  bool stopped_ = false;
  bool resume_requested_ = false;
  Scalar grasp_held_ = Scalar(0);  // s the grasp was extended waiting for the gripper
};

STACKPICK_DOUBLE_ALIAS(PickCycle);

}  // namespace stackpick
