// Linear and circular segments: geometry to 1e-12 m, exact ends, unit quaternions,
// twists equal to finite differences, the thesis's arc formula (with and without its
// stray r), degenerate input, fixed-period sampling, and limits over 1e5 random segments.
#include <cmath>
#include <string>
#include <vector>

#include <stackpick/motion/circular_segment.hpp>
#include <stackpick/motion/linear_segment.hpp>
#include <stackpick/motion/timed_segment.hpp>

#include "catch.hpp"
#include "random.hpp"

using namespace stackpick;

namespace {

template <typename F>
std::string argument_of(F&& make) {
  try {
    make();
  } catch (const InvalidArgument& e) {
    return e.argument();
  }
  return "(no throw)";
}

Posed pose_at(const Eigen::Vector3d& p, const Eigen::Matrix3d& R) {
  Posed T = Posed::Identity();
  T.linear() = R;
  T.translation() = p;
  return T;
}

/// ω from rotation matrices by central difference: vee(Ṙ Rᵀ).
template <typename Seg>
Eigen::Vector3d numeric_omega(const Seg& seg, double t, double h) {
  const Eigen::Matrix3d W =
      (seg.pose(t + h).linear() - seg.pose(t - h).linear()) / (2 * h) * seg.pose(t).linear().transpose();
  return Eigen::Vector3d(W(2, 1) - W(1, 2), W(0, 2) - W(2, 0), W(1, 0) - W(0, 1)) / 2;
}

double rotation_error(const Eigen::Matrix3d& R) {
  return (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
}

/// A random circular segment: centre, radius, plane, arc angle in (0.05, 2π − 0.05).
CircularSegmentd random_arc(test::Random& rng, double& alpha) {
  const Eigen::Vector3d c = rng.vector(1.0), n = rng.unit();
  const Eigen::Vector3d u = n.unitOrthogonal() * rng.uniform(0.05, 1.0);
  alpha = rng.uniform(0.05, 2 * pi<double> - 0.05);
  const Eigen::Vector3d v = Eigen::AngleAxisd(alpha, n) * u;
  const Posed start = pose_at(c + u, rng.rotation()), end = pose_at(c + v, rng.rotation());
  if (rng.integer(0, 1) == 0) {
    const Eigen::Vector3d mid = c + Eigen::AngleAxisd(alpha * rng.uniform(0.1, 0.9), n) * u;
    return CircularSegmentd::from_interim(start, mid, end);
  }
  return CircularSegmentd::from_centre(start, end, c, n);
}

}  // namespace

TEST_CASE("line: samples on the segment to 1e-12 m, exact ends, unit rotations", "[motion][segment]") {
  test::Random rng(321);
  const CartesianLimitsd limits;
  double worst_line = 0, worst_rot = 0;
  for (int i = 0; i < 2000; ++i) {
    const Posed a = rng.pose(), b = rng.pose();
    const LinearSegmentd seg(a, b);
    const auto traj = time_trapezoidal(seg, limits);
    const Eigen::Vector3d d = (b.translation() - a.translation()).normalized();
    for (int k = 0; k <= 50; ++k) {
      const double t = traj.duration() * k / 50;
      const Posed T = traj.pose(t);
      const Eigen::Vector3d r = T.translation() - a.translation();
      worst_line = std::max(worst_line, (r - r.dot(d) * d).norm());
      const double along = r.dot(d);
      REQUIRE(along >= -1e-12);
      REQUIRE(along <= seg.translation_length() + 1e-12);
      worst_rot = std::max(worst_rot, rotation_error(T.linear()));
    }
    REQUIRE(traj.pose(0).matrix() == a.matrix());
    REQUIRE(traj.pose(traj.duration()).matrix() == b.matrix());
    REQUIRE(traj.sample(traj.duration()).twist.coeffs().norm() == 0);
  }
  CHECK(worst_line < 1e-12);
  CHECK(worst_rot < 1e-14);
}

TEST_CASE("interpolated quaternions are unit to 1e-14", "[motion][segment]") {
  test::Random rng(322);
  double worst = 0;
  for (int i = 0; i < 20000; ++i) {
    const LinearSegmentd seg(rng.pose(), rng.pose());
    const double s = rng.uniform(0, 1);
    worst = std::max(worst, std::abs(seg.orientation().at(s).norm() - 1));
    double c, sn;
    detail::small_sincos(0.3 * s - 0.15, c, sn);
    worst = std::max(worst, std::abs(seg.orientation().from_trig(s, c, sn).norm() - 1) *
                                (seg.orientation().parallel() ? 0.0 : 1.0));
  }
  INFO("worst |norm - 1| = " << worst);
  CHECK(worst < 1e-14);
}

TEST_CASE("line and arc: twist and acceleration equal finite differences", "[motion][segment]") {
  test::Random rng(323);
  const CartesianLimitsd limits{0.4, 0.8, 8.0, 0.7, 1.4, 14.0};
  auto check = [&](const auto& traj) {
    const double h = 1e-6;
    for (int k = 0; k < 20; ++k) {
      const double t = rng.uniform(2 * h, traj.duration() - 2 * h);
      const CartesianSampled m = traj.sample(t), p = traj.sample(t + h), q = traj.sample(t - h);
      const Eigen::Vector3d v_fd =
          (traj.pose(t + h).translation() - traj.pose(t - h).translation()) / (2 * h);
      REQUIRE((v_fd - m.twist.linear()).norm() < 1e-7);
      REQUIRE((numeric_omega(traj, t, h) - m.twist.angular()).norm() < 1e-7);
      // Double-S has continuous acceleration, so the difference of velocities is clean everywhere.
      const Vector6<double> a_fd = (p.twist.coeffs() - q.twist.coeffs()) / (2 * h);
      REQUIRE((a_fd - m.acceleration.coeffs()).norm() < 1e-5);
    }
  };
  for (int i = 0; i < 300; ++i) {
    check(time_double_s(LinearSegmentd(rng.pose(), rng.pose()), limits));
    double alpha;
    check(time_double_s(random_arc(rng, alpha), limits));
  }
}

TEST_CASE("constant angular and linear speed under the thesis's constant profile", "[motion][segment]") {
  test::Random rng(324);
  for (int i = 0; i < 200; ++i) {
    const Posed a = rng.pose(), b = rng.pose();
    const double T = rng.uniform(0.5, 5.0);
    const auto line = time_constant_velocity(LinearSegmentd(a, b), T);
    double alpha;
    const auto arc = time_constant_velocity(random_arc(rng, alpha), T);
    const double w_line = line.path().rotation_angle() / T, w_arc = arc.path().rotation_angle() / T;
    const double v_arc = arc.path().radius() * alpha / T;
    for (int k = 1; k < 40; ++k) {
      const double t = T * k / 40;
      REQUIRE(std::abs(line.sample(t).twist.angular().norm() - w_line) < 1e-12);
      REQUIRE(std::abs(arc.sample(t).twist.angular().norm() - w_arc) < 1e-12);
      REQUIRE(std::abs(arc.sample(t).twist.linear().norm() - v_arc) < 1e-12);
      // The rotation angle from the start grows linearly in t (checked on the rotations).
      const double from_start = Eigen::AngleAxisd(a.linear().transpose() * line.pose(t).linear()).angle();
      REQUIRE(std::abs(from_start - w_line * t) < 1e-9);
    }
  }
}

TEST_CASE("arc: samples on the circle to 1e-12 m, through the interim point, exact ends",
          "[motion][segment]") {
  test::Random rng(325);
  double worst_radius = 0, worst_plane = 0;
  for (int i = 0; i < 2000; ++i) {
    double alpha;
    const CircularSegmentd arc = random_arc(rng, alpha);
    REQUIRE(std::abs(arc.arc_angle() - alpha) < 1e-9);
    const auto traj = time_trapezoidal(arc, CartesianLimitsd{});
    for (int k = 0; k <= 50; ++k) {
      const Posed T = traj.pose(traj.duration() * k / 50);
      const Eigen::Vector3d r = T.translation() - arc.centre();
      worst_radius = std::max(worst_radius, std::abs(r.norm() - arc.radius()));
      worst_plane = std::max(worst_plane, std::abs(r.dot(arc.normal())));
    }
    REQUIRE(traj.pose(0).matrix() == arc.start().matrix());
    REQUIRE(traj.pose(traj.duration()).matrix() == arc.end().matrix());
  }
  CHECK(worst_radius < 1e-12);
  CHECK(worst_plane < 1e-12);

  // Interim mode passes through the interim point, here on a 270° arc.
  const Eigen::Vector3d c(0.8, 0.1, 0.3);
  const double r = 0.2;
  auto on = [&](double phi) {
    return Eigen::Vector3d(c + r * Eigen::Vector3d(std::cos(phi), 0, std::sin(phi)));
  };
  const Posed s = pose_at(on(0), Eigen::Matrix3d::Identity());
  const Posed e =
      pose_at(on(1.5 * pi<double>), Eigen::Matrix3d(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitX())));
  const CircularSegmentd big = CircularSegmentd::from_interim(s, on(0.9), e);
  CHECK_THAT(big.arc_angle(), WithinAbs(1.5 * pi<double>, 1e-12));
  CHECK_THAT(big.radius(), WithinAbs(r, 1e-15));
  CHECK((big.centre() - c).norm() < 1e-15);
  CHECK((big.pose(0.9 / (1.5 * pi<double>)).translation() - on(0.9)).norm() < 1e-12);
  // A half circle with an explicit normal; it turns counter-clockwise about the normal.
  const Posed half_end = pose_at(on(pi<double>), Eigen::Matrix3d::Identity());
  const CircularSegmentd half = CircularSegmentd::from_centre(s, half_end, c, Eigen::Vector3d(0, -1, 0));
  CHECK_THAT(half.arc_angle(), WithinAbs(pi<double>, 1e-15));
  CHECK((half.pose(0.5).translation() - on(0.5 * pi<double>)).norm() < 1e-15);
  const CircularSegmentd other_way = CircularSegmentd::from_centre(s, half_end, c, Eigen::Vector3d(0, 1, 0));
  CHECK((other_way.pose(0.5).translation() - on(-0.5 * pi<double>)).norm() < 1e-15);
}

