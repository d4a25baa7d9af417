// The final descent behind a moving notch: the thesis's fixed-point descent meets the
// notch plate at every belt speed of chapter 6, the belt-synchronised one keeps the
// planned 2 mm behind it.
#include <cmath>
#include <cstdio>

#include <stackpick/pick/intercept.hpp>
#include <stackpick/pick/synchronised_approach.hpp>

#include "catch.hpp"

using namespace stackpick;

namespace {

InterceptPland plan_for(double v) {
  NotchObservationd notch;
  const EnvelopeGeometryd env;
  // Cell model: line near face at 0.80 − 0.1205; the notch position is the middle of the
  // 15 mm protrusion, at the stack-top height.
  notch.position = Eigen::Vector3d(0.80 - env.width / 2 - env.notch_offset / 2, -0.30, env.height);
  notch.time = 0.0;
  notch.position_std = 0.0005;
  ConveyorEstimated belt;
  belt.velocity = Eigen::Vector3d(0, v, 0);
  belt.velocity_std = 0.00005;
  Posed current = Posed::Identity();
  current.translation() = Eigen::Vector3d(0.4, -0.3, 0.4);
  return plan_intercept(notch, belt, 0.0, current);  // the thesis-timed defaults: t_down = 2 s
}

}  // namespace

TEST_CASE("the fixed-point descent reproduces the intercept plan's down move", "[pick][descent]") {
  const InterceptPland plan = plan_for(0.019);
  REQUIRE(plan.status == InterceptStatus::Ok);
  const SynchronisedDescentd d = plan_descent(plan, DescentMode::FixedPoint);
  CHECK_THAT(d.t_start, WithinAbs(plan.down_start, 1e-12));
  CHECK((d.position_at(d.t_start) - plan.down_move.start.translation()).norm() < 1e-12);
  CHECK((d.position_at(d.t1) - plan.down_move.end.translation()).norm() < 1e-12);
  CHECK((d.position_at(d.t_start + 0.5) - plan.down_move.end.translation()).head<2>().norm() < 1e-12);
  CHECK_THAT(d.velocity_at(d.t_start + 1.0).z(), WithinAbs(-0.05, 1e-12));  // 0.10 m in 2 s
}

TEST_CASE("the synchronised descent keeps its pose in the belt frame", "[pick][descent]") {
  const InterceptPland plan = plan_for(0.019);
  const SynchronisedDescentd d = plan_descent(plan, DescentMode::BeltSynchronised);
  // Same touchdown at t1; the hover point is v·t_down upstream of the plan's.
  CHECK((d.position_at(d.t1) - plan.down_move.end.translation()).norm() < 1e-12);
  CHECK((d.position_at(d.t_start) - (plan.down_move.start.translation() - Eigen::Vector3d(0, 0.019 * 2.0, 0)))
            .norm() < 1e-12);
  for (double t = d.t_start; t <= d.t1; t += 0.25) {
    // Relative to the notch (moving at v) the TCP only goes down.
    const Eigen::Vector3d rel =
        d.position_at(t) - (plan.notch_at_t1 + Eigen::Vector3d(0, 0.019, 0) * (t - d.t1));
    const Eigen::Vector3d rel1 = d.position_at(d.t1) - plan.notch_at_t1;
    CHECK((rel - rel1).head<2>().norm() < 1e-12);
    CHECK_THAT(d.velocity_at(t).y(), WithinAbs(0.019, 1e-12));
  }
  CHECK_THROWS_AS(plan_descent(InterceptPland{}, DescentMode::FixedPoint), InvalidArgument);
}

TEST_CASE("fixed-point descent meets the notch; the synchronised one keeps clearance", "[pick][descent]") {
  const EnvelopeGeometryd env;
  const JawPlated jaw;
  for (double v : {0.014, 0.017, 0.019, 0.022, 0.024}) {  // thesis chapter 6 belt speeds
    const InterceptPland plan = plan_for(v);
    REQUIRE(plan.status == InterceptStatus::Ok);
    const Eigen::Vector3d belt(0, v, 0), out(-1, 0, 0);
    const DescentClearanced fixed = descent_notch_clearance(
        plan_descent(plan, DescentMode::FixedPoint), plan.notch_at_t1, belt, out, plan.slice_sign, env, jaw);
    const DescentClearanced sync =
        descent_notch_clearance(plan_descent(plan, DescentMode::BeltSynchronised), plan.notch_at_t1, belt,
                                out, plan.slice_sign, env, jaw);
    std::printf(
        "belt %.3f m/s: fixed-point min clearance %+.4f mm (first contact %.3f s before t1), "
        "synchronised %+.4f mm (certified >= %+.4f mm)\n",
        v, 1e3 * fixed.min_clearance, plan.t1 - fixed.first_contact, 1e3 * sync.min_clearance,
        1e3 * sync.lower_bound);
    // Closed form: the 0.775 mm plate passes wholly through the 4 mm jaw while the jaw
    // tip is below the notch's top edge (it passes when the tip is 0.05·(2.79…5.61 mm / v)
    // above touchdown, i.e. 5.8–20 mm, touchdown being 20 mm below the top). The deepest
    // point is the plate centred in the jaw: the shortest push that frees it is
    // (jaw + plate)/2 = 2.3875 mm, to within half the notch's travel per sample.
    const double dt = 2.0 / 2000;
    CHECK_THAT(fixed.min_clearance, WithinAbs(-(jaw.thickness + env.thickness) / 2, v * dt / 2 + 1e-9));
    REQUIRE(fixed.first_contact == fixed.first_contact);
    // Contact starts when the notch's front face reaches the jaw's back face,
    // (standoff + e/2 + jaw)/v before t1, or, if that is earlier, when the tip passes the
    // top edge, touchdown_depth / down_speed = 0.4 s before t1; to within one sample.
    const double window = std::min((plan.standoff + env.thickness / 2 + jaw.thickness) / v, 0.02 / 0.05);
    CHECK_THAT(plan.t1 - fixed.first_contact, WithinAbs(window, dt + 1e-9));
    // Synchronised: the gripping face stays behind_clearance (2 mm) behind the rear face.
    CHECK_THAT(sync.min_clearance, WithinAbs(0.002, 1e-9));
    CHECK(sync.lower_bound > 0.0);
    CHECK(!(sync.first_contact == sync.first_contact));
  }
}

TEST_CASE("the synchronised descent tolerates a belt-speed estimate error", "[pick][descent]") {
  const EnvelopeGeometryd env;
  for (double err : {-0.01, 0.01}) {  // ±1 %, three times the tracker's worst 1 s error (docs/tracking.md)
    const InterceptPland plan = plan_for(0.019);
    const Eigen::Vector3d truth(0, 0.019 * (1 + err), 0);
    const DescentClearanced c =
        descent_notch_clearance(plan_descent(plan, DescentMode::BeltSynchronised), plan.notch_at_t1, truth,
                                Eigen::Vector3d(-1, 0, 0), plan.slice_sign, env);
    CHECK(c.lower_bound > 0.0);
    if (err < 0)
      CHECK_THAT(c.min_clearance, WithinAbs(0.002, 1e-9));  // notch slower: gap grows backward in time
  }
}
