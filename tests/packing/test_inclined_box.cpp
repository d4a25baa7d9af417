// Inclined-box geometry (thesis Figure 5.3) and filled-length bookkeeping (Algorithm 1).
#include <cmath>
#include <limits>

#include <stackpick/packing/inclined_box.hpp>

#include "catch.hpp"
#include "random.hpp"

using namespace stackpick;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

TEST_CASE("box points reproduce the thesis's Figure 5.3 equations", "[packing][box]") {
  const InclinedBoxd box;  // 0.568 x 0.254 x 0.35 at 0.3785 rad, cb = (-0.75, 0, 0.15)
  // Hand calculation: cos(0.3785) = 0.92921997, sin(0.3785) = 0.36952706.
  struct Row {
    double a, b, x, z;
  };
  const Row rows[] = {
      {0.0, 0.105, -0.3955673994981984, 0.27271320915667674},     // first stack, b = envelope height
      {0.1136, 0.105, -0.5011267882406579, 0.31469148268380387},  // second stack: a = 200 * 0.568 mm
      {0.3, 0.2, -0.7094384611867102, 0.29529542858981483},
  };
  for (const Row& r : rows) {
    const Eigen::Vector3d t = thesis_box_point(box, r.a, r.b);
    const Eigen::Vector3d ours = box_point(box, r.a, r.b);
    CHECK_THAT(t.x(), WithinAbs(r.x, 1e-12));
    CHECK_THAT(t.z(), WithinAbs(r.z, 1e-12));
    CHECK(t.y() == box.origin.y());
    CHECK((t - ours).norm() < 1e-12);  // same point for the thesis's positive θ
  }
}

TEST_CASE("the thesis's mixed |θ| and θ is rigid only for θ >= 0", "[packing][box]") {
  test::Random rng(7);
  InclinedBoxd box;
  for (double theta : {0.0, 0.2, 0.3785, 1.2}) {
    box.inclination = theta;
    for (int i = 0; i < 20; ++i) {
      const double a = rng.uniform(0, 0.568), b = rng.uniform(0, 0.35);
      CHECK((thesis_box_point(box, a, b) - box_point(box, a, b)).norm() < 1e-12);
    }
  }
  // θ < 0: the literal formula is not a rotation: the distance from the floor centre
  // (a = L1/2, b = L3) to another point changes; the rigid one keeps it.
  box.inclination = -0.3785;
  const double a = 0.0, b = 0.105;
  const double local = std::hypot(box.length / 2 - a, box.height - b);
  const Eigen::Vector3d centre = box_point(box, box.length / 2, box.height);
  CHECK((centre - box.origin).norm() < 1e-12);
  CHECK_THAT((box_point(box, a, b) - box.origin).norm(), WithinAbs(local, 1e-12));
  CHECK(std::abs((thesis_box_point(box, a, b) - box.origin).norm() - local) > 0.05);
}

TEST_CASE("box frame and place orientation are proper rotations matching the incline", "[packing][box]") {
  const InclinedBoxd box;
  const Eigen::Matrix3d B = box_rotation(box);
  CHECK((B.transpose() * B - Eigen::Matrix3d::Identity()).norm() < 1e-14);
  CHECK_THAT(B.determinant(), WithinAbs(1.0, 1e-14));
  CHECK_THAT(B(2, 0), WithinAbs(-std::sin(0.3785), 1e-15));  // +B_x end is the low one
  CHECK(B.col(2).z() > 0.9);                                 // the opening faces up
  CHECK(world_T_box(box).translation() == box.origin);
  const Eigen::Matrix3d R = place_rotation(box);
  CHECK_THAT(R.determinant(), WithinAbs(1.0, 1e-14));
  CHECK((R.col(2) + B.col(2)).norm() < 1e-14);  // jaws point into the box
  CHECK((R.col(1) + B.col(0)).norm() < 1e-14);  // the stack extends from the fixed jaw toward the open end
  // The tool's tilt from vertical is the box's inclination.
  CHECK_THAT(std::acos(-R.col(2).z()), WithinAbs(0.3785, 1e-12));
}

TEMPLATE_TEST_CASE("place and pre-place poses", "[packing][box]", float, double) {
  using S = TestType;
  const InclinedBox<S> box;
  const EnvelopeGeometry<S> env;
  const PlaceParams<S> pp;
  const double tol = std::is_same<S, float>::value ? 2e-6 : 1e-12;
  const PlacePoses<S> p = place_poses(box, S(0.1136), env, pp);
  // Tool point 0.005 + 0.105 - 0.07 = 0.04 above the floor: b = 0.35 - 0.04 = 0.31.
  CHECK_THAT(double(p.depth_place), WithinAbs(0.31, tol));
  CHECK_THAT(double(p.depth_pre_place), WithinAbs(-(0.05 + 0.035), tol));
  CHECK((p.place.translation() - box_point(box, S(0.1136), S(0.31))).norm() < tol);
  // The held stack's bottom is floor_clearance above the floor (along B_z, from the floor plane).
  const Matrix3<S> B = box_rotation(box);
  const Vector3<S> bottom = p.place.translation() + (env.height - pp.grasp_depth) * p.place.linear().col(2);
  CHECK_THAT(double(B.col(2).dot(bottom - box.origin)), WithinAbs(0.005, 10 * tol));
  // At pre-place it is rim_clearance above the rim.
  const Vector3<S> bottom_pre =
      p.pre_place.translation() + (env.height - pp.grasp_depth) * p.pre_place.linear().col(2);
  CHECK_THAT(double(B.col(2).dot(bottom_pre - box.origin)), WithinAbs(0.35 + 0.05, 10 * tol));
  // Pre-place -> place is a straight line along -B_z with the same orientation.
  const Vector3<S> d = p.place.translation() - p.pre_place.translation();
  CHECK(d.normalized().dot(-B.col(2)) > S(1) - S(10) * S(tol));
  CHECK(p.place.linear().isApprox(p.pre_place.linear()));
  // The fixed jaw's face sits a from the low wall.
  CHECK_THAT(double(B.col(0).dot(p.place.translation() - box.origin)), WithinAbs(0.284 - 0.1136, 10 * tol));
}

