// stackpick::collision against FCL 0.7 (MoveIt's default checker) in the same run: the
// three primitive distance queries on seeded random pairs (typical), on near-touching
// thin plates (the jaw against a 0.775 mm notch, GJK's hard case) and on overlapping
// pairs; and the cost of checking one whole pick cycle's 500 Hz trajectory.
#include <cmath>
#include <cstdio>
#include <optional>
#include <memory>
#include <random>
#include <vector>

#include <stackpick/collision.hpp>
#include <stackpick/kinematics/ur.hpp>
#include <stackpick/kinematics/ur_ik.hpp>
#include <stackpick/packing/inclined_box.hpp>
#include <stackpick/planning/transfer.hpp>

#include "bench_main.hpp"

#if defined(STACKPICK_HAVE_FCL)
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/distance.h>
#endif

namespace {
using namespace stackpick;
using Q = Eigen::Matrix<double, 6, 1>;

Eigen::Matrix3d random_rotation(std::mt19937_64& g) {
  std::normal_distribution<double> n;
  Eigen::Quaterniond q(n(g), n(g), n(g), n(g));
  return q.normalized().toRotationMatrix();
}

struct Pairs {
  std::vector<Capsuled> ca, cb;
  std::vector<Obbd> ba, bb;
};

// kind 0: random in a 0.8 m cube; 1: thin plates 0.1 mm apart (jaw vs notch);
// 2: overlapping (same centre region).
Pairs make_pairs(int kind) {
  std::mt19937_64 g(42 + static_cast<unsigned>(kind));
  std::uniform_real_distribution<double> u(-1, 1), s(0.0004, 0.25), r(0.005, 0.1);
  Pairs p;
  for (int i = 0; i < 512; ++i) {
    const double spread = kind == 2 ? 0.02 : 0.4;
    Capsuled a, b;
    for (Capsuled* c : {&a, &b}) {
      const Eigen::Vector3d m(spread * u(g), spread * u(g), spread * u(g));
      const Eigen::Vector3d d = random_rotation(g).col(0) * 0.2 * (1 + u(g));
      c->p0 = m - d / 2;
      c->p1 = m + d / 2;
      c->radius = r(g);
    }
    p.ca.push_back(a);
    p.cb.push_back(b);
    Obbd x, y;
    if (kind == 1) {
      const Eigen::Matrix3d R = random_rotation(g);
      x.rotation = y.rotation = R;
      x.half_extents = Eigen::Vector3d(0.035, 0.002, 0.075);         // the fixed jaw
      y.half_extents = Eigen::Vector3d(0.12, 0.000775 / 2, 0.0525);  // the notch envelope
      x.center = Eigen::Vector3d(u(g), u(g), u(g)) * 0.3;
      y.center = x.center + R * Eigen::Vector3d(0.01 * u(g), 0.002 + 0.000775 / 2 + 0.0001, 0.01 * u(g));
      y.rotation = R * Eigen::AngleAxisd(0.05 * u(g), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    } else {
      for (Obbd* o : {&x, &y}) {
        o->center = Eigen::Vector3d(spread * u(g), spread * u(g), spread * u(g));
        o->rotation = random_rotation(g);
        o->half_extents = Eigen::Vector3d(s(g), s(g), s(g));
      }
    }
    p.ba.push_back(x);
    p.bb.push_back(y);
  }
  return p;
}

const Pairs& pairs(int kind) {
  static const Pairs p[3] = {make_pairs(0), make_pairs(1), make_pairs(2)};
  return p[kind];
}

void BM_Ours_CapsuleCapsule(benchmark::State& st) {
  const Pairs& p = pairs(static_cast<int>(st.range(0)));
  std::size_t i = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(distance(p.ca[i & 511], p.cb[i & 511]).distance);
    ++i;
  }
}
void BM_Ours_CapsuleBox(benchmark::State& st) {
  const Pairs& p = pairs(static_cast<int>(st.range(0)));
  std::size_t i = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(distance(p.ca[i & 511], p.bb[i & 511]).distance);
    ++i;
  }
}
void BM_Ours_BoxBox(benchmark::State& st) {
  const Pairs& p = pairs(static_cast<int>(st.range(0)));
  std::size_t i = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(distance(p.ba[i & 511], p.bb[i & 511]).distance);
    ++i;
  }
}
BENCHMARK(BM_Ours_CapsuleCapsule)->Arg(0)->Arg(2);
BENCHMARK(BM_Ours_CapsuleBox)->Arg(0)->Arg(2);
BENCHMARK(BM_Ours_BoxBox)->Arg(0)->Arg(1)->Arg(2);

