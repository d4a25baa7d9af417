// The physics judge of the simulated cell (docs/cell-sim.md "Judging by physics"): every
// sample of every move and servo phase is checked against the cell as it is at that
// sample's time.
//  - Collisions: the UR10's link capsules, the gripper's jaws and body and, while held,
//    the stack against the belt, the rails, the line with its notch plates (riding the
//    belt: each obstacle is where the simulated line is at the sample's time), the
//    inclined box (floor, walls), the stacks already in it and the ceiling camera. The
//    samples of each command are checked with CollisionChecker::check_path, whose
//    bounding-sphere broad phase and conservative advancement skip far pairs and certify
//    the path between samples. Contacts the task makes are allowed per phase (below).
//  - Notch clearance: the jaws against every notch plate on every sample before the probe
//    (to hover, the wait, the descent): the smallest distance, and any contact is a
//    collision of the approach.
//  - Grip: from the lift to the release, the stack's centre-of-mass acceleration (second
//    differences of the sampled tool poses) against the friction grip of thesis 3.1
//    (collision/grip_check.hpp grip_margin()); below 1 the stack slips.
// The world (the line on the belt, the stacks in the box) is set by set_world(); the
// samples come from the cell's loop in cell_run.hpp.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <stackpick/collision/checker.hpp>
#include <stackpick/collision/grip_check.hpp>
#include <stackpick/planning/checker_obstacle_check.hpp>
#include <stackpick/pick/cycle.hpp>
#include <stackpick/sim/scene.hpp>

namespace cellsim {

/// Which allowed contacts apply while a state's command runs.
enum class JudgePhase {
  Free,      ///< transfers with an empty gripper: nothing may be touched
  Approach,  ///< to hover, wait, descent: the jaws may run along the line's near face; notch plates checked
  Contact,   ///< probe to grasp and the recovery: the gripper may touch the target stack and its notch
  Lift,      ///< holding: the held stack slides out along its neighbours on the belt
  Place,     ///< holding: the held stack onto the box floor, the fixed jaw along the placed stacks
  Retract,   ///< released: the fixed jaw drags out along the placed stacks
};
inline constexpr int kJudgePhases = 6;

inline JudgePhase judge_phase(stackpick::CycleState s) {
  using stackpick::CycleState;
  switch (s) {
    case CycleState::MovingToHover:
    case CycleState::WaitingToDescend:
    case CycleState::Descending: return JudgePhase::Approach;
    case CycleState::Probing:
    case CycleState::Slicing:
    case CycleState::MovingDown:
    case CycleState::SlidingNotch:
    case CycleState::Grasping:
    case CycleState::RecoveringOpen:
    case CycleState::RecoveringLift: return JudgePhase::Contact;
    case CycleState::Lifting: return JudgePhase::Lift;
    case CycleState::MovingToPrePlace:
    case CycleState::MovingToPlace: return JudgePhase::Place;
    case CycleState::Releasing:
    case CycleState::ZigzagRetract:
    case CycleState::LeavingBox: return JudgePhase::Retract;
    default: return JudgePhase::Free;
  }
}

/// What the judge measured over a run.
struct JudgeStats {
  int collisions = 0;  ///< checked command segments with a contact
  /// m, smallest distance evaluated over every checked pair and sample (the arm, the
  /// gripper and the held stack against the cell; allowed contacts excluded)
  double min_clearance = std::numeric_limits<double>::infinity();
  std::string min_clearance_pair;  ///< "body / obstacle" of it
  double min_clearance_time = 0;   ///< s
  /// m, a certified lower bound of the clearance between samples (CollisionChecker::check_path)
  double certified_clearance = std::numeric_limits<double>::infinity();
  /// m, smallest jaw–notch-plate distance on the samples before the probe (≤ 0: contact)
  double min_notch_clearance = std::numeric_limits<double>::infinity();
  double min_notch_time = 0;  ///< s
  int notch_contacts = 0;     ///< approaches with a jaw–notch contact
  /// lowest grip margin (friction capacity / needed in-plane force) while holding
  double grip_margin = std::numeric_limits<double>::infinity();
  double grip_margin_time = 0;                                 ///< s
  double peak_stack_acceleration = 0;                          ///< m/s², largest |a_com| of the held stack
  long exact_queries = 0, sphere_queries = 0, bisections = 0;  ///< cost of the swept checks
  long samples = 0;                                            ///< samples checked
};

class PhysicsJudge {
 public:
  using JointVector = Eigen::Matrix<double, 6, 1>;

