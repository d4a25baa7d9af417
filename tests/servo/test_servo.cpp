// The servo step (thesis ch. 5) on the UR10: J·q̇ = V far from singularities, finite and
// within limits everywhere (exact wrist, elbow and shoulder singularities included),
// input rejection, the limit laws, the twist semantics, the singularity hysteresis
// without chatter, and no heap allocation.
#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <limits>
#include <new>
#include <vector>

#include <stackpick/geometry/adjoint.hpp>
#include <stackpick/kinematics/ur.hpp>
#include <stackpick/servo/servo.hpp>

#include "catch.hpp"
#include "random.hpp"
#include "reference_linalg.hpp"
#include "sanitized.hpp"

// Counting allocator: every operator new in this executable goes through here; the
// count is read around servo steps only (Catch2 itself allocates between them).
// GCC's -Wmismatched-new-delete cannot see that new and delete are both replaced here.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 11
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
namespace {
std::atomic<long> g_allocations{0};
}
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  ++g_allocations;
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  ++g_allocations;
  return std::malloc(n ? n : 1);
}
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

using namespace stackpick;

namespace {

// 1e6 full servo steps take a few seconds in Release; under ASan (5-10x slower) the
// same loop runs 1e5 of them.
#if defined(STACKPICK_TEST_SANITIZED)
constexpr int kManyConfigurations = 100000;
#else
constexpr int kManyConfigurations = 1000000;
#endif

using Vec6 = Eigen::Matrix<double, 6, 1>;
constexpr double a2 = -0.612, a3 = -0.5723, d5 = 0.1157;

// Joint angles: uniform, or exactly at one of the UR's three singularities.
// det J ∝ s3 · s5 · (a2 c2 + a3 c23 + d5 s234): elbow (q3 = 0), wrist (q5 = 0) and
// shoulder (the wrist point on the base axis' plane: the last factor zero).
Vec6 configuration(test::Random& rng, int kind) {
  Vec6 q;
  for (int j = 0; j < 6; ++j) q(j) = rng.uniform(-pi<double>, pi<double>);
  if (kind == 1) q(4) = 0.0;
  if (kind == 2) q(2) = 0.0;
  if (kind == 3) {
    for (;;) {
      const double phi = rng.uniform(-pi<double>, pi<double>);
      q(1) = rng.uniform(-pi<double>, pi<double>);
      const double c23 = (-d5 * std::sin(phi) - a2 * std::cos(q(1))) / a3;
      if (std::abs(c23) > 1) continue;
      const double t23 = (rng.integer(0, 1) ? 1 : -1) * std::acos(c23);
      q(2) = t23 - q(1);
      q(3) = phi - t23;
      break;
    }
  }
  if (kind == 4) {  // two at once
    q(4) = 0.0;
    q(2) = 0.0;
  }
  return q;
}

double condition(const UrChain& chain, const Vec6& q, double L = 0.5) {
  const Eigen::VectorXd sig = test::singular_values(weight_jacobian(chain.jacobian(q), L));
  return sig(0) / sig(5);
}

Twistd random_twist(test::Random& rng, double v, double w) { return Twistd(rng.vector(v), rng.vector(w)); }

}  // namespace

TEST_CASE("the constructed singular configurations are singular", "[servo]") {
  const UrChain chain = ur10<double>();
  test::Random rng(200);
  for (int kind = 1; kind <= 4; ++kind)
    for (int k = 0; k < 200; ++k) {
      REQUIRE(test::singular_values(chain.jacobian(configuration(rng, kind)))(5) < 1e-12);
    }
}

