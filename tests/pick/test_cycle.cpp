// The pick-and-place cycle (thesis Algorithm 1, steps 1-17) driven by a small
// simulated integrator: moves finish in their planned time, servo twists move the tool
// by their displacement, the belt carries a fresh notch into view.
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <stackpick/execution/simulated.hpp>
#include <stackpick/pick/cycle.hpp>

#include "catch.hpp"

using namespace stackpick;
using Catch::Matchers::StartsWith;

namespace {

struct Sim {
  explicit Sim(const CycleParamsd& p = {}) : cycle(p) {
    in.robot.tool = Posed::Identity();
    in.robot.tool.translation() = Eigen::Vector3d(0.3, 0.2, 0.6);
  }

  PickCycled cycle;
  CycleInputd in;
  std::uint32_t last = 0;
  double belt = 0.019;
  double thickness = 0.155;
  bool perceive = true;
  std::optional<CycleState> fail_in;      // report the command issued in this state as failed
  int fail_times = 1;                     // how many times to do so
  double hover_delay = 0.0;               // extra time the integrator needs for the hover move
  std::optional<CycleState> withhold_in;  // report failure (not completion) once in this non-pick state
  double close_time = -1;  // s the gripper takes to report closed (< 0: no signal, always true)
  double close_started = 0;
  std::vector<CycleState> states;
  std::vector<CycleEvent> events;
  std::vector<CycleCommandd> commands;
  std::vector<double> notch_obs_time;

  void perceive_now() {
    in.perception = PerceptionInputd{};
    if (!perceive) return;
    NotchObservationd n;
    n.position = Eigen::Vector3d(0.672, -0.25, 0.105);  // a fresh notch entering the view
    n.time = in.time;
    n.position_std = 0.002;
    ConveyorEstimated c;
    c.velocity = Eigen::Vector3d(0, belt, 0);
    c.velocity_std = 0.0002;
    in.perception.notch = n;
    in.perception.conveyor = c;
    in.perception.stack_thickness = thickness;
  }

  CycleOutputd step() {
    perceive_now();
    in.robot.gripper_closed = close_time < 0 || in.time - close_started >= close_time - 1e-9;
    const CycleOutputd out = cycle.step(in);
    if (states.empty() || states.back() != out.state) states.push_back(out.state);
    if (out.event != CycleEvent::None) events.push_back(out.event);
    const CycleCommandd& c = out.command;
    if (c.id != last) {
      last = c.id;
      commands.push_back(c);
      execute(out.state, c);
    } else if (c.type == CommandType::Wait) {
      in.time = std::max(in.time, c.wait_until);  // the machine checks time >= wait_until
    } else if (c.type == CommandType::None) {
      in.time += 0.05;
    }
    return out;
  }

  void execute(CycleState state, const CycleCommandd& c) {
    if (c.gripper == GripperAction::Close) close_started = in.time;
    bool fail = false;
    if (fail_in && *fail_in == state && fail_times > 0) {
      fail = true;
      --fail_times;
    }
    if (withhold_in && *withhold_in == state) {
      withhold_in.reset();
      in.robot.failed_command = c.id;  // ignored outside the pick: the machine must not advance
      return;
    }
    switch (c.type) {
      case CommandType::MoveLinear:
        in.time += c.move.duration + (state == CycleState::MovingToHover ? hover_delay : 0.0);
        in.robot.tool = c.move.end;
        break;
      case CommandType::ServoTwist:
        in.time += c.servo.duration;
        in.robot.tool.translation() += c.servo.base_displacement();
        break;
      case CommandType::Gripper: in.time += 0.3; break;
      case CommandType::Wait: return;  // finishes by time alone
      default: return;
    }
    if (fail)
      in.robot.failed_command = c.id;
    else
      in.robot.completed_command = c.id;
  }

  void run(int max_steps = 20000) {
    for (int i = 0; i < max_steps; ++i) {
      const CycleState s = cycle.state();
      if (s == CycleState::Finished || s == CycleState::Fault) return;
      step();
    }
  }

