// The UR10 collision model and the swept checker: FK consistency, the displacement bound,
// thin plates between samples, moving obstacles, allowed contacts, the reference cell.
#include <cmath>
#include <cstdio>

#include <stackpick/collision/checker.hpp>
#include <stackpick/kinematics/ur.hpp>

#include "catch.hpp"
#include "random.hpp"

using namespace stackpick;
using Q = Eigen::Matrix<double, 6, 1>;

namespace {

SerialChain<6, double> arm() {
  auto ur = ur10();
  Posed tool = Posed::Identity();
  tool.translation() = Eigen::Vector3d(0, 0, GripperGeometry{}.tool_length);
  ur.set_tool(tool);
  return ur;
}

Q home() {
  Q q;
  q << 0.3, -1.2, 1.6, -1.97, -1.5708, 0.0;  // tool down over the belt side
  return q;
}

// Every point that defines a body: capsule core ends ± radius along each axis, box corners.
std::vector<Eigen::Vector3d> body_points(const UrBodies& b, int body) {
  std::vector<Eigen::Vector3d> pts;
  if (body < ur_link_count) {
    const Capsuled& c = b.links[static_cast<std::size_t>(body)];
    for (const Eigen::Vector3d& e : {c.p0, c.p1})
      for (int a = 0; a < 3; ++a)
        for (double s : {-1.0, 1.0}) pts.push_back(e + s * c.radius * Eigen::Vector3d::Unit(a));
  } else {
    const Obbd& o = b.tool[static_cast<std::size_t>(body - ur_link_count)];
    for (int k = 0; k < 8; ++k) {
      Eigen::Vector3d u;
      for (int a = 0; a < 3; ++a) u(a) = (k >> a) & 1 ? o.half_extents(a) : -o.half_extents(a);
      pts.push_back(o.center + o.rotation * u);
    }
  }
  return pts;
}

Obstacle plate(const Obbd& box, const Eigen::Vector3d& v = Eigen::Vector3d::Zero()) {
  Obstacle o;
  o.name = "plate";
  o.kind = ObstacleKind::Notch;
  o.box = box;
  o.velocity = v;
  return o;
}

}  // namespace

TEST_CASE("the model's DH frames and tool agree with the chain's forward kinematics", "[collision][model]") {
  const auto ur = arm();
  const UrCollisionModel model(ur);
  test::Random rng(3);
  for (int i = 0; i < 100; ++i) {
    Q q;
    for (int j = 0; j < 6; ++j) q(j) = rng.uniform(-3, 3);
    std::array<Posed, 7> F;
    model.dh_frames(q, F);
    CHECK((F[6].matrix() - ur.forward_flange(q).matrix()).norm() < 1e-12);
    UrBodies b;
    model.pose(q, b);
    CHECK((b.world_T_tool.matrix() - ur.forward(q).matrix()).norm() < 1e-12);
    // The fixed jaw's gripping face holds the TCP: the tool box corner at the origin.
    const Eigen::Vector3d tcp_local =
        b.world_T_tool.inverse() * b.tool[0].support(b.world_T_tool.linear() * Eigen::Vector3d(-1, 1, 1));
    CHECK(tcp_local.norm() < 1e-12);
  }
  // The capsules follow UR's joint-axis offsets: the upper arm's core at 0.220941 m along
  // the shoulder axis, the wrist 1 core ending at d4.
  CHECK_THAT(model.link_capsules()[2].p0.z(), WithinAbs(0.220941, 1e-12));
  CHECK_THAT(model.link_capsules()[2].p0.x(), WithinAbs(0.612, 1e-12));
  CHECK_THAT(model.link_capsules()[5].p1.z(), WithinAbs(0.163941, 1e-12));
}

TEST_CASE("the displacement bound holds for every body point", "[collision][model]") {
  const auto ur = arm();
  const UrCollisionModel model(ur);
  test::Random rng(4);
  for (int i = 0; i < 300; ++i) {
    Q q, dq;
    for (int j = 0; j < 6; ++j) {
      q(j) = rng.uniform(-3, 3);
      dq(j) = rng.uniform(-0.3, 0.3);
    }
    UrBodies a, b;
    model.pose(q, a);
    for (double s : {0.25, 0.5, 1.0}) {
      model.pose(q + s * dq, b);
      for (int body = 0; body < arm_body_count; ++body) {
        const Eigen::Matrix<double, 6, 1>& rho =
            body < ur_link_count ? model.link_rho(body) : model.tool_rho();
        const double B = rho.dot((s * dq).cwiseAbs());
        const auto pa = body_points(a, body), pb = body_points(b, body);
        for (std::size_t k = 0; k < pa.size(); ++k) CHECK((pb[k] - pa[k]).norm() <= B + 1e-12);
      }
    }
  }
}