TEST_CASE("arc: equals the thesis's R_z form without its stray factor r", "[motion][segment][thesis]") {
  // Thesis ch. 5: r = |Ps - Pc|, θ = acos(dot(Ps - Pc, Pe - Pc)/r²), ω = θ/T, θ_t = ω t,
  // P(t) = Pc + r · R_z(θ_t) (Ps - Pc). A horizontal arc, counter-clockwise about +z.
  const Eigen::Vector3d Pc(0.8, 0.0, 0.25);
  const double r = 0.3, T = 2.0;
  const Eigen::Vector3d Ps = Pc + r * Eigen::Vector3d(std::cos(0.2), std::sin(0.2), 0);
  const Eigen::Vector3d Pe = Pc + r * Eigen::Vector3d(std::cos(1.4), std::sin(1.4), 0);
  const Eigen::Matrix3d R0 = Eigen::Matrix3d(Eigen::AngleAxisd(pi<double>, Eigen::Vector3d::UnitX()));
  const Eigen::Matrix3d R1 = Eigen::AngleAxisd(1.2, Eigen::Vector3d::UnitZ()) * R0;
  const auto arc =
      time_constant_velocity(CircularSegmentd::from_centre(pose_at(Ps, R0), pose_at(Pe, R1), Pc), T);
  const double theta = std::acos((Ps - Pc).dot(Pe - Pc) / (r * r));
  CHECK_THAT(arc.path().arc_angle(), WithinAbs(theta, 1e-12));
  CHECK((arc.path().normal() - Eigen::Vector3d::UnitZ()).norm() < 1e-15);
  double worst_corrected = 0, worst_literal = 1e9;
  for (int k = 0; k <= 100; ++k) {
    const double t = T * k / 100, theta_t = theta / T * t;
    const Eigen::Matrix3d Rz = Eigen::AngleAxisd(theta_t, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Vector3d corrected = Pc + Rz * (Ps - Pc);
    const Eigen::Vector3d literal = Pc + r * Rz * (Ps - Pc);
    const Eigen::Vector3d ours = arc.pose(t).translation();
    worst_corrected = std::max(worst_corrected, (ours - corrected).norm());
    worst_literal = std::min(worst_literal, (ours - literal).norm());
    // The literal formula has radius r², not r: off the circle by r(1 - r) = 0.21 m here.
    REQUIRE_THAT((literal - Pc).norm(), WithinAbs(r * r, 1e-12));
  }
  CHECK(worst_corrected < 1e-12);
  CHECK(worst_literal > 0.2);
  // Orientation follows the thesis's slerp with the same t/T.
  const Eigen::Quaterniond q0(R0), q1(R1);
  CHECK(arc.pose(0.7).linear().isApprox(slerp(q0, q1, 0.7 / T).toRotationMatrix(), 1e-14));
}

TEST_CASE("rotation-only and translation-only segments are executed and timed", "[motion][segment]") {
  // KDL's Path_Line with eqradius 0 gives a rotation on the spot zero path length.
  const Posed a = pose_at(Eigen::Vector3d(0.5, 0.2, 0.4), Eigen::Matrix3d::Identity());
  const Posed b = pose_at(a.translation(), Eigen::Matrix3d(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ())));
  const CartesianLimitsd limits;  // 0.5 rad/s, 1 rad/s²: trapezoid 1/v + v/a in normalised units
  const auto spin = time_trapezoidal(LinearSegmentd(a, b), limits);
  CHECK(spin.path().translation_length() == 0);
  CHECK_THAT(spin.duration(), WithinAbs(1.0 / 0.5 + 0.5 / 1.0, 1e-12));
  CHECK(spin.pose(spin.duration() / 2).translation() == a.translation());
  CHECK_THAT(Eigen::AngleAxisd(spin.pose(spin.duration() / 2).linear()).angle(), WithinAbs(0.5, 1e-12));
  CHECK_THAT(spin.sample(spin.duration() / 2).twist.angular().z(), WithinAbs(0.5, 1e-12));
  CHECK(spin.sample(spin.duration() / 2).twist.linear().norm() == 0);

  // The slower motion sets the duration: 0.1 m with a 1 rad turn is rotation-bound.
  const Posed c = pose_at(a.translation() + Eigen::Vector3d(0.1, 0, 0), b.linear());
  const auto both = time_trapezoidal(LinearSegmentd(a, c), limits);
  CHECK_THAT(both.duration(), WithinAbs(spin.duration(), 1e-12));
  double peak_v = 0, peak_w = 0;
  for (int k = 0; k <= 100; ++k) {
    const auto smp = both.sample(both.duration() * k / 100);
    peak_v = std::max(peak_v, smp.twist.linear().norm());
    peak_w = std::max(peak_w, smp.twist.angular().norm());
  }
  CHECK(peak_v <= limits.linear_velocity);
  CHECK_THAT(peak_w, WithinAbs(limits.angular_velocity, 1e-12));

  // A pure translation of 1 m: 1/0.25 + 0.25/0.5 = 4.5 s.
  const Posed d = pose_at(a.translation() + Eigen::Vector3d(0, 1, 0), a.linear());
  CHECK_THAT(time_trapezoidal(LinearSegmentd(a, d), limits).duration(), WithinAbs(4.5, 1e-12));
  // Identical poses: a dwell that only a duration can time.
  CHECK(argument_of([&] { time_trapezoidal(LinearSegmentd(a, a), limits); }) == "path");
  CHECK(time_constant_velocity(LinearSegmentd(a, a), 1.0).pose(0.5).matrix() == a.matrix());
}