TEST_CASE("J q̇ = V far from singularities, for both twist meanings", "[servo]") {
  const UrChain chain = ur10<double>();
  test::Random rng(201);
  for (TwistReference ref : {TwistReference::ToolPoint, TwistReference::FrameOrigin}) {
    ServoParamsd p;
    p.twist_reference = ref;
    Servo6d servo(chain, p);
    int tested = 0;
    double worst = 0;
    while (tested < 20000) {
      const Vec6 q = configuration(rng, 0);
      if (condition(chain, q) > 12) continue;
      ++tested;
      const Posed base_T_X = rng.pose(1.0);
      const Twistd V_X = random_twist(rng, 0.02, 0.04);
      servo.reset();
      const auto r = servo.step(q, V_X, base_T_X, 0.002);
      REQUIRE(r.status == ServoStatus::Ok);
      REQUIRE(r.damping == 0.0);
      // Independent truth for the TCP twist in the base frame.
      const Posed T = chain.forward(q);
      Vector6<double> expected;
      if (ref == TwistReference::ToolPoint) {
        expected = rotate_twist(base_T_X.linear(), V_X).coeffs();
      } else {  // full adjoint, then the TCP point's velocity v + ω × p_tcp
        expected = shift_twist(transform_twist(base_T_X, V_X), T.translation()).coeffs();
      }
      worst = std::max(worst, (chain.jacobian(q) * r.joint_velocity - expected).norm());
      REQUIRE((r.next_position - (q + 0.002 * r.joint_velocity)).norm() < 1e-15);
      REQUIRE((r.base_T_tool.matrix() - T.matrix()).norm() < 1e-14);
    }
    CHECK(worst < 1e-11);
  }
}

TEST_CASE("the two twist meanings agree without rotation and differ by ω × r with it", "[servo]") {
  const UrChain chain = ur10<double>();
  Vec6 q;
  q << 3.0, -1.2, 1.6, -1.97, -1.57, 0.0;
  const Posed base_T_A =
      make_pose(exp_so3(Eigen::Vector3d(pi<double>, 0, 0)), Eigen::Vector3d(0.8, 0.0, 0.0));
  ServoParamsd tool, origin;
  origin.twist_reference = TwistReference::FrameOrigin;
  Servo6d s_tool(chain, tool), s_origin(chain, origin);
  const Twistd along_belt(Eigen::Vector3d(0.0, 0.019, 0.0), Eigen::Vector3d::Zero());
  const auto a = s_tool.step(q, along_belt, base_T_A, 0.002),
             b = s_origin.step(q, along_belt, base_T_A, 0.002);
  CHECK((a.joint_velocity - b.joint_velocity).norm() < 1e-15);
  CHECK((a.tcp_twist - Vector6<double>(0, -0.019, 0, 0, 0, 0)).norm() < 1e-15);  // A_y = −y_W here
  // A yaw about A_z: the TCP turns in place (tool_point) or swings about A's origin.
  const Twistd yaw(Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 0.1));
  const auto c = s_tool.step(q, yaw, base_T_A, 0.002), d = s_origin.step(q, yaw, base_T_A, 0.002);
  CHECK(c.tcp_twist.head<3>().norm() == 0.0);
  const Eigen::Vector3d r = c.base_T_tool.translation() - base_T_A.translation();
  CHECK((d.tcp_twist.head<3>() - c.tcp_twist.tail<3>().cross(r)).norm() < 1e-15);
}

TEST_CASE("q̇ is finite and within the speed limits over many configurations, singular ones included",
          "[servo]") {
  const UrChain chain = ur10<double>();
  const Vec6 vmax = chain.limits().max_velocity;
  test::Random rng(202);
  Servo6d servo(chain);
  int by_status[6] = {0, 0, 0, 0, 0, 0};
  for (int k = 0; k < kManyConfigurations; ++k) {
    const int kind = k % 5;  // uniform, wrist, elbow, shoulder, wrist + elbow
    const Vec6 q = configuration(rng, kind);
    const double v = std::pow(10.0, rng.uniform(-3.0, 0.5));
    const Twistd V = random_twist(rng, v, 2 * v);
    servo.reset();
    const auto r = servo.step(q, V, 0.002);
    bool ok = detail::all_finite(r.joint_velocity) && detail::all_finite(r.next_position);
    for (int j = 0; j < 6; ++j) ok = ok && std::abs(r.joint_velocity(j)) <= vmax(j) * (1 + 1e-12);
    ok = ok && r.status != ServoStatus::RejectedInput && r.singularity_scale >= 0 && r.singularity_scale <= 1;
    if (!ok) {
      INFO("configuration " << k << " kind " << kind << " status " << to_string(r.status));
      REQUIRE(ok);
    }
    ++by_status[static_cast<int>(r.status)];
  }
  // Every law was exercised.
  CHECK(by_status[static_cast<int>(ServoStatus::Ok)] > 0);
  CHECK(by_status[static_cast<int>(ServoStatus::VelocityLimited)] > 0);
  CHECK(by_status[static_cast<int>(ServoStatus::DeceleratingForSingularity)] > 0);
  CHECK(by_status[static_cast<int>(ServoStatus::HaltedAtSingularity)] > 0);
}

