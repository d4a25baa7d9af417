// The servo's certified singularity measure (detail::ExtremeEigen: Rayleigh quotients
// bracketed by Cholesky tests) against the full eigenvalue solver it replaces: the
// extreme eigenvalues themselves, and whole servo runs near the UR10's singularities
// driven side by side (same statuses, same hysteresis, same commands).
#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include <stackpick/kinematics/ur.hpp>
#include <stackpick/servo/extreme_eigen.hpp>
#include <stackpick/servo/servo.hpp>

#include "catch.hpp"
#include "random.hpp"
#include "sanitized.hpp"

using namespace stackpick;

namespace {
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

#if defined(STACKPICK_TEST_SANITIZED)
constexpr int kWalks = 20;
#else
constexpr int kWalks = 200;
#endif

// Near a singularity: one of the UR's three singular factors (s3, s5, the shoulder's
// a2c2 + a3c23 + d5s234) made small by pulling a joint toward its singular value.
Vec6 near_singular(test::Random& rng) {
  Vec6 q;
  for (int j = 0; j < 6; ++j) q(j) = rng.uniform(-3.0, 3.0);
  const int kind = rng.integer(0, 2);
  const double offset = std::pow(10.0, rng.uniform(-3.5, -0.5)) * (rng.integer(0, 1) ? 1 : -1);
  if (kind == 0) q(4) = offset;  // wrist
  if (kind == 1) q(2) = offset;  // elbow
  return q;                      // kind 2: uniform (about half of them have κ > 10)
}

double kappa(const UrChain& chain, const Vec6& q) {
  const auto Jw = weight_jacobian(chain.jacobian(q), 0.5);
  Eigen::SelfAdjointEigenSolver<Mat6> es(Mat6(Jw.transpose() * Jw), Eigen::EigenvaluesOnly);
  return std::sqrt(es.eigenvalues()(5) / es.eigenvalues()(0));
}
}  // namespace

TEST_CASE("certified extreme eigenvalues equal the eigenvalue solver's near singularities",
          "[servo][measure]") {
  const UrChain chain = ur10<double>();
  test::Random rng(41);
  int certified = 0, total = 0;
  double worst_min = 0, worst_max = 0;
  for (int n = 0; n < 20 * kWalks; ++n) {
    const Vec6 q = near_singular(rng);
    const auto Jw = weight_jacobian(chain.jacobian(q), 0.5);
    const Mat6 G = Jw.transpose() * Jw;
    Eigen::SelfAdjointEigenSolver<Mat6> es(G, Eigen::EigenvaluesOnly);
    const double l1 = es.eigenvalues()(0), l6 = es.eigenvalues()(5);
    if (!(l6 / l1 <= 1e6)) continue;  // κ ≤ 1000
    ++total;
    detail::ExtremeEigen<double, 6> e;
    if (!e.compute(G, G.trace(), false)) continue;  // inconclusive: the servo falls back
    ++certified;
    // Both are exact up to the rounding of G itself (ε·λ_max absolute).
    const double floor = 64 * std::numeric_limits<double>::epsilon() * l6;
    worst_min = std::max(worst_min, std::abs(e.lambda_min() - l1) / (1e-13 * l1 + floor));
    worst_max = std::max(worst_max, std::abs(e.lambda_max() - l6) / (1e-13 * l6 + floor));
    // the vectors are eigenvectors
    CHECK((G * e.v_min() - e.lambda_min() * e.v_min()).norm() < 1e-6 * l6);
  }
  CHECK(worst_min <= 1.0);
  CHECK(worst_max <= 1.0);
  CHECK(certified >= 0.95 * total);
}