#if defined(STACKPICK_HAVE_FCL)
struct FclPairs {
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> ca, cb, ba, bb;
};
std::unique_ptr<fcl::CollisionObjectd> fcl_of(const Capsuled& c) {
  const Eigen::Vector3d axis = c.p1 - c.p0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = (c.p0 + c.p1) / 2;
  T.linear() =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis.normalized()).toRotationMatrix();
  return std::make_unique<fcl::CollisionObjectd>(std::make_shared<fcl::Capsuled>(c.radius, axis.norm()), T);
}
std::unique_ptr<fcl::CollisionObjectd> fcl_of(const Obbd& b) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = b.center;
  T.linear() = b.rotation;
  const Eigen::Vector3d s = 2 * b.half_extents;
  return std::make_unique<fcl::CollisionObjectd>(std::make_shared<fcl::Boxd>(s.x(), s.y(), s.z()), T);
}
const FclPairs& fcl_pairs(int kind) {
  static FclPairs f[3];
  static bool made[3] = {false, false, false};
  if (!made[kind]) {
    const Pairs& p = pairs(kind);
    for (int i = 0; i < 512; ++i) {
      f[kind].ca.push_back(fcl_of(p.ca[static_cast<std::size_t>(i)]));
      f[kind].cb.push_back(fcl_of(p.cb[static_cast<std::size_t>(i)]));
      f[kind].ba.push_back(fcl_of(p.ba[static_cast<std::size_t>(i)]));
      f[kind].bb.push_back(fcl_of(p.bb[static_cast<std::size_t>(i)]));
    }
    made[kind] = true;
  }
  return f[kind];
}
double fcl_dist(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b) {
  fcl::DistanceRequestd req;
  fcl::DistanceResultd res;
  fcl::distance(&a, &b, req, res);
  return res.min_distance;
}
void BM_Fcl_CapsuleCapsule(benchmark::State& st) {
  const FclPairs& p = fcl_pairs(static_cast<int>(st.range(0)));
  std::size_t i = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(fcl_dist(*p.ca[i & 511], *p.cb[i & 511]));
    ++i;
  }
}
void BM_Fcl_CapsuleBox(benchmark::State& st) {
  const FclPairs& p = fcl_pairs(static_cast<int>(st.range(0)));
  std::size_t i = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(fcl_dist(*p.ca[i & 511], *p.bb[i & 511]));
    ++i;
  }
}
void BM_Fcl_BoxBox(benchmark::State& st) {
  const FclPairs& p = fcl_pairs(static_cast<int>(st.range(0)));
  std::size_t i = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(fcl_dist(*p.ba[i & 511], *p.bb[i & 511]));
    ++i;
  }
}
BENCHMARK(BM_Fcl_CapsuleCapsule)->Arg(0)->Arg(2);
BENCHMARK(BM_Fcl_CapsuleBox)->Arg(0)->Arg(2);
BENCHMARK(BM_Fcl_BoxBox)->Arg(0)->Arg(1)->Arg(2);
STACKPICK_BENCH_RATIO("capsule-capsule distance, random pairs, FCL / ours", "BM_Fcl_CapsuleCapsule/0",
                      "BM_Ours_CapsuleCapsule/0");
