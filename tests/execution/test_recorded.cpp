// A recorded run replays: the cycle and the executor driven by ReplayRobot / ReplayGripper
// from a RunLog send exactly the commands of the recorded run; recorded frames come back
// with their bytes at their arrival times.
#include <cstring>
#include <functional>
#include <vector>

#include <stackpick/execution/recorded.hpp>

#include "catch.hpp"
#include "cell_loop.hpp"

using namespace stackpick;
using cell_loop::J6;
using cell_loop::Timing;

namespace {

/// The integrator's loop against the interfaces only; @p advance moves a simulated world.
int run_loop(RobotInterface<double>& robot, GripperInterface<double>& gripper,
             const std::function<void(double)>& advance, double t_end) {
  const auto ik = cell_loop::ur10_with_jaw();
  PickCycled cycle(cell_loop::cycle_params(Timing::Thesis));
  MotionExecutord exec(ik, cell_loop::executor_params(Timing::Thesis, 0.008));
  ExecutorOutputd ex;
  ex.robot.tool = cycle.params().start_pose;
  double t_spawn = -1;
  for (double t = 0; t < t_end; t += 0.008) {
    advance(t);
    const JointStated js = robot.read();
    PerceptionInputd per;
    if (cycle.state() == CycleState::WaitingForStack) {
      if (t_spawn < 0) t_spawn = t;
      if (t - t_spawn >= 1.0) {
        NotchObservationd n;
        n.time = t;
        n.position = Eigen::Vector3d(0.672, -0.40 + 0.019 * (t - t_spawn), 0.105);
        n.position_std = 0.0005;
        ConveyorEstimated c;
        c.velocity = Eigen::Vector3d(0, 0.019, 0);
        c.velocity_std = 0.00005;
        per.notch = n;
        per.conveyor = c;
        per.stack_thickness = 0.155;
      }
    } else {
      t_spawn = -1;
    }
    const CycleOutputd out = cycle.step(CycleInputd{t, per, ex.robot});
    ex = exec.step(ExecutorInputd{t, js, gripper.read()}, out);
    robot.send(ex.command);
    gripper.command(ex.gripper);
  }
  return cycle.stacks_placed();
}

}  // namespace

TEST_CASE("a recorded run replays to the same commands", "[execution][recorded]") {
  const auto ik = cell_loop::ur10_with_jaw();
  const J6 seed = (J6() << 0.0, -1.9, 1.9, -1.57, -1.57, 0.0).finished();
  SimulatedRobotd sim_robot(*ik.nearest(cell_loop::cycle_params(Timing::Thesis).start_pose, seed));
  SimulatedGripperd sim_gripper;
  RunLogd log;
  RecordingRobotd robot(sim_robot, log);
  RecordingGripperd gripper(sim_gripper, log);
  const int placed = run_loop(
      robot, gripper,
      [&](double t) {
        sim_robot.advance(t);
        sim_gripper.advance(t);
      },
      50.0);
  CHECK(placed == 1);
  REQUIRE(log.periods.size() > 6000);

  ReplayRobotd replay_robot(log);
  ReplayGripperd replay_gripper(log, replay_robot);
  const int replayed = run_loop(
      replay_robot, replay_gripper, [](double) {}, 50.0);
  CHECK(replayed == placed);
  CHECK(replay_robot.done());
  REQUIRE(replay_robot.sent().size() == log.periods.size());
  std::size_t same = 0, gripper_same = 0;
  for (std::size_t k = 0; k < log.periods.size(); ++k) {
    same += replay_robot.sent()[k].q == log.periods[k].command.q &&
            replay_robot.sent()[k].time == log.periods[k].command.time;
    gripper_same += replay_gripper.sent()[k] == log.periods[k].gripper_command;
  }
  CHECK(same == log.periods.size());
  CHECK(gripper_same == log.periods.size());
}

TEST_CASE("recorded frames come back with their bytes at their arrival times", "[execution][recorded]") {
  std::vector<std::uint8_t> color(4 * 3 * 2), depth(4 * 2 * 2);
  for (std::size_t i = 0; i < color.size(); ++i) color[i] = static_cast<std::uint8_t>(i * 7);
  for (std::size_t i = 0; i < depth.size(); ++i) depth[i] = static_cast<std::uint8_t>(200 - i);
  Framed f;
  f.timestamp = 1.0;
  f.latency = 0.066;
  f.color = {color.data(), 4, 2, 12, PixelFormat::Bgr8};
  f.depth = {depth.data(), 4, 2, 8, PixelFormat::Depth16};
  RunLogd log;
  record_frame(f, log);
  color.assign(color.size(), 0);  // the log owns its copy
  ReplayFramesd frames(log);
  Framed out;
  CHECK_FALSE(frames.poll(1.05, out));  // captured at 1.0, not arrived before 1.066
  REQUIRE(frames.poll(1.07, out));
  CHECK(out.timestamp == 1.0);
  CHECK(out.latency == 0.066);
  REQUIRE(out.color.data != nullptr);
  CHECK(out.color.data[5] == 35);
  CHECK(out.depth.data[3] == 197);
  CHECK_FALSE(frames.poll(2.0, out));
}