  int count(CycleEvent e) const {
    int n = 0;
    for (CycleEvent x : events) n += x == e;
    return n;
  }
};

}  // namespace

TEST_CASE("a full run fills the box with five stacks", "[pick][cycle]") {
  Sim sim;
  sim.run();
  CHECK(sim.cycle.state() == CycleState::Finished);
  CHECK(sim.cycle.stacks_placed() == 5);
  CHECK_THAT(sim.cycle.filled_length(), WithinAbs(0.568, 1e-9));
  CHECK(sim.cycle.failures() == 0);
  CHECK(sim.count(CycleEvent::StackPlaced) == 5);
  CHECK(sim.count(CycleEvent::Planned) == 5);
  CHECK(sim.count(CycleEvent::BoxFull) == 1);
  CHECK(sim.commands.back().type == CommandType::Finished);
  // Steps 1-17 in order for the first stack.
  const std::vector<CycleState> first = {
      CycleState::MovingToStart,    CycleState::WaitingForStack, CycleState::MovingToHover,
      CycleState::WaitingToDescend, CycleState::Descending,      CycleState::Probing,
      CycleState::Slicing,          CycleState::MovingDown,      CycleState::SlidingNotch,
      CycleState::Grasping,         CycleState::Lifting,         CycleState::MovingToPrePlace,
      CycleState::MovingToPlace,    CycleState::Releasing,       CycleState::ZigzagRetract,
      CycleState::LeavingBox,       CycleState::MovingToStart,   CycleState::WaitingForStack};
  REQUIRE(sim.states.size() > first.size());
  for (std::size_t i = 0; i < first.size(); ++i) {
    INFO("state " << i << ": " << to_string(sim.states[i]));
    CHECK(sim.states[i] == first[i]);
  }
}

TEST_CASE("commands carry the plan: gripper actions, servo phases, place poses", "[pick][cycle]") {
  Sim sim;
  sim.run();
  int hover = 0, grasp = 0, release = 0, places = 0, zigzag_legs = 0;
  BoxFilld fill;
  for (std::size_t i = 0; i < sim.commands.size(); ++i) {
    const CycleCommandd& c = sim.commands[i];
    if (c.type == CommandType::MoveLinear && c.gripper == GripperAction::Open) ++hover;
    if (c.type == CommandType::ServoTwist && c.gripper == GripperAction::Close) {
      ++grasp;
      CHECK_THAT(c.servo.duration, WithinAbs(2.0, 1e-12));  // step 13's ~2 s
      CHECK_THAT(c.servo.base_twist().linear().y(), WithinAbs(0.019, 1e-12));
    }
    if (c.type == CommandType::Gripper && c.gripper == GripperAction::Open) ++release;
    if (c.type == CommandType::ServoTwist && std::abs(c.servo.twist.linear().z() - 0.01) < 1e-15 &&
        std::abs(std::abs(c.servo.twist.linear().x()) - 0.05) < 1e-15)
      ++zigzag_legs;
    // The move into the box ends at the place pose of the current filled length.
    if (c.type == CommandType::MoveLinear && i + 1 < sim.commands.size() &&
        sim.commands[i + 1].type == CommandType::Gripper && c.gripper == GripperAction::None) {
      const PlacePosesd expect = fill.next_place();
      CHECK(c.move.end.isApprox(expect.place, 1e-12));
      CHECK(c.move.start.isApprox(expect.pre_place, 1e-12));
      CHECK_THAT(c.move.duration, WithinAbs(c.move.distance() / 0.05, 1e-12));
      fill.add(0.155);
      ++places;
    }
  }
  CHECK(hover == 5);
  CHECK(grasp == 5);
  CHECK(release == 5);
  CHECK(places == 5);
  CHECK(zigzag_legs == 5 * zigzag_leg_count(ZigzagParamsd{}));
}