STACKPICK_BENCH_RATIO("capsule-capsule distance, overlapping, FCL / ours", "BM_Fcl_CapsuleCapsule/2",
                      "BM_Ours_CapsuleCapsule/2");
STACKPICK_BENCH_RATIO("capsule-box distance, random pairs, FCL / ours", "BM_Fcl_CapsuleBox/0",
                      "BM_Ours_CapsuleBox/0");
STACKPICK_BENCH_RATIO("capsule-box distance, overlapping, FCL / ours", "BM_Fcl_CapsuleBox/2",
                      "BM_Ours_CapsuleBox/2");
STACKPICK_BENCH_RATIO("box-box distance, random pairs, FCL / ours", "BM_Fcl_BoxBox/0", "BM_Ours_BoxBox/0");
STACKPICK_BENCH_RATIO("box-box distance, jaw 0.1 mm from notch, FCL / ours", "BM_Fcl_BoxBox/1",
                      "BM_Ours_BoxBox/1");
STACKPICK_BENCH_RATIO("box-box distance, overlapping, FCL / ours", "BM_Fcl_BoxBox/2", "BM_Ours_BoxBox/2");
#endif

// One pick cycle's 500 Hz joint trajectory (≈ 21 s): P_start → hover → descent → lift →
// pre-place → into the box → out → P_start, joint-space quintics and IK lines.
struct Cycle {
  std::vector<Q> q;
  std::vector<double> t;
  std::unique_ptr<CollisionChecker> checker;
  // the cycle's moves as the executor plans them: start joints, goal pose, duration
  std::vector<Q> leg_start;
  std::vector<Posed> leg_goal;
  std::vector<double> leg_duration;
  std::unique_ptr<UrInverseKinematics<double>> planner_ik;
  Cycle() {
    SerialChain<6, double> ur = ur10();
    GripperGeometry gripper;
    gripper.tool_length = 0.32;  // 0.25 m puts the wrist into the box wall (docs/collision.md)
    Posed tool = Posed::Identity();
    tool.translation() = Eigen::Vector3d(0, 0, gripper.tool_length);
    ur.set_tool(tool);
    const UrInverseKinematics<double> ik(ur);
    CellLayout layout;
    layout.placed_length = 0.15;
    std::vector<Obstacle> obs = cell_obstacles(layout);
    checker = std::make_unique<CollisionChecker>(UrCollisionModel(ur, gripper), obs);
    // The jaws go into the line and the placed stacks (gripping, placing): allowed.
    for (ToolPart jaw : {ToolPart::FixedJaw, ToolPart::MovingJaw}) {
      checker->allow(jaw, ObstacleKind::Line);
      checker->allow(jaw, ObstacleKind::Notch);
      checker->allow(jaw, ObstacleKind::PlacedStacks);
    }
    auto pose = [](const Eigen::Matrix3d& R, const Eigen::Vector3d& p) {
      Posed T = Posed::Identity();
      T.linear() = R;
      T.translation() = p;
      return T;
    };
    const Eigen::Matrix3d down = Eigen::Vector3d(-1, 1, -1).asDiagonal();
    const PlacePosesd place = place_poses(layout.box, layout.placed_length);
    const std::vector<std::pair<Posed, double>> goals = {{pose(down, {0.45, 0.0, 0.5}), 0.0},
                                                         {pose(down, {0.67, 0.0, 0.185}), 3.0},
                                                         {pose(down, {0.67, 0.0, 0.085}), 2.0},
                                                         {pose(down, {0.67, 0.05, 0.3}), 2.0},
                                                         {place.pre_place, 5.0},
                                                         {place.place, 2.0},
                                                         {place.pre_place, 2.0},
                                                         {pose(down, {0.45, 0.0, 0.5}), 5.0}};
    Q seed;
    seed << 2.77, -1.62, 1.44, 1.75, 1.5708, -1.94;  // elbow up, facing the belt (+x_W)
    // The IK solution with the elbow highest, nearest the current joints.
    auto elbow_up = [&](const Posed& goal, const Q& near) {
      const auto sol = ik.solve_near(goal, near, near(5));
      Q best = near;
      double best_z = -1e9;
      for (int k = 0; k < sol.count; ++k) {
        std::array<Posed, 7> F;
        checker->model().dh_frames(sol.q[static_cast<std::size_t>(k)], F);
        if (F[2].translation().z() > best_z + 1e-9) {
          best_z = F[2].translation().z();
          best = sol.q[static_cast<std::size_t>(k)];
        }
      }
      return best;
    };
    Q qc = *ik.nearest(goals[0].first, seed);
    q.push_back(qc);
    t.push_back(0.0);
    for (std::size_t k = 1; k < goals.size(); ++k) {
      const auto qg =
          k == 4 ? std::optional<Q>(elbow_up(goals[k].first, qc)) : ik.nearest(goals[k].first, qc);
      const double T = goals[k].second;
      leg_start.push_back(qc);
      leg_goal.push_back(goals[k].first);
      leg_duration.push_back(T);
      const int n = static_cast<int>(T / 0.002);
      for (int i = 1; i <= n; ++i) {
        const double s = double(i) / n, h = s * s * s * (10 - 15 * s + 6 * s * s);
        q.push_back(qc + h * (*qg - qc));
        t.push_back(t.back() + 0.002);
      }
      qc = *qg;
    }
    planner_ik = std::make_unique<UrInverseKinematics<double>>(ur);
    const SweptReport r = checker->check_path(q, t);
    if (!r.collision_free)
      std::fprintf(stderr, "collision_bench: the cycle has a contact at t = %.3f s (%s)\n",
                   r.first_contact_time, checker->pair_name(r.first_contact.pair).c_str());
  }
};
const Cycle& cycle() {
  static const Cycle c;
  return c;
}