TEST_CASE("degenerate input throws InvalidArgument naming the argument", "[motion][segment]") {
  const Eigen::Vector3d c(0.8, 0, 0.3);
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Posed s = pose_at(c + Eigen::Vector3d(0.2, 0, 0), I);
  const Posed e = pose_at(c + Eigen::Vector3d(0, 0.2, 0), I);
  const Posed opposite = pose_at(c - Eigen::Vector3d(0.2, 0, 0), I);
  CHECK(argument_of([&] { time_constant_velocity(LinearSegmentd(s, e), 0.0); }) == "T");
  CHECK(argument_of([&] { time_constant_velocity(LinearSegmentd(s, e), -2.0); }) == "T");
  CHECK(argument_of([&] {
          CircularSegmentd::from_centre(s, pose_at(c + Eigen::Vector3d(0, 0.21, 0), I), c);
        }) == "end");
  CHECK(argument_of([&] { CircularSegmentd::from_centre(s, opposite, c); }) == "normal");
  CHECK_NOTHROW(CircularSegmentd::from_centre(s, opposite, c, Eigen::Vector3d::UnitZ()));
  CHECK(argument_of([&] { CircularSegmentd::from_centre(s, s, c); }) == "end");
  CHECK(argument_of([&] { CircularSegmentd::from_centre(s, e, s.translation()); }) == "centre");
  CHECK(argument_of([&] { CircularSegmentd::from_centre(s, e, c, Eigen::Vector3d(1, 0, 0)); }) == "normal");
  CHECK(argument_of([&] { CircularSegmentd::from_centre(s, e, c, Eigen::Vector3d::Zero()); }) == "normal");
  CHECK(argument_of([&] {
          CircularSegmentd::from_interim(s, Eigen::Vector3d(c + Eigen::Vector3d(0.1, 0, 0)), opposite);
        }) == "interim");
  CHECK(argument_of([&] { CircularSegmentd::from_interim(s, s.translation(), e); }) == "interim");
  CHECK(argument_of([&] { CircularSegmentd::from_interim(s, c, s); }) == "end");
  Posed bad = s;
  bad.linear() *= 1.1;
  CHECK(argument_of([&] { LinearSegmentd(bad, e); }) == "start");
  CHECK(argument_of([&] { LinearSegmentd(s, bad); }) == "end");
  Posed nan_pose = e;
  nan_pose.translation().x() = std::nan("");
  CHECK(argument_of([&] { LinearSegmentd(s, nan_pose); }) == "end");
  CartesianLimitsd lim;
  lim.linear_velocity = 0;
  CHECK(argument_of([&] { time_trapezoidal(LinearSegmentd(s, e), lim); }) == "limits.linear_velocity");
  lim = CartesianLimitsd{};
  lim.angular_jerk = -1;
  CHECK(argument_of([&] { time_double_s(LinearSegmentd(s, e), lim); }) == "limits.angular_jerk");
  CHECK_NOTHROW(time_trapezoidal(LinearSegmentd(s, e), lim));  // jerk unused there
  CHECK(argument_of([&] { time_trapezoidal(LinearSegmentd(s, e), CartesianLimitsd{}, 0.01); }) == "duration");
}