TEST_CASE("the jaw touches down behind the notch at t1", "[pick][cycle]") {
  Sim sim;
  for (int i = 0; i < 200 && sim.cycle.state() != CycleState::Probing; ++i) sim.step();
  REQUIRE(sim.cycle.state() == CycleState::Probing);
  const InterceptPland& plan = sim.cycle.intercept_plan();
  // The probe was issued when the down move ended: the wait and the 2 s descent end at t1.
  const CycleCommandd& probe = sim.commands.back();
  const CycleCommandd& down = sim.commands[sim.commands.size() - 2];
  CHECK_THAT(probe.issued_at, WithinAbs(plan.t1, 1e-9));
  CHECK_THAT(down.issued_at, WithinAbs(plan.down_start, 1e-9));
  // The notch observed at planning time, carried by the belt to t1: the gripping face is
  // standoff behind it, 0.02 m below its top edge.
  const double notch_y = -0.25 + 0.019 * (plan.t1 - plan.now);
  CHECK_THAT(down.move.end.translation().y(), WithinAbs(notch_y - plan.standoff, 1e-9));
  CHECK_THAT(down.move.end.translation().z(), WithinAbs(0.085, 1e-12));
  CHECK(probe.servo.base_T_frame.isApprox(down.move.end));
}

TEST_CASE("the wait before the descent ends by time only", "[pick][cycle]") {
  Sim sim;
  for (int i = 0; i < 50 && sim.cycle.state() != CycleState::WaitingToDescend; ++i) sim.step();
  REQUIRE(sim.cycle.state() == CycleState::WaitingToDescend);
  const CycleCommandd wait = sim.cycle.command();
  REQUIRE(wait.type == CommandType::Wait);
  CHECK_THAT(wait.wait_until, WithinAbs(sim.cycle.intercept_plan().down_start, 1e-12));
  CycleInputd in = sim.in;
  in.robot.completed_command = wait.id;  // an over-eager acknowledgement
  in.time = wait.wait_until - 0.01;
  CHECK(sim.cycle.step(in).state == CycleState::WaitingToDescend);
  in.time = wait.wait_until;
  const CycleOutputd out = sim.cycle.step(in);
  CHECK(out.state == CycleState::Descending);
  CHECK(out.command.type == CommandType::MoveLinear);
  CHECK(out.command.move.end.isApprox(sim.cycle.intercept_plan().down_move.end));
}

TEST_CASE("waiting: no stack, a still belt, a stack too thick", "[pick][cycle]") {
  Sim sim;
  sim.perceive = false;
  for (int i = 0; i < 10; ++i) sim.step();
  CHECK(sim.cycle.state() == CycleState::WaitingForStack);
  CHECK(sim.count(CycleEvent::NoStack) > 0);

  Sim still;
  still.belt = 0.0005;
  for (int i = 0; i < 10; ++i) still.step();
  CHECK(still.cycle.state() == CycleState::WaitingForStack);
  const CycleOutputd out = still.step();
  CHECK(out.event == CycleEvent::InterceptRefused);
  CHECK(out.intercept == InterceptStatus::BeltStopped);
  CHECK(out.command.type == CommandType::None);

  Sim thick;
  thick.thickness = 0.8;  // 0.586 m packed > 0.568 m box
  for (int i = 0; i < 10; ++i) thick.step();
  CHECK(thick.cycle.state() == CycleState::WaitingForStack);
  CHECK(thick.count(CycleEvent::StackTooThick) > 0);
  CHECK(thick.cycle.filled_length() == 0.0);
}

TEST_CASE("an intercept that cannot make it is refused and re-planned", "[pick][cycle]") {
  CycleParamsd p;
  p.intercept.lead_time = 2.5;  // the hover move alone takes longer from P_start
  Sim sim(p);
  for (int i = 0; i < 20; ++i) sim.step();
  CHECK(sim.cycle.state() == CycleState::WaitingForStack);
  CHECK(sim.count(CycleEvent::InterceptRefused) > 0);
  CHECK(sim.cycle.intercept_plan().status == InterceptStatus::TooLate);
}