void BM_Ours_CycleSwept(benchmark::State& st) {
  const Cycle& c = cycle();
  long queries = 0;
  for (auto _ : st) {
    const SweptReport r = c.checker->check_path(c.q, c.t);
    queries = r.exact_queries;
    benchmark::DoNotOptimize(r.collision_free);
  }
  st.counters["samples"] = static_cast<double>(c.q.size());
  st.counters["exact_queries"] = static_cast<double>(queries);
  st.counters["pairs"] = static_cast<double>(c.checker->pairs().size());
  st.counters["collision_free"] = c.checker->check_path(c.q, c.t).collision_free ? 1.0 : 0.0;
}
BENCHMARK(BM_Ours_CycleSwept)->Unit(benchmark::kMillisecond);

// Every pair at every sample with our distances (what a per-sample check costs; it also
// misses contacts between samples).
void BM_Ours_CycleEverySample(benchmark::State& st) {
  const Cycle& c = cycle();
  for (auto _ : st) {
    double m = 1e9;
    for (std::size_t k = 0; k < c.q.size(); ++k)
      m = std::min(m, c.checker->clearance(c.q[k], c.t[k]).closest.distance);
    benchmark::DoNotOptimize(m);
  }
}
BENCHMARK(BM_Ours_CycleEverySample)->Unit(benchmark::kMillisecond)->Iterations(2);

