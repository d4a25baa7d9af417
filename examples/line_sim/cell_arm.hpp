// The full-fidelity arm of the packing line (docs/line.md "Full fidelity"): a LineArm
// that runs, for every cycle the line gives it, the cell simulation's integrator loop
//   PickCycle → MotionExecutor → SimulatedRobot, SimulatedGripper (+ SimulatedNotchContact)
// in the arm's own frame W_k (the cell's frame shifted along the belt to the arm's base:
// belt along +y, its own inclined box behind it), stepping at the cell's servo rate
// (Config::servo_rate, 500 Hz), every pick judged as stackpick-cell-sim judges it: the
// physics judge of examples/cell_sim/physics_judge.hpp on every sample (collisions of the
// arm, the gripper and the held stack against the cell riding the belt, the jaws against
// the notch plates, the grip margin) and the geometric checks of cell_run.hpp (touchdown
// behind the notch and on the protrusion, the probe's deformation, the gripper closed at
// the lift). Its geometry and parameters come from the cell's Config (cell_config.hpp).
//
// Perception is the line's ground truth plus the error the cell simulation measured for
// its camera pipeline (PerceptionErrors): rendering every frame for N arms does not fit
// the line's wall-time budget.
//
// A cycle is simulated whole when the line starts it (start_cycle()): an arm's cycle
// depends only on its stack, so the line's events stay in time order.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <stackpick/collision/ur_model.hpp>
#include <stackpick/execution/motion_executor.hpp>
#include <stackpick/execution/simulated.hpp>
#include <stackpick/kinematics/ur.hpp>
#include <stackpick/kinematics/ur_ik.hpp>
#include <stackpick/line/cycle_timing.hpp>
#include <stackpick/line/line_arm.hpp>
#include <stackpick/pick/cycle.hpp>
#include <stackpick/pick/synchronised_approach.hpp>
#include <stackpick/planning/blended_transfer.hpp>

#include "../cell_sim/cell_config.hpp"
#include "../cell_sim/cell_setup.hpp"
#include "../cell_sim/physics_judge.hpp"
#include "../cell_sim/pick_judging.hpp"

