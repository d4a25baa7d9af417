// Property tests of the motion module on seeded random input: slerp stays
// on the unit sphere and on the great circle between its ends, and every sample of a
// circular arc lies on its circle, in its plane, between its ends. 10^6 slerp cases
// (~0.1 µs each); under AddressSanitizer (CI) a tenth.
#include <cmath>

#include <stackpick/motion/circular_segment.hpp>
#include <stackpick/motion/slerp.hpp>

#include "catch.hpp"
#include "random.hpp"
#include "sanitized.hpp"

using namespace stackpick;

namespace {

constexpr int kScale = test::kSanitizedScale;

Eigen::Quaterniond random_unit_quaternion(test::Random& rng) {
  Eigen::Quaterniond q(rng.rotation());
  if (rng.integer(0, 1)) q.coeffs() = -q.coeffs();  // both hemispheres
  return q;
}

}  // namespace

TEST_CASE("slerp is a unit quaternion on the shortest great circle for random ends and t",
          "[motion][property]") {
  test::Random rng(1101);
  const int n = 1000000 / kScale;
  double worst_norm = 0, worst_split = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Quaterniond q1 = random_unit_quaternion(rng);
    // One case in four: q2 within 1e-9..1e-3 rad of q1 or of -q1 (the nlerp branch and
    // the antipodal sign flip).
    Eigen::Quaterniond q2 = random_unit_quaternion(rng);
    if (rng.integer(0, 3) == 0) {
      const Eigen::Vector3d w = rng.unit() * std::pow(10.0, rng.uniform(-9, -3));
      q2 = Eigen::Quaterniond(Eigen::AngleAxisd(w.norm(), w.normalized())) * q1;
      if (rng.integer(0, 1)) q2.coeffs() = -q2.coeffs();
    }
    const double t = rng.uniform(0.0, 1.0);
    const Eigen::Quaterniond q = slerp(q1, q2, t);
    REQUIRE(q.coeffs().allFinite());
    worst_norm = std::max(worst_norm, std::abs(q.norm() - 1.0));
    // Angle(q1, q) + angle(q, q2) = angle(q1, q2): q lies between the ends on the
    // great circle, a fraction t of the way.
    const double a12 = q1.angularDistance(q2), a1 = q1.angularDistance(q), a2 = q.angularDistance(q2);
    worst_split = std::max(worst_split, std::max(std::abs(a1 + a2 - a12), std::abs(a1 - t * a12)));
  }
  CHECK(worst_norm < 1e-14);
  CHECK(worst_split < 1e-7);  // angularDistance itself loses digits near 0 (acos-like)
}

TEST_CASE("SlerpInterpolator::at stays unit for random ends, float and double", "[motion][property]") {
  test::Random rng(1102);
  const int n = 200000 / kScale;
  double worst_d = 0, worst_f = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Quaterniond q1 = random_unit_quaternion(rng), q2 = random_unit_quaternion(rng);
    const double t = rng.uniform(0.0, 1.0);
    const SlerpInterpolator<double> sd(q1, q2);
    const SlerpInterpolator<float> sf(q1.cast<float>(), q2.cast<float>());
    const auto qd = sd.at(t);
    const auto qf = sf.at(float(t));
    REQUIRE(qd.coeffs().allFinite());
    REQUIRE(qf.coeffs().allFinite());
    worst_d = std::max(worst_d, std::abs(qd.norm() - 1.0));
    worst_f = std::max(worst_f, double(std::abs(qf.norm() - 1.0f)));
  }
  CHECK(worst_d < 1e-14);
  CHECK(worst_f < 1e-6);
}

TEST_CASE("circular arc samples lie on their circle, in its plane, between the ends", "[motion][property]") {
  test::Random rng(1103);
  const int arcs = 20000 / kScale, samples = 10;
  double worst_radius = 0, worst_plane = 0, worst_angle = 0, worst_rot = 0;
  int built = 0;
  for (int i = 0; i < arcs; ++i) {
    Posed start = rng.pose(1.0), end = rng.pose(1.0);
    const Eigen::Vector3d c = rng.vector(1.0);
    const double r = std::pow(10.0, rng.uniform(-3, 0.5));  // 1 mm .. 3 m
    const Eigen::Vector3d n = rng.unit();
    const Eigen::Vector3d e1 = n.unitOrthogonal(), e2 = n.cross(e1);
    const double a0 = rng.uniform(0, 2 * pi<double>), sweep = rng.uniform(1e-3, 2 * pi<double> - 1e-3);
    start.translation() = c + r * (std::cos(a0) * e1 + std::sin(a0) * e2);
    end.translation() = c + r * (std::cos(a0 + sweep) * e1 + std::sin(a0 + sweep) * e2);
    const auto arc = CircularSegment<double>::from_centre(start, end, c, n, 1e-9 * (1 + r));
    ++built;
    CHECK_THAT(arc.arc_angle(), Catch::Matchers::WithinAbs(sweep, 1e-6));
    for (int k = 0; k <= samples; ++k) {
      const double s = k == 0 ? 0.0 : k == samples ? 1.0 : rng.uniform(0.0, 1.0);
      const Posed T = arc.pose(s);
      REQUIRE(T.matrix().allFinite());
      const Eigen::Vector3d d = T.translation() - c;
      worst_radius = std::max(worst_radius, std::abs(d.norm() - r) / r);
      worst_plane = std::max(worst_plane, std::abs(d.dot(n)) / r);
      // Counter-clockwise angle from the start, about n: s times the sweep.
      const Eigen::Vector3d u = start.translation() - c;
      double ang = std::atan2(u.cross(d).dot(n), u.dot(d));
      if (ang < -1e-9) ang += 2 * pi<double>;
      if (s == 1.0 && ang < 1e-6) ang = 2 * pi<double>;  // a full-circle-ish end wraps
      worst_angle = std::max(worst_angle, std::abs(ang - s * sweep));
      worst_rot =
          std::max(worst_rot, (T.linear().transpose() * T.linear() - Eigen::Matrix3d::Identity()).norm());
    }
  }
  CHECK(built == arcs);
  CHECK(worst_radius < 1e-12);
  CHECK(worst_plane < 1e-12);
  CHECK(worst_angle < 1e-9);
  CHECK(worst_rot < 1e-13);
}