TEST_CASE("a thin plate between two samples is found", "[collision][swept]") {
  const auto ur = arm();
  const UrCollisionModel model(ur);
  // Two samples 0.2 rad apart on the base joint; a 0.775 mm plate (the notch) across the
  // fixed jaw's path at the middle configuration, 2 cm square.
  const Q q0 = home();
  Q q1 = q0;
  q1(0) += 0.2;
  const Q qm = (q0 + q1) / 2;
  UrBodies bm, b0, b1;
  model.pose(qm, bm);
  model.pose(q0, b0);
  model.pose(q1, b1);
  const Eigen::Vector3d jaw_mid = bm.tool[0].center;
  const Eigen::Vector3d dir = (b1.tool[0].center - b0.tool[0].center).normalized();
  Obbd p;
  p.center = jaw_mid;
  p.rotation = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitX(), dir).toRotationMatrix();
  p.half_extents = Eigen::Vector3d(0.000775 / 2, 0.01, 0.01);
  CollisionChecker checker(model, {plate(p)});
  // Both samples are clear of it: a per-sample check passes the path.
  CHECK(checker.clearance(q0, 0.0).closest.distance > 0.01);
  CHECK(checker.clearance(q1, 0.002).closest.distance > 0.01);
  const SweptReport r = checker.check_path({q0, q1}, {0.0, 0.002});
  CHECK(!r.collision_free);
  CHECK(checker.pair_name(r.first_contact.pair) == "fixed_jaw / plate");
  CHECK(r.first_contact_time > 0.0);
  CHECK(r.first_contact_time < 0.002);
  std::printf("thin plate between samples: found at t = %.6f s after %ld exact queries, %ld bisections\n",
              r.first_contact_time, r.exact_queries, r.bisections);

  // Moved 2 cm off the path (along the jaw, above the tip): the sweep passes it; the
  // certified clearance is a lower bound of a dense sampling's minimum.
  Obbd off = p;
  off.center +=
      0.26 * bm.world_T_tool.linear().col(2);  // below the jaw tip: 0.26 − 0.075 m past the jaw's centre
  CollisionChecker clear(model, {plate(off)});
  const SweptReport c = clear.check_path({q0, q1}, {0.0, 0.002});
  CHECK(c.collision_free);
  double dense = 1e9;
  for (int i = 0; i <= 4000; ++i) {
    const Q q = q0 + (q1 - q0) * (i / 4000.0);
    dense = std::min(dense, clear.clearance(q, 0.0).closest.distance);
  }
  CHECK(c.certified_clearance > 0.0);
  CHECK(c.certified_clearance <= dense + 1e-12);
  CHECK(c.min_evaluated >= dense - 1e-12);
}

TEST_CASE("a plate riding the belt through a still jaw is found", "[collision][swept]") {
  const auto ur = arm();
  const UrCollisionModel model(ur);
  const Q q = home();
  UrBodies b;
  model.pose(q, b);
  // A 0.775 mm plate 5 cm behind the fixed jaw's centre (along −tool y), moving toward
  // it at 0.1 m/s: it passes through the jaw during the 1 s between two samples.
  const Eigen::Vector3d u = b.world_T_tool.linear().col(1);
  Obbd p;
  p.center = b.tool[0].center - 0.05 * u;
  p.rotation = b.world_T_tool.linear();
  p.half_extents = Eigen::Vector3d(0.01, 0.000775 / 2, 0.01);
  CollisionChecker checker(model, {plate(p, 0.1 * u)});
  CHECK(checker.clearance(q, 0.0).closest.distance > 0.01);
  CHECK(checker.clearance(q, 1.0).closest.distance > 0.01);
  const SweptReport r = checker.check_path({q, q}, {0.0, 1.0});
  CHECK(!r.collision_free);
  // Its leading face (0.0496 m behind the jaw's centre) meets the jaw's back face (0.002 m
  // behind it) after 0.0476 m, i.e. within the 0.1 mm contact tolerance of t = 0.476 s.
  CHECK_THAT(r.first_contact_time, WithinAbs(0.475, 0.0011));
  std::printf("moving plate through a still jaw: contact at t = %.4f s (closed form 0.475-0.476 s)\n",
              r.first_contact_time);
}

TEST_CASE("allowed contacts are not checked, and only those", "[collision][swept]") {
  const auto ur = arm();
  const UrCollisionModel model(ur);
  const Q q = home();
  UrBodies b;
  model.pose(q, b);
  Obbd touching = b.tool[0];  // the fixed jaw's own box: in contact
  CollisionChecker checker(model, {plate(touching)});
  CHECK(checker.clearance(q, 0.0).colliding);
  checker.allow(body_index(ToolPart::FixedJaw), 0);
  CHECK(checker.allowed(body_index(ToolPart::FixedJaw), 0));
  const ClearanceReport r = checker.clearance(q, 0.0);
  CHECK(r.closest.pair.body != body_index(ToolPart::FixedJaw));
  checker.clear_allowed();
  CHECK(checker.clearance(q, 0.0).colliding);
  CHECK_THROWS_AS(checker.allow(99, 0), InvalidArgument);
}

TEST_CASE("the reference cell: pairs, and a clear pose over the belt", "[collision][cell]") {
  const auto ur = arm();
  CellLayout layout;
  const std::vector<Obstacle> obs = cell_obstacles(layout);
  int notches = 0;
  for (const Obstacle& o : obs) notches += o.kind == ObstacleKind::Notch;
  CHECK(notches == 3);
  // Notch plates: 0.775 mm thick, shifted 15 mm toward the robot, riding the belt.
  for (const Obstacle& o : obs)
    if (o.kind == ObstacleKind::Notch) {
      CHECK_THAT(2 * o.box.half_extents.y(), WithinAbs(0.000775, 1e-12));
      CHECK_THAT(o.box.center.x(), WithinAbs(0.80 - 0.015, 1e-12));
      CHECK_THAT(o.velocity.y(), WithinAbs(0.019, 1e-15));
    }
  CollisionChecker checker(UrCollisionModel(ur), obs);
  CHECK(checker.pairs().size() ==
        static_cast<std::size_t>((arm_body_count - 1) * static_cast<int>(obs.size()) +
                                 (tool_part_count - 1) * 5));
  checker.set_holding(true);
  CHECK(checker.pairs().size() ==
        static_cast<std::size_t>(arm_body_count * static_cast<int>(obs.size()) + tool_part_count * 5));
  checker.set_holding(false);
  const ClearanceReport r = checker.clearance(home(), 0.0);
  CHECK(!r.colliding);
  CHECK(r.closest.distance > 0.0);
}