TEST_CASE("a hover move that ends late abandons the attempt without counting a failure", "[pick][cycle]") {
  Sim sim;
  sim.hover_delay = 10.0;
  for (int i = 0; i < 30 && sim.count(CycleEvent::Late) == 0; ++i) sim.step();
  REQUIRE(sim.count(CycleEvent::Late) == 1);
  CHECK(sim.cycle.state() == CycleState::MovingToStart);
  CHECK(sim.cycle.failures() == 0);
  sim.hover_delay = 0.0;
  sim.run();
  CHECK(sim.cycle.stacks_placed() == 5);
}

TEST_CASE("a failed pick is retried and leaves the filled length alone", "[pick][cycle]") {
  for (CycleState where :
       {CycleState::MovingToHover, CycleState::Descending, CycleState::Probing, CycleState::Slicing,
        CycleState::MovingDown, CycleState::SlidingNotch, CycleState::Grasping, CycleState::Lifting,
        CycleState::MovingToPrePlace, CycleState::MovingToPlace}) {
    INFO("failure in " << to_string(where));
    Sim sim;
    sim.fail_in = where;
    for (int i = 0; i < 400 && sim.count(CycleEvent::PickFailed) == 0; ++i) sim.step();
    REQUIRE(sim.count(CycleEvent::PickFailed) == 1);
    CHECK(sim.cycle.state() == CycleState::RecoveringOpen);
    CHECK(sim.commands.back().type == CommandType::Gripper);
    CHECK(sim.commands.back().gripper == GripperAction::Open);
    CHECK(sim.cycle.filled_length() == 0.0);
    sim.step();
    CHECK(sim.cycle.state() == CycleState::RecoveringLift);
    CHECK_THAT(
        sim.commands.back().move.end.translation().z() - sim.commands.back().move.start.translation().z(),
        WithinAbs(0.20, 1e-12));
    sim.step();
    CHECK(sim.cycle.state() == CycleState::MovingToStart);
    sim.run();
    CHECK(sim.cycle.state() == CycleState::Finished);
    CHECK(sim.cycle.stacks_placed() == 5);  // the failed stack was re-run, as in the thesis
    CHECK(sim.cycle.failures() == 1);
    CHECK(sim.count(CycleEvent::Planned) == 6);
  }
}

TEST_CASE("the grasp lasts until the gripper reports closed, the jaw following the belt", "[pick][cycle]") {
  // thesis chapter 5: the gripper needs 1-2 s; here 3.5 s, longer than t_grasp = 2 s
  Sim sim;
  sim.close_time = 3.5;
  for (int i = 0; i < 2000 && sim.cycle.state() != CycleState::Lifting; ++i) sim.step();
  REQUIRE(sim.cycle.state() == CycleState::Lifting);
  double grasp_time = 0;
  int grasp_commands = 0;
  const CycleParamsd p;
  for (const auto& c : sim.commands)
    if (c.type == CommandType::ServoTwist && c.servo.twist.linear().norm() > 0 &&
        std::abs(c.servo.base_twist().linear().y() - sim.belt) < 1e-12 &&
        std::abs(c.servo.base_twist().linear().x()) < 1e-12 &&
        std::abs(c.servo.base_twist().linear().z()) < 1e-12) {
      grasp_time += c.servo.duration;
      ++grasp_commands;
    }
  // t_grasp, then 50 ms steps at the belt's velocity until closed
  CHECK_THAT(grasp_time, WithinAbs(3.5, p.grasp_hold_step + 1e-9));
  CHECK(grasp_commands ==
        1 + static_cast<int>(std::ceil((3.5 - p.servo.grasp_time) / p.grasp_hold_step - 1e-9)));
  CHECK(sim.count(CycleEvent::PickFailed) == 0);
  sim.run();
  CHECK(sim.cycle.state() == CycleState::Finished);
  CHECK(sim.cycle.stacks_placed() == 5);
}

