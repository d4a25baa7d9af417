// Collision-aware transfers (rule 5 of planning/transfer.hpp) against an independent
// truth: the CollisionChecker's per-configuration clearance sampled finely along the
// returned path (joint-linear between its samples, as the executor interpolates), a wall
// the straight line provably crosses, a goal inside an obstacle that no path can reach.
#include <cmath>
#include <cstdio>
#include <optional>
#include <random>

#include <stackpick/planning/blended_transfer.hpp>
#include <stackpick/planning/checker_obstacle_check.hpp>
#include <stackpick/planning/transfer.hpp>

#include "catch.hpp"
#include "wall_scene.hpp"

using namespace stackpick;
using namespace stackpick::test;
using Q = Eigen::Matrix<double, 6, 1>;

namespace {

struct Scene {
  SerialChain<6, double> arm = wall_arm();
  UrInverseKinematics<double> ik{arm};
  CollisionChecker checker;
  CheckerObstacleCheck<double> check{&checker};
  explicit Scene(std::vector<Obstacle> obs) : checker(UrCollisionModel(arm), std::move(obs)) {}
};

TransferParamsd checked_params(const TransferObstacleCheck<double>& c) {
  TransferParamsd p;
  p.obstacle_check = &c;
  return p;
}

}  // namespace

TEST_CASE("a line through a wall is repaired by a lift; the repaired path is clear",
          "[planning][collision]") {
  Scene s({the_wall()});
  const Posed a = wall_pose(0.6, -0.3, 0.25), b = wall_pose(0.6, 0.3, 0.25);
  const Q q0 = wall_joints(s.ik, a);
  for (TransferTiming timing : {TransferTiming::Duration, TransferTiming::JointLimits}) {
    // The unchecked line crosses the wall: the jaws are at z ≤ 0.25 + 0.15 below its top.
    const TransferPland raw = plan_transfer(s.ik, q0, b, 3.0, timing);
    REQUIRE(raw.ok());
    CHECK(raw.kind == TransferKind::Line);
    CHECK_FALSE(raw.clearance.checked);
    CHECK(sampled_clearance(s.checker, q0, raw.q, raw.time, 0.0, 1) <= 0.0);

    const TransferPland plan = plan_transfer(s.ik, q0, b, 3.0, timing, checked_params(s.check));
    REQUIRE(plan.ok());
    CHECK(plan.repair == TransferRepair::Lift);
    CHECK(plan.kind == TransferKind::Lift);
    CHECK(plan.reason == TransferReason::Collision);
    CHECK(plan.clearance.checked);
    CHECK(plan.clearance.clear);
    CHECK(plan.clearance.candidates >= 3);  // the line, the joint-space move, a lift
    CHECK(plan.lift > 0.0);
    CHECK(plan.legs >= 3);
    CHECK(plan.max_speed_ratio <= 1.0 + 1e-9);
    CHECK(plan.max_acceleration_ratio <= 1.0 + 1e-6);
    // ends exactly at an IK solution of the goal
    CHECK((s.ik.chain().forward(plan.q.back()).matrix() - b.matrix()).cwiseAbs().maxCoeff() < 1e-9);
    // Independent truth: the checker's clearance at 8 points per 2 ms step.
    const double fine = sampled_clearance(s.checker, q0, plan.q, plan.time, 0.0, 8);
    std::printf(
        "%s: lift %.2f m, %d candidates, fine-sampled min clearance %.2f mm, reported %.2f mm "
        "(certified >= %.2f mm) at %s\n",
        timing == TransferTiming::Duration ? "duration" : "joint limits", plan.lift,
        plan.clearance.candidates, 1e3 * fine, 1e3 * plan.clearance.min_clearance,
        1e3 * plan.clearance.certified_clearance, plan.clearance.closest_pair.c_str());
    CHECK(fine > 0.0);
    // The reported minimum brackets the truth: certified ≤ true ≤ reported, and the true
    // minimum is at most fine (fine samples lie on the path).
    CHECK(plan.clearance.certified_clearance > 0.0);
    CHECK(plan.clearance.certified_clearance <= fine + 1e-12);
    CHECK(plan.clearance.min_clearance >= plan.clearance.certified_clearance);
    CHECK(plan.clearance.min_clearance <= fine + 1e-4);
    CHECK(plan.clearance.min_clearance >= 0.75 * fine);
  }
}

