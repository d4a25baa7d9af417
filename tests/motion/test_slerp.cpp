// Slerp (thesis ch. 5) against its defining properties, Eigen's Quaternion::slerp and
// finite differences, over seeded random quaternion pairs (near-parallel and
// near-antipodal pairs included).
#include <cmath>

#include <stackpick/motion/slerp.hpp>

#include "catch.hpp"
#include "random.hpp"

using namespace stackpick;

namespace {

template <typename S>
Quaternion<S> random_quaternion(test::Random& rng) {
  return Quaternion<S>(Eigen::Quaterniond(rng.rotation()).cast<S>()).normalized();
}

/// A pair of quaternions; one draw in five is nearly parallel, one in five nearly opposite.
template <typename S>
std::pair<Quaternion<S>, Quaternion<S>> random_pair(test::Random& rng) {
  const Quaternion<S> q1 = random_quaternion<S>(rng);
  const int kind = rng.integer(0, 4);
  Quaternion<S> q2;
  if (kind == 0) {  // within 1e-12 .. 1e-2 rad of q1
    const Eigen::Vector3d w = rng.unit() * std::pow(10.0, rng.uniform(-12.0, -2.0));
    q2 = Quaternion<S>(Eigen::Quaterniond(Eigen::AngleAxisd(w.norm(), w.normalized())).cast<S>()) * q1;
  } else if (kind == 1) {  // the same but on the other hemisphere
    const Eigen::Vector3d w = rng.unit() * std::pow(10.0, rng.uniform(-12.0, -2.0));
    q2 = Quaternion<S>(Eigen::Quaterniond(Eigen::AngleAxisd(w.norm(), w.normalized())).cast<S>()) * q1;
    q2.coeffs() = -q2.coeffs();
  } else {
    q2 = random_quaternion<S>(rng);
  }
  return {q1, q2.normalized()};
}

template <typename S>
S unit_tolerance() {
  return std::is_same<S, float>::value ? S(1e-6) : S(1e-14);
}

}  // namespace

TEMPLATE_TEST_CASE("slerp output is unit and hits both ends", "[motion][slerp]", float, double) {
  using S = TestType;
  test::Random rng(301);
  S worst_norm = 0, worst_end = 0;
  for (int i = 0; i < 100000; ++i) {
    const auto [q1, q2] = random_pair<S>(rng);
    const S t = static_cast<S>(rng.uniform(0.0, 1.0));
    worst_norm = std::max(worst_norm, std::abs(slerp(q1, q2, t).norm() - S(1)));
    const Quaternion<S> e0 = slerp(q1, q2, S(0)), e1 = slerp(q1, q2, S(1));
    worst_end = std::max(worst_end, (e0.coeffs() - q1.coeffs()).norm());
    const S d1 = std::min((e1.coeffs() - q2.coeffs()).norm(), (e1.coeffs() + q2.coeffs()).norm());
    worst_end = std::max(worst_end, d1);
  }
  CHECK(worst_norm <= unit_tolerance<S>());
  CHECK(worst_end <= S(16) * std::numeric_limits<S>::epsilon());
}

TEST_CASE("slerp agrees with Eigen's Quaternion::slerp outside Eigen's near-parallel branch",
          "[motion][slerp]") {
  test::Random rng(302);
  double worst = 0;
  int compared = 0;
  for (int i = 0; i < 100000; ++i) {
    const auto [q1, q2] = random_pair<double>(rng);
    // Eigen switches to a plain (unnormalised) lerp when |q1·q2| >= 1 - epsilon.
    if (std::abs(q1.dot(q2)) >= 1.0 - std::numeric_limits<double>::epsilon()) continue;
    const double t = rng.uniform(0.0, 1.0);
    const Eigen::Quaterniond ours = slerp(q1, q2, t), eigen = q1.slerp(t, q2);
    worst = std::max(worst, (ours.coeffs() - eigen.coeffs()).norm());
    ++compared;
  }
  CHECK(compared > 75000);  // about a fifth of the near-parallel draws are Eigen's branch
  CHECK(worst < 1e-12);
}