TEST_CASE("a gripper that never reports closed is a failed pick, nothing lifted", "[pick][cycle]") {
  Sim sim;
  sim.close_time = 1e9;
  for (int i = 0; i < 4000 && sim.count(CycleEvent::PickFailed) == 0; ++i) sim.step();
  REQUIRE(sim.count(CycleEvent::PickFailed) == 1);
  CHECK(sim.cycle.state() == CycleState::RecoveringOpen);
  CHECK(std::find(sim.states.begin(), sim.states.end(), CycleState::Lifting) == sim.states.end());
  CHECK(sim.cycle.filled_length() == 0.0);
  CHECK(sim.cycle.failures() == 1);
}

TEST_CASE("an empty perception window after a pick is no stack, never the last notch", "[pick][cycle]") {
  Sim sim;
  for (int i = 0; i < 4000 && sim.count(CycleEvent::StackPlaced) == 0; ++i) sim.step();
  REQUIRE(sim.count(CycleEvent::StackPlaced) == 1);
  sim.perceive = false;  // the next line never comes into view
  for (int i = 0; i < 400; ++i) sim.step();
  CHECK(sim.cycle.state() == CycleState::WaitingForStack);
  CHECK(sim.count(CycleEvent::Planned) == 1);
  CHECK(sim.count(CycleEvent::NoStack) > 100);
  CHECK(sim.commands.back().type == CommandType::None);
}

TEST_CASE("too many failures in a row is a fault", "[pick][cycle]") {
  Sim sim;
  sim.fail_in = CycleState::Probing;
  sim.fail_times = 100;
  sim.run();
  CHECK(sim.cycle.state() == CycleState::Fault);
  CHECK(sim.cycle.failures() == 3);
  CHECK(sim.count(CycleEvent::RetriesExhausted) == 1);
  CHECK(sim.commands.back().type == CommandType::Fault);
  CHECK(sim.cycle.filled_length() == 0.0);
  // It stays there.
  const CycleOutputd out = sim.step();
  CHECK(out.state == CycleState::Fault);
}

TEST_CASE("a failure report outside the pick does not stop a placed stack", "[pick][cycle]") {
  Sim sim;
  sim.withhold_in = CycleState::ZigzagRetract;
  for (int i = 0; i < 400 && sim.cycle.state() != CycleState::ZigzagRetract; ++i) sim.step();
  REQUIRE(sim.cycle.state() == CycleState::ZigzagRetract);
  CHECK(sim.cycle.stacks_placed() == 1);
  const std::uint32_t id = sim.cycle.command().id;
  sim.step();  // the failure report is ignored: same command, same state
  CHECK(sim.cycle.state() == CycleState::ZigzagRetract);
  CHECK(sim.cycle.command().id == id);
  CHECK(sim.cycle.failures() == 0);
  sim.in.robot.completed_command = id;
  sim.run();
  CHECK(sim.cycle.stacks_placed() == 5);
}

TEST_CASE("invalid input is ignored, not thrown", "[pick][cycle][errors]") {
  Sim sim;
  for (int i = 0; i < 5; ++i) sim.step();
  const CycleState before = sim.cycle.state();
  const std::uint32_t id = sim.cycle.command().id;
  CycleInputd bad = sim.in;
  bad.time = std::numeric_limits<double>::quiet_NaN();
  CycleOutputd out = sim.cycle.step(bad);
  CHECK(out.event == CycleEvent::InvalidInput);
  CHECK(out.state == before);
  CHECK(out.command.id == id);
  bad = sim.in;
  bad.robot.tool.translation().x() = std::numeric_limits<double>::infinity();
  out = sim.cycle.step(bad);
  CHECK(out.event == CycleEvent::InvalidInput);
  // A non-finite notch is a refused plan, not a crash.
  CycleInputd nan_notch = sim.in;
  nan_notch.perception.notch->position.y() = std::numeric_limits<double>::quiet_NaN();
  PickCycled fresh;
  CycleInputd start = sim.in;
  fresh.step(start);
  start.robot.completed_command = fresh.command().id;
  fresh.step(start);
  REQUIRE(fresh.state() == CycleState::WaitingForStack);
  nan_notch.robot.completed_command = fresh.command().id;
  out = fresh.step(nan_notch);
  CHECK(out.event == CycleEvent::InterceptRefused);
  CHECK(out.intercept == InterceptStatus::InvalidInput);
}

