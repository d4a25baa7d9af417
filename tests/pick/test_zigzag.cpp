// Zig-zag retract (thesis Figures 5.7, 5.8 and Table 6.3).
#include <algorithm>
#include <cmath>
#include <limits>

#include <stackpick/pick/zigzag.hpp>

#include "catch.hpp"

using namespace stackpick;
using Catch::Matchers::StartsWith;

TEST_CASE("Table 6.3: the defaults are the best successful trial", "[pick][zigzag]") {
  const RetractTrial* best = nullptr;
  for (const RetractTrial& t : thesis_table_6_3)
    if (t.succeeded && (!best || t.displacement_cm < best->displacement_cm)) best = &t;
  REQUIRE(best != nullptr);
  const ZigzagParamsd p;
  CHECK(best->x_speed == p.x_speed);
  CHECK(best->z_speed == p.z_speed);
  CHECK(best->displacement_cm == 0.3);
  // X 0.2 m/s pulled the envelope out of the stack: the one failure.
  CHECK(std::count_if(thesis_table_6_3.begin(), thesis_table_6_3.end(),
                      [](const RetractTrial& t) { return !t.succeeded; }) == 1);
  CHECK_FALSE(thesis_table_6_3[3].succeeded);
  CHECK(thesis_table_6_3[3].x_speed == 0.2);
}

TEMPLATE_TEST_CASE("zig-zag twist, period and offsets", "[pick][zigzag]", float, double) {
  using S = TestType;
  const double tol = std::is_same<S, float>::value ? 1e-5 : 1e-12;
  const ZigzagParams<S> p;
  CHECK_THAT(double(zigzag_period(p)), WithinAbs(0.4, tol));     // 4 * 5 mm / 0.05 m/s
  CHECK_THAT(double(zigzag_duration(p)), WithinAbs(10.0, tol));  // 0.10 m / 0.01 m/s
  // +X for the first quarter period, -X for the next half, +X for the last quarter.
  const struct {
    double t, vx;
  } samples[] = {{0.05, 0.05}, {0.15, -0.05}, {0.25, -0.05}, {0.35, 0.05},
                 {0.45, 0.05}, {0.55, -0.05}, {9.95, 0.05}};
  for (const auto& s : samples) {
    const Twist<S> v = zigzag_twist(p, S(s.t));
    INFO("t = " << s.t);
    CHECK_THAT(double(v.linear().x()), WithinAbs(s.vx, tol));
    CHECK_THAT(double(v.linear().z()), WithinAbs(0.01, tol));
    CHECK(v.linear().y() == S(0));
    CHECK(v.angular().isZero());
  }
  CHECK(zigzag_twist(p, S(10.0)).coeffs().isZero());
  CHECK(zigzag_twist(p, S(-0.1)).coeffs().isZero());
  CHECK(zigzag_twist(p, std::numeric_limits<S>::quiet_NaN()).coeffs().isZero());
  // Offsets: the triangle wave peaks at ±A and returns to 0 each period.
  CHECK_THAT(double(zigzag_offset(p, S(0.1)).x()), WithinAbs(0.005, tol));
  CHECK_THAT(double(zigzag_offset(p, S(0.3)).x()), WithinAbs(-0.005, tol));
  CHECK_THAT(double(zigzag_offset(p, S(0.2)).x()), WithinAbs(0.0, tol));
  CHECK_THAT(double(zigzag_offset(p, S(10.0)).x()), WithinAbs(0.0, 100 * tol));
  CHECK_THAT(double(zigzag_offset(p, S(10.0)).z()), WithinAbs(0.1, tol));
  CHECK_THAT(double(zigzag_offset(p, S(50.0)).z()), WithinAbs(0.1, tol));  // clamped
}

TEST_CASE("integrating the twist gives the offset", "[pick][zigzag]") {
  ZigzagParamsd p;
  p.amplitude = 0.0037;  // a period (0.296 s) that does not divide the duration
  const double dt = 1e-4;
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  double max_abs_x = 0;
  for (double t = 0.5 * dt; t < zigzag_duration(p); t += dt) {
    x += zigzag_twist(p, t).linear() * dt;
    max_abs_x = std::max(max_abs_x, std::abs(x.x()));
    const double tn = t + 0.5 * dt;
    if (tn < zigzag_duration(p)) REQUIRE((x - zigzag_offset(p, tn)).norm() < 2 * 0.05 * dt);
  }
  CHECK(max_abs_x <= p.amplitude + 0.05 * dt);
}

