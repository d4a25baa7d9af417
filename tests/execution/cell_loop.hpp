// A core-only cell for the executor tests: PickCycle + MotionExecutor + SimulatedRobot +
// SimulatedGripper, perception from the belt's ground truth (a fresh notch per pick),
// stepped at a fixed control period as an integrator's loop is.
#pragma once

#include <cmath>
#include <vector>

#include <stackpick/execution/motion_executor.hpp>
#include <stackpick/execution/simulated.hpp>
#include <stackpick/kinematics/ur.hpp>

namespace cell_loop {

using namespace stackpick;
using J6 = Eigen::Matrix<double, 6, 1>;

inline UrInverseKinematics<double> ur10_with_jaw() {
  SerialChain<6, double> chain = ur10<double>();
  Posed flange_T_tool = Posed::Identity();
  flange_T_tool.translation() = Eigen::Vector3d(0, 0, 0.25);
  chain.set_tool(flange_T_tool);
  UrInverseKinematics<double> ik(chain);
  ik.set_tool(flange_T_tool);
  return ik;
}

/// The two timings of docs/cell-sim.md.
enum class Timing { Thesis, JointLimits };

inline CycleParamsd cycle_params(Timing t) {
  CycleParamsd p;
  p.box.fit_tolerance = 0.004;
  if (t == Timing::JointLimits) {
    p.intercept.lead_time = 0.90;
    p.intercept.hover_speed = 2.0;
    p.intercept.min_move_time = 0.2;
    p.intercept.down_time = 0.4;
    p.place_speed = 0.15;
    p.zigzag.distance = zigzag_clear_distance(p.place.grasp_depth, 0.005);
    p.start_pose.translation() = Eigen::Vector3d(0.40, -0.40, 0.35);
    p.lift_blend_radius = 0.07;
    p.box_blend_radius = 0.04;
    p.hover_blend_radius = 0.04;
  }
  return p;
}

inline ExecutorParamsd executor_params(Timing t, double period) {
  ExecutorParamsd e;
  e.control_period = period;
  e.transfer.joint_acceleration = t == Timing::Thesis ? 3.0 : 5.0;
  if (t == Timing::JointLimits) {
    e.timing = TransferTiming::JointLimits;
    e.joint_space_transfers = true;
    e.transfer.cartesian.linear_acceleration = 2.5;
  }
  return e;
}

inline ExecutorParamsd with_lead(ExecutorParamsd e, double lead) {
  e.command_lead = lead;
  return e;
}

/// The loop: world (belt truth, robot, gripper) + cycle + executor.
struct Loop {
  Loop(Timing timing, double period, double robot_lag = 0.0, double command_lead = 0.0)
      : ik(ur10_with_jaw()),
        params(cycle_params(timing)),
        cycle(params),
        exec(ik, with_lead(executor_params(timing, period), command_lead)),
        robot(start_joints(), robot_lag),
        dt(period) {}

  J6 start_joints() const {
    const J6 nominal = (J6() << 0.0, -1.9, 1.9, -1.57, -1.57, 0.0).finished();
    return *ik.nearest(params.start_pose, nominal);
  }

  /// m, y_W of the notch at time t (the line put on the belt when the arm reached P_start).
  double notch_y(double time) const { return y0 + belt * (time - t_spawn); }

  /// One control period.
  void step() {
    robot.advance(t);
    gripper.advance(t);
    const JointStated js = robot.read();
    PerceptionInputd per;
    if (last.state == CycleState::WaitingForStack) {
      if (!spawned) {
        spawned = true;
        t_spawn = t;
      }
      if (t - t_spawn >= perception_delay) {
        NotchObservationd n;
        const double captured = t - observation_age;  // the frame's capture time
        n.time = stamp_with_arrival ? t : captured;
        n.position = Eigen::Vector3d(0.672, notch_y(captured), 0.105);
        n.position_std = 0.0005;
        ConveyorEstimated c;
        c.velocity = Eigen::Vector3d(0, belt, 0);
        c.velocity_std = 0.00005;
        per.notch = n;
        per.conveyor = c;
        per.stack_thickness = 0.155;
      }
    } else {
      spawned = false;
    }
    last = cycle.step(CycleInputd{t, per, ex.robot});
    events.push_back(last.event);
    if (last.event == CycleEvent::Planned) plan = cycle.intercept_plan();
    ex = exec.step(ExecutorInputd{t, js, gripper.read()}, last);
    if (last.state == CycleState::Descending && ex.robot.completed_command == last.command.id && !touched) {
      touched = true;
      touchdown_error.push_back(
          (ik.chain().forward(js.q).translation() - plan.down_move.end.translation()).norm());
      touchdown_time.push_back(t);
    }
    if (last.state != CycleState::Descending) touched = false;
    // at t1: the jaw against where the true notch puts the touchdown
    if (plan.status == InterceptStatus::Ok && t >= plan.t1 && t1_checked != plan.t1) {
      t1_checked = plan.t1;
      const Eigen::Vector3d truth_shift = Eigen::Vector3d(0.672, notch_y(plan.t1), 0.105) - plan.notch_at_t1;
      const Eigen::Vector3d truth = plan.down_move.end.translation() + truth_shift;
      t1_error.push_back((ik.chain().forward(js.q).translation() - truth).norm());
    }
    robot.send(ex.command);
    gripper.command(ex.gripper);
    commands.push_back(ex.command);
    t += dt;
  }

  /// Runs until @p stacks are placed or the cycle stops; false on a time-out.
  bool run(int stacks, double t_max) {
    while (t < t_max) {
      step();
      if (cycle.stacks_placed() >= stacks && last.state == CycleState::MovingToStart) return true;
      if (last.state == CycleState::Fault || last.state == CycleState::Finished) return false;
    }
    return false;
  }

  UrInverseKinematics<double> ik;
  CycleParamsd params;
  PickCycled cycle;
  MotionExecutord exec;
  SimulatedRobotd robot;
  SimulatedGripperd gripper;
  double dt;
  double t = 0;
  double belt = 0.019;
  double y0 =
      -0.40;  ///< m, notch y_W when the line is put on the belt (the cell's: 0.155 m behind the leading face at -0.25 m)
  double t_spawn = 0;
  double perception_delay = 1.0;  ///< s of frames before the first estimate
  double observation_age = 0.0;   ///< s, how old the observation is when it reaches the cycle
  bool stamp_with_arrival =
      false;  ///< stamp the observation with its arrival time instead of its capture time
  bool spawned = false, touched = false;
  CycleOutputd last;
  ExecutorOutputd ex;
  InterceptPland plan;
  std::vector<CycleEvent> events;
  std::vector<JointCommandd> commands;
  std::vector<double> touchdown_error, touchdown_time;
  std::vector<double> t1_error;  ///< m, |jaw − true touchdown point| at each t1
  double t1_checked = -1;
};

}  // namespace cell_loop