TEST_CASE("time going backwards and a stack thickness that is not a length are refused by name",
          "[pick][cycle][errors]") {
  Sim sim;
  for (int i = 0; i < 5; ++i) sim.step();
  CHECK(sim.cycle.step(sim.in).input_fault == CycleInputFault::None);  // accepted at sim.in.time
  const CycleState before = sim.cycle.state();
  CycleInputd back = sim.in;
  back.time -= 0.5;
  CycleOutputd out = sim.cycle.step(back);
  CHECK(out.event == CycleEvent::InvalidInput);
  CHECK(out.input_fault == CycleInputFault::TimeBackwards);
  CHECK(out.state == before);
  CHECK(std::string(to_string(out.input_fault)) == "time must not go backwards");
  CycleInputd same = sim.in;  // the same time again is in order
  CHECK(sim.cycle.step(same).input_fault == CycleInputFault::None);
  CycleInputd nan_time = sim.in;
  nan_time.time = std::numeric_limits<double>::quiet_NaN();
  CHECK(sim.cycle.step(nan_time).input_fault == CycleInputFault::Time);

  for (const double thickness :
       {std::numeric_limits<double>::quiet_NaN(), 0.0, -0.1, std::numeric_limits<double>::infinity()}) {
    CAPTURE(thickness);
    PickCycled fresh;
    CycleInputd in = sim.in;
    fresh.step(in);
    in.robot.completed_command = fresh.command().id;
    fresh.step(in);
    REQUIRE(fresh.state() == CycleState::WaitingForStack);
    in.perception.stack_thickness = thickness;
    out = fresh.step(in);
    CHECK(out.event == CycleEvent::InvalidInput);  // not "stack too thick"
    CHECK(out.input_fault == CycleInputFault::StackThickness);
    CHECK(std::string(to_string(out.input_fault)) == "perception.stack_thickness must be finite and > 0");
    CHECK(out.state == CycleState::WaitingForStack);
    in.perception.stack_thickness = 0.155;  // a real stack is planned on the next input
    CHECK(fresh.step(in).event == CycleEvent::Planned);
  }
}

TEST_CASE("cycle parameters are checked by name", "[pick][cycle][errors]") {
  CycleParamsd p;
  p.lift_height = 0;
  CHECK_THROWS_WITH(PickCycled(p), StartsWith("lift_height:"));
  p = {};
  p.max_consecutive_failures = 0;
  CHECK_THROWS_WITH(PickCycled(p), StartsWith("max_consecutive_failures:"));
  p = {};
  p.start_pose.linear()(0, 1) = 0.5;
  CHECK_THROWS_WITH(PickCycled(p), StartsWith("start_pose:"));
  p = {};
  p.servo.slice_time = 0;
  CHECK_THROWS_WITH(PickCycled(p), StartsWith("servo.slice_time:"));
  p = {};
  p.box.height = -1;
  CHECK_THROWS_WITH(PickCycled(p), StartsWith("box.height:"));
  p = {};
  p.place.grasp_depth = 0.2;
  CHECK_THROWS_WITH(PickCycled(p), StartsWith("place.grasp_depth:"));
  p = {};
  p.zigzag.amplitude = 0;
  CHECK_THROWS_WITH(PickCycled(p), StartsWith("zigzag.amplitude:"));
  p = {};
  p.move_speed = -1;
  CHECK_THROWS_WITH(PickCycled(p), StartsWith("move_speed:"));
}

