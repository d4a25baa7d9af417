// The bounded-acceleration entry into a constant phase (motion/velocity_ramp.hpp) against
// its closed form: the phase's displacement and duration kept, the ramp's rate exactly
// the limit, the error W − V as derived, and a phase too short for its ramp keeping the
// limit and reporting its shortfall.
#include <cmath>
#include <limits>
#include <random>

#include "catch.hpp"
#include "stackpick/motion/velocity_ramp.hpp"

using namespace stackpick;
using V6 = Eigen::Matrix<double, 6, 1>;

TEST_CASE("a ramped phase travels the constant twist's displacement in the same time", "[motion][ramp]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.1, 0.1), dur(0.2, 3.0);
  for (int trial = 0; trial < 1000; ++trial) {
    V6 v0, v;
    for (int i = 0; i < 6; ++i) {
      v0(i) = u(rng);
      v(i) = u(rng);
    }
    const double T = dur(rng);
    const double a_lin = 2.5, a_ang = 5.0;
    const V6 dv = v - v0;
    const double s0 = ramp_time_for(dv, Eigen::Matrix<double, 0, 1>(), a_lin, a_ang, 1.0);
    const PhaseRamp<double> r = plan_phase_ramp<double, 6>(v0, v, T, s0);
    if (s0 > 3 * T / 8) {
      CHECK(!r.preserves_displacement);
      continue;
    }
    REQUIRE(r.preserves_displacement);
    CHECK((r.displacement(T) - v * T).norm() < 1e-12);
    CHECK(r.displacement_error().norm() < 1e-12);
    // the rate is the limit: |W − V₀| / τ = |ΔV| / s₀ on the binding part
    const V6 rate = (r.held - v0) / r.ramp_time;
    CHECK(std::max(rate.head<3>().norm() / a_lin, rate.tail<3>().norm() / a_ang) ==
          Approx(1.0).epsilon(1e-9));
    // W − V = (V − V₀)·τ / (2T − τ)
    CHECK((r.held - v - dv * (r.ramp_time / (2 * T - r.ramp_time))).norm() < 1e-12);
    CHECK(r.velocity(0).isApprox(v0));
    CHECK(r.velocity(T).isApprox(r.held));
    // the mean over a step is the displacement over it
    const double a = 0.3 * r.ramp_time, b = 1.7 * r.ramp_time;
    CHECK((r.mean_velocity(a, b) * (b - a) - (r.displacement(b) - r.displacement(a))).norm() < 1e-12);
  }
}

TEST_CASE("a phase too short for its ramp keeps the limit and reports the shortfall", "[motion][ramp]") {
  V6 v0 = V6::Zero(), v = V6::Zero();
  v0(0) = 0.05;
  v(0) = -0.05;                          // a zig-zag reversal
  const double T = 0.2, s0 = 0.1 / 1.2;  // at 1.2 m/s²: s₀ = 83 ms > 3T/8 = 75 ms
  const PhaseRamp<double> r = plan_phase_ramp<double, 6>(v0, v, T, s0);
  CHECK(!r.preserves_displacement);
  CHECK(r.ramp_time == Approx(s0));
  CHECK(r.held.isApprox(v));
  // shortfall: the ramp's triangle, ΔV·s₀/2
  CHECK(r.displacement_error()(0) == Approx(0.1 * s0 / 2));
  // no change allowed (a singular Jacobian): the phase keeps the start velocity
  const PhaseRamp<double> frozen =
      plan_phase_ramp<double, 6>(v0, v, T, std::numeric_limits<double>::infinity());
  CHECK(frozen.held.isApprox(v0));
  CHECK(!frozen.preserves_displacement);
  // no ramp needed
  const PhaseRamp<double> none = plan_phase_ramp<double, 6>(v, v, T, 0.0);
  CHECK(none.preserves_displacement);
  CHECK(none.ramp_time == 0);
  CHECK((none.displacement(T) - v * T).norm() < 1e-15);
  // a non-finite Jacobian solve needs an infinite ramp
  Eigen::Matrix<double, 6, 1> dq = Eigen::Matrix<double, 6, 1>::Zero();
  dq(2) = std::numeric_limits<double>::quiet_NaN();
  const V6 dv = v - v0;
  CHECK(std::isinf(ramp_time_for(dv, dq, 2.5, 5.0, 3.0)));
  dq(2) = 0.3;
  CHECK(ramp_time_for(dv, dq, 2.5, 5.0, 3.0) == Approx(0.1));  // the joint binds: 0.3 / 3
}