TEST_CASE("at an exact singularity the adaptive laws damp fully and the fixed law keeps its λ", "[servo]") {
  const UrChain chain = ur10<double>();
  Vec6 q;
  q << 0.3, -1.0, 0.8, -1.2, 0.0, 0.1;  // wrist: q5 = 0
  const Twistd V(Eigen::Vector3d(0.01, 0.0, 0.0), Eigen::Vector3d(0.0, 0.0, 0.02));
  ServoParamsd p;
  p.singularity_scaling = false;  // damping alone
  p.exact_measure = true;
  for (DampingMode mode : {DampingMode::Fixed, DampingMode::SigmaMin, DampingMode::Manipulability}) {
    p.damping = mode;
    Servo6d servo(chain, p);
    const auto r = servo.step(q, V, 0.002);
    CHECK(r.status == ServoStatus::Ok);
    CHECK(r.damping == Approx(mode == DampingMode::Fixed ? p.lambda : p.lambda_max));
    CHECK(r.measure_exact);
    CHECK(r.sigma_min < 1e-7);
    // the DLS result for that λ, computed independently through the SVD filter
    const Vec6 expected = test::svd_filtered_dls(weight_jacobian(chain.jacobian(q), 0.5),
                                                 weight_twist(V.coeffs(), 0.5), r.damping * r.damping);
    CHECK((r.joint_velocity - expected).norm() < 1e-10);
  }
}

TEST_CASE("bad input is rejected with a zero command and never passed on", "[servo][errors]") {
  const UrChain chain = ur10<double>();
  Servo6d servo(chain);
  Vec6 q;
  q << 3.0, -1.2, 1.6, -1.97, -1.57, 0.0;
  const Twistd V(Eigen::Vector3d(0.0, 0.02, 0.0), Eigen::Vector3d::Zero());
  const auto good = servo.step(q, V, 0.002);
  REQUIRE(good.status == ServoStatus::Ok);
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  auto expect_rejected = [&](const ServoResult<6>& r) {
    CHECK(r.status == ServoStatus::RejectedInput);
    CHECK(r.joint_velocity.isZero(0.0));
    CHECK(r.next_position == q);  // the last accepted q
  };
  Vec6 bad_q = q;
  bad_q(3) = nan;
  expect_rejected(servo.step(bad_q, V, 0.002));
  bad_q(3) = inf;
  expect_rejected(servo.step(bad_q, V, 0.002));
  Twistd bad_V = V;
  bad_V.coeffs()(4) = nan;
  expect_rejected(servo.step(q, bad_V, 0.002));
  bad_V.coeffs()(4) = -inf;
  expect_rejected(servo.step(q, bad_V, 0.002));
  Posed bad_T = Posed::Identity();
  bad_T.translation().x() = nan;
  expect_rejected(servo.step(q, V, bad_T, 0.002));
  bad_T = Posed::Identity();
  bad_T.linear()(1, 2) = inf;
  expect_rejected(servo.step(q, V, bad_T, 0.002));
  for (double dt : {0.0, -0.002, nan, inf}) expect_rejected(servo.step(q, V, dt));
  // A finite twist so large that q̇ overflows is rejected too.
  expect_rejected(
      servo.step(q, Twistd(Eigen::Vector3d(1e308, -1e308, 1e308), Eigen::Vector3d(1e308, 1e308, 0)), 0.002));
  // A measured angle outside the position limits (100 rad; just past a limit) cannot be
  // the arm's: rejected, whichever way the twist would move it.
  Vec6 out_q = q;
  out_q(0) = 100.0;
  expect_rejected(servo.step(out_q, V, 0.002));
  out_q(0) = chain.limits().upper(0) + 1e-9;
  expect_rejected(servo.step(out_q, V, 0.002));
  out_q = q;
  out_q(5) = chain.limits().lower(5) - 1e-9;
  expect_rejected(servo.step(out_q, -V, 0.002));
  // Before any accepted step, the held position is zero.
  Servo6d fresh(chain);
  CHECK(fresh.step(bad_q, V, 0.002).next_position.isZero(0.0));
  // And the servo carries on normally afterwards.
  CHECK(servo.step(q, V, 0.002).status == ServoStatus::Ok);
}

