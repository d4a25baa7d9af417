// 12: checking a UR10 pick trajectory against the reference cell (stackpick::collision).
//
// The arm waits at P_start, moves (a joint-space quintic at 5 rad/s² peak) to the hover
// pose of an intercept plan, descends behind notch 0 of a line riding a 0.019 m/s belt,
// grips, lifts and carries the stack to the inclined box, all sampled at 500 Hz. The
// descent runs twice: the thesis's fixed-point descent and the belt-synchronised one
// (pick/synchronised_approach.hpp). Each trajectory is checked with the swept checker
// (no contact between samples is missed) against belt, rails, line, notch plates, box,
// camera and mount, with the allowed contacts named; the carry is also checked for grip
// (thesis 3.1) and stroke. Prints the minimum clearance and the closest pair.
//
//   12_collision_check [--speed V] [--svg FILE] [--help]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include <stackpick/collision.hpp>
#include <stackpick/kinematics/ur.hpp>
#include <stackpick/kinematics/ur_ik.hpp>
#include <stackpick/packing/inclined_box.hpp>
#include <stackpick/pick/intercept.hpp>
#include <stackpick/pick/synchronised_approach.hpp>

namespace {

using namespace stackpick;
using Q = Eigen::Matrix<double, 6, 1>;

struct Trajectory {
  std::vector<Q> q;
  std::vector<double> t;
};

// Joint-space quintic (rest to rest) from the last sample to q1, as fast as a peak joint
// acceleration of acc (rad/s²) and the chain's speed limits allow, at step dt.
void joint_move(Trajectory& tr, const Q& q1, const SerialChain<6, double>& chain, double acc, double dt) {
  const Q q0 = tr.q.back();
  const Q d = q1 - q0;
  double T = 0.2;
  for (int i = 0; i < 6; ++i) {
    T = std::max(T, std::sqrt(5.7735 * std::abs(d(i)) / acc));  // peak acceleration 10/√3·Δ/T²
    T = std::max(T, 1.875 * std::abs(d(i)) / chain.limits().max_velocity(i));  // peak speed 15/8·Δ/T
  }
  const int n = static_cast<int>(std::ceil(T / dt));
  const double t0 = tr.t.back();
  for (int k = 1; k <= n; ++k) {
    const double s = static_cast<double>(k) / n, h = s * s * s * (10 - 15 * s + 6 * s * s);
    tr.q.push_back(q0 + h * d);
    tr.t.push_back(t0 + k * T / n);
  }
}

// A tool path given as poses at times, through IK nearest to the previous sample.
template <typename PoseAt>
bool follow(Trajectory& tr, const UrInverseKinematics<double>& ik, double t_end, double dt, PoseAt pose_at) {
  double t = tr.t.back();
  while (t < t_end - 1e-12) {
    t = std::min(t + dt, t_end);
    const auto q = ik.nearest(pose_at(t), tr.q.back());
    if (!q) return false;
    tr.q.push_back(*q);
    tr.t.push_back(t);
  }
  return true;
}

// The IK solution with the elbow highest (the arm arching over what it reaches into),
// each joint the 2π-equivalent nearest the current joints.
std::optional<Q> elbow_up(const UrInverseKinematics<double>& ik, const UrCollisionModel& model,
                          const Posed& goal, const Q& near) {
  const auto sol = ik.solve_near(goal, near, near(5));
  std::optional<Q> best;
  double best_z = -1e9;
  for (int k = 0; k < sol.count; ++k) {
    std::array<Posed, 7> F;
    model.dh_frames(sol.q[static_cast<std::size_t>(k)], F);
    if (F[2].translation().z() > best_z + 1e-9) {
      best_z = F[2].translation().z();
      best = sol.q[static_cast<std::size_t>(k)];
    }
  }
  return best;
}

void print_report(const CollisionChecker& c, const SweptReport& r, const char* what) {
  std::printf("%s:\n", what);
  if (r.collision_free)
    std::printf("  collision free; certified clearance >= %.2f mm everywhere between samples\n",
                1e3 * r.certified_clearance);
  else
    std::printf("  CONTACT at t = %.3f s: %s (distance %.2f mm)\n", r.first_contact_time,
                c.pair_name(r.first_contact.pair).c_str(), 1e3 * r.first_contact.distance);
  std::printf("  min clearance evaluated %.2f mm at t = %.3f s: %s\n", 1e3 * r.min_evaluated,
              r.min_evaluated_time, c.pair_name(r.min_pair.pair).c_str());
  std::printf("  cost: %ld exact distance queries, %ld bounding-sphere bounds, %ld bisections\n",
              r.exact_queries, r.sphere_queries, r.bisections);
}

void help() {
  std::printf(
      "12_collision_check: checks a UR10 pick trajectory (P_start -> hover -> descent behind a moving\n"
      "notch, then lift and carry to the inclined box) against the reference cell.\n\n"
      "  --speed V   belt speed in m/s (default 0.019; the thesis tested 0.014-0.024)\n"
      "  --tool-length L  flange to jaw tip in m (default 0.25, the cell simulation's)\n"
      "  --svg FILE  write the clearance of the closest pairs over time as an SVG\n"
      "  --help      this text\n\n"
      "Prints, for the fixed-point and the belt-synchronised descent, whether the swept path is\n"
      "collision free, the minimum clearance and its pair, and the carry's grip margin.\n"
      "Exit code 0 when the belt-synchronised approach is collision free (the carry's findings are\n"
      "reported, not judged), 1 when it is not or no plan exists, 2 for bad arguments.\n");
}

}  // namespace