namespace linesim {

using namespace stackpick;
using JointVector = Eigen::Matrix<double, 6, 1>;

/// The perception error of the cell simulation's camera pipeline (docs/cell-sim.md,
/// Table 6.2 judged by geometry: notch error 0.58–0.62 mm, velocity error 0.11–0.28 %,
/// stack-length error 0.1 mm), drawn per pick as zero-mean Gaussians.
struct PerceptionErrors {
  double notch_std = 0.00042;     ///< m per horizontal axis (an RMS horizontal error of 0.6 mm)
  double speed_rel_std = 0.002;   ///< relative belt speed error
  double thickness_std = 0.0001;  ///< m, stack length error
  double reported_std = 0.001;  ///< m, the notch's 1-σ the planner is told (NotchObservation::position_std)
};

/// What a full-fidelity arm needs besides its work area.
struct CellArmParams {
  cellsim::Config cfg;  ///< the cell (geometry, rates, judging); its joint-limit table is used
  CycleTiming timing;   ///< the timed model the dispatcher plans with (lead and expected cycle)
  double lead_margin =
      0.05;  ///< s, added to the timed model's lead (the blended hover sequence is not the movej)
  double late_step = 0.25;  ///< s, added to the lead when a hover move was late and the stack is re-planned
  /// s, the arm is free this long after it arrived at P_start (ours: a settle time before
  /// the next plan).
  double settle = 0.1;
  /// Back at P_start on another IK branch than the start configuration (a joint more than
  /// 0.5 rad away: the executor's movejs go to the IK solution nearest the current joints,
  /// and after picks far from the cell's touchdown they arrive wound), the arm moves back
  /// to the start joints first (a synchronised joint move at the joint limits).
  bool rehome = true;
  /// The executor's joint-space moves go to the IK solution nearest the start joints
  /// (TransferParams::use_branch_reference): the arm comes back to P_start in its start
  /// configuration whatever it picked, and the rehome move is not needed.
  bool keep_branch = true;
  /// The lead of each touchdown is at least the one the executor's plan of the hover
  /// sequence needs (CellArm::planned_lead()): no hover move is late for want of lead.
  bool planned_lead = true;
  ProbeEnd probe_end = ProbeEnd::Fixed;  ///< how the probe ends
  bool grasp_on_closed = false;          ///< the grasp ends when the gripper reports closed
  PerceptionErrors perception;           ///< error model of the line arms' perception
  /// The intercept's standoff covers this many 1-σ of the predicted notch position
  /// (InterceptParams::clearance_sigmas; 2: one-sided 97.7 % of the reported error).
  double clearance_sigmas = 2.0;
  /// The standoff covers the descent's lead over the belt (InterceptParams::descent_lead).
  bool descent_lead = true;
  int stacks_per_box = 5;  ///< a new box after this many stacks
};

/// One pick of a full-fidelity arm.
struct CellPick {
  int stack = -1;
  bool success = false;
  std::string failure;  ///< empty on success
  double u = 0;         ///< m, touchdown position of the notch from the arm's base
  double lead = 0;      ///< s, t_d asked for
  int late = 0;         ///< hover moves that were late (re-planned)
  double plan_time = 0, touchdown_time = 0, picked_time = 0, place_start = 0, placed_time = 0, free_time = 0;
  std::array<double, kCycleStateCount> state_time{};  ///< s per CycleState
  double deformation = 0;                             ///< m, at the end of the probe (truth)
  /// m, the smallest jaw–notch-plate distance before the probe (the physics judge's)
  double notch_clearance = std::numeric_limits<double>::infinity();
  double notch_error = 0;  ///< m, the drawn perception error of the notch along the belt (seen − true)
  double speed_error = 0;  ///< relative, the drawn belt speed error (seen / true − 1)
};

/// A LineArm that runs the cell's loop (see the file comment).
class CellArm : public LineArm {
 public:
  /**
   * @param[in] p     the cell and the options
   * @param[in] area  the arm's work area (absolute belt coordinates; its base at area.arm_position)
   * @param[in] speed m/s, the true belt speed
   * @param[in] index the arm's index on the line
   * @param[in] seed  seed of the perception errors and the gripper's closing times
   */
  CellArm(const CellArmParams& p, const WorkArea& area, double speed, int index, std::uint64_t seed)
      : p_(p),
        area_(area),
        speed_(speed),
        index_(index),
        rng_(seed),
        ik_(cellsim::ur10_with_tool(p.cfg)),
        params_(cycle_params(p)),
        judge_(ik_.chain(), cellsim::gripper_geometry(p.cfg), params_.box) {
    validate(p_.timing);
    book_.max_kept = 200;
    q_home_ = cellsim::start_joints(ik_, params_);
    robot_.emplace(q_home_);
    exec_.emplace(ik_, executor_params());
    ex_.robot.tool = ik_.chain().forward(q_home_);
    gripper_.open_time = p.cfg.gripper_open_time;
    scene_.belt.speed = speed_;
    scene_.line.stacks = p.cfg.line_stacks;
    judge_.set_world(scene_, camera_pose(), 0.0, -1, 0.0);
    new_box(0.0);
    free_ = t_;
  }

  const WorkArea& work_area() const noexcept override { return area_; }
  double free_time() const noexcept override { return free_; }
  double lead_time(double touchdown_position) const noexcept override {
    const double u = touchdown_position - area_.arm_position;
    const double timed = p_.timing.lead_time + p_.timing.extra_at(u).approach_extra;
    return std::max(timed, p_.planned_lead ? planned_lead(u) : 0.0) + p_.lead_margin;
  }

  /**
   * s, the lead a touchdown at @p u (m, from the arm's base) needs, as the executor plans
   * it: the blended sequence P_start → synchronised hover point → touchdown from the start
   * joints (the arm plans at rest there: CellArmParams::keep_branch), its descent as
   * executed (cellsim::executed_descent_time()). The executor starts that sequence at
   * t1 − its duration, so a shorter lead is late. Planned on a 5 mm grid (cached), the
   * larger of the two points around @p u; 0 when it cannot be planned (the timed model's
   * lead then decides).
   */
  double planned_lead(double u) const noexcept {
    // the larger of the two grid points around u: near the ends of the reach the lead
    // grows by tens of ms per 5 mm
    const long k0 = static_cast<long>(std::floor(u / 0.005));
    return std::max(grid_lead(k0), grid_lead(k0 + 1));
  }
  double expected_cycle_time(double touchdown_position) const noexcept override {
    const MoveTimeSample e = p_.timing.extra_at(touchdown_position - area_.arm_position);
    return p_.timing.cycle_time() + e.approach_extra + e.transfer_extra + p_.lead_margin;
  }