TEST_CASE("configuration errors throw with the parameter's name", "[servo][errors]") {
  using Catch::Matchers::StartsWith;
  const UrChain chain = ur10<double>();
  auto with = [&](auto set) {
    ServoParamsd p;
    set(p);
    return Servo6d(chain, p);
  };
  CHECK_THROWS_WITH(with([](ServoParamsd& p) {
                      p.damping = DampingMode::Fixed;
                      p.lambda = 0;
                    }),
                    StartsWith("params.lambda:"));
  CHECK_THROWS_WITH(with([](ServoParamsd& p) { p.lambda = std::numeric_limits<double>::quiet_NaN(); }),
                    StartsWith("params.lambda:"));
  CHECK_THROWS_WITH(with([](ServoParamsd& p) { p.lambda_max = -1; }), StartsWith("params.lambda_max:"));
  CHECK_THROWS_WITH(with([](ServoParamsd& p) { p.sigma_epsilon = 0; }), StartsWith("params.sigma_epsilon:"));
  CHECK_THROWS_WITH(with([](ServoParamsd& p) { p.manipulability_threshold = 0; }),
                    StartsWith("params.manipulability_threshold:"));
  CHECK_THROWS_WITH(with([](ServoParamsd& p) { p.characteristic_length = 0; }),
                    StartsWith("params.characteristic_length:"));
  CHECK_THROWS_WITH(with([](ServoParamsd& p) { p.lower_singularity_threshold = 0.5; }),
                    StartsWith("params.lower_singularity_threshold:"));
  CHECK_THROWS_WITH(with([](ServoParamsd& p) { p.hard_stop_singularity_threshold = 17; }),
                    StartsWith("params.hard_stop_singularity_threshold:"));
  CHECK_THROWS_WITH(with([](ServoParamsd& p) { p.leaving_singularity_threshold_multiplier = 1; }),
                    StartsWith("params.leaving_singularity_threshold_multiplier:"));
  CHECK_THROWS_WITH(with([](ServoParamsd& p) { p.scale_recovery_rate = 0; }),
                    StartsWith("params.scale_recovery_rate:"));
  CHECK_THROWS_WITH(with([](ServoParamsd& p) { p.direction_probe_step = 0; }),
                    StartsWith("params.direction_probe_step:"));
  CHECK_THROWS_WITH(with([](ServoParamsd& p) { p.direction_deadband = -1; }),
                    StartsWith("params.direction_deadband:"));
  CHECK_THROWS_WITH(with([](ServoParamsd& p) { p.joint_margin = 7.0; }), StartsWith("params.joint_margin:"));
  CHECK_NOTHROW(
      with([](ServoParamsd& p) { p.scale_recovery_rate = std::numeric_limits<double>::infinity(); }));
}

TEST_CASE("speed limits scale all joints by one factor: the Cartesian direction is kept", "[servo]") {
  const UrChain chain = ur10<double>();
  const Vec6 vmax = chain.limits().max_velocity;
  test::Random rng(203);
  Servo6d servo(chain);
  int tested = 0;
  while (tested < 2000) {
    const Vec6 q = configuration(rng, 0);
    if (condition(chain, q) > 12) continue;
    ++tested;
    const Twistd V(rng.unit() * 30.0, rng.unit() * 60.0);  // far too fast
    servo.reset();
    const auto r = servo.step(q, V, 0.002);
    REQUIRE(r.status == ServoStatus::VelocityLimited);
    REQUIRE(r.velocity_limited);
    REQUIRE(r.velocity_scale < 1);
    // J q̇ = s V exactly (same direction), and the fastest joint is at its limit.
    REQUIRE((chain.jacobian(q) * r.joint_velocity - r.velocity_scale * V.coeffs()).norm() < 1e-10);
    REQUIRE((r.joint_velocity.cwiseAbs().cwiseQuotient(vmax)).maxCoeff() == Approx(1.0).epsilon(1e-12));
  }
}