TEST_CASE("a clear path is returned as planned, with its clearance", "[planning][collision]") {
  Scene s({wall_box("far", {-1.0, -1.0, 0.0}, {-0.8, -0.8, 0.3})});
  const Posed a = wall_pose(0.6, -0.3, 0.25), b = wall_pose(0.6, 0.3, 0.25);
  const Q q0 = wall_joints(s.ik, a);
  const TransferPland raw = plan_transfer(s.ik, q0, b, 3.0, TransferTiming::Duration);
  const TransferPland plan =
      plan_transfer(s.ik, q0, b, 3.0, TransferTiming::Duration, checked_params(s.check));
  REQUIRE(plan.ok());
  CHECK(plan.repair == TransferRepair::None);
  CHECK(plan.kind == TransferKind::Line);
  CHECK(plan.clearance.clear);
  CHECK(plan.clearance.candidates == 1);
  REQUIRE(plan.q.size() == raw.q.size());
  for (std::size_t k = 0; k < plan.q.size(); ++k) CHECK(plan.q[k] == raw.q[k]);
}

TEST_CASE("a goal inside an obstacle is refused with status collision, naming the pair",
          "[planning][collision]") {
  // a block around the goal's jaws: every path ends in contact
  Scene s({wall_box("block", {0.55, 0.25, 0.20}, {0.65, 0.35, 0.30})});
  const Posed a = wall_pose(0.6, -0.3, 0.25), b = wall_pose(0.6, 0.3, 0.25);
  const Q q0 = wall_joints(s.ik, a);
  const TransferPland plan =
      plan_transfer(s.ik, q0, b, 3.0, TransferTiming::Duration, checked_params(s.check));
  CHECK(plan.status == TransferStatus::Collision);
  CHECK(std::string(to_string(plan.status)) == "collision");
  CHECK(plan.q.empty());
  CHECK(plan.clearance.checked);
  CHECK_FALSE(plan.clearance.clear);
  CHECK(plan.clearance.certified_clearance <= 0.0);
  CHECK(plan.clearance.closest_pair.find("block") != std::string::npos);
  CHECK(plan.clearance.first_contact_time > 0.0);
  CHECK(plan.clearance.first_contact_time <= plan.duration + 3.0);
  // the line, the joint-space move, three lifts, the other IK branches (up to 7)
  CHECK(plan.clearance.candidates >= 5);

  // a move that must stay straight is not repaired: one candidate
  Scene w({the_wall()});
  TransferParamsd wl = checked_params(w.check);
  wl.allow_joint_fallback = false;
  const TransferPland straight = plan_transfer(w.ik, q0, b, 3.0, TransferTiming::Duration, wl);
  CHECK(straight.status == TransferStatus::Collision);
  CHECK(straight.clearance.candidates == 1);
  CHECK(straight.clearance.closest_pair.find("wall") != std::string::npos);
}

TEST_CASE("a blend that cuts a corner into an obstacle is dropped; the stopped sequence is clear",
          "[planning][collision][blend]") {
  // Along +y at z = 0.45, then straight down at y = 0: a block inside the corner, 6 mm
  // from the descent's gripper body and 10 mm below the first line's jaw tips, which the
  // 0.12 m blend cuts into.
  Scene s({wall_box("corner", {0.5, -0.10, 0.20}, {0.7, -0.040, 0.44})});
  const Q q0 = wall_joints(s.ik, wall_pose(0.6, -0.4, 0.45));
  std::vector<TransferStepd> steps(2);
  steps[0].goal = wall_pose(0.6, 0.0, 0.45);
  steps[0].blend_radius = 0.12;
  steps[0].allow_joint_fallback = false;
  steps[1].goal = wall_pose(0.6, 0.0, 0.30);
  steps[1].allow_joint_fallback = false;
  const BlendedTransferPland raw = plan_blended_transfer(s.ik, q0, steps);
  REQUIRE(raw.ok());
  REQUIRE(raw.overlap.at(0) > 0.0);
  const double raw_clear = sampled_clearance(s.checker, q0, raw.q, raw.time, 0.0, 1);
  TransferParamsd p = checked_params(s.check);
  const BlendedTransferPland plan = plan_blended_transfer(s.ik, q0, steps, p);
  std::printf("blended corner: unchecked min clearance %.2f mm; checked: %s, blends dropped %d, %.2f mm\n",
              1e3 * raw_clear, to_string(plan.status), plan.blends_dropped ? 1 : 0,
              1e3 * plan.clearance.min_clearance);
  CHECK(raw_clear <= 0.0);
  REQUIRE(plan.ok());
  CHECK(plan.blends_dropped);
  CHECK(plan.overlap.at(0) == 0.0);
  CHECK(plan.clearance.clear);
  CHECK(sampled_clearance(s.checker, q0, plan.q, plan.time, 0.0, 8) > 0.0);
}