TEST_CASE("fixed-period sampling equals per-sample evaluation, ends included", "[motion][segment]") {
  test::Random rng(326);
  const CartesianLimitsd limits;
  std::vector<Posed> poses(100000);
  std::vector<CartesianSampled> samples(100000);
  double worst_pose = 0, worst_twist = 0;
  for (int i = 0; i < 60; ++i) {
    double alpha;
    const auto arc = time_trapezoidal(random_arc(rng, alpha), limits);
    const auto line = time_double_s(LinearSegmentd(rng.pose(0.5), rng.pose(0.5)), limits);
    for (const double period : {0.001, 0.004, 0.1}) {
      for (int which = 0; which < 2; ++which) {
        const SampleResult res = which == 0 ? arc.sample_poses(period, poses.data(), poses.size())
                                            : line.sample_poses(period, poses.data(), poses.size());
        REQUIRE(res.status == SampleStatus::Ok);
        const double T = which == 0 ? arc.duration() : line.duration();
        REQUIRE(res.count == static_cast<std::size_t>(std::ceil(T / period - 1e-9)) + 1);
        for (std::size_t k = 0; k < res.count; ++k) {
          const double t = k + 1 == res.count ? T : static_cast<double>(k) * period;
          const Posed ref = which == 0 ? arc.pose(t) : line.pose(t);
          worst_pose = std::max(worst_pose, (poses[k].matrix() - ref.matrix()).cwiseAbs().maxCoeff());
        }
        const Posed& first = poses[0];
        const Posed& last = poses[res.count - 1];
        REQUIRE(first.matrix() == (which == 0 ? arc.path().start() : line.path().start()).matrix());
        REQUIRE(last.matrix() == (which == 0 ? arc.path().end() : line.path().end()).matrix());
      }
      const SampleResult all = arc.sample_all(period, samples.data(), samples.size());
      REQUIRE(all.status == SampleStatus::Ok);
      for (std::size_t k = 0; k < all.count; ++k) {
        const CartesianSampled ref = arc.sample(samples[k].time);
        worst_twist =
            std::max(worst_twist, (samples[k].twist.coeffs() - ref.twist.coeffs()).norm() +
                                      (samples[k].acceleration.coeffs() - ref.acceleration.coeffs()).norm());
      }
    }
  }
  CHECK(worst_pose < 1e-14);
  CHECK(worst_twist < 1e-13);

  const auto seg = time_trapezoidal(LinearSegmentd(rng.pose(), rng.pose()), limits);
  const std::size_t need = seg.sample_count(0.001);
  REQUIRE(need > 2);
  const SampleResult small = seg.sample_poses(0.001, poses.data(), need - 1);
  CHECK(small.status == SampleStatus::CapacityTooSmall);
  CHECK(small.count == need);
  CHECK(seg.sample_poses(0.0, poses.data(), poses.size()).status == SampleStatus::InvalidPeriod);
  CHECK(seg.sample_poses(std::nan(""), poses.data(), poses.size()).status == SampleStatus::InvalidPeriod);
  std::size_t calls = 0;
  double last_t = -1;
  const SampleResult cb = seg.for_each_sample(0.001, need, [&](const CartesianSampled& smp) {
    ++calls;
    last_t = smp.time;
  });
  CHECK(cb.status == SampleStatus::Ok);
  CHECK(calls == need);
  CHECK(last_t == seg.duration());
}

