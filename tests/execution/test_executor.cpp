// The motion executor against closed forms and the cycle: one line equals its trapezoid,
// a blended chain keeps every joint limit on every setpoint, the cycle + executor +
// simulated robot and gripper place stacks at both timings and both control periods,
// and a protective stop mid-transfer ends in Fault with the arm stopped, from which
// resume() recovers.
#include <cmath>
#include <vector>

#include "catch.hpp"
#include "cell_loop.hpp"

using namespace stackpick;
using cell_loop::J6;
using cell_loop::Loop;
using cell_loop::Timing;

namespace {

/// A command for the executor alone (no cycle): one MoveLinear of a chain.
CycleOutputd move_command(std::uint32_t id, const MotionChaind& chain, int index, const Posed& from) {
  CycleOutputd o;
  const MotionIntentd& m = chain.moves[static_cast<std::size_t>(index)];
  o.command.id = id;
  o.command.type = CommandType::MoveLinear;
  o.command.motion = m.kind;
  o.command.move.start = from;
  o.command.move.end = m.goal;
  o.command.move.duration = m.duration;
  o.command.deadline = m.deadline;
  o.command.exact = m.exact;
  o.command.blend_radius = m.blend_radius;
  o.command.chain_id = chain.id;
  o.command.chain_index = index;
  o.chain = chain;
  return o;
}

Posed tool_down(double x, double y, double z) {
  Posed T = Posed::Identity();
  T.linear() = Eigen::Vector3d(-1, 1, -1).asDiagonal();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

}  // namespace

TEST_CASE("one line through the executor is its trapezoid, at 125 Hz and 500 Hz", "[execution][executor]") {
  const double period = GENERATE(0.008, 0.002);
  const auto ik = cell_loop::ur10_with_jaw();
  ExecutorParamsd ep;
  ep.control_period = period;
  MotionExecutord exec(ik, ep);
  const J6 seed = (J6() << 0.0, -1.9, 1.9, -1.57, -1.57, 0.0).finished();
  const Posed a = tool_down(0.672, -0.1, 0.2);
  const J6 q0 = *ik.nearest(a, seed);
  SimulatedRobotd robot(q0);
  // a 0.2 m lift in 2 s with the 0.5 m/s² Cartesian ramp: a stretched trapezoid
  // (Biagiotti-Melchiorri 3.2.2): normalised a = 0.5 / 0.2, cruise v = (aT - sqrt(a²T² - 4a)) / 2
  const double D = 0.2, T = 2.0, acc = 0.5 / D;
  const double v = (acc * T - std::sqrt(acc * acc * T * T - 4 * acc)) / 2, ta = v / acc;
  auto s_of = [&](double t) {
    if (t <= 0) return 0.0;
    if (t >= T) return 1.0;
    if (t < ta) return 0.5 * acc * t * t;
    if (t > T - ta) return 1 - 0.5 * acc * (T - t) * (T - t);
    return v * (t - ta / 2);
  };
  MotionChaind chain;
  chain.id = 1;
  chain.count = 1;
  chain.moves[0].state = CycleState::Lifting;
  chain.moves[0].kind = MotionKind::Line;
  chain.moves[0].goal = tool_down(0.672, -0.1, 0.4);
  chain.moves[0].duration = T;
  const CycleOutputd cmd = move_command(1, chain, 0, a);
  double worst = 0, t = 0;
  bool done = false;
  for (int k = 0; k < 2000 && !done; ++k, t += period) {
    robot.advance(t);
    const ExecutorOutputd o = exec.step(ExecutorInputd{t, robot.read(), {}}, cmd);
    const Eigen::Vector3d p = ik.chain().forward(robot.read().q).translation();
    worst = std::max(worst, std::abs(p.z() - (0.2 + D * s_of(t))) + std::hypot(p.x() - 0.672, p.y() + 0.1));
    robot.send(o.command);
    done = o.robot.completed_command == 1;
    if (done) CHECK(o.completed_at == Approx(T).margin(1e-9));
  }
  CHECK(done);
  CHECK(worst < 1e-6);  // m: the arm is on the closed-form line at every period
  CHECK(exec.stats().max_speed_ratio <= 1.0 + 1e-9);
}

TEST_CASE("a blended chain keeps every joint limit on every setpoint", "[execution][executor]") {
  const double period = GENERATE(0.008, 0.002);
  const auto ik = cell_loop::ur10_with_jaw();
  ExecutorParamsd ep = cell_loop::executor_params(Timing::JointLimits, period);
  MotionExecutord exec(ik, ep);
  const J6 seed = (J6() << 0.0, -1.9, 1.9, -1.57, -1.57, 0.0).finished();
  const Posed grasp = tool_down(0.672, -0.1, 0.05);
  const J6 q0 = *ik.nearest(grasp, seed);
  SimulatedRobotd robot(q0);
  // lift -> to the box -> into it, as the cycle publishes it after the grasp
  PickCycled cycle;  // for the place poses of an empty box
  const PlacePosesd place = cycle.box_fill().next_place(cycle.params().envelope, cycle.params().place);
  MotionChaind chain;
  chain.id = 7;
  chain.count = 3;
  const Posed lift = tool_down(0.672, -0.1, 0.25);
  chain.moves[0] = {CycleState::Lifting, MotionKind::Line, lift, 0.8, -1, false, 0.07};
  chain.moves[1] = {
      CycleState::MovingToPrePlace, MotionKind::Transfer, place.pre_place, 4.0, -1, false, 0.04};
  chain.moves[2] = {CycleState::MovingToPlace, MotionKind::Line, place.place, 2.0, -1, false, 0.0};
  std::uint32_t id = 1;
  int index = 0;
  Posed from = grasp;
  std::vector<JointCommandd> sent;
  std::vector<bool> blending;
  double t = 0;
  for (int k = 0; k < 20000; ++k, t += period) {
    robot.advance(t);
    const CycleOutputd cmd = move_command(id, chain, index, from);
    const ExecutorOutputd o = exec.step(ExecutorInputd{t, robot.read(), {}}, cmd);
    robot.send(o.command);
    sent.push_back(o.command);
    if (o.robot.completed_command == id) {
      blending.push_back(o.robot.blending);
      if (index == 2) break;
      from = chain.moves[static_cast<std::size_t>(index)].goal;
      ++index;
      ++id;
    }
  }
  REQUIRE(blending.size() == 3);
  CHECK(blending[0]);   // the lift handed over inside the 70 mm sphere
  CHECK(!blending[2]);  // the last move stops
  CHECK(exec.stats().blended_sequences == 1);
  CHECK(exec.stats().blended_waypoints >= 1);
  const auto& lim = ik.chain().limits();
  double worst_v = 0, worst_a = 0;
  J6 prev_v = J6::Zero();
  JointCommandd rest;  // the arm at rest at the grasp, t = 0
  rest.q = q0;
  sent.insert(sent.begin(), rest);
  for (std::size_t k = 1; k < sent.size(); ++k) {
    const double h = sent[k].time - sent[k - 1].time;
    const J6 v = (sent[k].q - sent[k - 1].q) / h;
    worst_v = std::max(worst_v, (v.cwiseAbs().array() / lim.max_velocity.array()).maxCoeff());
    worst_a = std::max(worst_a, ((v - prev_v) / h).cwiseAbs().maxCoeff() / ep.transfer.joint_acceleration);
    prev_v = v;
  }
  CHECK(worst_v <= 1.0 + 1e-6);
  CHECK(worst_a <= 1.0 + 1e-3);
  CHECK((ik.chain().forward(robot.read().q).translation() - place.place.translation()).norm() < 1e-6);
}

TEST_CASE("cycle + executor + simulated robot and gripper place stacks at both timings",
          "[execution][cycle]") {
  const double period = GENERATE(0.008, 0.002);
  const Timing timing = GENERATE(Timing::Thesis, Timing::JointLimits);
  Loop loop(timing, period);
  REQUIRE(loop.run(2, 200.0));
  CHECK(loop.cycle.stacks_placed() == 2);
  CHECK(loop.cycle.failures() == 0);
  REQUIRE(loop.touchdown_error.size() == 2);
  for (double e : loop.touchdown_error) CHECK(e < 1e-4);  // m: the jaw is where the plan put it, at t1
  CHECK(loop.exec.stats().max_speed_ratio <= 1.0 + 1e-6);
  if (timing == Timing::JointLimits) {
    CHECK(loop.exec.stats().blended_sequences == 6);  // three chains per cycle
  } else {
    CHECK(loop.exec.stats().blended_sequences == 0);
  }
}

TEST_CASE("a protective stop mid-transfer faults the cycle with the arm stopped, resume() recovers",
          "[execution][cycle]") {
  const double period = GENERATE(0.008, 0.002);
  Loop loop(Timing::Thesis, period);
  // run into the transfer to the box, then stop the arm halfway
  double entered = -1;
  while (loop.t < 200) {
    loop.step();
    if (loop.last.state == CycleState::MovingToPrePlace && entered < 0) entered = loop.t;
    if (entered >= 0 && loop.t > entered + 2.0) break;
  }
  REQUIRE(entered >= 0);
  loop.robot.stop();
  const J6 q_stop = loop.robot.read().q;
  for (int k = 0; k < 50; ++k) loop.step();
  CHECK(loop.last.state == CycleState::Fault);
  CHECK(loop.cycle.stopped());
  CHECK(std::count(loop.events.begin(), loop.events.end(), CycleEvent::RobotStopped) == 1);
  CHECK((loop.robot.read().q - q_stop).norm() == 0.0);
  CHECK(loop.robot.read().qdot.norm() == 0.0);
  CHECK(loop.ex.robot.stopped);
  // the operator clears the stop; the integrator resumes the cycle
  loop.robot.clear_stop();
  for (int k = 0; k < 10; ++k) loop.step();
  CHECK(loop.last.state == CycleState::Fault);  // nothing moves before resume()
  CHECK((loop.robot.read().q - q_stop).norm() < 1e-12);
  REQUIRE(loop.cycle.resume());
  loop.step();
  CHECK(loop.events.back() == CycleEvent::Resumed);
  CHECK(loop.last.state == CycleState::RecoveringOpen);
  REQUIRE(loop.run(1, 400.0));
  CHECK(loop.cycle.stacks_placed() == 1);
  CHECK(loop.cycle.failures() == 1);  // the interrupted pick
}

TEST_CASE("a branch reference sends joint-space transfers to the goal's solution nearest it",
          "[execution][executor][branch]") {
  const auto ik = cell_loop::ur10_with_jaw();
  ExecutorParamsd ep;
  ep.timing = TransferTiming::JointLimits;
  ep.joint_space_transfers = true;
  const J6 seed = (J6() << 0.0, -1.9, 1.9, -1.57, -1.57, 0.0).finished();
  const Posed a = tool_down(0.45, -0.2, 0.4);
  const J6 q_home = *ik.nearest(a, seed);
  // the same pose on another branch (the farthest of the closed form's solutions): an arm
  // that came back there wound
  J6 q_wound = q_home;
  for (const J6& q : ik.solve_near(a, seed, seed(5)))
    if ((q - q_home).cwiseAbs().maxCoeff() > (q_wound - q_home).cwiseAbs().maxCoeff()) q_wound = q;
  REQUIRE((q_wound - q_home).cwiseAbs().maxCoeff() > 1.0);
  REQUIRE(ik.chain().forward(q_wound).isApprox(a, 1e-9));
  MotionChaind chain;
  chain.id = 1;
  chain.count = 1;
  chain.moves[0].state = CycleState::MovingToStart;
  chain.moves[0].kind = MotionKind::Transfer;
  chain.moves[0].goal = a;
  chain.moves[0].duration = 0.5;
  auto run = [&](const J6* reference) {
    MotionExecutord exec(ik, ep);
    exec.set_branch_reference(reference);
    SimulatedRobotd robot(q_wound);
    const CycleOutputd cmd = move_command(1, chain, 0, a);
    for (int k = 0; k < 20000; ++k) {
      const double t = k * ep.control_period;
      robot.advance(t);
      const ExecutorOutputd o = exec.step(ExecutorInputd{t, robot.read(), {}}, cmd);
      robot.send(o.command);
      if (o.robot.completed_command == 1) break;
    }
    robot.advance(20000 * ep.control_period);
    return J6(robot.read().q);
  };
  // without a reference: the solution nearest the current joints, where the arm already is
  CHECK((run(nullptr) - q_wound).cwiseAbs().maxCoeff() < 1e-9);
  // with the start configuration as the reference: back to it, the same pose
  const J6 back = run(&q_home);
  CHECK((back - q_home).cwiseAbs().maxCoeff() < 1e-9);
  CHECK(ik.chain().forward(back).isApprox(a, 1e-9));
}