  /// @param chain   the UR10 with its tool (flange_T_tool(gripper))
  /// @param gripper the gripper's geometry (collision/ur_model.hpp)
  /// @param box     the packing box where the cycle places (its walls, floor and contents)
  PhysicsJudge(const stackpick::SerialChain<6, double>& chain, const stackpick::GripperGeometry& gripper,
               const stackpick::InclinedBoxd& box)
      : chain_(chain), gripper_(gripper), box_(box) {}

  /**
   * The cell at time 0 as it is now: the line of @p scene riding the belt, @p placed_length
   * (m, the true packed length of the stacks in the box), the camera at @p world_T_camera.
   * @p target_stack: the stack being picked (its slab and notch are allowed contacts from
   * the probe on), @p held_thickness: the held stack's true thickness.
   */
  void set_world(const stackpick::CellScene& scene, const stackpick::Posed& world_T_camera,
                 double placed_length, int target_stack, double held_thickness) {
    using namespace stackpick;
    CellLayout layout;
    layout.stack_thicknesses.clear();
    layout.trailing_length = 0;
    layout.rails = false;  // from the scene below
    layout.box = box_;
    layout.placed_length = std::clamp(placed_length, 0.0, layout.box.length);
    layout.camera_center = world_T_camera.translation();
    std::vector<Obstacle> obs = cell_obstacles(layout);
    const Eigen::Vector3d v(0, scene.belt.speed, 0);
    for (const SceneBox& b : scene_boxes(scene, 0.0)) {
      Obstacle o;
      o.box = aabb_box<double>(b.min, b.max);
      if (b.kind == SurfaceKind::Envelopes) {
        o.kind = b.notch ? ObstacleKind::Notch : ObstacleKind::Line;
        o.name = b.stack >= scene.line.stacks ? std::string("trailing")
                                              : (b.notch ? "notch_" : "stack_") + std::to_string(b.stack);
        o.velocity = v;
      } else if (b.kind == SurfaceKind::Rail) {
        o.kind = ObstacleKind::Rail;
        o.name = b.min.x() < scene.line.center_x ? "rail_near" : "rail_far";
      } else {
        continue;  // clutter: none in the cell simulation
      }
      obs.push_back(std::move(o));
    }
    notch_obstacles_.clear();
    target_.clear();
    for (std::size_t i = 0; i < obs.size(); ++i) {
      if (obs[i].kind == ObstacleKind::Notch) notch_obstacles_.push_back(static_cast<int>(i));
      if (target_stack >= 0 && (obs[i].name == "stack_" + std::to_string(target_stack) ||
                                obs[i].name == "notch_" + std::to_string(target_stack)))
        target_.push_back(static_cast<int>(i));
    }
    // Gripped at 65.4 N the stack is as tight as it packs in the box: the thesis's box takes
    // five stacks of 200 in L1 = 0.568 m, so each went in at its packed thickness.
    const double thickness = (held_thickness > 0 ? held_thickness : 0.155) * box_.packing_ratio;
    int wall_low = -1, wall_high = -1;
    for (std::size_t i = 0; i < obs.size(); ++i) {
      if (obs[i].name == "box_wall_low") wall_low = static_cast<int>(i);
      if (obs[i].name == "box_wall_high") wall_high = static_cast<int>(i);
    }
    // The allowed contacts of each phase (docs/cell-sim.md "Judging by physics").
    auto configure = [&](CollisionChecker& c, JudgePhase phase) {
      const bool holding = phase == JudgePhase::Lift || phase == JudgePhase::Place;
      if (phase != JudgePhase::Free)
        for (ToolPart jaw : {ToolPart::FixedJaw, ToolPart::MovingJaw}) c.allow(jaw, ObstacleKind::Line);
      if (phase == JudgePhase::Contact || holding)
        for (int o : target_)
          for (ToolPart part : {ToolPart::FixedJaw, ToolPart::MovingJaw, ToolPart::Body, ToolPart::HeldStack})
            c.allow(body_index(part), o);
      if (phase == JudgePhase::Lift) {
        c.allow(ToolPart::HeldStack, ObstacleKind::Belt);  // it stood on the belt until the lift
        c.allow(ToolPart::HeldStack, ObstacleKind::Line);
        c.allow(ToolPart::HeldStack, ObstacleKind::Notch);
      }
      if (phase == JudgePhase::Place) {
        c.allow(ToolPart::HeldStack, ObstacleKind::BoxFloor);
        c.allow(ToolPart::HeldStack, ObstacleKind::PlacedStacks);  // face to face, the fixed jaw between
        c.allow(ToolPart::FixedJaw, ObstacleKind::PlacedStacks);
      }
      if (phase == JudgePhase::Retract) c.allow(ToolPart::FixedJaw, ObstacleKind::PlacedStacks);
      if (phase == JudgePhase::Place || phase == JudgePhase::Retract) {
        // The box is five packed stacks long: the fixed jaw's plate goes down along the low
        // wall (the thesis's fixed jaw places "precisely at the edges of the cardboard box",
        // chapter 3), the last stack and the moving jaw press against the high wall.
        if (wall_low >= 0) c.allow(body_index(ToolPart::FixedJaw), wall_low);
        if (wall_high >= 0) {
          c.allow(body_index(ToolPart::MovingJaw), wall_high);
          c.allow(body_index(ToolPart::HeldStack), wall_high);
        }
      }
    };
    for (int ph = 0; ph < kJudgePhases; ++ph) {
      const auto phase = static_cast<JudgePhase>(ph);
      const bool holding = phase == JudgePhase::Lift || phase == JudgePhase::Place;
      const double opening = holding ? thickness : gripper_.stroke;
      CollisionChecker& c = checkers_[static_cast<std::size_t>(ph)].emplace(
          UrCollisionModel(chain_, gripper_, opening, thickness), obs);
      c.set_holding(holding);
      configure(c, phase);
      // The planner's check of a command that starts in this phase covers the moves the
      // cycle chains to it: the lift's chain goes on into the box (Place), the way out of
      // the box on to P_start (Free, whose contacts are a subset).
      CollisionChecker& pc = planners_[static_cast<std::size_t>(ph)].emplace(
          UrCollisionModel(chain_, gripper_, opening, thickness), obs);
      pc.set_holding(holding);
      configure(pc, phase);
      if (phase == JudgePhase::Lift) configure(pc, JudgePhase::Place);
      // The descent's jaw–notch clearance (1–2 mm by design, belt-synchronised) is the
      // intercept's and is judged on every executed sample; the planner checks a held,
      // blended hover sequence at its planning time, not where the notch is when it runs.
      if (phase == JudgePhase::Approach)
        for (ToolPart jaw : {ToolPart::FixedJaw, ToolPart::MovingJaw}) pc.allow(jaw, ObstacleKind::Notch);
      checks_[static_cast<std::size_t>(ph)].emplace(&pc, planning_params());
    }
    held_thickness_ = thickness;
  }