int main(int argc, char** argv) {
  double speed = 0.019;
  double tool_length = GripperGeometry{}.tool_length;
  std::string svg;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h")) {
      help();
      return 0;
    } else if (!std::strcmp(argv[i], "--speed") && i + 1 < argc) {
      speed = std::atof(argv[++i]);
    } else if (!std::strcmp(argv[i], "--tool-length") && i + 1 < argc) {
      tool_length = std::atof(argv[++i]);
    } else if (!std::strcmp(argv[i], "--svg") && i + 1 < argc) {
      svg = argv[++i];
    } else {
      std::fprintf(stderr, "12_collision_check: unknown argument '%s' (see --help)\n", argv[i]);
      return 2;
    }
  }
  if (!(tool_length > 0.16 && tool_length < 0.6)) {
    std::fprintf(stderr, "12_collision_check: --tool-length must be in (0.16, 0.6) m\n");
    return 2;
  }
  if (!(speed > 0.002 && speed < 0.2)) {
    std::fprintf(stderr, "12_collision_check: --speed must be in (0.002, 0.2) m/s\n");
    return 2;
  }

  // The arm with the thesis's gripper: TCP at the fixed jaw's tip, 0.25 m along the flange z.
  GripperGeometry gripper;
  gripper.tool_length = tool_length;
  SerialChain<6, double> ur = ur10();
  Posed flange_T_tool = Posed::Identity();
  flange_T_tool.translation() = Eigen::Vector3d(0, 0, gripper.tool_length);
  ur.set_tool(flange_T_tool);
  const UrInverseKinematics<double> ik(ur);

  // The reference cell; the line's notch 0 will be near y = 0.06 at t1.
  CellLayout layout;
  layout.belt_speed = speed;
  layout.line_leading_y = 0.10 + (0.019 - speed) * 6.0;
  layout.placed_length = 0.15;  // one stack already in the box
  const std::vector<Obstacle> obstacles = cell_obstacles(layout);
  const std::vector<double> notch_y = notch_positions_y(layout);
  const EnvelopeGeometryd env = layout.envelope;
  int notch0 = 0;
  for (std::size_t o = 0; o < obstacles.size(); ++o)
    if (obstacles[o].name == "notch_0") notch0 = static_cast<int>(o);

  NotchObservationd notch;
  notch.position =
      Eigen::Vector3d(layout.belt_center_x - env.width / 2 - env.notch_offset / 2, notch_y[0], env.height);
  notch.time = 0.0;
  notch.position_std = 0.0005;
  ConveyorEstimated belt;
  belt.velocity = Eigen::Vector3d(0, speed, 0);
  belt.velocity_std = 0.00005;
  Posed start = Posed::Identity();
  start.linear() = Eigen::Vector3d(-1, 1, -1).asDiagonal();
  start.translation() = Eigen::Vector3d(0.45, 0.0, 0.5);
  Q seed;
  seed << 2.77, -1.62, 1.44, 1.75, 1.5708, -1.94;  // elbow up, facing the belt (+x_W)
  const auto q_start = elbow_up(ik, UrCollisionModel(ur), start, seed);
  const InterceptPland plan = plan_intercept(notch, belt, 0.0, start);
  if (!q_start || plan.status != InterceptStatus::Ok) {
    std::fprintf(stderr, "12_collision_check: no plan (%s)\n", to_string(plan.status));
    return 1;
  }
  const double dt = 0.002;  // the UR controller's 500 Hz
  const double acc = 5.0;   // rad/s², UR's ur_moveit_config limit (the cell simulation's fast table)
  int exit_code = 0;
  std::vector<std::pair<std::string, std::vector<std::pair<double, double>>>> curves;

  for (DescentMode mode : {DescentMode::FixedPoint, DescentMode::BeltSynchronised}) {
    const SynchronisedDescentd descent = plan_descent(plan, mode);
    // --- approach: P_start -> hover (joint move), wait/track at hover height, descend ---
    Trajectory app;
    app.q.push_back(*q_start);
    app.t.push_back(0.0);
    const double arrive = plan.hover_move.duration;
    const auto q_hover = ik.nearest(descent.pose_at(arrive), *q_start);
    if (!q_hover) return 1;
    joint_move(app, *q_hover, ur, acc, dt);
    if (!follow(app, ik, plan.t1, dt, [&](double t) { return descent.pose_at(t); })) return 1;

    CollisionChecker checker(UrCollisionModel(ur, gripper, 0.2, env.stack_thickness()), obstacles);
    // Allowed: the jaws' leading edge runs along the line's near face (they touch only the
    // notch by design, docs/pick.md), so jaws vs line slabs are allowed contacts; the
    // notch plates stay checked.
    for (ToolPart jaw : {ToolPart::FixedJaw, ToolPart::MovingJaw}) checker.allow(jaw, ObstacleKind::Line);
    const SweptReport r = checker.check_path(app.q, app.t);
    std::printf("\n== approach with the %s descent (belt %.3f m/s, %zu samples over %.2f s)\n",
                to_string(mode), speed, app.q.size(), app.t.back());
    print_report(checker, r, "  swept check");
    if (mode == DescentMode::BeltSynchronised && !r.collision_free) exit_code = 1;
    // Clearance of the fixed jaw to notch 0 over the descent, sampled for the plot.
    std::vector<std::pair<double, double>> curve;
    for (std::size_t k = 0; k < app.q.size(); k += 5)
      if (app.t[k] >= descent.t_start - 0.5) {
        UrBodies b;
        checker.model().pose(app.q[k], b);
        const CollisionPair p{body_index(ToolPart::FixedJaw), notch0, false};
        curve.push_back({app.t[k], 1e3 * checker.pair_distance(b, p, app.t[k]).distance});
      }
    curves.push_back({to_string(mode), curve});

    if (mode != DescentMode::BeltSynchronised) continue;
    // --- carry: grip, lift 0.2 m with the belt, movej to pre-place, line into the box ---
    Trajectory carry;
    carry.q.push_back(app.q.back());
    carry.t.push_back(app.t.back());
    const Posed touchdown = descent.pose_at(plan.t1);
    const double t_lift = 1.0;
    follow(carry, ik, plan.t1 + t_lift, dt, [&](double t) {
      Posed P = touchdown;
      const double s = (t - plan.t1) / t_lift, h = s * s * s * (10 - 15 * s + 6 * s * s);
      P.translation() += belt.velocity * (t - plan.t1) + Eigen::Vector3d(0, 0, 0.2 * h);
      return P;
    });
    const std::size_t lift_end = carry.q.size() - 1;
    const PlacePosesd place = place_poses(layout.box, layout.placed_length, env);
    const auto q_pre = elbow_up(ik, UrCollisionModel(ur), place.pre_place, carry.q.back());
    if (!q_pre) return 1;
    joint_move(carry, *q_pre, ur, acc, dt);
    const double t_in0 = carry.t.back(), t_in = 1.5;
    follow(carry, ik, t_in0 + t_in, dt, [&](double t) {
      const double s = (t - t_in0) / t_in, h = s * s * s * (10 - 15 * s + 6 * s * s);
      Posed P = place.pre_place;
      P.translation() += h * (place.place.translation() - place.pre_place.translation());
      return P;
    });
    // Allowed contacts, phase by phase. Lift: the gripped stack (slab 0 and notch 0, which
    // the obstacle list still has riding the belt) with everything of the gripper, and the
    // held stack sliding out along its neighbours (line slabs, notches). Transfer and place:
    // the gripped stack still, the held stack against the box floor it is lowered onto, the
    // fixed jaw against the stacks already placed (it slides down along them).
    auto held_checker = [&](bool lifting) {
      CollisionChecker c(UrCollisionModel(ur, gripper, env.stack_thickness(), env.stack_thickness()),
                         obstacles);
      c.set_holding(true);
      for (std::size_t o = 0; o < c.obstacles().size(); ++o) {
        const std::string& n = c.obstacles()[o].name;
        if (n == "stack_0" || n == "notch_0")
          for (ToolPart part : {ToolPart::FixedJaw, ToolPart::MovingJaw, ToolPart::Body, ToolPart::HeldStack})
            c.allow(body_index(part), static_cast<int>(o));
      }
      for (ToolPart jaw : {ToolPart::FixedJaw, ToolPart::MovingJaw}) c.allow(jaw, ObstacleKind::Line);
      if (lifting) {
        c.allow(ToolPart::HeldStack, ObstacleKind::Line);
        c.allow(ToolPart::HeldStack, ObstacleKind::Notch);
      } else {
        c.allow(ToolPart::HeldStack, ObstacleKind::BoxFloor);
        c.allow(ToolPart::FixedJaw, ObstacleKind::PlacedStacks);
        c.allow(ToolPart::HeldStack, ObstacleKind::PlacedStacks);  // face to face, the fixed jaw between
      }
      return c;
    };
    const std::vector<Q> lift_q(carry.q.begin(), carry.q.begin() + lift_end + 1);
    const std::vector<double> lift_t(carry.t.begin(), carry.t.begin() + lift_end + 1);
    const std::vector<Q> move_q(carry.q.begin() + lift_end, carry.q.end());
    const std::vector<double> move_t(carry.t.begin() + lift_end, carry.t.end());
    const CollisionChecker lift_checker = held_checker(true), move_checker = held_checker(false);
    const SweptReport rl = lift_checker.check_path(lift_q, lift_t);
    const SweptReport rc = move_checker.check_path(move_q, move_t);
    std::printf("\n== carry to the box, holding %d envelopes (%zu samples over %.2f s)\n",
                env.envelopes_per_stack, carry.q.size(), carry.t.back() - carry.t.front());
    print_report(lift_checker, rl, "  swept check, lift (held stack may slide along the line)");
    print_report(move_checker, rc, "  swept check, transfer and place (held stack may touch the box floor)");
    // Grip along the carry (thesis 3.1): the stack's centre of mass in the tool frame.
    const Eigen::Vector3d com(0, env.stack_thickness() / 2, env.height / 2 - gripper.grasp_depth);
    std::vector<Q> uniform(carry.q.begin(), carry.q.end());
    const GripReport g = check_grip(ur, uniform, dt, com);
    std::printf(
        "  grip: mass %.2f kg, thickness %.3f m (stroke margin %.3f m), peak acceleration %.2f m/s^2,\n"
        "        lowest grip margin %.2f at t = %.3f s (needs >= 1; holding still: 2.00 = the thesis's S)\n",
        g.mass, g.thickness, g.stroke_margin, g.peak_acceleration, g.min_margin,
        carry.t.front() + g.time_of_min);
  }

  if (!svg.empty()) {
    std::ofstream f(svg);
    if (!f) {
      std::fprintf(stderr, "12_collision_check: cannot write %s\n", svg.c_str());
      return 2;
    }
    // A minimal line plot: fixed jaw to notch 0 clearance (mm) over the end of the approach.
    const double W = 640, H = 360, x0 = 50, y0 = 20, w = W - 70, h = H - 60;
    double tmin = 1e9, tmax = -1e9, dmin = -3, dmax = 20;
    for (const auto& c : curves)
      for (const auto& p : c.second) tmin = std::min(tmin, p.first), tmax = std::max(tmax, p.first);
    auto X = [&](double t) { return x0 + w * (t - tmin) / (tmax - tmin); };
    auto Y = [&](double d) { return y0 + h * (1 - (std::clamp(d, dmin, dmax) - dmin) / (dmax - dmin)); };
    f << "<svg xmlns='http://www.w3.org/2000/svg' width='" << W << "' height='" << H << "'>\n"
      << "<rect width='100%' height='100%' fill='white'/>\n"
      << "<line x1='" << x0 << "' y1='" << Y(0) << "' x2='" << x0 + w << "' y2='" << Y(0)
      << "' stroke='gray'/>\n"
      << "<text x='" << x0
      << "' y='14' font-size='12'>fixed jaw to notch 0 clearance (mm, clipped to [-3, 20]) vs time "
         "(s)</text>\n";
    const char* colours[] = {"#c0392b", "#2471a3"};
    for (std::size_t i = 0; i < curves.size(); ++i) {
      f << "<polyline fill='none' stroke='" << colours[i % 2] << "' points='";
      for (const auto& p : curves[i].second) f << X(p.first) << "," << Y(p.second) << " ";
      f << "'/>\n<text x='" << x0 + 10 << "' y='" << y0 + 20 + 16 * static_cast<double>(i)
        << "' font-size='12' fill='" << colours[i % 2] << "'>" << curves[i].first << "</text>\n";
    }
    f << "</svg>\n";
    std::printf("\nwrote %s\n", svg.c_str());
  }
  return exit_code;
}