TEST_CASE("slerp takes the shortest path and interpolates the rotation angle linearly", "[motion][slerp]") {
  test::Random rng(303);
  for (int i = 0; i < 2000; ++i) {
    const auto [q1, q2] = random_pair<double>(rng);
    const double total = q1.angularDistance(q2);  // ≤ π: the shortest rotation
    const double t = rng.uniform(0.0, 1.0);
    const Eigen::Quaterniond q = slerp(q1, q2, t);
    REQUIRE(std::abs(q1.angularDistance(q) - t * total) < 1e-9);
    REQUIRE(std::abs(q.angularDistance(q2) - (1 - t) * total) < 1e-9);
  }
  // Antipodal input (the same rotation written twice): no motion at all.
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  Eigen::Quaterniond minus_q = q;
  minus_q.coeffs() = -q.coeffs();
  CHECK(q.angularDistance(slerp(q, minus_q, 0.5)) < 1e-15);
}

TEMPLATE_TEST_CASE("SlerpInterpolator equals the thesis formula", "[motion][slerp]", float, double) {
  using S = TestType;
  test::Random rng(304);
  S worst = 0, worst_norm = 0;
  for (int i = 0; i < 100000; ++i) {
    const auto [q1, q2] = random_pair<S>(rng);
    const SlerpInterpolator<S> interp(q1, q2);
    const S t = static_cast<S>(rng.uniform(0.0, 1.0));
    const Quaternion<S> a = interp.at(t), b = slerp(q1, q2, t);
    worst = std::max(worst, (a.coeffs() - b.coeffs()).norm());
    worst_norm = std::max(worst_norm, std::abs(a.norm() - S(1)));
  }
  CHECK(worst <= (std::is_same<S, float>::value ? S(2e-6) : S(1e-14)));
  CHECK(worst_norm <= unit_tolerance<S>());
}

TEST_CASE("slerp angular velocity is the derivative of the interpolated rotation", "[motion][slerp]") {
  test::Random rng(305);
  for (int i = 0; i < 2000; ++i) {
    const auto [q1, q2] = random_pair<double>(rng);
    const double t = rng.uniform(0.05, 0.95), t_dot = rng.uniform(0.1, 3.0), h = 1e-6;
    // ω from the rotation matrices: vee(Ṙ Rᵀ), Ṙ by central difference in time.
    const Eigen::Matrix3d Rp = slerp(q1, q2, t + h * t_dot).toRotationMatrix();
    const Eigen::Matrix3d Rm = slerp(q1, q2, t - h * t_dot).toRotationMatrix();
    const Eigen::Matrix3d W = (Rp - Rm) / (2 * h) * slerp(q1, q2, t).toRotationMatrix().transpose();
    const Eigen::Vector3d numeric(W(2, 1), W(0, 2), W(1, 0));
    const Eigen::Vector3d omega = slerp_angular_velocity(q1, q2, t_dot);
    REQUIRE((numeric - omega).norm() < 1e-7);
    REQUIRE(std::abs(omega.norm() - t_dot * q1.angularDistance(q2)) < 1e-12);
    REQUIRE((SlerpInterpolatord(q1, q2).rotation_vector() * t_dot - omega).norm() < 1e-12);
  }
}

TEST_CASE("slerp at a half turn and at exact parallels stays finite", "[motion][slerp]") {
  const Eigen::Quaterniond q1 = Eigen::Quaterniond::Identity();
  const Eigen::Quaterniond q2(Eigen::AngleAxisd(pi<double>, Eigen::Vector3d::UnitZ()));  // dot = 0
  const Eigen::Quaterniond mid = slerp(q1, q2, 0.5);
  CHECK(std::abs(mid.norm() - 1) < 1e-15);
  CHECK(std::abs(q1.angularDistance(mid) - pi<double> / 2) < 1e-14);
  const Eigen::Quaterniond same = slerp(q1, q1, 0.3);
  CHECK(same.coeffs() == q1.coeffs());
  CHECK(slerp_angular_velocity(q1, q1, 1.0).norm() == 0.0);
  // |dot| rounded above 1 would make a literal sqrt(1 - cos²) NaN.
  Eigen::Quaterniond big = q1;
  big.coeffs() *= 1.0 + 1e-15;
  CHECK(std::isfinite(slerp(q1, big, 0.5).w()));
}