  /// The joints @p q at time @p t (s) while the command of state @p st runs. Returns the
  /// cause of a grip failure found at this sample (empty: none).
  std::string sample(double t, const JointVector& q, stackpick::CycleState st) {
    const JudgePhase ph = judge_phase(st);
    if (!q_.empty() && ph != phase_) flush_segment();
    if (!q_.empty() && t <= t_.back() + 1e-9) {
      q_.back() = q;  // the same instant again (an event): keep the newest
    } else {
      q_.push_back(q);
      t_.push_back(t);
    }
    phase_ = ph;
    ++stats_.samples;
    if (ph == JudgePhase::Approach) notch_clearance(t, q);
    return grip(t, q, st);
  }

  /// Checks the samples since the last check (the command that just ended); returns the
  /// cause of the first contact ("collision: wrist_3 / box_wall_low at t = … s, …"), or empty.
  std::string flush() {
    if (q_.size() < 2) return {};
    return flush_segment();
  }

  /// Drops the buffered samples without checking them (the world is about to change and
  /// they were already checked by flush()).
  void restart() {
    if (q_.empty()) return;
    const JointVector q = q_.back();
    const double t = t_.back();
    q_.assign(1, q);
    t_.assign(1, t);
  }

  /// A new pick: the grip history and the approach's notch contact flag start over.
  void new_attempt() {
    com_n_ = 0;
    notch_contact_ = false;
    grip_reported_ = false;
    attempt_notch_clearance_ = std::numeric_limits<double>::infinity();
  }