// The same cycle's own planning: plan_transfer() (500 Hz IK along each move, joint limits,
// the joint-space fallback; no collision check) for its seven moves, as the executor plans
// them. Against BM_Ours_CycleSwept: what checking the whole cycle costs beside planning it.
void BM_Ours_CyclePlanning(benchmark::State& st) {
  const Cycle& c = cycle();
  std::size_t samples = 0;
  for (auto _ : st) {
    samples = 0;
    for (std::size_t k = 0; k < c.leg_goal.size(); ++k) {
      TransferParamsd p;
      const TransferPland plan = plan_transfer(*c.planner_ik, c.leg_start[k], c.leg_goal[k],
                                               c.leg_duration[k], TransferTiming::Duration, p);
      samples += plan.q.size();
      benchmark::DoNotOptimize(plan.q.data());
    }
  }
  st.counters["samples"] = static_cast<double>(samples);
  st.counters["moves"] = static_cast<double>(c.leg_goal.size());
}
BENCHMARK(BM_Ours_CyclePlanning)->Unit(benchmark::kMillisecond);
STACKPICK_BENCH_RATIO("whole cycle, its planning / ours swept check of its trajectory",
                      "BM_Ours_CyclePlanning", "BM_Ours_CycleSwept");

// Collision-aware transfer planning (plan_transfer() with CheckerObstacleCheck) beside the
// same plan unchecked, on four cases: 0, a clear line (a far box: one candidate checked);
// 1, a line through a 0.30 m wall, repaired by a lift (line, joint space, lift: three
// candidates); 2, a goal inside a block, refused after every candidate (line, joint space,
// three lifts, the other IK branches); 3, the reference cell's belt → box transfer (the
// cycle's cell above, with its allowed contacts).
struct TransferCase {
  SerialChain<6, double> arm = ur10();
  std::unique_ptr<UrInverseKinematics<double>> ik;
  std::unique_ptr<CollisionChecker> own;
  const CollisionChecker* checker = nullptr;
  std::unique_ptr<CheckerObstacleCheck<double>> check;
  Q q0;
  Posed goal;
  double duration = 3.0;
};
Posed jaw_pose(double x, double y, double z) {
  Posed T = Posed::Identity();
  T.linear() = Eigen::Vector3d(-1, 1, -1).asDiagonal();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}