TEST_CASE("the cycle runs in single precision too", "[pick][cycle]") {
  PickCycle<float> cycle;
  CycleInput<float> in;
  in.robot.tool = CycleParams<float>::default_start_pose();
  std::uint32_t last = 0;
  for (int i = 0; i < 20000 && cycle.state() != CycleState::Finished; ++i) {
    NotchObservation<float> n;
    n.position = Eigen::Vector3f(0.672f, -0.25f, 0.105f);
    n.time = in.time;
    n.position_std = 0.002f;
    ConveyorEstimate<float> c;
    c.velocity = Eigen::Vector3f(0, 0.019f, 0);
    in.perception.notch = n;
    in.perception.conveyor = c;
    in.perception.stack_thickness = 0.155f;
    const CycleOutput<float> out = cycle.step(in);
    if (out.command.id == last) {
      in.time += 0.05f;
      continue;
    }
    last = out.command.id;
    const CycleCommand<float>& cmd = out.command;
    if (cmd.type == CommandType::MoveLinear) {
      in.time += cmd.move.duration;
      in.robot.tool = cmd.move.end;
    } else if (cmd.type == CommandType::ServoTwist) {
      in.time += cmd.servo.duration;
      in.robot.tool.translation() += cmd.servo.base_displacement();
    }
    if (cmd.type != CommandType::Wait) in.robot.completed_command = cmd.id;
  }
  CHECK(cycle.state() == CycleState::Finished);
  CHECK(cycle.stacks_placed() == 5);
  CHECK_THAT(double(cycle.filled_length()), WithinAbs(0.568, 1e-5));
}

namespace {

/// Runs @p sim until the probe starts, then steps the probe at 2 ms with the tool moving
/// at the probe twist and the deformation measured against a rear face @p face_offset
/// (m) further along the belt than the intercept planned it. Returns the probe's
/// duration (s) and the state after it.
struct ProbeRun {
  double duration = 0;
  double deformation_at_end = 0;
  CycleState after = CycleState::Idle;
  CycleEvent event = CycleEvent::None;
};
ProbeRun run_probe(Sim& sim, double face_offset, bool contact = true) {
  for (int i = 0; i < 1000 && sim.cycle.state() != CycleState::Probing; ++i) sim.step();
  REQUIRE(sim.cycle.state() == CycleState::Probing);
  // the command was issued but not executed by Sim::execute: undo the servo's one-shot move
  const CycleCommandd probe = sim.commands.back();
  REQUIRE(probe.type == CommandType::ServoTwist);
  const double t0 = probe.issued_at;
  sim.in.time = t0;
  sim.in.robot.tool.translation() -= probe.servo.base_displacement();
  sim.in.robot.completed_command = probe.id - 1;
  const Eigen::Vector3d tcp0 = sim.in.robot.tool.translation();
  const InterceptPland& plan = sim.cycle.intercept_plan();
  // the true rear face: the standoff ahead of the touchdown point, moving with the belt
  SimulatedNotchContactd contact_sensor;
  const Eigen::Vector3d along = plan.world_R_A.col(1);
  if (contact)
    contact_sensor.set_face(along.dot(tcp0) + plan.standoff + face_offset, t0, plan.belt_speed, along);
  const Eigen::Vector3d v = probe.servo.base_twist().linear();
  ProbeRun r;
  for (int k = 1; k < 100000; ++k) {
    const double t = t0 + 0.002 * k;
    sim.in.time = t;
    sim.in.robot.tool.translation() = tcp0 + v * (t - t0);
    if (t >= t0 + probe.servo.duration - 1e-9) sim.in.robot.completed_command = probe.id;
    sim.in.robot.probe_deformation = contact_sensor.deformation(t, sim.in.robot.tool.translation());
    sim.perceive_now();
    const CycleOutputd out = sim.cycle.step(sim.in);
    if (out.state != CycleState::Probing) {
      r.duration = t - t0;
      r.deformation_at_end = std::isnan(sim.in.robot.probe_deformation) ? 0 : sim.in.robot.probe_deformation;
      r.after = out.state;
      r.event = out.event;
      sim.last = out.command.id;
      return r;
    }
  }
  return r;
}

}  // namespace