  /// m, the smallest jaw–notch-plate distance on the samples before the probe since the
  /// last new_attempt() (≤ 0: contact; infinity: none sampled).
  double attempt_notch_clearance() const { return attempt_notch_clearance_; }

  const JudgeStats& stats() const { return stats_; }
  /// The gripper's geometry.
  const stackpick::GripperGeometry& gripper() const { return gripper_; }

  /// The collision check the motion planner gets for a command issued in state @p st (its
  /// phase's allowed contacts, and those of the moves chained to it); valid until the next
  /// set_world().
  const stackpick::TransferObstacleCheck<double>* planning_check(stackpick::CycleState st) const {
    const auto& c = checks_[static_cast<std::size_t>(judge_phase(st))];
    return c ? &*c : nullptr;
  }

  /// The swept check's parameters for planning (CheckerObstacleCheck's defaults: clear by
  /// 0.1 mm, certified between the samples).
  static stackpick::SweptParams planning_params() {
    return stackpick::CheckerObstacleCheck<double>::default_params();
  }

 private:
  std::string flush_segment() {
    std::string cause;
    const stackpick::CollisionChecker& c = *checkers_[static_cast<std::size_t>(phase_)];
    if (q_.size() >= 2) {
      stackpick::SweptParams sp;
      const stackpick::SweptReport r = c.check_path(q_, t_, sp);
      stats_.exact_queries += r.exact_queries;
      stats_.sphere_queries += r.sphere_queries;
      stats_.bisections += r.bisections;
      if (r.min_evaluated < stats_.min_clearance) {
        stats_.min_clearance = r.min_evaluated;
        stats_.min_clearance_pair = c.pair_name(r.min_pair.pair);
        stats_.min_clearance_time = r.min_evaluated_time;
      }
      stats_.certified_clearance = std::min(stats_.certified_clearance, r.certified_clearance);
      if (!r.collision_free) {
        ++stats_.collisions;
        char buf[200];
        std::snprintf(buf, sizeof buf, "collision: %s at t = %.3f s (deepest %.1f mm at t = %.3f s: %s)",
                      c.pair_name(r.first_contact.pair).c_str(), r.first_contact_time, -1e3 * r.min_evaluated,
                      r.min_evaluated_time, c.pair_name(r.min_pair.pair).c_str());
        cause = buf;
        if (phase_ == JudgePhase::Approach) {
          const auto& o = c.obstacles()[static_cast<std::size_t>(r.first_contact.pair.other)];
          if (!r.first_contact.pair.self && o.kind == stackpick::ObstacleKind::Notch && !notch_contact_) {
            notch_contact_ = true;
            ++stats_.notch_contacts;
          }
        }
      }
    }
    restart();
    return cause;
  }