  ArmCycle start_cycle(const BeltStack& s, const LineIntercept& plan) override {
    STACKPICK_CHECK(plan.plan_time >= free_ - 1e-9, "plan.plan_time", "the arm is not free yet");
    CellPick pick;
    pick.stack = s.id;
    stack_ = s;
    begin_pick(plan.plan_time);
    double tp = plan.plan_time, lead = plan.touchdown_time - plan.plan_time;
    for (;;) {
      pick.lead = lead;
      pick.u = stack_.position(tp + lead) - area_.arm_position;
      const Outcome o = run_pick(tp, lead, pick);
      if (o != Outcome::Late) break;
      ++pick.late;  // re-plan the same stack with more lead, if it is still in the area
      tp = t_ + p_.settle;
      lead = lead_time(stack_.position(tp + lead)) + pick.late * p_.late_step;
      if (pick.late > 3 || stack_.position(tp + lead) > area_.exit) {
        pick.failure = "late: the hover move could not reach the touchdown in time";
        break;
      }
    }
    book_.open = false;
    pick.notch_clearance = judge_.attempt_notch_clearance();
    const double back = t_;  // at P_start
    if (!fault_.empty()) {
      // a move outside the pick failed (the recovery lift out of reach): the cycle cannot
      // go on; the arm moves back to its start joints and starts over with a new box
      if (pick.failure.empty()) pick.failure = fault_;
      faults_.push_back(fault_);
      fault_.clear();
      rehome(true);
      new_box(t_);
    } else if (p_.rehome) {
      rehome();
    }
    if (pick.success) ++in_box_;
    if ((in_box_ >= p_.stacks_per_box || cycle_->state() != CycleState::WaitingForStack))
      new_box(t_);  // the next box is in place (docs/line.md "Boxes"); the new cycle starts at P_start
    pick.free_time = t_ + p_.settle;
    free_ = pick.free_time;
    ArmCycle c;
    c.arm = index_;
    c.stack = s.id;
    c.plan_time = pick.plan_time;
    c.touchdown_time = pick.touchdown_time;
    c.touchdown_position = stack_.position(pick.touchdown_time);
    c.picked_time = pick.success ? pick.picked_time : back;
    c.place_start = pick.success ? pick.place_start : back;
    c.placed_time = pick.success ? pick.placed_time : back;
    c.free_time = pick.free_time;
    c.grasp_time = pick.state_time[static_cast<std::size_t>(CycleState::Grasping)];
    c.packed = pick.success;
    picks_.push_back(pick);
    return c;
  }

  const std::vector<CellPick>& picks() const noexcept { return picks_; }                ///< every pick so far
  const cellsim::JudgeStats& judge_stats() const noexcept { return judge_.stats(); }    ///< the physics judge
  const std::vector<std::string>& findings() const noexcept { return book_.findings; }  ///< its findings
  long steps() const noexcept { return steps_; }  ///< loop iterations so far
  int rehomes() const noexcept {
    return rehomes_;
  }  ///< moves back to the start joints (CellArmParams::rehome)
  /// The moves outside a pick that failed (each ended the cycle: the arm moved back to its
  /// start joints and started over with a new box).
  const std::vector<std::string>& faults() const noexcept { return faults_; }

 private:
  enum class Outcome { Done, Late, Failed };

