// Gripper force sizing (thesis section 3.1) against the thesis's own numbers.
#include <cmath>
#include <limits>

#include <stackpick/packing/gripper_sizing.hpp>

#include "catch.hpp"

using namespace stackpick;
using Catch::Matchers::StartsWith;

TEMPLATE_TEST_CASE("gripper sizing reproduces section 3.1", "[packing][gripper]", float, double) {
  using S = TestType;
  const GripperSizing<S> g = size_gripper(GripperSizingParams<S>{});
  const double tol = std::is_same<S, float>::value ? 1e-4 : 1e-9;
  CHECK_THAT(double(g.weight), WithinRel(19.62, tol));              // F = 2 kg * 9.81
  CHECK_THAT(double(g.normal_force), WithinRel(32.7, tol));         // 19.62 / 0.6
  CHECK_THAT(double(g.grip_force), WithinRel(65.4, tol));           // 32.7 * 2
  CHECK_THAT(double(g.force_per_d2), WithinRel(274889.357, 1e-6));  // the thesis's P*pi/4
  // D = sqrt(4 * 65.4 / (pi * 350000)) = 0.015424 m; the thesis rounds to 0.0154.
  CHECK_THAT(double(g.min_bore), WithinRel(0.0154244579646, 10 * tol));
  CHECK_THAT(double(g.min_bore), WithinAbs(0.0154, 5e-5));
  REQUIRE(g.standard_bore.has_value());
  CHECK_THAT(double(*g.standard_bore), WithinAbs(0.016, 1e-7));  // the 16 mm cylinder the thesis chose
}

TEST_CASE("gripper sizing follows the formula for other inputs", "[packing][gripper]") {
  GripperSizingParamsd p;
  p.pressure = 6e5;  // 6 bar: D = sqrt(4*65.4/(pi*6e5)) = 11.78 mm -> 12 mm
  GripperSizingd g = size_gripper(p);
  CHECK_THAT(g.min_bore, WithinRel(0.0117806243627, 1e-9));
  CHECK_THAT(*g.standard_bore, WithinAbs(0.012, 1e-12));
  // Force ∝ D²: four times the mass doubles the bore.
  p = GripperSizingParamsd{};
  p.stack_mass = 8.0;
  g = size_gripper(p);
  CHECK_THAT(g.min_bore, WithinRel(2 * 0.0154244579646, 1e-9));
  CHECK_THAT(*g.standard_bore, WithinAbs(0.032, 1e-12));
  // Far too heavy for the series: no standard bore, but the minimum is still reported.
  p.stack_mass = 500.0;
  g = size_gripper(p);
  CHECK_FALSE(g.standard_bore.has_value());
  CHECK(g.min_bore > 0.1);
}

TEST_CASE("next_standard_bore walks the ISO 6432 / 15552 series", "[packing][gripper]") {
  CHECK_THAT(*next_standard_bore(0.0), WithinAbs(0.008, 1e-12));
  CHECK_THAT(*next_standard_bore(0.0154), WithinAbs(0.016, 1e-12));
  CHECK_THAT(*next_standard_bore(0.016), WithinAbs(0.016, 1e-12));          // exact size selects itself
  CHECK_THAT(*next_standard_bore(0.016 + 1e-12), WithinAbs(0.016, 1e-12));  // rounding noise too
  CHECK_THAT(*next_standard_bore(0.0161), WithinAbs(0.020, 1e-12));
  CHECK_THAT(*next_standard_bore(0.026), WithinAbs(0.032, 1e-12));
  CHECK_THAT(*next_standard_bore(0.064), WithinAbs(0.080, 1e-12));
  CHECK_THAT(*next_standard_bore(0.1), WithinAbs(0.100, 1e-12));
  CHECK_FALSE(next_standard_bore(0.1001).has_value());
  CHECK(standard_bores_mm.size() == 12);
  CHECK_THROWS_WITH(next_standard_bore(-0.001), StartsWith("min_bore:"));
  CHECK_THROWS_WITH(next_standard_bore(std::numeric_limits<double>::quiet_NaN()), StartsWith("min_bore:"));
}

TEST_CASE("gripper sizing refuses bad parameters by name", "[packing][gripper][errors]") {
  GripperSizingParamsd p;
  p.friction = 0;
  CHECK_THROWS_WITH(size_gripper(p), StartsWith("friction:"));
  p = {};
  p.safety_factor = 0.5;
  CHECK_THROWS_WITH(size_gripper(p), StartsWith("safety_factor:"));
  p = {};
  p.pressure = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(size_gripper(p), StartsWith("pressure:"));
  p = {};
  p.stack_mass = -2;
  CHECK_THROWS_WITH(size_gripper(p), StartsWith("stack_mass:"));
  p = {};
  p.gravity = 0;
  CHECK_THROWS_AS(size_gripper(p), InvalidArgument);
}
