// Frame A and the intercept plan (thesis chapter 5, steps 5-8) against hand calculation.
#include <algorithm>
#include <cmath>
#include <limits>

#include <stackpick/motion/trapezoidal_profile.hpp>
#include <stackpick/pick/intercept.hpp>

#include "catch.hpp"

using namespace stackpick;
using Catch::Matchers::StartsWith;

namespace {

template <typename S>
Pose<S> start_pose() {
  Pose<S> T = Pose<S>::Identity();
  T.linear() = Vector3<S>(S(-1), S(1), S(-1)).asDiagonal();
  T.translation() = Vector3<S>(S(0.45), S(0), S(0.5));
  return T;
}

template <typename S>
NotchObservation<S> notch(S y = S(0.1), S t = S(10)) {
  NotchObservation<S> n;
  n.position = Vector3<S>(S(0.672), y, S(0.105));  // middle of the protruding part, stack top
  n.time = t;
  n.position_std = S(0.002);
  return n;
}

template <typename S>
ConveyorEstimate<S> belt(S vy = S(0.019)) {
  ConveyorEstimate<S> c;
  c.velocity = Vector3<S>(S(0), vy, S(0));
  c.velocity_std = S(0.0002);
  return c;
}

}  // namespace

TEST_CASE("frame A: y along the belt, z down, right-handed", "[pick][frame]") {
  const auto R = frame_a_rotation(Eigen::Vector3d(0, 0.019, 0));
  REQUIRE(R.has_value());
  CHECK(R->col(0).isApprox(Eigen::Vector3d(-1, 0, 0)));  // A_x = A_y x A_z points at the robot
  CHECK(R->col(1).isApprox(Eigen::Vector3d(0, 1, 0)));
  CHECK(R->col(2).isApprox(Eigen::Vector3d(0, 0, -1)));
  CHECK_THAT(R->determinant(), WithinAbs(1.0, 1e-15));
  // The slice goes into the line, away from where the notch sticks out (-x_W): -A_x here.
  CHECK(slice_sign(*R, Eigen::Vector3d(-1, 0, 0)) == -1.0);
  // A belt running the other way flips A_x and the sign, not the slicing direction.
  const auto Rm = frame_a_rotation(Eigen::Vector3d(0, -0.019, 0));
  CHECK(Rm->col(0).isApprox(Eigen::Vector3d(1, 0, 0)));
  CHECK(slice_sign(*Rm, Eigen::Vector3d(-1, 0, 0)) == 1.0);
  // A slightly climbing, diagonal belt: only the horizontal part sets A_y.
  const auto Rd = frame_a_rotation(Eigen::Vector3d(0.01, 0.01, 0.003));
  CHECK(Rd->col(1).isApprox(Eigen::Vector3d(1, 1, 0).normalized()));
  CHECK_THAT(Rd->determinant(), WithinAbs(1.0, 1e-15));
  // No direction for a still belt or bad data.
  CHECK_FALSE(frame_a_rotation(Eigen::Vector3d(0, 0, 0.02)).has_value());
  CHECK_FALSE(frame_a_rotation(Eigen::Vector3d(0, 0.001, 0), 0.002).has_value());
  CHECK_FALSE(frame_a_rotation(Eigen::Vector3d(0, std::numeric_limits<double>::quiet_NaN(), 0)).has_value());
}

