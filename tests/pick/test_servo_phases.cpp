// Servo phases in frame A (thesis chapter 5, steps 9-13) against hand calculation.
#include <cmath>
#include <limits>

#include <stackpick/pick/intercept.hpp>
#include <stackpick/pick/servo_phases.hpp>

#include "catch.hpp"
#include "random.hpp"

using namespace stackpick;
using Catch::Matchers::StartsWith;

namespace {

template <typename S>
Pose<S> touchdown() {
  Pose<S> T = Pose<S>::Identity();
  T.linear() = Vector3<S>(S(-1), S(1), S(-1)).asDiagonal();  // frame A for a +y_W belt
  T.translation() = Vector3<S>(S(0.6795), S(0.2211125), S(0.085));
  return T;
}

}  // namespace

TEMPLATE_TEST_CASE("servo phase twists and durations", "[pick][servo]", float, double) {
  using S = TestType;
  const double tol = std::is_same<S, float>::value ? 2e-6 : 1e-12;
  const S standoff = S(0.0003875 + 0.002);
  const ServoPlan<S> plan = plan_servo_phases(touchdown<S>(), S(0.019), S(-1), standoff);
  const auto& probe = plan[ServoPhase::Probe];
  // Step 9: 0.01 m/s faster than the belt until 2.3875 mm + 10 mm are gained: 1.23875 s.
  CHECK_THAT(double(probe.twist.linear().y()), WithinAbs(0.029, tol));
  CHECK_THAT(double(probe.duration), WithinAbs(1.23875, 10 * tol));
  CHECK(probe.twist.angular().isZero());
  // Step 10: d_x1 = 0.241/2 - 0.015 = 0.1055 m over 2 s along -A_x, belt speed, 5 mm down.
  const auto& slice = plan[ServoPhase::Slice];
  CHECK_THAT(double(plan.slice_distance), WithinAbs(0.1055, tol));
  CHECK_THAT(double(slice.twist.linear().x()), WithinAbs(-0.05275, tol));
  CHECK_THAT(double(slice.twist.linear().y()), WithinAbs(0.019, tol));
  CHECK_THAT(double(slice.twist.linear().z()), WithinAbs(0.0025, tol));
  CHECK_THAT(double(slice.duration), WithinAbs(2.0, tol));
  // Step 11: 45 mm down in 1.5 s at belt speed.
  const auto& down = plan[ServoPhase::MoveDown];
  CHECK_THAT(double(down.twist.linear().x()), WithinAbs(0.0, tol));
  CHECK_THAT(double(down.twist.linear().y()), WithinAbs(0.019, tol));
  CHECK_THAT(double(down.twist.linear().z()), WithinAbs(0.03, tol));
  // Step 12: l_notch in 1 s, 5 mm/s faster than the belt.
  const auto& slide = plan[ServoPhase::SlideNotch];
  CHECK_THAT(double(slide.twist.linear().x()), WithinAbs(-0.015, tol));
  CHECK_THAT(double(slide.twist.linear().y()), WithinAbs(0.024, tol));
  CHECK_THAT(double(slide.twist.linear().z()), WithinAbs(0.0, tol));
  // Step 13: 2 s matching the belt.
  const auto& grasp = plan[ServoPhase::Grasp];
  CHECK(grasp.twist.linear().isApprox(Vector3<S>(S(0), S(0.019), S(0))));
  CHECK_THAT(double(grasp.duration), WithinAbs(2.0, tol));
  CHECK_THAT(double(plan.total_duration), WithinAbs(1.23875 + 2 + 1.5 + 1 + 2, 10 * tol));
  CHECK_THAT(double(plan.start_times[3]), WithinAbs(1.23875 + 2 + 1.5, 10 * tol));
  // In the base frame the slice runs +x_W (into the line) and down.
  const Twist<S> vb = slice.base_twist();
  CHECK_THAT(double(vb.linear().x()), WithinAbs(0.05275, tol));
  CHECK_THAT(double(vb.linear().y()), WithinAbs(0.019, tol));
  CHECK_THAT(double(vb.linear().z()), WithinAbs(-0.0025, tol));
}