TEST_CASE("the schedule is the twist, leg by leg", "[pick][zigzag]") {
  for (double amplitude : {0.005, 0.0037, 0.05}) {
    ZigzagParamsd p;
    p.amplitude = amplitude;
    Posed R = Posed::Identity();
    R.translation() = Eigen::Vector3d(-0.4, 0.0, 0.2);
    const auto legs = zigzag_schedule(p, R);
    REQUIRE(static_cast<int>(legs.size()) == zigzag_leg_count(p));
    double t = 0, total = 0;
    Eigen::Vector3d disp = Eigen::Vector3d::Zero();
    for (const auto& leg : legs) {
      CHECK(leg.duration > 0);
      CHECK(leg.duration <= zigzag_period(p) / 2 + 1e-12);
      const Twistd mid = zigzag_twist(p, t + leg.duration / 2);
      CHECK((mid.coeffs() - leg.twist.coeffs()).norm() < 1e-15);
      disp += leg.twist.linear() * leg.duration;
      t += leg.duration;
      total += leg.duration;
    }
    CHECK_THAT(total, WithinAbs(zigzag_duration(p), 1e-9));
    CHECK((disp - zigzag_offset(p, zigzag_duration(p))).norm() < 1e-9);
  }
  // Defaults: a 0.1 s leg, 49 half periods of 0.2 s and a last 0.1 s leg.
  const ZigzagParamsd p;
  const auto legs = zigzag_schedule(p, Posed::Identity());
  CHECK(legs.size() == 51);
  CHECK_THAT(legs.front().duration, WithinAbs(0.1, 1e-12));
  CHECK_THAT(legs[1].duration, WithinAbs(0.2, 1e-12));
  CHECK_THAT(legs.back().duration, WithinAbs(0.1, 1e-9));
  CHECK(legs[1].twist.linear().x() == -0.05);
  CHECK_THAT(p.with_period(0.8).amplitude, WithinAbs(0.01, 1e-15));
  CHECK_THAT(zigzag_period(p.with_period(0.8)), WithinAbs(0.8, 1e-15));
}

TEST_CASE("the retract frame is inclined with the box", "[pick][zigzag]") {
  const InclinedBoxd box;
  const PlacePosesd pl = place_poses(box, 0.1136);
  const Posed R = zigzag_frame(box, pl.place);
  const Eigen::Matrix3d B = box_rotation(box);
  CHECK_THAT(R.linear().determinant(), WithinAbs(1.0, 1e-14));
  CHECK((R.linear().col(2) - B.col(2)).norm() < 1e-15);  // Z: out of the box along its walls
  CHECK((R.linear().col(0) - B.col(1)).norm() < 1e-15);  // X: along the envelope faces
  CHECK((R.translation() - pl.place.translation()).norm() < 1e-15);
  // Both motions stay in the jaw plane: no velocity along the stacking direction B_x.
  const TwistSegmentd leg = zigzag_leg(ZigzagParamsd{}, 0, R);
  CHECK(std::abs(leg.base_twist().linear().dot(B.col(0))) < 1e-15);
  CHECK_THAT(leg.base_twist().linear().dot(B.col(2)), WithinAbs(0.01, 1e-15));
  // The Z retract climbs at 0.01 cos θ in W.
  CHECK_THAT(leg.base_twist().linear().z(), WithinAbs(0.01 * std::cos(0.3785), 1e-15));
}

TEST_CASE("the zig-zag ends when the jaw tip clears the placed stack's top edge", "[pick][zigzag]") {
  // Closed form: the tool point (jaw tip) is released grasp_depth below the stack top;
  // retracting the clear distance along R_z puts it `margin` above the top edge, at the
  // box point of depth (L3 − floor_clearance − envelope height) − margin below the rim.
  const InclinedBoxd box;
  const EnvelopeGeometryd env;
  const PlaceParamsd pp;
  for (double filled : {0.0, 0.1136, 0.4}) {
    const PlacePosesd pl = place_poses(box, filled, env, pp);
    const Posed R = zigzag_frame(box, pl.place);
    ZigzagParamsd z;
    z.distance = zigzag_clear_distance(pp.grasp_depth, 0.005);
    CHECK_THAT(z.distance, WithinAbs(0.075, 1e-15));
    CHECK_THAT(zigzag_duration(z), WithinAbs(7.5, 1e-12));
    const Eigen::Vector3d end = R * zigzag_offset(z, zigzag_duration(z));
    const double top_depth = box.height - pp.floor_clearance - env.height;
    const Eigen::Vector3d expect = box_point(box, filled, top_depth - 0.005);
    // along B_x and B_z exactly; across (B_y) the triangle wave's phase at 7.5 s
    const Eigen::Matrix3d B = box_rotation(box);
    CHECK_THAT((end - expect).dot(B.col(0)), WithinAbs(0.0, 1e-12));
    CHECK_THAT((end - expect).dot(B.col(2)), WithinAbs(0.0, 1e-12));
    CHECK(std::abs((end - expect).dot(B.col(1))) <= z.amplitude + 1e-12);
  }
  CHECK_THROWS_WITH(zigzag_clear_distance(0.0), StartsWith("grasp_depth"));
  CHECK_THROWS_WITH(zigzag_clear_distance(0.07, -0.001), StartsWith("margin"));
}

TEST_CASE("zig-zag parameters are checked by name", "[pick][zigzag][errors]") {
  ZigzagParamsd p;
  p.x_speed = 0;
  CHECK_THROWS_WITH(zigzag_schedule(p, Posed::Identity()), StartsWith("zigzag.x_speed:"));
  p = {};
  p.z_speed = -0.01;
  CHECK_THROWS_WITH(validate(p), StartsWith("zigzag.z_speed:"));
  p = {};
  p.amplitude = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(validate(p), StartsWith("zigzag.amplitude:"));
  p = {};
  p.distance = -0.1;
  CHECK_THROWS_WITH(validate(p), StartsWith("zigzag.distance:"));
  p = {};
  p.amplitude = 1e-9;  // 2e8 legs
  CHECK_THROWS_WITH(validate(p), StartsWith("zigzag.amplitude:"));
}
