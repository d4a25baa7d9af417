// What the motion module's noexcept evaluations give for bad input (docs/errors.md):
// profile and segment times outside [0, T] or non-finite give the start or end at rest
// (never NaN), path parameters are clamped, slerp of unit quaternions is never NaN, and
// fixed-period sampling reports invalid_period instead of writing anything.
#include <cmath>
#include <limits>
#include <vector>

#include <stackpick/motion/circular_segment.hpp>
#include <stackpick/motion/constant_velocity_profile.hpp>
#include <stackpick/motion/double_s_profile.hpp>
#include <stackpick/motion/linear_segment.hpp>
#include <stackpick/motion/slerp.hpp>
#include <stackpick/motion/timed_segment.hpp>
#include <stackpick/motion/trapezoidal_profile.hpp>

#include "catch.hpp"

using namespace stackpick;

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

template <typename Profile>
void check_clamped(const Profile& p) {
  for (double t : {kNan, -kInf, -1.0, 0.0}) {
    const auto s = p.evaluate(t);
    CHECK(s.s == 0.0);
    CHECK(s.s_dot == 0.0);
    CHECK(s.s_ddot == 0.0);
  }
  for (double t : {p.duration(), p.duration() + 1.0, kInf}) {
    const auto s = p.evaluate(t);
    CHECK(s.s == 1.0);
    CHECK(s.s_dot == 0.0);
    CHECK(s.s_ddot == 0.0);
  }
}

}  // namespace

TEST_CASE("profiles evaluated at non-finite or out-of-range times give the start or the end at rest",
          "[motion][errors]") {
  check_clamped(ConstantVelocityProfiled(2.0));
  check_clamped(TrapezoidalProfiled(0.5, 1.0));
  check_clamped(DoubleSProfiled(0.5, 1.0, 10.0));
}

TEST_CASE("timed segments sampled at non-finite times return the start or end pose, finite",
          "[motion][errors]") {
  const Posed a = Posed::Identity();
  Posed b = Posed::Identity();
  b.translation() << 0.3, -0.2, 0.1;
  b.linear() = Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const auto seg = time_trapezoidal(LinearSegmentd(a, b), CartesianLimitsd{});
  const auto s0 = seg.sample(kNan), s1 = seg.sample(kInf), sm = seg.sample(-kInf);
  CHECK(s0.pose.isApprox(a));
  CHECK(sm.pose.isApprox(a));
  CHECK(s1.pose.isApprox(b));
  for (const auto& s : {s0, s1, sm}) {
    CHECK(s.pose.matrix().allFinite());
    CHECK(s.twist.coeffs().isZero(0));
  }
  // Path parameters outside [0, 1] or NaN are clamped (never extrapolated).
  const LinearSegmentd line(a, b);
  CHECK(line.pose(-3.0).isApprox(a));
  CHECK(line.pose(7.0).isApprox(b));
  CHECK(line.pose(kNan).isApprox(a));
  std::vector<Posed> out(4);
  CHECK(seg.sample_poses(-1.0, out.data(), out.size()).status == SampleStatus::InvalidPeriod);
  CHECK(seg.sample_poses(kInf, out.data(), out.size()).status == SampleStatus::InvalidPeriod);
  CHECK(seg.sample_poses(1e-12, out.data(), out.size()).status ==
        SampleStatus::InvalidPeriod);  // > 1e8 samples
}

TEST_CASE("slerp of unit quaternions is finite at the antipode, at identity and for t outside [0, 1]",
          "[motion][errors]") {
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  Eigen::Quaterniond minus_q = q;
  minus_q.coeffs() = -q.coeffs();
  for (double t : {0.0, 0.5, 1.0, -2.0, 3.0}) {
    CHECK(slerp(q, q, t).coeffs().allFinite());
    CHECK(slerp(q, minus_q, t).coeffs().allFinite());  // the same rotation: no motion
    CHECK(slerp(q, minus_q, t).angularDistance(q) < 1e-12);
  }
  const SlerpInterpolator<double> same(q, minus_q);
  CHECK(same.angle() == 0.0);
  CHECK(same.at(0.5).coeffs().allFinite());
}