TEMPLATE_TEST_CASE("intercept plan matches the hand calculation", "[pick][intercept]", float, double) {
  using S = TestType;
  const double tol = std::is_same<S, float>::value ? 2e-5 : 1e-12;
  const InterceptPlan<S> p = plan_intercept(notch<S>(), belt<S>(), S(10.5), start_pose<S>());
  REQUIRE(p.status == InterceptStatus::Ok);
  CHECK_THAT(double(p.t1), WithinAbs(16.5, tol));  // now + t_d (6 s)
  CHECK_THAT(double(p.notch_at_t1.y()), WithinAbs(0.1 + 0.019 * 6.5, tol));
  CHECK_THAT(double(p.notch_at_t1.x()), WithinAbs(0.672, tol));
  // sqrt(0.002^2 + (0.0002 * 6.5)^2)
  CHECK_THAT(double(p.predicted_std), WithinAbs(std::sqrt(0.002 * 0.002 + 0.0013 * 0.0013), tol));
  CHECK_THAT(double(p.standoff), WithinAbs(0.0003875 + 0.002, tol));
  CHECK_THAT(double(p.belt_speed), WithinAbs(0.019, tol));
  CHECK(p.slice_sign == S(-1));
  // Touchdown: l_notch/2 into the line, standoff upstream, 0.02 below the top edge.
  const Vector3<S> td = p.down_move.end.translation();
  CHECK_THAT(double(td.x()), WithinAbs(0.6795, tol));
  CHECK_THAT(double(td.y()), WithinAbs(0.2235 - 0.0023875, tol));
  CHECK_THAT(double(td.z()), WithinAbs(0.085, tol));
  // Hover 0.10 above; the down move is vertical and takes 0.10 / 0.05 = 2 s.
  CHECK((p.hover_move.end.translation() - (td + Vector3<S>(S(0), S(0), S(0.1)))).norm() < S(tol));
  CHECK(p.down_move.start.isApprox(p.hover_move.end));
  CHECK_THAT(double(p.down_move.duration), WithinAbs(2.0, tol));
  // Hover move: 0.44809 m at 0.25 m/s = 1.79237 s; wait = 6 - 1.79237 - 2.
  CHECK_THAT(double(p.hover_move.duration), WithinAbs(1.7923659789507276, 10 * tol));
  CHECK_THAT(double(p.wait), WithinAbs(2.207634021049272, 10 * tol));
  CHECK_THAT(double(p.down_start), WithinAbs(14.5, tol));
  CHECK_THAT(double(p.hover_arrival + p.wait), WithinAbs(double(p.down_start), 10 * tol));
  // Orientation: frame A at hover and touchdown.
  CHECK(p.hover_move.end.linear().isApprox(Matrix3<S>(Vector3<S>(S(-1), S(1), S(-1)).asDiagonal())));
  CHECK(p.hover_move.start.isApprox(start_pose<S>()));
}

TEST_CASE("a plan that cannot make it is refused with the reason", "[pick][intercept]") {
  const Posed tool = start_pose<double>();
  // Too little lead time: 1.79 s hover + 2 s descent > 3 s.
  InterceptParamsd p;
  p.lead_time = 3.0;
  InterceptPland r = plan_intercept(notch<double>(), belt<double>(), 10.5, tool, p);
  CHECK(r.status == InterceptStatus::TooLate);
  CHECK(r.wait < 0);
  CHECK_THAT(r.wait, WithinAbs(3.0 - r.hover_move.duration - 2.0, 1e-12));
  // The boundary: lead time = t_hover + t_down (a fixed point: the hover target moves
  // with the lead time) is a zero wait, accepted.
  for (int i = 0; i < 60; ++i) {
    p.lead_time = r.hover_move.duration + 2.0 + 1e-12;
    r = plan_intercept(notch<double>(), belt<double>(), 10.5, tool, p);
  }
  CHECK(r.status == InterceptStatus::Ok);
  CHECK_THAT(r.wait, WithinAbs(0.0, 1e-9));
  // Out of reach: a notch 1.5 m out, or right next to the shoulder.
  NotchObservationd far = notch<double>();
  far.position.x() = 1.5;
  CHECK(plan_intercept(far, belt<double>(), 10.5, tool).status == InterceptStatus::OutOfReach);
  NotchObservationd near = notch<double>();
  near.position = Eigen::Vector3d(0.05, -0.1, 0.2);
  CHECK(plan_intercept(near, belt<double>(), 10.5, tool).status == InterceptStatus::OutOfReach);
  // Too uncertain: a 1 mm/s velocity error grows to 6.5 mm over 6.5 s.
  ConveyorEstimated noisy = belt<double>();
  noisy.velocity_std = 0.001;
  r = plan_intercept(notch<double>(), noisy, 10.5, tool);
  CHECK(r.status == InterceptStatus::TooUncertain);
  CHECK_THAT(r.predicted_std, WithinAbs(std::hypot(0.002, 0.0065), 1e-12));
  // A stopped belt: nothing to intercept.
  CHECK(plan_intercept(notch<double>(), belt<double>(0.001), 10.5, tool).status ==
        InterceptStatus::BeltStopped);
  CHECK(std::string(to_string(InterceptStatus::TooLate)) == "too late");
}

