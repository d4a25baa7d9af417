// The executor with an obstacle check (ExecutorParams::transfer.obstacle_check): a
// transfer across a wall is executed as its repaired path, every setpoint the robot
// receives clear of the wall by the checker's own clearance; a straight move that must
// cross it fails with ExecutionFailure::Collision and the arm holds; without a check the
// executor plans the line as before.
#include <cmath>
#include <cstdio>
#include <vector>

#include <stackpick/execution/motion_executor.hpp>
#include <stackpick/execution/simulated.hpp>
#include <stackpick/planning/checker_obstacle_check.hpp>

#include "../planning/wall_scene.hpp"
#include "cell_loop.hpp"
#include "catch.hpp"

using namespace stackpick;
using namespace stackpick::test;
using Q = Eigen::Matrix<double, 6, 1>;

namespace {

/// One MoveLinear of kind @p kind from @p from to @p to in @p duration seconds.
CycleOutputd one_move(MotionKind kind, const Posed& from, const Posed& to, double duration) {
  CycleOutputd o;
  o.chain.id = 1;
  o.chain.count = 1;
  o.chain.moves[0].kind = kind;
  o.chain.moves[0].goal = to;
  o.chain.moves[0].duration = duration;
  o.command.id = 1;
  o.command.type = CommandType::MoveLinear;
  o.command.motion = kind;
  o.command.move.start = from;
  o.command.move.end = to;
  o.command.move.duration = duration;
  o.command.chain_id = 1;
  o.command.chain_index = 0;
  return o;
}

struct Run {
  bool completed = false;
  ExecutionFailure failure = ExecutionFailure::None;
  double min_clearance = 1e9;  ///< m, the checker's clearance at every setpoint sent
  double moved = 0.0;          ///< rad, farthest any setpoint was from the start
};

Run execute(MotionExecutord& exec, const CollisionChecker& truth, const Q& q0, const CycleOutputd& cmd) {
  SimulatedRobotd robot(q0);
  Run r;
  double t = 0.0;
  for (int k = 0; k < 10000 && !r.completed && r.failure == ExecutionFailure::None; ++k, t += 0.002) {
    robot.advance(t);
    const ExecutorOutputd o = exec.step(ExecutorInputd{t, robot.read(), {}}, cmd);
    r.min_clearance = std::min(r.min_clearance, truth.clearance(o.command.q, t).closest.distance);
    r.moved = std::max(r.moved, (o.command.q - q0).cwiseAbs().maxCoeff());
    robot.send(o.command);
    r.completed = o.robot.completed_command == 1;
    r.failure = o.failure;
  }
  return r;
}

}  // namespace

TEST_CASE("the executor runs a transfer across a wall as its repaired path", "[execution][collision]") {
  const SerialChain<6, double> arm = wall_arm();
  const UrInverseKinematics<double> ik(arm);
  const CollisionChecker checker(UrCollisionModel(arm), {the_wall()});
  const CheckerObstacleCheck<double> check(&checker);
  const Posed a = wall_pose(0.6, -0.3, 0.25), b = wall_pose(0.6, 0.3, 0.25);
  const Q q0 = wall_joints(ik, a);

  MotionExecutord plain(ik);
  const Run unchecked = execute(plain, checker, q0, one_move(MotionKind::Transfer, a, b, 3.0));
  CHECK(unchecked.completed);
  CHECK(unchecked.min_clearance <= 0.0);  // the line goes through the wall
  CHECK(plain.stats().collision_repairs == 0);
  CHECK(std::isinf(plain.stats().min_clearance));

  ExecutorParamsd ep;
  ep.transfer.obstacle_check = &check;
  MotionExecutord exec(ik, ep);
  const Run run = execute(exec, checker, q0, one_move(MotionKind::Transfer, a, b, 3.0));
  CHECK(run.completed);
  CHECK(run.failure == ExecutionFailure::None);
  CHECK(run.min_clearance > 0.0);
  CHECK(exec.stats().collision_repairs == 1);
  CHECK(exec.stats().min_clearance > 0.0);
  CHECK(exec.stats().min_clearance <= run.min_clearance + 1e-4);
  CHECK(exec.stats().min_clearance_pair.find("wall") != std::string::npos);

  // set after construction: the same
  MotionExecutord later(ik);
  later.set_obstacle_check(&check);
  CHECK(execute(later, checker, q0, one_move(MotionKind::Transfer, a, b, 3.0)).min_clearance > 0.0);
}

