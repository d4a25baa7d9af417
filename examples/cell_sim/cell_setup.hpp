// The composition of the simulated cell from its Config (cell_config.hpp), shared by the
// cell simulation (cell_run.hpp, CellRun) and the line simulation's full-fidelity arms
// (examples/line_sim/cell_arm.hpp, CellArm): the UR10 with the thesis gripper on its
// flange and the base joint range, the cycle's and the executor's parameters for a
// timing, the elbow-up start configuration, and what the cell does to each cycle output
// before the executor sees it (the belt-synchronised descent, the fixed jaw's plate
// behind its gripping face, the collision-aware planning check of the command's phase).
// Eigen and the library only: no OpenCV.
#pragma once

#include <array>
#include <optional>
#include <vector>

#include <stackpick/collision/ur_model.hpp>
#include <stackpick/execution/motion_executor.hpp>
#include <stackpick/kinematics/ur.hpp>
#include <stackpick/kinematics/ur_ik.hpp>
#include <stackpick/pick/cycle.hpp>
#include <stackpick/pick/synchronised_approach.hpp>
#include <stackpick/planning/transfer.hpp>

#include "cell_config.hpp"
#include "physics_judge.hpp"

namespace cellsim {

/// The two ways moves are timed.
enum class Timing {
  Thesis,  ///< the cycle's move durations (distance / 0.25 m/s), joint limits enforced
  Fast,    ///< free-space moves as fast as the UR10's joint velocity and acceleration limits allow
};
/// A short label of @p t for reports.
inline const char* to_string(Timing t) {
  return t == Timing::Thesis ? "thesis timing" : "joint-limit timing";
}

/// The gripper of the configuration (collision/ur_model.hpp thesis_gripper() with the
/// Config's tool length, jaw length and flange offset).
inline stackpick::GripperGeometry gripper_geometry(const Config& cfg) {
  stackpick::GripperGeometry g = stackpick::thesis_gripper();
  g.tool_length = cfg.tool_length;
  g.jaw_length = cfg.jaw_length;
  g.flange_x = cfg.flange_offset.at(0);
  g.flange_y = cfg.flange_offset.at(1);
  return g;
}

/// The UR10 with the gripper of @p cfg (flange_T_tool) and the base joint's range
/// Config::base_joint_range (rad), chain and IK.
inline stackpick::UrInverseKinematics<double> ur10_with_tool(const Config& cfg) {
  using namespace stackpick;
  const SerialChain<6, double> ur = ur10<double>();
  JointLimits<6, double> limits = ur.limits();
  limits.lower(0) = cfg.base_joint_range.at(0);
  limits.upper(0) = cfg.base_joint_range.at(1);
  SerialChain<6, double> chain(ur.dh(), DhConvention::Standard, limits);
  const Posed tool = flange_T_tool(gripper_geometry(cfg));
  chain.set_tool(tool);
  UrInverseKinematics<double> ik(chain);
  ik.set_tool(tool);
  return ik;
}

/// The cycle's parameters for @p timing: the box (Config::box_origin, fit tolerance) and,
/// for Timing::Fast, the joint-limit table's lead, hover, place, zig-zag, start and blends.
inline stackpick::CycleParamsd cycle_params(const Config& cfg, Timing timing) {
  using namespace stackpick;
  CycleParamsd p;
  p.box.fit_tolerance = cfg.box_fit_tolerance;
  p.box.origin = Eigen::Vector3d(cfg.box_origin.at(0), cfg.box_origin.at(1), cfg.box_origin.at(2));
  if (timing != Timing::Fast) return p;
  p.intercept.lead_time = cfg.fast_lead_time;
  p.intercept.hover_speed = cfg.fast_hover_speed;
  p.intercept.min_move_time = cfg.fast_hover_min_time;
  p.intercept.down_time = cfg.fast_down_time;
  p.place_speed = cfg.fast_place_speed;
  // the zig-zag only while the jaw overlaps the placed stack (zigzag_clear_distance)
  p.zigzag.distance = zigzag_clear_distance(p.place.grasp_depth, cfg.fast_zigzag_margin);
  if (cfg.fast_start_position.size() == 3)
    p.start_pose.translation() =
        Eigen::Vector3d(cfg.fast_start_position[0], cfg.fast_start_position[1], cfg.fast_start_position[2]);
  if (cfg.fast_blend) {
    p.lift_blend_radius = cfg.fast_blend_lift_radius;
    p.box_blend_radius = cfg.fast_blend_box_radius;
    p.hover_blend_radius = cfg.fast_blend_hover_radius;
  }
  return p;
}

/// The executor's parameters for @p timing (servo rate, joint acceleration, via radius;
/// for Timing::Fast joint-limit timing, joint-space transfers and the Cartesian ramp).
inline stackpick::ExecutorParamsd executor_params(const Config& cfg, Timing timing) {
  using namespace stackpick;
  ExecutorParamsd e;
  e.control_period = 1.0 / cfg.servo_rate;
  e.event_aligned = true;  // the simulation steps to the executor's next sample or event
  e.transfer.joint_acceleration =
      timing == Timing::Fast ? cfg.fast_joint_acceleration : cfg.joint_acceleration;
  e.transfer.via_radius = cfg.via_radius;
  if (timing == Timing::Fast) {
    e.timing = TransferTiming::JointLimits;
    e.joint_space_transfers = cfg.fast_joint_space;
    // the descent must still arrive at t1 exactly: a faster Cartesian ramp than the thesis-timed 0.5 m/s²
    e.transfer.cartesian.linear_acceleration = cfg.fast_linear_acceleration;
  }
  return e;
}

/// rad, the joints the start configuration is chosen nearest to (elbow up, wrist down).
inline Eigen::Matrix<double, 6, 1> nominal_start_joints() {
  return (Eigen::Matrix<double, 6, 1>() << 0.0, -1.9, 1.9, -1.57, -1.57, 0.0).finished();
}

/// The IK solution of @p goal nearest to @p nominal among those with the elbow up
/// (above the line from the shoulder to the wrist, as a UR10 beside a conveyor is run:
/// the base sits at the belt's level, and an elbow-down arm reaching 0.7 m out puts
/// its elbow into the belt); any solution nearest to @p nominal when none is elbow up.
/// Later moves stay on its branch.
inline std::optional<Eigen::Matrix<double, 6, 1>> elbow_up(const stackpick::UrInverseKinematics<double>& ik,
                                                           const stackpick::Posed& goal,
                                                           const Eigen::Matrix<double, 6, 1>& nominal) {
  using namespace stackpick;
  using JointVector = Eigen::Matrix<double, 6, 1>;
  const auto sol = ik.solve_near(goal, nominal, nominal(5));
  const UrCollisionModel model(ik.chain());
  std::optional<JointVector> best;
  double best_d = 1e9;
  for (int k = 0; k < sol.count; ++k) {
    const JointVector& q = sol.q[static_cast<std::size_t>(k)];
    std::array<Posed, 7> F;
    model.dh_frames(q, F);
    const Eigen::Vector3d e = F[2].translation() - F[1].translation();
    const Eigen::Vector3d u = F[3].translation() - F[1].translation();
    const Eigen::Vector3d e_perp = e - e.dot(u) / u.squaredNorm() * u;
    const double d = (q - nominal).norm();
    if (e_perp.z() > 0 && d < best_d) {
      best = q;
      best_d = d;
    }
  }
  return best ? best : ik.nearest(goal, nominal);
}

/// rad, the cell's start configuration: the elbow-up solution of the cycle's P_start
/// (@p params start_pose) nearest to nominal_start_joints(); throws when unreachable.
inline Eigen::Matrix<double, 6, 1> start_joints(const stackpick::UrInverseKinematics<double>& ik,
                                                const stackpick::CycleParamsd& params) {
  const auto q0 = elbow_up(ik, params.start_pose, nominal_start_joints());
  STACKPICK_CHECK(q0.has_value(), "start_pose", "not reachable by the UR10 with this tool");
  return *q0;
}

/// The belt-synchronised descent (pick/synchronised_approach.hpp) from the cycle's
/// fixed-point one: the hover point moves v̂·@p duration upstream, so the line hover →
/// touchdown, timed to end at t1, travels along the belt with the notch. @p duration (s)
/// is the descent as the executor flies it (executed_descent_time(); ≤ 0: the plan's t_down).
inline void synchronise_descent(stackpick::CycleOutputd& out, const stackpick::InterceptPland& plan,
                                double duration = 0) {
  using namespace stackpick;
  if (out.chain.count < 2 || out.chain.moves[0].state != CycleState::MovingToHover ||
      out.chain.moves[1].state != CycleState::Descending || plan.status != InterceptStatus::Ok)
    return;
  const double T = duration > 0 ? duration : plan.down_move.duration;
  const Eigen::Vector3d shift = plan.belt_speed * T * plan.world_R_A.col(1);
  out.chain.moves[0].goal.translation() -= shift;
  if (out.command.type != CommandType::MoveLinear || out.command.chain_id != out.chain.id) return;
  if (out.state == CycleState::MovingToHover) out.command.move.end.translation() -= shift;
  if (out.state == CycleState::Descending) out.command.move.start.translation() -= shift;
}

/**
 * s, how long the executor takes for the descent line @p hover → @p touchdown commanded
 * over @p planned s: it stretches an exact line until every joint speed and acceleration
 * is within its limit (planning/transfer.hpp, TransferTiming::Duration), which near the
 * ends of the reach takes longer than the plan's t_down. The descent then starts that
 * much before t1 − t_down, and the synchronised hover point must be v̂ times this
 * duration upstream, or the jaw starts the descent ahead of the notch by v̂·(excess).
 * The hover joints are the IK solution nearest @p q_seed; @p planned when none.
 */
inline double executed_descent_time(const stackpick::UrInverseKinematics<double>& ik,
                                    const stackpick::ExecutorParamsd& ep,
                                    const Eigen::Matrix<double, 6, 1>& q_seed, const stackpick::Posed& hover,
                                    const stackpick::Posed& touchdown, double planned) {
  using namespace stackpick;
  TransferParamsd tp = ep.transfer;
  tp.sample_period = ep.control_period;
  tp.obstacle_check = nullptr;
  tp.joint_space_first = false;
  tp.allow_joint_fallback = false;
  const auto qh = ik.nearest(hover, q_seed);
  if (!qh) return planned;
  const TransferPland plan = plan_transfer(ik, *qh, touchdown, planned, TransferTiming::Duration, tp);
  return plan.ok() ? std::max(planned, plan.duration) : planned;
}

/// The descent duration the synchronised hover point was computed with, per chain
/// (prepare_command() computes it once, when the hover command is new).
struct DescentSync {
  std::uint32_t chain_id = 0;  ///< the cycle's chain (MotionChain::id) it belongs to
  double duration = 0;         ///< s, the descent as the executor flies it
};

/// The fixed jaw's plate goes between the low wall (or the last placed stack) and the new
/// stack: the cycle's place poses put the gripping face at Figure 5.3's a = filled
/// length, i.e. the plate behind it inside the wall; the cell moves the pre-place and
/// place poses (and the way back out to the pre-place pose) by the plate's thickness
/// @p jaw_thickness (m) along tool y (−B_x), so the plate's back is at a. Released, the
/// stack leans back against it as the jaw is drawn out (the box is inclined).
inline void place_behind_jaw(stackpick::CycleOutputd& out, double jaw_thickness) {
  using namespace stackpick;
  auto in_box = [](CycleState s) {
    return s == CycleState::MovingToPrePlace || s == CycleState::MovingToPlace || s == CycleState::LeavingBox;
  };
  for (int k = 0; k < out.chain.count; ++k) {
    auto& m = out.chain.moves[static_cast<std::size_t>(k)];
    if (in_box(m.state)) m.goal.translation() += jaw_thickness * m.goal.linear().col(1);
  }
  if (out.command.type != CommandType::MoveLinear || !in_box(out.state)) return;
  out.command.move.end.translation() += jaw_thickness * out.command.move.end.linear().col(1);
  if (out.state == CycleState::MovingToPlace)
    out.command.move.start.translation() += jaw_thickness * out.command.move.start.linear().col(1);
}

/**
 * What the cell does to a cycle output before the executor steps on it: the
 * belt-synchronised descent (Config::descent, shifted by the descent's executed duration,
 * executed_descent_time()), the fixed jaw's plate behind its face, and, for a new command
 * with Config::collision_aware, the judge's planning check of the command's phase on the
 * executor (it repairs or refuses a move whose path meets the cell).
 * @param[in]     cfg         the cell
 * @param[in,out] out         the cycle's output of this step
 * @param[in]     plan        the cycle's intercept plan (PickCycle::intercept_plan())
 * @param[in]     judge       the physics judge whose world is the cell now
 * @param[in,out] exec        the executor about to step on @p out
 * @param[in]     new_command @p out carries a command the executor has not seen
 * @param[in]     ik          the arm's IK (the executor's)
 * @param[in]     q           rad, the arm's joints now
 * @param[in,out] sync        the descent timing of the current chain (kept between calls)
 */
inline void prepare_command(const Config& cfg, stackpick::CycleOutputd& out,
                            const stackpick::InterceptPland& plan, const PhysicsJudge& judge,
                            stackpick::MotionExecutord& exec, bool new_command,
                            const stackpick::UrInverseKinematics<double>& ik,
                            const Eigen::Matrix<double, 6, 1>& q, DescentSync& sync) {
  using namespace stackpick;
  if (cfg.descent == DescentMode::BeltSynchronised) {
    if (new_command && out.state == CycleState::MovingToHover && out.chain.count >= 2 &&
        plan.status == InterceptStatus::Ok) {
      // two rounds: the shifted hover point changes the line a little
      double T = plan.down_move.duration;
      for (int k = 0; k < 2; ++k) {
        Posed hover = plan.down_move.start;
        hover.translation() -= plan.belt_speed * T * plan.world_R_A.col(1);
        T = executed_descent_time(ik, exec.params(), q, hover, plan.down_move.end, plan.down_move.duration);
      }
      sync.chain_id = out.chain.id;
      sync.duration = T;
    }
    synchronise_descent(out, plan, sync.chain_id == out.chain.id ? sync.duration : 0.0);
  }
  place_behind_jaw(out, judge.gripper().jaw_thickness);
  if (new_command && cfg.collision_aware) exec.set_obstacle_check(judge.planning_check(out.state));
}

}  // namespace cellsim