  /// The move back to the start joints (CellArmParams::rehome), through the executor: a
  /// movej to P_start given as the start joints (set_branch_reference()), planned with the
  /// cell's obstacle check of a free-space move (Config::collision_aware: repaired or
  /// refused like any transfer), sampled and judged like any other move. A move that no
  /// repair clears is not made (an arm fault). The executor then starts again from the
  /// measured joints.
  void rehome(bool always = false) {
    const JointVector q_a = robot_->read().q;
    if (!always && (q_home_ - q_a).cwiseAbs().maxCoeff() <= 0.5) return;
    exec_.emplace(ik_, executor_params());
    exec_->set_branch_reference(&q_home_);
    if (p_.cfg.collision_aware) exec_->set_obstacle_check(judge_.planning_check(CycleState::MovingToStart));
    CycleOutputd o;
    o.state = CycleState::MovingToStart;
    o.chain.id = 1;
    o.chain.count = 1;
    o.chain.moves[0].state = CycleState::MovingToStart;
    o.chain.moves[0].kind = MotionKind::Transfer;
    o.chain.moves[0].goal = params_.start_pose;
    o.chain.moves[0].duration = params_.min_move_time;
    o.command.id = 1;
    o.command.type = CommandType::MoveLinear;
    o.command.motion = MotionKind::Transfer;
    o.command.move.start = ik_.chain().forward(q_a);
    o.command.move.end = params_.start_pose;
    o.command.move.duration = params_.min_move_time;
    o.command.chain_id = 1;
    o.command.chain_index = 0;
    bool done = false;
    for (long k = 0; k < 200000 && !done; ++k) {
      ++steps_;
      robot_->advance(t_);
      const JointStated js = robot_->read();
      note(judge_.sample(t_, js.q, CycleState::WaitingForStack), CycleState::WaitingForStack, t_);
      const ExecutorOutputd e = exec_->step(ExecutorInputd{t_, js, gripper_.read()}, o);
      robot_->send(e.command);
      if (e.robot.failed_command == 1) {
        faults_.push_back(std::string("rehome: ") + to_string(e.failure));
        break;
      }
      done = e.robot.completed_command == 1;
      t_ = e.next_time > t_ ? e.next_time : t_ + exec_->params().control_period;
    }
    note(judge_.flush(), CycleState::WaitingForStack, t_);
    ++rehomes_;
    exec_.emplace(ik_, executor_params());
    ex_ = ExecutorOutputd{};
    ex_.robot.tool = ik_.chain().forward(robot_->read().q);
    ex_.robot.completed_command = started_;
    judged_ = started_;
  }

  double grid_lead(long key) const noexcept {
    if (const auto it = lead_cache_.find(key); it != lead_cache_.end()) return it->second;
    double lead = 0;
    try {
      lead = plan_lead(static_cast<double>(key) * 0.005);
    } catch (...) {
      lead = 0;  // a planner refusal: no prediction
    }
    lead_cache_.emplace(key, lead);
    return lead;
  }

  double plan_lead(double u) const {
    // the notch at u at t1 = 10 s, seen at 0 (a lead long enough for any hover move)
    const double T_lead = 10.0;
    NotchObservationd obs;
    obs.position = Eigen::Vector3d(notch_x(), u - speed_ * T_lead, scene_.line.envelope_height);
    obs.time = 0;
    obs.position_std = p_.perception.reported_std;
    ConveyorEstimated conv;
    conv.velocity = Eigen::Vector3d(0, speed_, 0);
    conv.velocity_std = p_.perception.speed_rel_std * speed_;
    InterceptParamsd ip = params_.intercept;
    ip.lead_time = T_lead;
    const InterceptPland plan =
        plan_intercept(obs, conv, 0.0, ik_.chain().forward(q_home_), ip, params_.envelope);
    if (plan.status != InterceptStatus::Ok) return 0;
    const ExecutorParamsd ep = executor_params();
    double T = plan.down_move.duration;
    Posed hover = plan.down_move.start;
    for (int k = 0; k < 2; ++k) {
      hover = plan.down_move.start;
      if (p_.cfg.descent == DescentMode::BeltSynchronised)
        hover.translation() -= plan.belt_speed * T * plan.world_R_A.col(1);
      T = cellsim::executed_descent_time(ik_, ep, q_home_, hover, plan.down_move.end,
                                         plan.down_move.duration);
    }
    TransferParamsd tp = ep.transfer;
    tp.sample_period = ep.control_period;
    tp.use_branch_reference = p_.keep_branch;
    tp.branch_reference = q_home_;
    // the executor's check of the sequence (a blend that meets the cell is dropped: the
    // steps stop at the hover point, which takes longer)
    if (p_.cfg.collision_aware) tp.obstacle_check = judge_.planning_check(CycleState::MovingToHover);
    std::vector<TransferStepd> steps(2);
    steps[0].goal = hover;
    steps[0].duration = plan.hover_move.duration;
    steps[0].timing = ep.timing;
    steps[0].joint_space_first = ep.joint_space_transfers;
    steps[0].blend_radius = ep.blend ? params_.hover_blend_radius : 0.0;
    steps[1].goal = plan.down_move.end;
    steps[1].duration = plan.down_move.duration;
    steps[1].timing = TransferTiming::Duration;
    steps[1].allow_joint_fallback = false;
    const BlendedTransferPland b = plan_blended_transfer(ik_, q_home_, steps, tp);
    return b.ok() ? b.duration : 0.0;
  }

