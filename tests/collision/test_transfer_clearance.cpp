// The collision-aware transfer's repaired path (planning/transfer.hpp rule 5) against
// FCL 0.7 (MoveIt's checker) on the same solids: every 500 Hz sample of the lift that
// replaces a line through a wall is clear by FCL's distance, and the planner's reported
// minimum clearance is FCL's minimum over the samples within the sampling resolution.
#include <cmath>
#include <cstdio>

#include <stackpick/planning/checker_obstacle_check.hpp>
#include <stackpick/planning/transfer.hpp>

#include "../planning/wall_scene.hpp"
#include "catch.hpp"
#include "fcl_peer.hpp"

using namespace stackpick;
using namespace stackpick::test;

#if defined(STACKPICK_HAVE_FCL)
namespace {

/// FCL's smallest distance over every checked pair at joints q (fixed obstacles).
double fcl_clearance(const CollisionChecker& checker, const Eigen::Matrix<double, 6, 1>& q) {
  UrBodies b;
  checker.model().pose(q, b);
  double m = 1e9;
  for (const CollisionPair& p : checker.pairs()) {
    const int body = p.body;
    auto arm_object = [&](int k) {
      return k < ur_link_count ? fcl_object(b.links[static_cast<std::size_t>(k)])
                               : fcl_object(b.tool[static_cast<std::size_t>(k - ur_link_count)]);
    };
    const fcl::CollisionObjectd a = arm_object(body);
    if (p.self) {
      m = std::min(m, fcl_distance(a, arm_object(p.other)));
    } else {
      const Obstacle& o = checker.obstacles()[static_cast<std::size_t>(p.other)];
      m = std::min(
          m, o.is_capsule ? fcl_distance(a, fcl_object(o.capsule)) : fcl_distance(a, fcl_object(o.box)));
    }
  }
  return m;
}

}  // namespace

TEST_CASE("FCL: the lift that repairs a line through a wall is clear at every sample",
          "[collision][fcl][transfer]") {
  const SerialChain<6, double> arm = wall_arm();
  const UrInverseKinematics<double> ik(arm);
  const CollisionChecker checker(UrCollisionModel(arm), {the_wall()});
  const CheckerObstacleCheck<double> check(&checker);
  const Posed a = wall_pose(0.6, -0.3, 0.25), b = wall_pose(0.6, 0.3, 0.25);
  const Eigen::Matrix<double, 6, 1> q0 = wall_joints(ik, a);
  TransferParamsd p;
  p.obstacle_check = &check;
  const TransferPland plan = plan_transfer(ik, q0, b, 3.0, TransferTiming::Duration, p);
  REQUIRE(plan.ok());
  REQUIRE(plan.repair == TransferRepair::Lift);
  // FCL at every sample; the unrepaired line for contrast
  double fcl_min = fcl_clearance(checker, q0);
  for (const auto& q : plan.q) fcl_min = std::min(fcl_min, fcl_clearance(checker, q));
  const TransferPland line = plan_transfer(ik, q0, b, 3.0, TransferTiming::Duration);
  double line_min = 1e9;
  for (const auto& q : line.q) line_min = std::min(line_min, fcl_clearance(checker, q));
  std::printf(
      "FCL: repaired lift min clearance %.3f mm (planner %.3f mm, certified >= %.3f mm); "
      "the unchecked line %s\n",
      1e3 * fcl_min, 1e3 * plan.clearance.min_clearance, 1e3 * plan.clearance.certified_clearance,
      line_min <= 0.0 ? "collides" : "is clear");
  CHECK(fcl_min > 0.0);
  CHECK(line_min <= 0.0);
  CHECK(plan.clearance.certified_clearance <= fcl_min + 1e-6);
  CHECK_THAT(plan.clearance.min_clearance, Catch::Matchers::WithinAbs(fcl_min, 1e-4));
}
#endif