TEST_CASE("bad data gives InvalidInput, bad parameters throw by name", "[pick][intercept][errors]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Posed tool = start_pose<double>();
  NotchObservationd n = notch<double>();
  n.position.y() = nan;
  CHECK(plan_intercept(n, belt<double>(), 10.5, tool).status == InterceptStatus::InvalidInput);
  n = notch<double>();
  n.position_std = -0.001;
  CHECK(plan_intercept(n, belt<double>(), 10.5, tool).status == InterceptStatus::InvalidInput);
  CHECK(plan_intercept(notch<double>(), belt<double>(), nan, tool).status == InterceptStatus::InvalidInput);
  Posed bad = tool;
  bad.translation().x() = nan;
  CHECK(plan_intercept(notch<double>(), belt<double>(), 10.5, bad).status == InterceptStatus::InvalidInput);

  InterceptParamsd p;
  p.lead_time = 0;
  CHECK_THROWS_WITH(plan_intercept(notch<double>(), belt<double>(), 10.5, tool, p),
                    StartsWith("intercept.lead_time:"));
  p = {};
  p.hover_height = -0.1;
  CHECK_THROWS_WITH(plan_intercept(notch<double>(), belt<double>(), 10.5, tool, p),
                    StartsWith("intercept.hover_height:"));
  p = {};
  p.down_speed = 0;
  CHECK_THROWS_WITH(validate(p), StartsWith("intercept.down_speed:"));
  p = {};
  p.down_time = -1.0;
  CHECK_THROWS_WITH(validate(p), StartsWith("intercept.down_time:"));
  p = {};
  p.behind_clearance = -0.001;
  CHECK_THROWS_WITH(validate(p), StartsWith("intercept.behind_clearance:"));
  p = {};
  p.protrusion_direction = Eigen::Vector3d(0, 0, 1);
  CHECK_THROWS_WITH(validate(p), StartsWith("intercept.protrusion_direction:"));
  p = {};
  p.reach.min_radius = 2.0;
  CHECK_THROWS_WITH(validate(p), StartsWith("intercept.reach:"));
}

TEST_CASE("t_down can be given instead of a speed", "[pick][intercept]") {
  InterceptParamsd p;
  p.down_time = 3.0;
  const InterceptPland r = plan_intercept(notch<double>(), belt<double>(), 10.5, start_pose<double>(), p);
  REQUIRE(r.status == InterceptStatus::Ok);
  CHECK(r.down_move.duration == 3.0);
  CHECK_THAT(r.down_start, WithinAbs(16.5 - 3.0, 1e-12));
  CHECK_THAT(r.wait, WithinAbs(6.0 - r.hover_move.duration - 3.0, 1e-12));
}

TEST_CASE("a belt running toward -y puts the jaw upstream on the other side", "[pick][intercept]") {
  const InterceptPland p =
      plan_intercept(notch<double>(0.3), belt<double>(-0.019), 10.5, start_pose<double>());
  REQUIRE(p.status == InterceptStatus::Ok);
  CHECK(p.slice_sign == 1.0);
  CHECK_THAT(p.down_move.end.translation().y(), WithinAbs(0.3 - 0.019 * 6.5 + 0.0023875, 1e-12));
  CHECK_THAT(p.down_move.end.translation().x(), WithinAbs(0.6795, 1e-12));  // still into the line
}