  /// The cell's executor (joint-limit table).
  ExecutorParamsd executor_params() const {
    ExecutorParamsd e = cellsim::executor_params(p_.cfg, cellsim::Timing::Fast);
    return e;
  }

  // ---------------------------------------------------------------------------
  // Composition: the cell's joint-limit table (cell_setup.hpp), with the line's options
  static CycleParamsd cycle_params(const CellArmParams& a) {
    CycleParamsd p = cellsim::cycle_params(a.cfg, cellsim::Timing::Fast);
    // the line, not the arm, decides what a failed pick costs: never Fault on failures
    p.max_consecutive_failures = 1000000;
    p.probe_end = a.probe_end;
    p.grasp_on_closed = a.grasp_on_closed;
    p.intercept.clearance_sigmas = a.clearance_sigmas;
    p.intercept.descent_lead = a.descent_lead;
    return p;
  }

  /// The ceiling camera of the reference cell (docs/cell-model.md: optical centre at
  /// (0.80, 0, 1.0) m), an obstacle of the judge's cell.
  static Posed camera_pose() {
    Posed T = Posed::Identity();
    T.linear() << 0, 1, 0, 1, 0, 0, 0, 0, -1;
    T.translation() << 0.80, 0.0, 1.0;
    return T;
  }

  // ---------------------------------------------------------------------------
  // World of the arm's frame: the true notch of stack_ at y = s(t) − base
  double truth_thickness() const { return scene_.line.envelopes_per_stack * scene_.line.envelope_thickness; }
  double notch_y(double t) const { return stack_.position(t) - area_.arm_position; }
  double notch_x() const {
    return scene_.line.center_x - scene_.line.envelope_width / 2 - scene_.line.l_notch / 2;
  }
  double line_near_x() const { return scene_.line.center_x - scene_.line.envelope_width / 2; }

  /// The judge's world for the pick of stack_: the line of Config::line_stacks stacks with
  /// the target as stack 0 (downstream end), as the cell simulation lays out each pick.
  void begin_pick(double t) {
    note(judge_.flush(), CycleState::WaitingForStack, t);
    const auto& L = scene_.line;
    // notch_y(t) = leading_y + v t − N e + e / 2 (sim/scene.hpp, the notch mid-plane)
    scene_.line.leading_y =
        notch_y(0.0) + L.envelopes_per_stack * L.envelope_thickness - L.envelope_thickness / 2;
    scene_.line.variation_seed = rng_();
    judge_.set_world(scene_, camera_pose(), true_filled_, 0, truth_thickness());
    judge_.new_attempt();
    book_.pending.clear();
    book_.open_pick();
    contact_.set_face(notch_y(t) - L.envelope_thickness / 2, t, speed_);
  }

  /// A new, empty box (the indexing box conveyor of docs/line.md) and a new cycle for it.
  void new_box(double t) {
    cycle_.emplace(params_);
    in_box_ = 0;
    true_filled_ = 0;
    t_ = std::max(t_, t);
    // Idle → MovingToStart → WaitingForStack at P_start
    for (int k = 0; k < 100000 && cycle_->state() != CycleState::WaitingForStack; ++k) {
      step(PerceptionInputd{}, 0.0);
      if (cycle_->state() == CycleState::Fault) break;
    }
    note(judge_.flush(), CycleState::WaitingForStack, t_);
    judge_.set_world(scene_, camera_pose(), 0.0, -1, 0.0);
  }

  PerceptionInputd perceive(double t) {
    std::normal_distribution<double> n(0.0, 1.0);
    const auto& e = p_.perception;
    PerceptionInputd in;
    NotchObservationd obs;
    const double ex = e.notch_std * n(rng_), ey = e.notch_std * n(rng_);
    obs.position = Eigen::Vector3d(notch_x() + ex, notch_y(t) + ey, scene_.line.envelope_height);
    seen_notch_error_ = ey;
    obs.time = t;
    obs.position_std = e.reported_std;
    ConveyorEstimated conv;
    seen_speed_error_ = e.speed_rel_std * n(rng_);
    conv.velocity = Eigen::Vector3d(0, speed_ * (1 + seen_speed_error_), 0);
    conv.velocity_std = e.speed_rel_std * speed_;
    in.notch = obs;
    in.conveyor = conv;
    in.stack_thickness = truth_thickness() + e.thickness_std * n(rng_);
    return in;
  }