TEST_CASE("the transfer's start time places the obstacles that move", "[planning][collision]") {
  // A plate moving along +x at 0.1 m/s crosses the line's path only later: at start time
  // 0 the line is clear, at 3 s it is in the way.
  Obstacle plate = wall_box("moving", {0.2, -0.005, 0.0}, {0.3, 0.005, 0.5});
  plate.velocity = Eigen::Vector3d(0.1, 0.0, 0.0);
  Scene s({plate});
  const Posed a = wall_pose(0.9, -0.3, 0.25), b = wall_pose(0.9, 0.3, 0.25);
  const Q q0 = wall_joints(s.ik, a);
  TransferParamsd p = checked_params(s.check);
  p.allow_joint_fallback = false;
  const TransferPland early = plan_transfer(s.ik, q0, b, 2.0, TransferTiming::Duration, p);
  CHECK(early.ok());
  p.start_time = 5.0;  // the plate at x ∈ [0.7, 0.8] + 0.1·t: across x = 0.9 during the move
  const TransferPland late = plan_transfer(s.ik, q0, b, 2.0, TransferTiming::Duration, p);
  CHECK(late.status == TransferStatus::Collision);
}

TEST_CASE("collision-aware parameters are checked", "[planning][collision]") {
  Scene s({the_wall()});
  TransferParamsd p = checked_params(s.check);
  p.lift_step = 0.0;
  CHECK_THROWS_WITH(validate(p), Catch::Matchers::StartsWith("transfer.lift_step"));
  p = checked_params(s.check);
  p.lift_tries = -1;
  CHECK_THROWS_WITH(validate(p), Catch::Matchers::StartsWith("transfer.lift_tries"));
  p = checked_params(s.check);
  p.start_time = std::nan("");
  CHECK_THROWS_WITH(validate(p), Catch::Matchers::StartsWith("transfer.start_time"));
  CHECK_THROWS_AS(CheckerObstacleCheck<double>(nullptr), InvalidArgument);
  CHECK(std::string(to_string(TransferRepair::OtherBranch)) == "other IK branch");
  CHECK(std::string(to_string(TransferKind::Lift)) == "lift");
  CHECK(std::string(to_string(TransferReason::Collision)) == "collision repair");
}

TEST_CASE(
    "seeded random transfers past a box: every returned path is clear by fine sampling, its minimum "
    "bracketed",
    "[planning][collision][random]") {
  std::mt19937_64 g(20261219);
  std::uniform_real_distribution<double> ux(0.45, 0.9), uy(-0.5, 0.5), uz(0.15, 0.45), uh(0.02, 0.08),
      u(-1, 1);
  const SerialChain<6, double> arm = wall_arm();
  const UrInverseKinematics<double> ik(arm);
  int ok = 0, repaired = 0, refused = 0, skipped = 0;
  double worst_ratio = 1.0;  // largest reported / fine-sampled minimum
  for (int trial = 0; trial < 24; ++trial) {
    const Posed a = wall_pose(ux(g), uy(g), uz(g)), b = wall_pose(ux(g), uy(g), uz(g));
    const Eigen::Vector3d mid =
        0.5 * (a.translation() + b.translation()) + 0.05 * Eigen::Vector3d(u(g), u(g), 0);
    const Eigen::Vector3d half(uh(g), uh(g), 0.5 * mid.z());
    const CollisionChecker checker(
        UrCollisionModel(arm), {wall_box("box", mid - half - Eigen::Vector3d(0, 0, half.z()), mid + half)});
    const CheckerObstacleCheck<double> check(&checker);
    // the start: the IK solution farthest from everything (the nominal one may fold the wrist
    // onto the forearm for some poses)
    std::optional<Q> qa;
    double best = 1e-3;
    for (const Q& q : ik.solve(a))
      if (const double d = checker.clearance(q, 0.0).closest.distance; d > best) best = d, qa = q;
    if (!qa) {
      ++skipped;
      continue;
    }
    const TransferPland plan =
        plan_transfer(ik, *qa, b, 3.0, TransferTiming::Duration, checked_params(check));
    if (!plan.ok()) {
      CHECK(plan.status == TransferStatus::Collision);
      ++refused;
      continue;
    }
    ++ok;
    repaired += plan.repair != TransferRepair::None ? 1 : 0;
    const double fine = sampled_clearance(checker, *qa, plan.q, plan.time, 0.0, 8);
    CHECK(fine > 0.0);
    CHECK(plan.clearance.certified_clearance <= fine + 1e-12);
    // An exact evaluation at least every quarter of the distance's motion bound
    // (certified_fraction 0.75), pairs beyond the 0.10 m sphere shortcut not evaluated.
    if (fine < 0.075) {
      CHECK(plan.clearance.min_clearance <= fine / 0.75 + 1e-9);
      CHECK(plan.clearance.min_clearance >= fine - 1e-3);
      worst_ratio = std::max(worst_ratio, plan.clearance.min_clearance / fine);
    }
  }
  std::printf(
      "random transfers: %d planned (%d repaired), %d refused, %d skipped; reported/fine-sampled "
      "minimum at most %.3f\n",
      ok, repaired, refused, skipped, worst_ratio);
  CHECK(ok >= 8);
  CHECK(repaired >= 2);
}