TEST_CASE("reach model is a shell around the UR10 shoulder", "[pick][intercept]") {
  const ReachModeld reach;
  CHECK(reach.contains(Eigen::Vector3d(1.2, 0, 0.1273)));
  CHECK_FALSE(reach.contains(Eigen::Vector3d(1.31, 0, 0.1273)));
  CHECK(reach.contains(Eigen::Vector3d(0, 0, 0.1273 + 1.3)));
  CHECK_FALSE(reach.contains(Eigen::Vector3d(0.1, 0, 0.2)));
}

TEST_CASE("the standoff covers the predicted notch error and the descent's lead over the belt",
          "[pick][intercept][clearance]") {
  const Posed tool = start_pose<double>();
  InterceptParamsd p;
  p.down_time = 0.4;
  const InterceptPland base = plan_intercept(notch<double>(), belt<double>(), 10.5, tool, p);
  REQUIRE(base.status == InterceptStatus::Ok);
  CHECK_THAT(base.standoff, WithinAbs(0.0003875 + 0.002, 1e-15));
  // k·σ of the prediction at t1: sqrt(0.002² + (0.0002 · 6.5)²), k = 2
  p.clearance_sigmas = 2.0;
  const InterceptPland k2 = plan_intercept(notch<double>(), belt<double>(), 10.5, tool, p);
  REQUIRE(k2.status == InterceptStatus::Ok);
  const double sigma = std::sqrt(0.002 * 0.002 + 0.0013 * 0.0013);
  CHECK_THAT(k2.standoff, WithinAbs(0.0023875 + 2 * sigma, 1e-15));
  // the touchdown (and the hover point above it) moves upstream by the extra standoff
  CHECK_THAT(k2.down_move.end.translation().y() - base.down_move.end.translation().y(),
             WithinAbs(-2 * sigma, 1e-14));
  CHECK_THAT(k2.hover_move.end.translation().y() - base.hover_move.end.translation().y(),
             WithinAbs(-2 * sigma, 1e-14));
  // + v̂·t_down/8 with descent_lead: 0.019 · 0.4 / 8
  p.descent_lead = true;
  const InterceptPland lead = plan_intercept(notch<double>(), belt<double>(), 10.5, tool, p);
  CHECK_THAT(lead.standoff, WithinAbs(0.0023875 + 2 * sigma + 0.019 * 0.4 / 8, 1e-15));
  // a belt running toward −y: the same gap, upstream on the other side
  const InterceptPland back = plan_intercept(notch<double>(0.3), belt<double>(-0.019), 10.5, tool, p);
  CHECK_THAT(back.standoff, WithinAbs(lead.standoff, 1e-15));
  p.clearance_sigmas = -1;
  CHECK_THROWS_WITH(validate(p), StartsWith("intercept.clearance_sigmas:"));
}

TEST_CASE("a rest-to-rest symmetric trapezoid runs ahead of constant speed by at most 1/8",
          "[pick][intercept][clearance]") {
  // descent_lead's bound: over a straight path timed by a symmetric trapezoid s(τ), the
  // largest s(τ) − τ/T is α(1 − α)/2 for a ramp of α·T, at most 1/8 (the triangle).
  double worst = 0;
  for (double alpha : {0.05, 0.1, 0.25, 0.4, 0.5}) {
    // the profile with ramps of α·T for T = 1: v = 1/(1 − α), a = v/α
    const double v = 1.0 / (1.0 - alpha), a = v / alpha;
    const TrapezoidalProfile<double> prof(v * 1.0000001, a, 1.0);
    double lead = -1;
    for (int i = 0; i <= 20000; ++i) {
      const double tau = i / 20000.0;
      lead = std::max(lead, prof.evaluate(tau).s - tau);
    }
    CHECK_THAT(lead, WithinAbs(alpha * (1 - alpha) / 2, 1e-6));
    worst = std::max(worst, lead);
  }
  CHECK(worst <= 0.125 + 1e-9);
  CHECK_THAT(worst, WithinAbs(0.125, 1e-6));
}