TEST_CASE("joint margins: motion toward a limit stops, motion away is free", "[servo]") {
  const UrChain chain = ur10<double>();
  Vec6 q;
  q << 2 * pi<double> - 0.05, -1.2, 1.6, -1.97, -1.57, 0.0;  // base joint inside its 0.1 rad margin
  const Vec6 e1 = (Vec6() << 1, 0, 0, 0, 0, 0).finished();
  const Twistd toward(Vector6<double>(chain.jacobian(q) * e1 * 0.1));  // pure base rotation, +q1
  const Twistd away(Vector6<double>(-toward.coeffs()));
  Servo6d halt(chain);
  auto r = halt.step(q, toward, 0.002);
  CHECK(r.status == ServoStatus::HaltedAtJointLimit);
  CHECK(r.joint_velocity.isZero(0.0));
  r = halt.step(q, away, 0.002);
  CHECK(r.status == ServoStatus::Ok);
  CHECK(r.joint_velocity(0) == Approx(-0.1).epsilon(1e-9));
  // Outside the margin, but the next position would enter it: stopped before it.
  Vec6 q_edge = q;
  q_edge(0) = 2 * pi<double> - 0.1 - 1e-4;
  CHECK(halt.step(q_edge, toward, 0.002).status == ServoStatus::HaltedAtJointLimit);  // 0.1·0.002 > 1e-4
  q_edge(0) = 2 * pi<double> - 0.1 - 1e-3;
  CHECK(halt.step(q_edge, toward, 0.002).status == ServoStatus::Ok);

  // lock_joint: the base joint is held, the others make the closest achievable twist.
  ServoParamsd p;
  p.margin_policy = JointMarginPolicy::LockJoint;
  Servo6d lock(chain, p);
  Twistd mixed(Eigen::Vector3d(0.02, 0.03, -0.01), Eigen::Vector3d(0.0, 0.05, 0.02));
  if (Servo6d(chain).step(q, mixed, 0.002).joint_velocity(0) < 0) mixed = -mixed;  // make it need +q1
  REQUIRE(Servo6d(chain).step(q, mixed, 0.002).status == ServoStatus::HaltedAtJointLimit);
  r = lock.step(q, mixed, 0.002);
  CHECK(r.status == ServoStatus::Ok);
  CHECK(r.locked_joints == 1u);
  CHECK(r.joint_velocity(0) == 0.0);
  CHECK(r.joint_velocity.tail<5>().norm() > 0);
  // Least squares over the free joints: the weighted residual is orthogonal to their columns.
  const Eigen::Matrix<double, 6, 6> Jw = weight_jacobian(chain.jacobian(q), 0.5);
  const Vector6<double> residual = Jw * r.joint_velocity - weight_twist(mixed.coeffs(), 0.5);
  CHECK((Jw.rightCols<5>().transpose() * residual).norm() < 1e-12);
  CHECK(residual.norm() > 1e-4);  // the direction did change: documented
}

namespace {
// Drives joint 5 toward or away from the wrist singularity q5 = 0 at a constant rate:
// the commanded twist is J(q)·q̇ each cycle, so it is always achievable.
struct Profile {
  std::vector<double> scale, kappa;
  std::vector<ServoStatus> status;
};
void run_wrist(Servo6d& servo, Vec6& q, int steps, double q5_rate, Profile& out) {
  const UrChain& chain = servo.chain();
  for (int k = 0; k < steps; ++k) {
    const Vec6 rate = (Vec6() << 0, 0, 0, 0, q5_rate, 0).finished();
    const Twistd V(Vector6<double>(chain.jacobian(q) * rate));
    const auto r = servo.step(q, V, 0.002);
    out.scale.push_back(r.singularity_scale);
    out.kappa.push_back(r.condition);
    out.status.push_back(r.status);
    q = r.next_position;
  }
}
int transitions(const std::vector<ServoStatus>& s) {
  int n = 0;
  for (std::size_t i = 1; i < s.size(); ++i) n += s[i] != s[i - 1];
  return n;
}
Vec6 wrist_start(double q5) { return (Vec6() << 0.4, -1.3, 1.5, -1.0, q5, 0.2).finished(); }
}  // namespace