Obstacle fixed_box(const char* name, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  Obstacle o;
  o.name = name;
  o.box = aabb_box<double>(lo, hi);
  return o;
}
const TransferCase& transfer_case(int k) {
  static std::unique_ptr<TransferCase> cases[4];
  if (!cases[k]) {
    auto c = std::make_unique<TransferCase>();
    const Q nominal = (Q() << 0.0, -1.9, 1.9, -1.57, -1.57, 0.0).finished();
    if (k < 3) {
      c->arm = ur10();
      Posed tool = Posed::Identity();
      tool.translation() = Eigen::Vector3d(0, 0, GripperGeometry{}.tool_length);
      c->arm.set_tool(tool);
      std::vector<Obstacle> obs;
      if (k == 0) obs.push_back(fixed_box("far", {-1.0, -1.0, 0.0}, {-0.8, -0.8, 0.3}));
      if (k == 1) obs.push_back(fixed_box("wall", {0.2, -0.005, 0.0}, {1.1, 0.005, 0.30}));
      if (k == 2) obs.push_back(fixed_box("block", {0.55, 0.25, 0.20}, {0.65, 0.35, 0.30}));
      c->own = std::make_unique<CollisionChecker>(UrCollisionModel(c->arm), obs);
      c->checker = c->own.get();
      c->ik = std::make_unique<UrInverseKinematics<double>>(c->arm);
      c->q0 = *c->ik->nearest(jaw_pose(0.6, -0.3, 0.25), nominal);
      c->goal = jaw_pose(0.6, 0.3, 0.25);
    } else {
      c->checker = cycle().checker.get();
      c->arm = c->checker->model().chain();
      c->ik = std::make_unique<UrInverseKinematics<double>>(c->arm);
      const Q seed = (Q() << 2.77, -1.62, 1.44, 1.75, 1.5708, -1.94).finished();
      c->q0 = *c->ik->nearest(jaw_pose(0.67, 0.05, 0.3), seed);
      c->goal = place_poses(InclinedBoxd{}, 0.15).pre_place;
      c->duration = 5.0;
    }
    c->check = std::make_unique<CheckerObstacleCheck<double>>(c->checker);
    // what each case is: the unchecked plan's contact and the checked plan's repair
    TransferParamsd p;
    const TransferPland raw = plan_transfer(*c->ik, c->q0, c->goal, c->duration, TransferTiming::Duration, p);
    const TransferClearanced rc = c->check->check(c->q0, raw.q, raw.time, 0.0);
    p.obstacle_check = c->check.get();
    const TransferPland plan =
        plan_transfer(*c->ik, c->q0, c->goal, c->duration, TransferTiming::Duration, p);
    std::fprintf(
        stderr,
        "collision_bench: transfer case %d: unchecked %s (%s), %s%s (first contact %.3f s); checked: %s, "
        "repair %s, %d candidates, min clearance %.2f mm at %s\n",
        k, to_string(raw.kind), to_string(raw.reason), rc.clear ? "clear" : "collides at ",
        rc.clear ? "" : rc.closest_pair.c_str(), rc.first_contact_time, to_string(plan.status),
        to_string(plan.repair), plan.clearance.candidates, 1e3 * plan.clearance.min_clearance,
        plan.clearance.closest_pair.c_str());
    cases[k] = std::move(c);
  }
  return *cases[k];
}
TransferPland plan_case(const TransferCase& c, bool checked) {
  TransferParamsd p;
  if (checked) p.obstacle_check = c.check.get();
  return plan_transfer(*c.ik, c.q0, c.goal, c.duration, TransferTiming::Duration, p);
}
void BM_Ours_TransferUnchecked(benchmark::State& st) {
  const TransferCase& c = transfer_case(static_cast<int>(st.range(0)));
  for (auto _ : st) benchmark::DoNotOptimize(plan_case(c, false).q.size());
}
void BM_Ours_TransferChecked(benchmark::State& st) {
  const TransferCase& c = transfer_case(static_cast<int>(st.range(0)));
  TransferPland plan;
  for (auto _ : st) {
    plan = plan_case(c, true);
    benchmark::DoNotOptimize(plan.q.size());
  }
  st.counters["ok"] = plan.ok() ? 1.0 : 0.0;
  st.counters["candidates"] = plan.clearance.candidates;
  st.counters["repair"] = static_cast<double>(plan.repair);
  st.counters["min_clearance_mm"] = 1e3 * plan.clearance.min_clearance;
  st.counters["samples"] = static_cast<double>(plan.q.size());
}
BENCHMARK(BM_Ours_TransferUnchecked)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Ours_TransferChecked)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);
STACKPICK_BENCH_RATIO("transfer, clear line: checked / unchecked", "BM_Ours_TransferChecked/0",
                      "BM_Ours_TransferUnchecked/0");
STACKPICK_BENCH_RATIO("transfer through a wall, lift repair: checked / unchecked",
                      "BM_Ours_TransferChecked/1", "BM_Ours_TransferUnchecked/1");
STACKPICK_BENCH_RATIO("transfer to a goal in a block, refused: checked / unchecked",
                      "BM_Ours_TransferChecked/2", "BM_Ours_TransferUnchecked/2");
STACKPICK_BENCH_RATIO("cell belt -> box transfer: checked / unchecked", "BM_Ours_TransferChecked/3",
                      "BM_Ours_TransferUnchecked/3");