TEST_CASE("no segment exceeds its Cartesian limits over 1e5 seeded random segments", "[motion][segment]") {
  test::Random rng(327);
  const double slack = 1 + 1e-9;
  for (int i = 0; i < 100000; ++i) {
    CartesianLimitsd lim;
    lim.linear_velocity = rng.uniform(0.01, 2.0);
    lim.linear_acceleration = rng.uniform(0.05, 10.0);
    lim.linear_jerk = rng.uniform(0.5, 100.0);
    lim.angular_velocity = rng.uniform(0.05, 3.0);
    lim.angular_acceleration = rng.uniform(0.1, 10.0);
    lim.angular_jerk = rng.uniform(1.0, 100.0);
    const int kind = rng.integer(0, 5);
    auto check = [&](const auto& traj, bool jerk) {
      const auto& path = traj.path();
      const double L = path.translation_length(), A = path.rotation_angle();
      for (int k = 0; k <= 12; ++k) {
        const double t = traj.duration() * (k + rng.uniform(-0.5, 0.5)) / 12;
        const auto st = traj.profile().evaluate(t);
        const CartesianSampled smp = traj.sample(t);
        REQUIRE(smp.twist.linear().norm() <= lim.linear_velocity * slack);
        REQUIRE(smp.twist.angular().norm() <= lim.angular_velocity * slack);
        REQUIRE(std::abs(st.s_ddot) * L <= lim.linear_acceleration * slack);  // tangential
        REQUIRE(smp.acceleration.angular().norm() <= lim.angular_acceleration * slack);
        if (jerk) {
          REQUIRE(std::abs(st.s_dddot) * L <= lim.linear_jerk * slack);
          REQUIRE(std::abs(st.s_dddot) * A <= lim.angular_jerk * slack);
        }
      }
    };
    if (kind < 3) {
      // Lines, some rotation-only or translation-only.
      Posed a = rng.pose(), b = rng.pose();
      if (kind == 1) b.translation() = a.translation();
      if (kind == 2) b.linear() = a.linear();
      const LinearSegmentd seg(a, b);
      if (i % 2 == 0) {
        check(time_trapezoidal(seg, lim), false);
      } else {
        check(time_double_s(seg, lim), true);
      }
    } else {
      double alpha;
      const CircularSegmentd arc = random_arc(rng, alpha);
      if (i % 2 == 0) {
        const auto fast = time_trapezoidal(arc, lim);
        check(time_trapezoidal(arc, lim, fast.duration() * rng.uniform(1.0, 2.0)), false);
      } else {
        const auto fast = time_double_s(arc, lim);
        check(time_double_s(arc, lim, fast.duration() * rng.uniform(1.0, 2.0)), true);
      }
    }
  }
}