TEST_CASE("certified extremes in float: inconclusive or right", "[servo][measure][float]") {
  const UrChainf chain = ur10<float>();
  test::Random rng(43);
  int certified = 0, total = 0;
  for (int n = 0; n < 10 * kWalks; ++n) {
    const Eigen::Matrix<float, 6, 1> q = near_singular(rng).cast<float>();
    const auto Jw = weight_jacobian(chain.jacobian(q), 0.5f);
    const Eigen::Matrix<float, 6, 6> G = Jw.transpose() * Jw;
    Eigen::SelfAdjointEigenSolver<Mat6> es(G.cast<double>(), Eigen::EigenvaluesOnly);
    const double l1 = es.eigenvalues()(0), l6 = es.eigenvalues()(5);
    if (!(l6 / l1 <= 1e4)) continue;  // κ ≤ 100: float resolves λ_min to ε·λ_max
    ++total;
    detail::ExtremeEigen<float, 6> e;
    if (!e.compute(G, G.trace(), false)) continue;
    ++certified;
    const double floor = 64 * double(std::numeric_limits<float>::epsilon()) * l6;
    CHECK(std::abs(e.lambda_min() - l1) <= 1e-4 * l1 + floor);
    CHECK(std::abs(e.lambda_max() - l6) <= 1e-4 * l6 + floor);
  }
  CHECK(certified >= 0.8 * total);
}

TEST_CASE("near singularities the certified servo equals the eigenvalue-solver servo step by step",
          "[servo][measure]") {
  const UrChain chain = ur10<double>();
  test::Random rng(47);
  // Default (σ_min damping, scaling), fixed λ, manipulability with the exact measure
  // every cycle, scaling off, lock_joint margins.
  std::vector<ServoParamsd> configs(5);
  configs[1].damping = DampingMode::Fixed;
  configs[2].damping = DampingMode::Manipulability;
  configs[2].exact_measure = true;
  configs[3].singularity_scaling = false;
  configs[4].margin_policy = JointMarginPolicy::LockJoint;
  int steps = 0, near = 0, decelerated = 0, halted = 0;
  double worst_qdot = 0, worst_kappa = 0;
  for (int walk = 0; walk < kWalks; ++walk) {
    const ServoParamsd& p = configs[static_cast<std::size_t>(walk) % configs.size()];
    Servo6d fast(chain, p), reference(chain, p);
    detail::use_reference_measure(reference, true);
    Vec6 q = near_singular(rng);
    // A random walk: the twist changes a little every cycle and flips now and then, so
    // the arm approaches and leaves (hysteresis state on both sides).
    Twistd V(rng.vector(0.05), rng.vector(0.2));
    for (int k = 0; k < 100; ++k) {
      if (rng.integer(0, 19) == 0) V = Twistd(-V.coeffs());
      Vector6<double> dv;
      dv << rng.vector(0.002), rng.vector(0.002);
      V = Twistd(V.coeffs() + dv);
      const auto a = fast.step(q, V, 0.002);
      const auto b = reference.step(q, V, 0.002);
      ++steps;
      REQUIRE(a.status == b.status);
      REQUIRE(a.measure_exact == b.measure_exact);
      REQUIRE(a.locked_joints == b.locked_joints);
      const double scale = std::max(1.0, b.joint_velocity.norm());
      worst_qdot = std::max(worst_qdot, (a.joint_velocity - b.joint_velocity).norm() / scale);
      worst_qdot = std::max(worst_qdot, std::abs(a.singularity_scale - b.singularity_scale));
      worst_qdot = std::max(worst_qdot, std::abs(a.damping - b.damping));
      if (b.measure_exact) {
        ++near;
        // κ is resolved to ε·κ² by either method (λ_min known to ε·λ_max).
        const double tol = 1e-12 + 64 * std::numeric_limits<double>::epsilon() * b.condition * b.condition;
        worst_kappa = std::max(worst_kappa, std::abs(a.condition - b.condition) / (b.condition * tol));
        CHECK(std::abs(a.sigma_min - b.sigma_min) <= tol * b.sigma_min);
      }
      decelerated += b.status == ServoStatus::DeceleratingForSingularity;
      halted += b.status == ServoStatus::HaltedAtSingularity;
      q = a.next_position;
    }
  }
  CHECK(worst_qdot <= 1e-12);
  CHECK(worst_kappa <= 1.0);
  // the walks do spend their time near singularities, on both sides of the hysteresis
  CHECK(near > steps / 2);
  CHECK(decelerated > steps / 20);
  CHECK(halted > steps / 50);
  CHECK(kappa(chain, Vec6::Zero()) > 1e3);  // the zero pose (elbow and wrist) is singular: a control
}