#if defined(STACKPICK_HAVE_FCL)
// The same per-sample check with FCL distances on the same solids, FCL objects built once
// and re-posed per sample (as a planning scene updates its transforms).
Eigen::Isometry3d capsule_transform(const Capsuled& c) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = (c.p0 + c.p1) / 2;
  T.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), (c.p1 - c.p0).normalized())
                   .toRotationMatrix();
  return T;
}
Eigen::Isometry3d box_transform(const Obbd& b) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = b.center;
  T.linear() = b.rotation;
  return T;
}
// The smallest FCL distance over every checked pair at every sample of (q, t).
double fcl_every_sample(const CollisionChecker& ck, const std::vector<Q>& q, const std::vector<double>& t) {
  UrBodies b;
  ck.model().pose(q[0], b);
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> body, obst;
  for (const Capsuled& l : b.links) body.push_back(fcl_of(l));
  for (const Obbd& tb : b.tool) body.push_back(fcl_of(tb));
  for (const Obstacle& o : ck.obstacles()) obst.push_back(o.is_capsule ? fcl_of(o.capsule) : fcl_of(o.box));
  double m = 1e9;
  for (std::size_t k = 0; k < q.size(); ++k) {
    ck.model().pose(q[k], b);
    for (int i = 0; i < ur_link_count; ++i)
      body[static_cast<std::size_t>(i)]->setTransform(
          capsule_transform(b.links[static_cast<std::size_t>(i)]));
    for (int i = 0; i < tool_part_count; ++i)
      body[static_cast<std::size_t>(ur_link_count + i)]->setTransform(
          box_transform(b.tool[static_cast<std::size_t>(i)]));
    for (std::size_t o = 0; o < obst.size(); ++o) {
      const Obstacle& ob = ck.obstacles()[o];
      if (ob.velocity.squaredNorm() == 0.0) continue;
      Eigen::Isometry3d T = ob.is_capsule ? capsule_transform(ob.capsule) : box_transform(ob.box);
      T.translation() += ob.velocity * t[k];
      obst[o]->setTransform(T);
    }
    for (const CollisionPair& p : ck.pairs())
      m = std::min(m, fcl_dist(*body[static_cast<std::size_t>(p.body)],
                               p.self ? *body[static_cast<std::size_t>(p.other)]
                                      : *obst[static_cast<std::size_t>(p.other)]));
  }
  return m;
}
void BM_Fcl_CycleEverySample(benchmark::State& st) {
  const Cycle& c = cycle();
  for (auto _ : st) benchmark::DoNotOptimize(fcl_every_sample(*c.checker, c.q, c.t));
}
BENCHMARK(BM_Fcl_CycleEverySample)->Unit(benchmark::kMillisecond)->Iterations(1);
STACKPICK_BENCH_RATIO("whole cycle, every pair at every sample, FCL / ours", "BM_Fcl_CycleEverySample",
                      "BM_Ours_CycleEverySample");
STACKPICK_BENCH_RATIO("whole cycle, FCL every sample / ours swept (certified between samples)",
                      "BM_Fcl_CycleEverySample", "BM_Ours_CycleSwept");

// The FCL way of validating a planned path: every pair at every 500 Hz sample of the
// unchecked plan (no repair, and blind between samples), beside our checked planning.
void BM_Fcl_TransferEverySample(benchmark::State& st) {
  const TransferCase& c = transfer_case(static_cast<int>(st.range(0)));
  TransferPland plan = plan_case(c, false);
  plan.q.insert(plan.q.begin(), c.q0);
  plan.time.insert(plan.time.begin(), 0.0);
  for (auto _ : st) benchmark::DoNotOptimize(fcl_every_sample(*c.checker, plan.q, plan.time));
}
BENCHMARK(BM_Fcl_TransferEverySample)->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->Iterations(1);
STACKPICK_BENCH_RATIO("transfer, clear line: FCL every sample / ours checked planning",
                      "BM_Fcl_TransferEverySample/0", "BM_Ours_TransferChecked/0");
STACKPICK_BENCH_RATIO("cell belt -> box transfer: FCL every sample / ours checked planning",
                      "BM_Fcl_TransferEverySample/3", "BM_Ours_TransferChecked/3");
#endif
STACKPICK_BENCH_RATIO("whole cycle, ours every sample / ours swept", "BM_Ours_CycleEverySample",
                      "BM_Ours_CycleSwept");

}  // namespace

STACKPICK_BENCH_MAIN()