TEST_CASE("singularity hysteresis: a slow approach and retreat give a monotone profile",
          "[servo][singularity]") {
  Servo6d servo(ur10<double>());
  Vec6 q = wrist_start(0.35);
  Profile p;
  const std::size_t approach = 6000;
  run_wrist(servo, q, static_cast<int>(approach), -0.05, p);
  run_wrist(servo, q, 6000, +0.05, p);
  // Approach: the scale never rises, and the linear law brakes the arm onto the hard
  // stop without crossing it (κ → 30 from below, exponentially).
  for (std::size_t i = 1; i < approach; ++i) REQUIRE(p.scale[i] <= p.scale[i - 1]);
  CHECK(p.scale[approach - 1] < 0.01);
  CHECK(*std::max_element(p.kappa.begin(), p.kappa.end()) < 30.0);
  // Retreat: the scale never falls (a ramp at scale_recovery_rate, then the lenient
  // leaving curve) and returns to 1.
  for (std::size_t i = approach + 1; i < p.scale.size(); ++i) REQUIRE(p.scale[i] >= p.scale[i - 1]);
  CHECK(p.scale.back() == 1.0);
  CHECK(p.status.back() == ServoStatus::Ok);
  // ok → decelerating → ok: two transitions, no chatter.
  CHECK(transitions(p.status) == 2);
  CHECK(servo.leave_scale(25.0) > servo.approach_scale(25.0));
  // At the same κ the scale is higher leaving than approaching (the hysteresis).
  const std::size_t back_at_25 =
      static_cast<std::size_t>(std::find_if(p.kappa.begin() + static_cast<long>(approach), p.kappa.end(),
                                            [](double k) { return k < 25.0; }) -
                               p.kappa.begin());
  const std::size_t first_at_25 = static_cast<std::size_t>(
      std::find_if(p.kappa.begin(), p.kappa.end(), [](double k) { return k > 25.0; }) - p.kappa.begin());
  CHECK(p.scale[back_at_25] > p.scale[first_at_25] + 0.2);
}

TEST_CASE("beyond the hard stop: halted while approaching, leaving always possible", "[servo][singularity]") {
  Servo6d servo(ur10<double>());
  Vec6 q = wrist_start(0.1);
  Profile p;
  run_wrist(servo, q, 500, -0.05, p);
  REQUIRE(p.kappa[0] > 30.0);
  for (std::size_t i = 0; i < 500; ++i) {  // exactly halted, every cycle, no flicker
    REQUIRE(p.status[i] == ServoStatus::HaltedAtSingularity);
    REQUIRE(p.scale[i] == 0.0);
  }
  run_wrist(servo, q, 6000, +0.05, p);
  for (std::size_t i = 501; i < p.scale.size(); ++i) REQUIRE(p.scale[i] >= p.scale[i - 1]);
  CHECK(p.scale.back() == 1.0);
  CHECK(transitions(p.status) == 2);  // halted → decelerating → ok
  // moveit_servo would stay halted here: it halts at κ ≥ 30 whatever the direction.
  CHECK(p.scale[501] > 0.0);
  CHECK(p.kappa[501] > 30.0);
}

TEST_CASE("motion tangent to the singular set does not flicker between the curves", "[servo][singularity]") {
  // A base rotation leaves κ unchanged (the whole arm turns rigidly), so the probe sees
  // no change beyond rounding: the Schmitt trigger keeps the last direction and the
  // scale holds still.
  const UrChain chain = ur10<double>();
  Servo6d servo(chain);
  Vec6 q = wrist_start(0.35);
  Profile p;
  for (int k = 0; k < 20000 && (p.kappa.empty() || p.kappa.back() < 24); ++k)
    run_wrist(servo, q, 1, -0.05, p);
  REQUIRE(servo.singularity_scale() < 1.0);
  REQUIRE(servo.singularity_scale() > 0.0);
  std::vector<double> scale;
  for (int k = 0; k < 1000; ++k) {
    const Twistd V(Vector6<double>(chain.jacobian(q) * (Vec6() << 0.05, 0, 0, 0, 0, 0).finished()));
    const auto r = servo.step(q, V, 0.002);
    REQUIRE(r.status == ServoStatus::DeceleratingForSingularity);
    scale.push_back(r.singularity_scale);
    q = r.next_position;
  }
  // A flicker between the approach and leave curves would jump by s_l − s_a ≈ 0.3 here;
  // what remains is rounding in κ (the base rotation leaves it invariant).
  double largest_jump = 0;
  for (std::size_t i = 1; i < scale.size(); ++i)
    largest_jump = std::max(largest_jump, std::abs(scale[i] - scale[i - 1]));
  CHECK(largest_jump < 1e-9);
  CHECK(std::abs(scale.back() - scale.front()) < 1e-6);
}