  /// Runs one planned pick from @p tp with t_d = @p lead until the arm is back at P_start.
  Outcome run_pick(double tp, double lead, CellPick& pick) {
    t_ = std::max(t_, tp);
    const PerceptionInputd seen = perceive(t_);
    pick.notch_error = seen_notch_error_;
    pick.speed_error = seen_speed_error_;
    t_state_ = t_;
    bool offered = false;
    Outcome outcome = Outcome::Failed;
    pick.success = false;
    pick.failure.clear();
    for (long guard = 0; guard < 2000000 && fault_.empty(); ++guard) {
      const CycleState before = cycle_->state();
      const CycleOutputd out = step(offered ? PerceptionInputd{} : seen, offered ? 0.0 : lead, &pick);
      if (!offered) {
        offered = true;
        if (out.event != CycleEvent::Planned) {
          pick.failure = std::string("no plan: ") + to_string(out.event) + ", " + to_string(out.intercept);
          pick.plan_time = pick.touchdown_time = t_;
          t_ += 0.2;  // the cell's retry interval: the arm waits a little before the next offer
          return Outcome::Failed;
        }
        pick.plan_time = t_;
        pick.touchdown_time = cycle_->intercept_plan().t1;
      }
      if (out.event == CycleEvent::Late) outcome = Outcome::Late;
      if (out.event == CycleEvent::StackPlaced) {
        pick.placed_time = t_;
        true_filled_ += cycle_->box_fill().packed_length(truth_thickness());
        note(judge_.flush(), before, t_);
        judge_.set_world(scene_, camera_pose(), true_filled_, 0, truth_thickness());
      }
      if (out.event == CycleEvent::PickFailed || out.event == CycleEvent::NoContact) {
        if (pick.failure.empty()) pick.failure = to_string(out.event);
      }
      if (before != out.state) {
        if (before == CycleState::Lifting) pick.picked_time = t_;
        if (out.state == CycleState::MovingToPlace) pick.place_start = t_;
        if (out.state == CycleState::WaitingForStack || out.state == CycleState::Finished ||
            out.state == CycleState::Fault) {
          if (out.state == CycleState::Fault && pick.failure.empty()) pick.failure = "cycle fault";
          break;
        }
      }
    }
    if (!fault_.empty() && pick.failure.empty()) pick.failure = fault_;
    if (outcome == Outcome::Late) return Outcome::Late;
    if (pick.failure.empty() && !book_.verdict.empty()) pick.failure = book_.verdict;
    pick.success = pick.failure.empty() && pick.placed_time > 0;
    if (!pick.success && pick.failure.empty()) pick.failure = "not placed";
    return pick.success ? Outcome::Done : Outcome::Failed;
  }