TEMPLATE_TEST_CASE("segments in float and double", "[motion][segment]", float, double) {
  using S = TestType;
  const S tol = std::is_same<S, float>::value ? S(2e-6) : S(1e-14);
  Pose<S> a = Pose<S>::Identity(), b = Pose<S>::Identity();
  a.translation() = Vector3<S>(S(0.8), S(-0.1), S(0.4));
  b.translation() = Vector3<S>(S(0.6), S(0.3), S(0.2));
  b.linear() = Eigen::AngleAxis<S>(S(0.8), Vector3<S>(S(0), S(0.6), S(0.8))).toRotationMatrix();
  const auto line = time_trapezoidal(LinearSegment<S>(a, b), CartesianLimits<S>{});
  CHECK(line.pose(S(0)).matrix() == a.matrix());
  CHECK(line.pose(line.duration()).matrix() == b.matrix());
  const Vector3<S> mid = line.pose(line.duration() / 2).translation();
  CHECK((mid - (a.translation() + b.translation()) / S(2)).norm() < tol * 10);
  const CircularSegment<S> arc = CircularSegment<S>::from_interim(a, Vector3<S>(S(0.7), S(0.1), S(0.5)), b);
  const auto timed = time_double_s(arc, CartesianLimits<S>{});
  std::vector<Pose<S>> out(timed.sample_count(S(0.001)));
  REQUIRE(timed.sample_poses(S(0.001), out.data(), out.size()).status == SampleStatus::Ok);
  S worst = 0;
  for (const auto& T : out)
    worst = std::max(worst, std::abs((T.translation() - arc.centre()).norm() - arc.radius()));
  CHECK(worst < tol * 10);
  CHECK(out.back().matrix() == b.matrix());
}

