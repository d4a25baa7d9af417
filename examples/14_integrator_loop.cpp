// 14: an integrator's main loop: PickCycle + MotionExecutor against the three hardware
// interfaces (robot, gripper, frame source), here their simulated implementations; a
// real cell swaps in a UR RTDE, a gripper and a RealSense adapter (docs/execution.md).
// Places one stack on a belt at 0.019 m/s, 500 Hz, and prints what happened.
//   14_integrator_loop [--help]
#include <cstdio>
#include <cstring>

#include <stackpick/execution/motion_executor.hpp>
#include <stackpick/execution/simulated.hpp>
#include <stackpick/kinematics/ur.hpp>
#include <stackpick/sim/scene.hpp>

#include "cell_sim/frame_perception.hpp"
#include "cell_sim/sim_camera.hpp"

using namespace stackpick;

int main(int argc, char** argv) {
  if (argc > 1 && (std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0)) {
    std::puts(
        "14_integrator_loop: the cycle, the executor and simulated robot, gripper and camera; one stack.");
    return 0;
  }
  // The arm: UR10 with the jaw's tip 0.25 m along the flange z.
  SerialChain<6, double> chain = ur10<double>();
  Posed flange_T_tool = Posed::Identity();
  flange_T_tool.translation().z() = 0.25;
  chain.set_tool(flange_T_tool);
  UrInverseKinematicsd ik(chain);
  ik.set_tool(flange_T_tool);

  PickCycled cycle;    // the thesis's timing (docs/pick.md)
  ExecutorParamsd ep;  // 500 Hz e-Series; 0.008 for a CB-series arm
  MotionExecutord executor(ik, ep);

  // The hardware (simulated): the arm at P_start, a gripper, a camera 66 ms late.
  const Eigen::Matrix<double, 6, 1> seed =
      (Eigen::Matrix<double, 6, 1>() << 0, -1.9, 1.9, -1.57, -1.57, 0).finished();
  SimulatedRobotd robot(*ik.nearest(cycle.params().start_pose, seed));
  SimulatedGripperd gripper;
  CellScene scene;
  scene.belt.speed = 0.019;
  scene.line.stacks = 8;  // a line longer than the view: it runs out of the image upstream
  cellsim::SimulatedCamera camera(scene, 30.0, 0.066, 1);
  cellsim::FramePerception perception(camera.renderer().camera_file());

  RobotInterface<double>& arm = robot;  // the loop sees only the interfaces
  GripperInterface<double>& hand = gripper;
  FrameSource<double>& eyes = camera;
  Framed frame;
  PerceptionInputd seen;
  ExecutorOutputd ex;
  CycleState state = CycleState::Idle;
  int frames = 0;
  double t = 0;
  for (; t < 120 && cycle.stacks_placed() < 1; t += ep.control_period) {
    robot.advance(t);  // simulation only: the world moves on
    gripper.advance(t);
    const JointStated joints = arm.read();
    if (state == CycleState::WaitingForStack && frames < 30 && eyes.poll(t, frame)) {
      perception.add(frame);  // stamped with the capture time, not the arrival
      if (++frames == 30) seen = perception.result();
    }
    const CycleOutputd out = cycle.step(CycleInputd{t, seen, ex.robot});
    if (out.state != state) {
      std::printf("%7.3f s  %s\n", t, to_string(out.state));
      if (out.state == CycleState::WaitingForStack) {  // a new line enters the view
        scene.line.leading_y = -0.25 - scene.belt.speed * (t + 1.0);
        perception.reset();
        camera.start(t);
        frames = 0;
        seen = {};
      }
      state = out.state;
    }
    ex = executor.step(ExecutorInputd{t, joints, hand.read()}, out);
    arm.send(ex.command);
    hand.command(ex.gripper);
    if (ex.failure != ExecutionFailure::None) std::printf("  executor: %s\n", to_string(ex.failure));
  }
  std::printf("placed %d stack(s) in %.1f s; %d moves, max joint speed %.2f of the limit\n",
              cycle.stacks_placed(), t, executor.stats().moves, executor.stats().max_speed_ratio);
  return cycle.stacks_placed() == 1 ? 0 : 1;
}
