// Joint accelerations on every 500 Hz sample of the measured joint speeds (the cell
// simulation judge's |Δq̇_i / Δt|): a lift that starts from the belt-following grasp, the
// five servo phases entered from rest and from each other, and the zig-zag retract, all
// within the joint acceleration limit; the positions at every phase end are the constant
// twists' closed form (motion/velocity_ramp.hpp keeps each phase's displacement).
#include <algorithm>
#include <cmath>
#include <vector>

#include "catch.hpp"
#include "cell_loop.hpp"

using namespace stackpick;
using cell_loop::J6;

namespace {

Posed tool_down(double x, double y, double z) {
  Posed T = Posed::Identity();
  T.linear() = Eigen::Vector3d(-1, 1, -1).asDiagonal();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

CycleOutputd servo_command(std::uint32_t id, const TwistSegmentd& seg) {
  CycleOutputd o;
  o.command.id = id;
  o.command.type = CommandType::ServoTwist;
  o.command.motion = MotionKind::Servo;
  o.command.servo = seg;
  return o;
}

CycleOutputd line_command(std::uint32_t id, const Posed& from, const Posed& to, double duration) {
  CycleOutputd o;
  o.command.id = id;
  o.command.type = CommandType::MoveLinear;
  o.command.motion = MotionKind::Line;
  o.command.move.start = from;
  o.command.move.end = to;
  o.command.move.duration = duration;
  o.chain.id = id;
  o.chain.count = 1;
  o.chain.moves[0].state = CycleState::Lifting;
  o.chain.moves[0].kind = MotionKind::Line;
  o.chain.moves[0].goal = to;
  o.chain.moves[0].duration = duration;
  o.command.chain_id = id;
  o.command.chain_index = 0;
  return o;
}

/// Runs @p cmds one after the other through an executor and a simulated robot, sampling
/// the robot's measured state as the cell simulation's judge does.
struct Run {
  double worst_acceleration = 0;              ///< max |Δq̇_i/Δt| over the samples, rad/s²
  double worst_time = 0;                      ///< s, where
  std::size_t worst_command = 0;              ///< during which command
  std::vector<Eigen::Vector3d> end_position;  ///< TCP at each command's completion
  std::vector<double> end_time;               ///< s, each command's completion step
  ExecutionStatsd stats;
};

Run run(const UrInverseKinematics<double>& ik, const ExecutorParamsd& ep, const J6& q0,
        const std::vector<CycleOutputd>& cmds) {
  MotionExecutord exec(ik, ep);
  SimulatedRobotd robot(q0);
  Run r;
  double t = 0, t_prev = -1;
  J6 v_prev = J6::Zero();
  std::size_t i = 0;
  for (long guard = 0; guard < 200000 && i < cmds.size(); ++guard) {
    robot.advance(t);
    const JointStated js = robot.read();
    if (t > t_prev + 1e-6) {
      const double a = t_prev >= 0 ? ((js.qdot - v_prev) / (t - t_prev)).cwiseAbs().maxCoeff() : 0.0;
      if (a > r.worst_acceleration) {
        r.worst_acceleration = a;
        r.worst_time = t;
        r.worst_command = i;
      }
      v_prev = js.qdot;
      t_prev = t;
    }
    const ExecutorOutputd o = exec.step(ExecutorInputd{t, js, {}}, cmds[i]);
    REQUIRE(o.failure == ExecutionFailure::None);
    robot.send(o.command);
    if (o.robot.completed_command == cmds[i].command.id) {
      r.end_position.push_back(ik.chain().forward(js.q).translation());
      r.end_time.push_back(t);
      ++i;
      continue;  // the next command starts at once, as the cycle issues it
    }
    t = ep.event_aligned ? std::max(o.next_time, t) : t + ep.control_period;
  }
  REQUIRE(i == cmds.size());
  r.stats = exec.stats();
  return r;
}

/// The servo phases of a pick at the cell's touchdown point, 0.019 m/s belt.
ServoPland pick_phases() { return plan_servo_phases(tool_down(0.672, -0.1, 0.1), 0.019, -1.0, 0.00239); }

}  // namespace

TEST_CASE("a lift from the belt-following grasp keeps the joint acceleration limit on every sample",
          "[execution][acceleration]") {
  const bool aligned = GENERATE(false, true);
  const auto ik = cell_loop::ur10_with_jaw();
  ExecutorParamsd ep = cell_loop::executor_params(cell_loop::Timing::JointLimits, 0.002);
  ep.event_aligned = aligned;
  const J6 seed = (J6() << 0.0, -1.9, 1.9, -1.57, -1.57, 0.0).finished();
  const Posed grasp = tool_down(0.672, -0.1, 0.05);
  const J6 q0 = *ik.nearest(grasp, seed);
  // the grasp follows the belt (0.5 s at 0.019 m/s along y), then the 0.1 m lift
  TwistSegmentd follow;  // in a frame with the base's axes at the grasp point
  follow.base_T_frame = Posed::Identity();
  follow.base_T_frame.translation() = grasp.translation();
  follow.twist = Twistd(Eigen::Vector3d(0, 0.019, 0), Eigen::Vector3d::Zero());
  follow.duration = 0.5;
  Posed at_lift = grasp;
  at_lift.translation().y() += 0.019 * 0.5;
  Posed up = at_lift;
  up.translation().z() += 0.1;
  const std::vector<CycleOutputd> cmds = {servo_command(1, follow), line_command(2, at_lift, up, 0.4)};
  const Run limited = run(ik, ep, q0, cmds);
  INFO("event aligned " << aligned << ", worst at t = " << limited.worst_time << " s, command "
                        << limited.worst_command << ", ends " << limited.end_time[0] << " "
                        << limited.end_time[1]);
  CHECK(limited.worst_acceleration <= ep.transfer.joint_acceleration * (1 + 1e-3));
  CHECK(limited.stats.brakes == 1);
  CHECK(limited.stats.servo_ramps == 1);
  // the brake runs on along the belt by v·τ/2 before the line starts: the goal's height,
  // and at most a millimetre along the belt
  REQUIRE(limited.end_position.size() == 2);
  CHECK(std::abs(limited.end_position[1].z() - up.translation().z()) < 1e-6);
  CHECK(std::abs(limited.end_position[1].x() - up.translation().x()) < 1e-6);
  CHECK(std::abs(limited.end_position[1].y() - up.translation().y()) < 1e-6);
  // the same commands as velocity steps: the lift starts from rest against the belt speed
  ExecutorParamsd steps = ep;
  steps.limit_acceleration = false;
  const Run stepped = run(ik, steps, q0, cmds);
  CHECK(stepped.worst_acceleration > 1.5 * ep.transfer.joint_acceleration);
}

TEST_CASE("the servo phases keep the joint acceleration limit and end where the constant twists put them",
          "[execution][acceleration]") {
  const bool aligned = GENERATE(false, true);
  const double period = GENERATE(0.002, 0.008);
  const auto ik = cell_loop::ur10_with_jaw();
  ExecutorParamsd ep = cell_loop::executor_params(cell_loop::Timing::Thesis, period);
  ep.event_aligned = aligned;
  const J6 seed = (J6() << 0.0, -1.9, 1.9, -1.57, -1.57, 0.0).finished();
  const ServoPland plan = pick_phases();
  const J6 q0 = *ik.nearest(plan.phases[0].base_T_frame, seed);
  std::vector<CycleOutputd> cmds;
  for (std::uint32_t k = 0; k < 5; ++k) cmds.push_back(servo_command(k + 1, plan.phases[k]));
  Posed up = plan.end_tool;
  up.translation().z() += 0.1;
  cmds.push_back(line_command(6, plan.end_tool, up, 1.0));
  const Run limited = run(ik, ep, q0, cmds);
  INFO("event aligned " << aligned << ", period " << period << ", worst at t = " << limited.worst_time
                        << " s, command " << limited.worst_command);
  CHECK(limited.worst_acceleration <= ep.transfer.joint_acceleration * (1 + 1e-3));
  CHECK(limited.stats.servo_ramps == 5);
  CHECK(limited.stats.servo_ramp_shortfalls == 0);
  CHECK(limited.stats.max_servo_acceleration_ratio <= ep.ramp_joint_fraction * 1.02);
  // every phase ends where the constant twists put it (the next phase's frame origin)
  REQUIRE(limited.end_position.size() == 6);
  for (std::size_t k = 0; k < 5; ++k) {
    const Eigen::Vector3d expected =
        k + 1 < 5 ? plan.phases[k + 1].base_T_frame.translation() : plan.end_tool.translation();
    INFO("phase " << k);
    CHECK((limited.end_position[k] - expected).norm() < (period == 0.002 ? 2e-5 : 1e-4));
  }
  // the constant twists themselves step at every change
  ExecutorParamsd steps = ep;
  steps.limit_acceleration = false;
  const Run stepped = run(ik, steps, q0, cmds);
  if (period == 0.002) CHECK(stepped.worst_acceleration > 2 * ep.transfer.joint_acceleration);
  for (std::size_t k = 0; k < 5; ++k)
    CHECK((stepped.end_position[k] - limited.end_position[k]).norm() < 2e-5);
}

TEST_CASE("the zig-zag retract keeps the joint acceleration limit, its rise and its centre",
          "[execution][acceleration]") {
  // Table 6.3's best zig-zag (X 0.05 m/s, A 5 mm: legs of 0.2 s) reverses 0.1 m/s per leg;
  // keeping its amplitude within each leg needs a tool acceleration of at least 4·X²/A =
  // 2 m/s², more than the table's joint limit allows at the box: a leg falls short and
  // the next makes it up, so at the leg ends X stays within ±A about the release point
  // and Z keeps its rise
  const auto timing = GENERATE(cell_loop::Timing::Thesis, cell_loop::Timing::JointLimits);
  const auto ik = cell_loop::ur10_with_jaw();
  ExecutorParamsd ep = cell_loop::executor_params(timing, 0.002);
  ep.event_aligned = true;
  PickCycled cycle;
  const PlacePosesd place = cycle.box_fill().next_place(cycle.params().envelope, cycle.params().place);
  const ZigzagParamsd zp;
  const Posed R = zigzag_frame(cycle.params().box, place.place);
  const J6 seed = (J6() << 0.0, -1.9, 1.9, -1.57, -1.57, 0.0).finished();
  const auto q0 = ik.nearest(place.place, seed);
  REQUIRE(q0.has_value());
  std::vector<CycleOutputd> cmds;
  const int legs = zigzag_leg_count(zp);
  for (int k = 0; k < legs; ++k)
    cmds.push_back(servo_command(static_cast<std::uint32_t>(k + 1), zigzag_leg(zp, k, R)));
  Posed out = place.place;
  out.translation() = R * zigzag_offset(zp, zigzag_duration(zp));
  cmds.push_back(line_command(static_cast<std::uint32_t>(legs + 1), out, place.pre_place, 2.0));
  const Run r = run(ik, ep, *q0, cmds);
  INFO("joint limit " << ep.transfer.joint_acceleration << " rad/s², worst at t = " << r.worst_time);
  CHECK(r.worst_acceleration <= ep.transfer.joint_acceleration * (1 + 1e-3));
  CHECK(r.stats.brakes == 1);
  REQUIRE(r.end_position.size() == static_cast<std::size_t>(legs + 1));
  double x_min = 0, x_max = 0, z_end = 0;
  for (int k = 0; k < legs; ++k) {
    const Eigen::Vector3d o = R.inverse() * r.end_position[static_cast<std::size_t>(k)];
    if (k >= 2) {  // after the first reversal
      x_min = std::min(x_min, o.x());
      x_max = std::max(x_max, o.x());
    }
    z_end = o.z();
  }
  INFO("x in [" << 1e3 * x_min << ", " << 1e3 * x_max << "] mm, " << r.stats.servo_ramp_shortfalls
                << " legs short, the largest by " << 1e3 * r.stats.max_servo_shortfall << " mm");
  CHECK(x_max <= zp.amplitude + 1e-4);
  CHECK(x_min >= -zp.amplitude - 1e-4);
  CHECK(x_max - x_min >= zp.amplitude);         // it still zig-zags, at least half the amplitude each side
  CHECK(std::abs(x_max + x_min) < 1e-3);        // about the release point
  CHECK(std::abs(z_end - zp.distance) < 1e-3);  // m: the retract's rise
  WARN("zig-zag at " << ep.transfer.joint_acceleration << " rad/s²: x in [" << 1e3 * x_min << ", "
                     << 1e3 * x_max << "] mm, z " << 1e3 * z_end << " mm, " << r.stats.servo_ramp_shortfalls
                     << " of " << legs << " legs short");
}