TEMPLATE_TEST_CASE("five stacks of 200 fill the default box", "[packing][box]", float, double) {
  using S = TestType;
  BoxFill<S> fill;
  const S stack = EnvelopeGeometry<S>{}.stack_thickness();  // 0.155 m
  CHECK_THAT(double(stack), WithinAbs(0.155, 1e-7));
  for (int i = 0; i < 5; ++i) {
    INFO("stack " << i);
    CHECK_FALSE(fill.full());
    REQUIRE(fill.fits(stack));
    CHECK_THAT(double(fill.next_place().a), WithinAbs(0.1136 * i, 1e-6));
    fill.add(stack);
  }
  CHECK(fill.stacks() == 5);
  CHECK_THAT(double(fill.filled_length()), WithinAbs(0.568, 1e-6));  // 1000 envelopes
  CHECK(fill.full());
  CHECK_FALSE(fill.fits(stack));
  CHECK_FALSE(fill.fits(S(0.001)));
  fill.reset();
  CHECK(fill.filled_length() == S(0));
  CHECK(fill.stacks() == 0);
}

TEST_CASE("a stack longer than the room left is refused", "[packing][box][errors]") {
  BoxFilld fill;
  fill.add(0.3);  // packs to 0.2199 m
  CHECK_THAT(fill.room_left(), WithinAbs(0.568 - 0.3 * 0.568 / 0.775, 1e-12));
  CHECK(fill.fits(0.4));        // 0.2932 <= 0.3481
  CHECK_FALSE(fill.fits(0.5));  // 0.3665 > 0.3481
  CHECK_THROWS_WITH(fill.add(0.5), StartsWith("stack_thickness:") && Contains("longer than the room left"));
  CHECK_THROWS_WITH(fill.add(-0.1), StartsWith("stack_thickness:"));
  CHECK_THROWS_WITH(fill.add(0.0), StartsWith("stack_thickness:"));
  CHECK_THROWS_WITH(fill.add(std::numeric_limits<double>::quiet_NaN()), StartsWith("stack_thickness:"));
  CHECK_FALSE(fill.fits(std::numeric_limits<double>::quiet_NaN()));
  CHECK_FALSE(fill.fits(-0.1));
  CHECK(fill.stacks() == 1);  // refusals leave the bookkeeping alone
  // Within fit_tolerance (1 mm) a slightly long stack still goes in and the box is full.
  const double exact = fill.room_left() / fill.box().packing_ratio;
  CHECK(fill.fits(exact + 0.0005 / fill.box().packing_ratio));
  fill.add(exact + 0.0005 / fill.box().packing_ratio);
  CHECK(fill.full());
  CHECK(fill.filled_length() <= 0.568);
}

TEST_CASE("box and place inputs are checked by name", "[packing][box][errors]") {
  InclinedBoxd box;
  CHECK_THROWS_WITH(place_poses(box, -0.01), StartsWith("filled_length:"));
  CHECK_THROWS_WITH(place_poses(box, 0.6), StartsWith("filled_length:"));
  CHECK_THROWS_WITH(place_poses(box, std::numeric_limits<double>::quiet_NaN()), StartsWith("filled_length:"));
  PlaceParamsd pp;
  pp.grasp_depth = 0.2;  // deeper than the 0.105 m envelope
  CHECK_THROWS_WITH(place_poses(box, 0.0, EnvelopeGeometryd{}, pp), StartsWith("place.grasp_depth:"));
  pp = {};
  pp.floor_clearance = -0.01;
  CHECK_THROWS_WITH(place_poses(box, 0.0, EnvelopeGeometryd{}, pp), StartsWith("place.floor_clearance:"));
  box.length = 0;
  CHECK_THROWS_WITH(BoxFilld(box), StartsWith("box.length:"));
  box = {};
  box.inclination = 2.0;
  CHECK_THROWS_WITH(BoxFilld(box), StartsWith("box.inclination:"));
  box = {};
  box.packing_ratio = 1.5;
  CHECK_THROWS_WITH(BoxFilld(box), StartsWith("box.packing_ratio:"));
  box = {};
  box.origin.x() = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(BoxFilld(box), StartsWith("box.origin:"));
  EnvelopeGeometryd env;
  env.notch_offset = 0.13;  // more than half the width
  CHECK_THROWS_WITH(place_poses(InclinedBoxd{}, 0.0, env), StartsWith("envelope.notch_offset:"));
}