TEST_CASE("the phases end where the geometry says, relative to the moving notch", "[pick][servo]") {
  const double v = 0.019, standoff = 0.0023875;
  const ServoPland plan = plan_servo_phases(touchdown<double>(), v, -1.0, standoff);
  // Gripping face vs the belt-moving notch position after the probe: exactly d_def ahead.
  const double probe_gain =
      (plan[ServoPhase::Probe].twist.linear().y() - v) * plan[ServoPhase::Probe].duration;
  CHECK_THAT(probe_gain - standoff, WithinAbs(0.010, 1e-15));
  // After all phases: across the belt width/2 (slice + slide) into the line, 50 mm lower,
  // and along the belt d_def + 5 mm/s * 1 s ahead of the belt-moving notch.
  const Eigen::Vector3d start = touchdown<double>().translation();
  const Eigen::Vector3d d = plan.end_tool.translation() - start;
  CHECK_THAT(d.x(), WithinAbs(0.1205, 1e-12));
  CHECK_THAT(d.z(), WithinAbs(-0.05, 1e-12));
  CHECK_THAT(d.y() - v * plan.total_duration, WithinAbs(standoff + 0.010 + 0.005, 1e-12));
  // The jaw's leading edge ends on the envelopes' centre line (x = 0.80 in the cell).
  CHECK_THAT(plan.end_tool.translation().x(), WithinAbs(0.80, 1e-12));
  // Each phase's frame starts where the previous one ended.
  for (int i = 1; i < 5; ++i) {
    const auto& a = plan.phases[static_cast<std::size_t>(i - 1)];
    const auto& b = plan.phases[static_cast<std::size_t>(i)];
    CHECK((a.base_T_frame.translation() + a.base_displacement() - b.base_T_frame.translation()).norm() <
          1e-15);
    CHECK(b.base_T_frame.linear().isApprox(touchdown<double>().linear()));
  }
}

TEST_CASE("base twists are the adjoint of the frame-A twists", "[pick][servo]") {
  test::Random rng(11);
  const ServoPland plan = plan_servo_phases(touchdown<double>(), 0.019, -1.0, 0.0023875);
  for (const auto& seg : plan.phases) {
    const Twistd vb = seg.base_twist();
    const Eigen::Matrix<double, 6, 1> ad = adjoint(seg.base_T_frame) * seg.twist.coeffs();
    CHECK((vb.coeffs() - ad).norm() < 1e-15);
    // Pure translation: every body point moves at R v, wherever the frame origin is.
    CHECK((vb.linear() - seg.base_T_frame.linear() * seg.twist.linear()).norm() < 1e-15);
    TwistSegmentd moved = seg;
    moved.base_T_frame.translation() = rng.vector(2.0);
    CHECK((moved.base_twist().coeffs() - vb.coeffs()).norm() < 1e-15);
  }
}

TEST_CASE("servo phase inputs are checked by name", "[pick][servo][errors]") {
  const Posed td = touchdown<double>();
  CHECK_THROWS_WITH(plan_servo_phases(td, 0.0, -1.0, 0.002), StartsWith("belt_speed:"));
  CHECK_THROWS_WITH(plan_servo_phases(td, -0.019, -1.0, 0.002), StartsWith("belt_speed:"));
  CHECK_THROWS_WITH(plan_servo_phases(td, 0.019, 0.5, 0.002), StartsWith("slice_sign:"));
  CHECK_THROWS_WITH(plan_servo_phases(td, 0.019, -1.0, -0.002), StartsWith("standoff:"));
  Posed bad = td;
  bad.translation().x() = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(plan_servo_phases(bad, 0.019, -1.0, 0.002), StartsWith("touchdown:"));
  ServoPhaseParamsd p;
  p.slice_time = 0;
  CHECK_THROWS_WITH(plan_servo_phases(td, 0.019, -1.0, 0.002, p), StartsWith("servo.slice_time:"));
  p = {};
  p.deformation = -0.01;
  CHECK_THROWS_WITH(validate(p), StartsWith("servo.deformation:"));
  p = {};
  p.probe_extra_speed = 0;
  CHECK_THROWS_WITH(validate(p), StartsWith("servo.probe_extra_speed:"));
  p = {};
  p.move_down_distance = -0.045;
  CHECK_THROWS_WITH(validate(p), StartsWith("servo.move_down_distance:"));
  p = {};
  p.grasp_time = 0;
  CHECK_THROWS_WITH(validate(p), StartsWith("servo.grasp_time:"));
  EnvelopeGeometryd env;
  env.width = -0.241;
  CHECK_THROWS_WITH(plan_servo_phases(td, 0.019, -1.0, 0.002, ServoPhaseParamsd{}, env),
                    StartsWith("envelope.width:"));
  CHECK(std::string(to_string(ServoPhase::SlideNotch)) == "slide notch");
}