TEST_CASE("the probe ends when the measured deformation reaches d_def", "[pick][cycle][probe]") {
  CycleParamsd p;
  p.probe_end = ProbeEnd::OnDeformation;
  const double d_def = p.servo.deformation, dv = p.servo.probe_extra_speed;
  for (double offset : {0.0, 0.001, -0.001, 0.003}) {
    Sim sim(p);
    const ProbeRun r = run_probe(sim, offset);
    INFO("rear face " << 1e3 * offset << " mm further than planned");
    CHECK(r.after == CycleState::Slicing);
    // closed-form: (true standoff + d_def) / Δv_probe, to one 2 ms step
    const double standoff = sim.cycle.intercept_plan().standoff + offset;
    CHECK_THAT(r.duration, WithinAbs((standoff + d_def) / dv, 0.0021));
    CHECK(r.deformation_at_end >= d_def);
    CHECK(r.deformation_at_end < d_def + dv * 0.0021);
  }
}

TEST_CASE("the fixed probe lasts (standoff + d_def) / dv wherever the face is", "[pick][cycle][probe]") {
  CycleParamsd p;  // ProbeEnd::Fixed
  Sim sim(p);
  const ProbeRun r = run_probe(sim, 0.003);
  CHECK(r.after == CycleState::Slicing);
  const double planned =
      (sim.cycle.intercept_plan().standoff + p.servo.deformation) / p.servo.probe_extra_speed;
  CHECK_THAT(r.duration, WithinAbs(planned, 0.0021));
}

TEST_CASE("a probe without contact ends on its guard time as a failed pick", "[pick][cycle][probe]") {
  CycleParamsd p;
  p.probe_end = ProbeEnd::OnDeformation;
  p.probe_guard_time = 1.5;
  Sim sim(p);
  const ProbeRun r = run_probe(sim, 0.0, false);
  CHECK(r.event == CycleEvent::NoContact);
  CHECK(r.after == CycleState::RecoveringOpen);
  CHECK_THAT(r.duration, WithinAbs(1.5, 0.0021));
  CHECK(sim.cycle.failures() == 1);
  CHECK(std::string(to_string(CycleEvent::NoContact)) == "no contact");
  CHECK(std::string(to_string(ProbeEnd::OnDeformation)) == "on_deformation");
  p.probe_guard_time = 0;
  CHECK_THROWS_WITH(PickCycled(p), StartsWith("probe_guard_time"));
}

TEST_CASE("a plan's lead time can be given with the input", "[pick][cycle]") {
  Sim sim;
  for (int i = 0; i < 100 && sim.cycle.state() != CycleState::WaitingForStack; ++i) sim.step();
  REQUIRE(sim.cycle.state() == CycleState::WaitingForStack);
  sim.in.lead_time = 7.5;
  const double t = sim.in.time;
  sim.step();
  REQUIRE(sim.cycle.state() != CycleState::WaitingForStack);
  CHECK_THAT(sim.cycle.intercept_plan().t1, WithinAbs(t + 7.5, 1e-12));
}

TEST_CASE("a descent the executor stretches starts that much before t1", "[pick][cycle][descent]") {
  // the default plan: t_d 6 s, hover move 1.79 s, t_down 2 s: the hover arrives 4.21 s before t1
  for (const double descent : {0.0, 1.5, 3.0}) {
    Sim sim;
    sim.in.descent_time = descent;
    for (int i = 0; i < 50 && sim.cycle.state() != CycleState::WaitingToDescend; ++i) sim.step();
    REQUIRE(sim.cycle.state() == CycleState::WaitingToDescend);
    const InterceptPland& plan = sim.cycle.intercept_plan();
    // shorter than t_down (or 0): the plan's down start, t1 − t_down
    const double expected = descent > plan.down_move.duration ? plan.t1 - descent : plan.down_start;
    CHECK_THAT(sim.cycle.command().wait_until, WithinAbs(expected, 1e-12));
  }
  // longer than the time left after the hover move: late, re-planned
  Sim late;
  late.in.descent_time = 4.5;
  for (int i = 0; i < 30 && late.count(CycleEvent::Late) == 0; ++i) late.step();
  CHECK(late.count(CycleEvent::Late) == 1);
  CHECK(late.cycle.failures() == 0);
}