  void notch_clearance(double t, const JointVector& q) {
    const stackpick::CollisionChecker& c = *checkers_[static_cast<std::size_t>(JudgePhase::Approach)];
    const stackpick::Posed tool = chain_.forward(q);
    stackpick::UrBodies bodies;
    bool posed = false;
    for (int o : notch_obstacles_) {
      const auto& ob = c.obstacles()[static_cast<std::size_t>(o)];
      const Eigen::Vector3d centre = ob.box.center + ob.velocity * t;
      if ((centre - tool.translation()).norm() > 0.3) continue;  // far: the jaws cannot be near it
      if (!posed) c.model().pose(q, bodies), posed = true;
      for (stackpick::ToolPart jaw : {stackpick::ToolPart::FixedJaw, stackpick::ToolPart::MovingJaw}) {
        const stackpick::CollisionPair p{stackpick::body_index(jaw), o, false};
        const double d = c.pair_distance(bodies, p, t).distance;
        attempt_notch_clearance_ = std::min(attempt_notch_clearance_, d);
        if (d < stats_.min_notch_clearance) {
          stats_.min_notch_clearance = d;
          stats_.min_notch_time = t;
        }
      }
    }
  }

  std::string grip(double t, const JointVector& q, stackpick::CycleState st) {
    using stackpick::CycleState;
    const bool held =
        st == CycleState::Lifting || st == CycleState::MovingToPrePlace || st == CycleState::MovingToPlace;
    const bool history = held || st == CycleState::Grasping;
    if (!history) {
      com_n_ = 0;
      return {};
    }
    const stackpick::Posed T = chain_.forward(q);
    const Eigen::Vector3d tool_com(0, held_thickness_ / 2,
                                   gripper_.envelope_height / 2 - gripper_.grasp_depth);
    const Eigen::Vector3d p = T * tool_com;
    if (com_n_ > 0 && t <= com_t_[(com_n_ - 1) % 3] + 1e-6) return {};  // the same instant
    com_t_[com_n_ % 3] = t;
    com_p_[com_n_ % 3] = p;
    com_R_[com_n_ % 3] = T.linear();
    ++com_n_;
    if (com_n_ < 3 || !held) return {};
    const std::size_t i0 = (com_n_ - 3) % 3, i1 = (com_n_ - 2) % 3, i2 = (com_n_ - 1) % 3;
    const double t0 = com_t_[i0], t1 = com_t_[i1], t2 = com_t_[i2];
    const Eigen::Vector3d a =
        2.0 * ((com_p_[i2] - com_p_[i1]) / (t2 - t1) - (com_p_[i1] - com_p_[i0]) / (t1 - t0)) / (t2 - t0);
    Eigen::Vector3d f;
    const double m = stackpick::grip_margin(com_R_[i1], a, grip_, f);
    stats_.peak_stack_acceleration = std::max(stats_.peak_stack_acceleration, a.norm());
    if (m < stats_.grip_margin) {
      stats_.grip_margin = m;
      stats_.grip_margin_time = t1;
    }
    if (m >= 1.0 || grip_reported_) return {};
    grip_reported_ = true;
    char buf[160];
    std::snprintf(buf, sizeof buf, "grip: slip, margin %.2f at t = %.3f s (stack acceleration %.1f m/s^2)", m,
                  t1, a.norm());
    return buf;
  }

  stackpick::SerialChain<6, double> chain_;
  stackpick::GripperGeometry gripper_;
  stackpick::InclinedBoxd box_;
  stackpick::GripParams grip_;
  std::array<std::optional<stackpick::CollisionChecker>, kJudgePhases> checkers_, planners_;
  std::array<std::optional<stackpick::CheckerObstacleCheck<double>>, kJudgePhases> checks_;
  std::vector<int> notch_obstacles_, target_;
  double held_thickness_ = 0.155;
  double attempt_notch_clearance_ = std::numeric_limits<double>::infinity();
  std::vector<JointVector> q_;
  std::vector<double> t_;
  JudgePhase phase_ = JudgePhase::Free;
  bool notch_contact_ = false, grip_reported_ = false;
  std::array<double, 3> com_t_{};
  std::array<Eigen::Vector3d, 3> com_p_{};
  std::array<Eigen::Matrix3d, 3> com_R_{};
  std::size_t com_n_ = 0;
  JudgeStats stats_;
};

}  // namespace cellsim