TEST_CASE("for_each_pose and sample_poses agree under every profile", "[motion][segment]") {
  test::Random rng(328);
  const CartesianLimitsd limits;
  std::vector<Posed> poses(20000);
  for (int i = 0; i < 20; ++i) {
    double alpha;
    const CircularSegmentd arc = random_arc(rng, alpha);
    auto compare = [&](const auto& traj) {
      const SampleResult a = traj.sample_poses(0.002, poses.data(), poses.size());
      REQUIRE(a.status == SampleStatus::Ok);
      std::size_t calls = 0;
      double worst = 0;
      const SampleResult b =
          traj.for_each_pose(0.002, poses.size(), [&](std::size_t k, double t, const Posed& T) {
            worst = std::max(worst, (T.matrix() - poses[k].matrix()).cwiseAbs().maxCoeff());
            worst = std::max(worst, (T.matrix() - traj.pose(t).matrix()).cwiseAbs().maxCoeff());
            ++calls;
          });
      REQUIRE(b.count == a.count);
      REQUIRE(calls == a.count);
      REQUIRE(worst < 1e-14);
    };
    compare(time_constant_velocity(arc, rng.uniform(0.5, 3.0)));
    compare(time_trapezoidal(arc, limits));
    compare(time_double_s(arc, limits));
  }
}