TEST_CASE("a servo step never allocates", "[servo][realtime]") {
  const UrChain chain = ur10<double>();
  test::Random rng(204);
  ServoParamsd lock;
  lock.margin_policy = JointMarginPolicy::LockJoint;
  ServoParamsd manip;
  manip.damping = DampingMode::Manipulability;
  manip.exact_measure = true;
  std::vector<Servo6d> servos{Servo6d(chain), Servo6d(chain, lock), Servo6d(chain, manip)};
  std::vector<Vec6> qs;
  std::vector<Twistd> vs;
  for (int k = 0; k < 3000; ++k) {
    Vec6 q = configuration(rng, k % 5);
    if (k % 7 == 0) q(0) = 2 * pi<double> - 0.01;  // in the margin
    qs.push_back(q);
    vs.push_back(random_twist(rng, 0.5, 1.0));
  }
  vs[5].coeffs()(0) = std::numeric_limits<double>::quiet_NaN();
  const long before = g_allocations.load();
  double sink = 0;
  for (Servo6d& s : servos)
    for (std::size_t k = 0; k < qs.size(); ++k) sink += s.step(qs[k], vs[k], 0.002).joint_velocity.sum();
  const long after = g_allocations.load();
  CHECK(after - before == 0);
  CHECK(std::isfinite(sink));
  // The counter does count (so a zero above means something).
  auto* probe = new int(3);
  CHECK(g_allocations.load() == after + 1);
  delete probe;
}

TEST_CASE("float servo: J q̇ = V far away, finite and limited everywhere", "[servo][float]") {
  const UrChainf chain = ur10<float>();
  const UrChain chain_d = ur10<double>();
  test::Random rng(205);
  Servo6f servo(chain);
  double worst = 0;
  int far = 0;
  for (int k = 0; k < 100000; ++k) {
    const Vec6 qd = configuration(rng, k % 5);
    const Eigen::Matrix<float, 6, 1> q = qd.cast<float>();
    const Twistf V = random_twist(rng, 0.05, 0.1).cast<float>();
    servo.reset();
    const auto r = servo.step(q, V, 0.002f);
    REQUIRE(detail::all_finite(r.joint_velocity));
    for (int j = 0; j < 6; ++j)
      REQUIRE(std::abs(r.joint_velocity(j)) <= chain.limits().max_velocity(j) * 1.00001f);
    if (k % 5 == 0 && r.status == ServoStatus::Ok && condition(chain_d, qd) < 10) {
      ++far;
      worst = std::max(worst, (chain.jacobian(q) * r.joint_velocity - r.tcp_twist).norm() /
                                  std::max(1e-3, static_cast<double>(r.tcp_twist.norm())));
    }
  }
  CHECK(far > 1000);
  CHECK(worst < 1e-3);
}

TEST_CASE("a redundant 7-joint chain servos with the 6x6 form", "[servo]") {
  // A made-up 7-DOF arm (standard DH), to exercise N > 6.
  const std::array<DhParametersd, 7> dh = {{{0, pi<double> / 2, 0.34, 0},
                                            {0, -pi<double> / 2, 0, 0},
                                            {0, pi<double> / 2, 0.4, 0},
                                            {0, -pi<double> / 2, 0, 0},
                                            {0, pi<double> / 2, 0.4, 0},
                                            {0, -pi<double> / 2, 0, 0},
                                            {0, 0, 0.126, 0}}};
  JointLimits<7> limits;
  limits.upper.setConstant(2.9);
  limits.lower = -limits.upper;
  limits.max_velocity.setConstant(1.7);
  const SerialChain<7> arm(dh, DhConvention::Standard, limits);
  Servo<7> servo(arm);
  test::Random rng(206);
  int tested = 0;
  while (tested < 1000) {
    Eigen::Matrix<double, 7, 1> q;
    for (int j = 0; j < 7; ++j) q(j) = rng.uniform(-2.0, 2.0);
    const Twistd V = random_twist(rng, 0.02, 0.05);
    servo.reset();
    const auto r = servo.step(q, V, 0.002);
    if (r.status != ServoStatus::Ok || r.damping != 0.0) continue;
    ++tested;
    REQUIRE((arm.jacobian(q) * r.joint_velocity - V.coeffs()).norm() < 1e-11);
    // minimum norm: q̇ lies in the row space of J (orthogonal to its null space)
    REQUIRE(std::abs(test::full_svd(arm.jacobian(q)).matrixV().col(6).dot(r.joint_velocity)) < 1e-11);
  }
}