TEST_CASE("a straight move through a wall fails with collision and the arm holds", "[execution][collision]") {
  const SerialChain<6, double> arm = wall_arm();
  const UrInverseKinematics<double> ik(arm);
  const CollisionChecker checker(UrCollisionModel(arm), {the_wall()});
  const CheckerObstacleCheck<double> check(&checker);
  const Posed a = wall_pose(0.6, -0.3, 0.25), b = wall_pose(0.6, 0.3, 0.25);
  const Q q0 = wall_joints(ik, a);
  ExecutorParamsd ep;
  ep.transfer.obstacle_check = &check;
  MotionExecutord exec(ik, ep);
  const Run run = execute(exec, checker, q0, one_move(MotionKind::Line, a, b, 3.0));
  CHECK_FALSE(run.completed);
  CHECK(run.failure == ExecutionFailure::Collision);
  CHECK(std::string(to_string(ExecutionFailure::Collision)) == "collision");
  CHECK(run.moved < 1e-12);
  CHECK(exec.stats().collision_refusals == 1);
}

TEST_CASE("the cell loop's place move, checked against the fixed cell, is refused at the low box wall",
          "[execution][collision][cycle]") {
  const cell_loop::Timing timing = GENERATE(cell_loop::Timing::Thesis, cell_loop::Timing::JointLimits);
  const bool allow_walls = GENERATE(false, true);
  cell_loop::Loop loop(timing, 0.002);
  // The fixed cell (belt, rails, box, camera): the loop's own line is not the layout's, so
  // the line and its notches are left out.
  std::vector<Obstacle> fixed;
  for (const Obstacle& o : cell_obstacles(CellLayout{}))
    if (o.kind != ObstacleKind::Line && o.kind != ObstacleKind::Notch) fixed.push_back(o);
  GripperGeometry g;
  g.tool_length = 0.25;  // the loop's tool
  CollisionChecker checker(UrCollisionModel(loop.ik.chain(), g), fixed);
  if (allow_walls)  // placing against the low wall and on the floor, as the thesis does
    for (ToolPart jaw : {ToolPart::FixedJaw, ToolPart::MovingJaw}) {
      checker.allow(jaw, ObstacleKind::BoxWall);
      checker.allow(jaw, ObstacleKind::BoxFloor);
    }
  const CheckerObstacleCheck<double> check(&checker);
  loop.exec.set_obstacle_check(&check);
  std::string refused;
  bool placed = false;
  while (loop.t < 200.0 && !placed) {
    loop.step();
    if (loop.ex.failure == ExecutionFailure::Collision && refused.empty()) {
      // the refused move, planned again with the same check: its cause
      TransferParamsd tp;
      tp.obstacle_check = &check;
      tp.allow_joint_fallback = loop.last.command.motion == MotionKind::Transfer;
      const TransferPland again =
          plan_transfer(loop.ik, loop.robot.read().q, loop.last.command.move.end,
                        loop.last.command.move.duration, TransferTiming::Duration, tp);
      refused = std::string(to_string(loop.last.state)) + ": " + again.clearance.closest_pair;
    }
    placed = loop.cycle.stacks_placed() >= 1 && loop.last.state == CycleState::MovingToStart;
    if (loop.last.state == CycleState::Fault || loop.last.state == CycleState::Finished) break;
  }
  std::printf(
      "%s timing, jaws %s the box: placed %d, repairs %d, refusals %d (%s), min clearance %.1f mm at %s\n",
      timing == cell_loop::Timing::Thesis ? "thesis" : "joint-limits",
      allow_walls ? "allowed on" : "kept off", loop.cycle.stacks_placed(),
      loop.exec.stats().collision_repairs, loop.exec.stats().collision_refusals, refused.c_str(),
      1e3 * loop.exec.stats().min_clearance, loop.exec.stats().min_clearance_pair.c_str());
  // The loop's 0.25 m tool does not fit the inclined box by the collision model (the
  // collision bench's cell uses 0.32 m, docs/collision.md): the line into the box takes
  // the fixed jaw through the low wall and, with the jaws allowed there, the gripper body.
  // The checked executor refuses that straight move (no repair for a Line) where the
  // unchecked one drives through; the transfers before it were checked, some repaired.
  CHECK_FALSE(placed);
  CHECK(refused == (allow_walls ? "moving to place: gripper_body / box_wall_low"
                                : "moving to place: fixed_jaw / box_wall_low"));
  CHECK(loop.exec.stats().collision_refusals >= 1);
  CHECK(loop.exec.stats().collision_repairs >= 1);
  CHECK(loop.exec.stats().min_clearance > 0.0);
}
