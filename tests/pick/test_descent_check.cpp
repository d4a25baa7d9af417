// The checked intercept (pick/descent_check.hpp): a plan whose swept fixed jaw meets the
// moving notch plate is refused with a status. Truth: the closed form of
// pick/synchronised_approach.hpp (the fixed-point descent sweeps the 0.775 mm plate through
// the 4 mm jaw; the synchronised one keeps behind_clearance) on the reference cell at the
// thesis's belt speeds.
#include <cmath>
#include <cstdio>

#include <stackpick/pick/descent_check.hpp>

#include "catch.hpp"

using namespace stackpick;

namespace {

NotchObservationd cell_notch() {
  const EnvelopeGeometryd env;
  NotchObservationd notch;  // cell model: the middle of the 15 mm protrusion, stack-top height
  notch.position = Eigen::Vector3d(0.80 - env.width / 2 - env.notch_offset / 2, -0.30, env.height);
  notch.time = 0.0;
  notch.position_std = 0.0005;
  return notch;
}

ConveyorEstimated cell_belt(double v, double sigma = 0.00005) {
  ConveyorEstimated belt;
  belt.velocity = Eigen::Vector3d(0, v, 0);
  belt.velocity_std = sigma;
  return belt;
}

Posed cell_tool() {
  Posed current = Posed::Identity();
  current.translation() = Eigen::Vector3d(0.4, -0.3, 0.4);
  return current;
}

}  // namespace

TEST_CASE("the default cell's belt-synchronised descent is accepted with its 2 mm", "[pick][descent_check]") {
  const InterceptParamsd ip;
  for (double v : {0.014, 0.017, 0.019, 0.022, 0.024}) {  // thesis chapter 6 belt speeds
    DescentClearanced c;
    const InterceptPland plan = plan_checked_intercept(cell_notch(), cell_belt(v), 0.0, cell_tool(), ip,
                                                       DescentCheckParamsd{}, EnvelopeGeometryd{}, &c);
    CHECK(plan.status == InterceptStatus::Ok);
    // closed form: the gripping face stays behind_clearance behind the plate's rear face
    CHECK_THAT(c.min_clearance, Catch::Matchers::WithinAbs(ip.behind_clearance, 1e-9));
    CHECK(c.lower_bound > 0.0);
    CHECK(std::isnan(c.first_contact));
  }
}

TEST_CASE("the fixed-point descent of the same plan is refused: its jaw meets the notch",
          "[pick][descent_check]") {
  DescentCheckParamsd dp;
  dp.mode = DescentMode::FixedPoint;
  for (double v : {0.014, 0.019, 0.024}) {
    DescentClearanced c;
    const InterceptPland plan = plan_checked_intercept(cell_notch(), cell_belt(v), 0.0, cell_tool(),
                                                       InterceptParamsd{}, dp, EnvelopeGeometryd{}, &c);
    CHECK(plan.status == InterceptStatus::JawMeetsLine);
    CHECK(std::string(to_string(plan.status)) == "jaw meets line");
    CHECK(c.min_clearance < 0.0);
    // the plate enters the jaw (standoff + thickness/2 + jaw thickness)/v before t1
    const EnvelopeGeometryd env;
    const double enter = (env.thickness / 2 + 0.002 + env.thickness / 2 + dp.jaw.thickness) / v;
    CHECK(plan.t1 - c.first_contact <= enter + 1e-3);
    CHECK(plan.t1 - c.first_contact > 0.0);
  }
}

TEST_CASE("constructed refusals: no clearance behind the notch, or a belt-speed error",
          "[pick][descent_check]") {
  InterceptParamsd ip;
  ip.behind_clearance = 0.0;  // the gripping face on the plate's rear face: a touch
  InterceptPland plan = plan_checked_intercept(cell_notch(), cell_belt(0.019), 0.0, cell_tool(), ip);
  CHECK(plan.status == InterceptStatus::JawMeetsLine);
  // a 2 mm margin refuses the default 2 mm plan, a 1 mm one accepts it
  DescentCheckParamsd dp;
  dp.min_clearance = 0.0025;
  plan = plan_checked_intercept(cell_notch(), cell_belt(0.019), 0.0, cell_tool(), InterceptParamsd{}, dp);
  CHECK(plan.status == InterceptStatus::JawMeetsLine);
  dp.min_clearance = 0.001;
  plan = plan_checked_intercept(cell_notch(), cell_belt(0.019), 0.0, cell_tool(), InterceptParamsd{}, dp);
  CHECK(plan.status == InterceptStatus::Ok);
  // A belt-speed error closes the along-belt gap only while the jaw is beside the plate:
  // the last touchdown_depth / down_speed = 0.4 s of the descent. σ_v = 2 mm/s at 3σ (the
  // position bar relaxed, else the plan is TooUncertain): 6 mm/s × 0.4 s = 2.4 mm > 2 mm.
  dp = DescentCheckParamsd{};
  dp.velocity_sigmas = 3.0;
  InterceptParamsd loose;
  loose.max_position_std = 0.05;
  DescentClearanced c;
  plan = plan_checked_intercept(cell_notch(), cell_belt(0.019, 0.002), 0.0, cell_tool(), loose, dp,
                                EnvelopeGeometryd{}, &c);
  CHECK(plan.status == InterceptStatus::JawMeetsLine);
  CHECK(c.min_clearance < 0.0);
  // the default cell's σ_v (0.05 mm/s) at 2σ: 0.04 mm of the 2 mm
  dp.velocity_sigmas = 2.0;
  plan = plan_checked_intercept(cell_notch(), cell_belt(0.019), 0.0, cell_tool(), InterceptParamsd{}, dp,
                                EnvelopeGeometryd{}, &c);
  CHECK(plan.status == InterceptStatus::Ok);
  CHECK_THAT(c.min_clearance, Catch::Matchers::WithinAbs(0.002 - 2 * 0.00005 * 0.4, 1e-6));
}

TEST_CASE("the descent check leaves refused plans alone and checks its parameters", "[pick][descent_check]") {
  DescentClearanced c;
  const InterceptPland stopped =
      plan_checked_intercept(cell_notch(), cell_belt(0.0), 0.0, cell_tool(), InterceptParamsd{},
                             DescentCheckParamsd{}, EnvelopeGeometryd{}, &c);
  CHECK(stopped.status == InterceptStatus::BeltStopped);
  CHECK(std::isinf(c.min_clearance));
  InterceptPland plan = plan_intercept(cell_notch(), cell_belt(0.019), 0.0, cell_tool());
  DescentCheckParamsd dp;
  dp.samples = 1;
  CHECK_THROWS_WITH(check_descent(plan, cell_belt(0.019), dp),
                    Catch::Matchers::StartsWith("descent_check.samples"));
  dp = DescentCheckParamsd{};
  dp.velocity_sigmas = -1.0;
  CHECK_THROWS_WITH(check_descent(plan, cell_belt(0.019), dp),
                    Catch::Matchers::StartsWith("descent_check.velocity_sigmas"));
  dp = DescentCheckParamsd{};
  dp.jaw.thickness = 0.0;
  CHECK_THROWS_WITH(check_descent(plan, cell_belt(0.019), dp),
                    Catch::Matchers::StartsWith("descent_check.jaw"));
}