  /// One iteration of the cell's loop (cell_run.hpp): read, judge, cycle, executor, send,
  /// then the time steps to the executor's next sample or event.
  CycleOutputd step(const PerceptionInputd& perception, double lead, CellPick* pick = nullptr) {
    ++steps_;
    robot_->advance(t_);
    gripper_.advance(t_);
    const JointStated js = robot_->read();
    const Eigen::Vector3d tcp = ik_.chain().forward(js.q).translation();
    note(judge_.sample(t_, js.q, state_), state_, t_);
    RobotStated robot = ex_.robot;
    if (robot.completed_command != 0 && robot.completed_command == started_ && judged_ != started_) {
      judged_ = started_;
      note(judge_.flush(), state_, t_);
      std::string failure = pick ? judge(state_, tcp, *pick) : std::string();
      if (failure.empty() && p_.cfg.physics_verdict && traits(state_).in_pick && !book_.pending.empty())
        failure = book_.pending;
      book_.pending.clear();
      if (!failure.empty() && traits(state_).in_pick) {
        robot.failed_command = started_;
        if (pick && pick->failure.empty()) pick->failure = failure;
      }
    }
    if (ex_.failure != ExecutionFailure::None && ex_.robot.failed_command == started_ &&
        judged_ != started_) {
      judged_ = started_;
      std::string why = std::string("motion: ") + to_string(ex_.failure) + " in state " + to_string(state_);
      if (ex_.failure == ExecutionFailure::Collision && !exec_->leg_plans().empty())
        why += " (" + exec_->leg_plans().back().clearance.closest_pair + ", no repair clears it)";
      if (!traits(state_).in_pick) fault_ = why;  // the cycle cannot recover outside a pick
      if (pick && pick->failure.empty()) pick->failure = why;
    }
    robot.gripper_closed = gripper_.read().closed;
    robot.probe_deformation = contact_.deformation(t_, tcp);
    CycleInputd in{t_, perception, robot};
    in.lead_time = lead;
    in.descent_time = sync_.duration;
    CycleOutputd out = cycle_->step(in);
    if (out.state != state_) {
      if (pick) pick->state_time[static_cast<std::size_t>(state_)] += t_ - t_state_;
      if (out.state == CycleState::Lifting) closed_at_lift_ = gripper_.read().closed;
      state_ = out.state;
      t_state_ = t_;
    }
    const bool new_command = out.command.id != started_;
    if (new_command && out.command.gripper == GripperAction::Close) {
      std::uniform_real_distribution<double> u(p_.cfg.gripper_close_min, p_.cfg.gripper_close_max);
      gripper_.close_time = u(rng_);
    }
    cellsim::prepare_command(p_.cfg, out, cycle_->intercept_plan(), judge_, *exec_, new_command, ik_, js.q,
                             sync_);
    if (new_command) {
      // P_start and the hover poses as joints of the start configuration's branch
      bool home = false;
      for (int k = 0; k < out.chain.count; ++k) {
        const CycleState st = out.chain.moves[static_cast<std::size_t>(k)].state;
        home = home || st == CycleState::MovingToStart || st == CycleState::MovingToHover;
      }
      exec_->set_branch_reference(p_.keep_branch && home ? &q_home_ : nullptr);
    }
    const std::uint32_t prev_completed = ex_.robot.completed_command, prev_failed = ex_.robot.failed_command;
    ex_ = exec_->step(ExecutorInputd{t_, js, gripper_.read()}, out);
    robot_->send(ex_.command);
    gripper_.command(ex_.gripper);
    if (new_command) started_ = out.command.id;
    double t_next = ex_.next_time;
    if (!(t_next > t_) && !new_command && ex_.robot.completed_command == prev_completed &&
        ex_.robot.failed_command == prev_failed)
      t_next = t_ + exec_->params().control_period;
    t_ = std::max(t_, t_next);
    return out;
  }

  /// The geometric judge (cellsim::judge_pick_geometry(), as the cell's) of the command of
  /// @p st that just completed, from the true notch.
  std::string judge(CycleState st, const Eigen::Vector3d& tcp, CellPick& pick) {
    cellsim::PickMeasures m;
    m.deformation = pick.deformation;
    const std::string f =
        cellsim::judge_pick_geometry(p_.cfg, scene_.line, st, tcp, notch_y(t_), closed_at_lift_, m);
    pick.deformation = m.deformation;
    return f;
  }

  /// Books a physics judge finding (cellsim::FindingBook, as the cell's).
  void note(const std::string& finding, CycleState st, double t) {
    book_.note(finding, st, t, p_.cfg.physics_verdict, "arm " + std::to_string(index_) + ", ");
  }

  CellArmParams p_;
  WorkArea area_;
  double speed_;
  int index_;
  std::mt19937_64 rng_;
  UrInverseKinematics<double> ik_;
  CycleParamsd params_;
  std::optional<MotionExecutord> exec_;
  cellsim::PhysicsJudge judge_;
  CellScene scene_;
  std::optional<SimulatedRobotd> robot_;
  SimulatedGripperd gripper_;
  SimulatedNotchContactd contact_;
  std::optional<PickCycled> cycle_;
  ExecutorOutputd ex_;
  BeltStack stack_;
  CycleState state_ = CycleState::Idle;
  std::uint32_t started_ = 0, judged_ = 0;
  double t_ = 0, t_state_ = 0, free_ = 0, true_filled_ = 0;
  double seen_notch_error_ = 0, seen_speed_error_ = 0;
  int in_box_ = 0;
  bool closed_at_lift_ = false;
  std::string fault_;
  cellsim::FindingBook
      book_;  // the judge's findings (at most 200 listed), the command's first, the pick's verdict
  std::vector<std::string> faults_;
  std::vector<CellPick> picks_;
  long steps_ = 0;
  int rehomes_ = 0;
  JointVector q_home_ = JointVector::Zero();
  cellsim::DescentSync sync_;
  mutable std::map<long, double> lead_cache_;  // planned_lead() per 5 mm of u
};

}  // namespace linesim
