// Property tests of the servo on seeded random closed-loop runs: random
// parameters (every damping law, both margin policies and twist meanings), random
// start configurations, twists from tiny to absurd, random cycle times and, now and
// then, non-finite input. Every step: a finite command within the joint speed limits,
// next_position = q + q̇·dt, the scales in range, the status consistent with them, and a
// joint inside its margin band never commanded out of it. The loop feeds next_position
// back, so the hysteresis and the scale's rate limit are exercised too.
#include <cmath>
#include <limits>

#include <stackpick/kinematics/ur.hpp>
#include <stackpick/servo/servo.hpp>

#include "catch.hpp"
#include "random.hpp"
#include "sanitized.hpp"

using namespace stackpick;

namespace {

constexpr int kScale = test::kSanitizedScale;

using Vec6 = Eigen::Matrix<double, 6, 1>;

ServoParamsd random_params(test::Random& rng) {
  ServoParamsd p;
  p.damping = DampingMode(rng.integer(0, 2));
  p.lambda = rng.uniform(1e-3, 0.1);
  p.lambda_max = rng.uniform(1e-3, 0.2);
  p.sigma_epsilon = rng.uniform(1e-3, 0.1);
  p.singularity_scaling = rng.integer(0, 3) != 0;
  p.lower_singularity_threshold = rng.uniform(5, 25);
  p.hard_stop_singularity_threshold = p.lower_singularity_threshold + rng.uniform(1, 20);
  p.scale_recovery_rate =
      rng.integer(0, 4) == 0 ? std::numeric_limits<double>::infinity() : rng.uniform(0.1, 20);
  p.joint_margin = rng.uniform(0, 0.3);
  p.margin_policy = rng.integer(0, 1) ? JointMarginPolicy::Halt : JointMarginPolicy::LockJoint;
  p.twist_reference = rng.integer(0, 1) ? TwistReference::ToolPoint : TwistReference::FrameOrigin;
  p.exact_measure = rng.integer(0, 3) == 0;
  return p;
}

}  // namespace

TEST_CASE("random closed-loop servo runs: finite, within the speed limits, never out of the margin band",
          "[servo][property]") {
  const auto chain = ur10<double>();
  const auto& lim = chain.limits();
  test::Random rng(1401);
  const int runs = 2000 / kScale, steps = 100;
  long checked = 0, rejected = 0;
  for (int run = 0; run < runs; ++run) {
    const ServoParamsd p = random_params(rng);
    Servo6d servo(chain, p);
    Vec6 q;
    for (int j = 0; j < 6; ++j)
      q(j) = rng.uniform(lim.lower(j) + p.joint_margin, lim.upper(j) - p.joint_margin);
    if (rng.integer(0, 3) == 0) q(4) = 0.0;  // start on the wrist singularity
    const Posed base_T_X = rng.integer(0, 1) ? Posed::Identity() : rng.pose(1.0);
    const double speed = std::pow(10.0, rng.uniform(-6, 2));  // 1 µm/s .. 100 m/s
    Twistd V(rng.vector(speed), rng.vector(speed));
    for (int k = 0; k < steps; ++k) {
      if (rng.integer(0, 9) == 0) V = Twistd(rng.vector(speed), rng.vector(speed));
      const double dt = rng.uniform(1e-4, 0.02);
      Vec6 q_in = q;
      Twistd V_in = V;
      const int bad = rng.integer(0, 199);
      if (bad == 0) q_in(rng.integer(0, 5)) = std::numeric_limits<double>::quiet_NaN();
      if (bad == 1) V_in.linear().x() = std::numeric_limits<double>::infinity();
      const auto r = servo.step(q_in, V_in, base_T_X, bad == 2 ? 0.0 : dt);
      ++checked;
      REQUIRE(r.joint_velocity.allFinite());
      REQUIRE(r.next_position.allFinite());
      if (bad <= 2) {
        REQUIRE(r.status == ServoStatus::RejectedInput);
        REQUIRE(r.joint_velocity.isZero(0));
        ++rejected;
        continue;
      }
      REQUIRE(r.status != ServoStatus::RejectedInput);
      for (int j = 0; j < 6; ++j) {
        REQUIRE(std::abs(r.joint_velocity(j)) <= lim.max_velocity(j) * (1 + 1e-12));
        // Inside the band [lower + m, upper - m], the command never leaves it.
        REQUIRE(r.next_position(j) <= lim.upper(j) - p.joint_margin + 1e-12);
        REQUIRE(r.next_position(j) >= lim.lower(j) + p.joint_margin - 1e-12);
      }
      REQUIRE((r.next_position - (q + r.joint_velocity * dt)).cwiseAbs().maxCoeff() <= 1e-12);
      REQUIRE(r.singularity_scale >= 0.0);
      REQUIRE(r.singularity_scale <= 1.0);
      REQUIRE(r.velocity_scale > 0.0);
      REQUIRE(r.velocity_scale <= 1.0);
      REQUIRE(r.damping >= 0.0);
      REQUIRE(std::isfinite(r.damping));
      REQUIRE(r.velocity_limited == (r.velocity_scale < 1.0));
      if (r.status == ServoStatus::HaltedAtJointLimit || r.status == ServoStatus::HaltedAtSingularity)
        REQUIRE(r.joint_velocity.isZero(0));
      if (!p.singularity_scaling) {
        REQUIRE(r.status != ServoStatus::HaltedAtSingularity);
        REQUIRE(r.status != ServoStatus::DeceleratingForSingularity);
      }
      q = r.next_position;
    }
  }
  CHECK(checked == long(runs) * steps);
  CHECK(rejected > 0);
}
