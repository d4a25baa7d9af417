// Cartesian segments (thesis ch. 5) against Orocos KDL's Trajectory_Segment with the same
// poses and trapezoidal timing: one sample at a time, and a whole segment at 1 kHz
// (our block sampler against KDL's per-sample loop); slerp against Eigen's.
//
// Before any timing, the program checks that our poses equal KDL's to 1e-9 on both
// segments (with angular limits = linear limits / eqradius, which is KDL's
// max(distance, eqradius·angle) path length) and aborts with a message if they do not.
// The unit tests cannot link KDL (the build finds it for benchmarks only), so this is
// where the peer agreement is enforced.
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>
#include <vector>

#include <stackpick/motion/circular_segment.hpp>
#include <stackpick/motion/linear_segment.hpp>
#include <stackpick/motion/slerp.hpp>
#include <stackpick/motion/timed_segment.hpp>

#include "bench_main.hpp"

#if defined(STACKPICK_HAVE_KDL)
#include <kdl/path_circle.hpp>
#include <kdl/path_line.hpp>
#include <kdl/rotational_interpolation_sa.hpp>
#include <kdl/trajectory_segment.hpp>
#include <kdl/velocityprofile_trap.hpp>
#endif

namespace {
using namespace stackpick;

constexpr double kVel = 0.5, kAcc = 1.0, kEqRadius = 0.2;  // m/s, m/s², m
constexpr double kPeriod = 0.001;                          // 1 kHz servo rate

CartesianLimitsd limits() {
  CartesianLimitsd l;
  l.linear_velocity = kVel;
  l.linear_acceleration = kAcc;
  l.angular_velocity = kVel / kEqRadius;
  l.angular_acceleration = kAcc / kEqRadius;
  return l;
}

Posed make(const Eigen::Vector3d& p, const Eigen::AngleAxisd& aa) {
  Posed T = Posed::Identity();
  T.linear() = aa.toRotationMatrix();
  T.translation() = p;
  return T;
}

// The approach of the pick cycle: 0.5 m down and across while turning 0.8 rad.
const Posed kLineStart =
    make({0.6, -0.2, 0.55}, Eigen::AngleAxisd(3.0, Eigen::Vector3d(1, 0.1, 0).normalized()));
const Posed kLineEnd =
    make({0.8, 0.15, 0.25}, Eigen::AngleAxisd(2.4, Eigen::Vector3d(1, 0.3, 0.2).normalized()));
// A 120° arc of radius 0.3 m in a tilted plane, turning the tool by 0.6 rad.
const Eigen::Vector3d kCentre(0.7, 0.0, 0.4);
const Eigen::Vector3d kNormal = Eigen::Vector3d(0.2, -0.3, 1.0).normalized();
const Eigen::Vector3d kU = kNormal.unitOrthogonal() * 0.3;
const Posed kArcStart = make(kCentre + kU, Eigen::AngleAxisd(2.9, Eigen::Vector3d::UnitX()));
const Posed kArcEnd = make(kCentre + Eigen::AngleAxisd(2.0944, kNormal) * kU,
                           Eigen::AngleAxisd(Eigen::AngleAxisd(2.9, Eigen::Vector3d::UnitX()) *
                                             Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitZ())));

const auto& line() {
  static const auto seg = time_trapezoidal(LinearSegmentd(kLineStart, kLineEnd), limits());
  return seg;
}
const auto& arc() {
  static const auto seg =
      time_trapezoidal(CircularSegmentd::from_centre(kArcStart, kArcEnd, kCentre), limits());
  return seg;
}

/// 1024 times spread over [0, T], shuffled, so that no two calls see the same branch pattern.
std::vector<double> times(double T) {
  std::vector<double> t(1024);
  std::mt19937_64 g(7);
  std::uniform_real_distribution<double> u(0.0, T);
  for (double& x : t) x = u(g);
  return t;
}

#if defined(STACKPICK_HAVE_KDL)
KDL::Frame to_kdl(const Posed& T) {
  return KDL::Frame(
      KDL::Rotation(T(0, 0), T(0, 1), T(0, 2), T(1, 0), T(1, 1), T(1, 2), T(2, 0), T(2, 1), T(2, 2)),
      KDL::Vector(T(0, 3), T(1, 3), T(2, 3)));
}
KDL::Vector to_kdl(const Eigen::Vector3d& v) { return KDL::Vector(v.x(), v.y(), v.z()); }

std::unique_ptr<KDL::Trajectory_Segment> kdl_line() {
  auto* path = new KDL::Path_Line(to_kdl(kLineStart), to_kdl(kLineEnd),
                                  new KDL::RotationalInterpolation_SingleAxis(), kEqRadius);
  auto* prof = new KDL::VelocityProfile_Trap(kVel, kAcc);
  prof->SetProfile(0, path->PathLength());
  return std::make_unique<KDL::Trajectory_Segment>(path, prof);
}
std::unique_ptr<KDL::Trajectory_Segment> kdl_arc() {
  const double alpha = arc().path().arc_angle();
  auto* path = new KDL::Path_Circle(to_kdl(kArcStart), to_kdl(kCentre), to_kdl(kArcEnd.translation()),
                                    to_kdl(kArcEnd).M, alpha, new KDL::RotationalInterpolation_SingleAxis(),
                                    kEqRadius);
  auto* prof = new KDL::VelocityProfile_Trap(kVel, kAcc);
  prof->SetProfile(0, path->PathLength());
  return std::make_unique<KDL::Trajectory_Segment>(path, prof);
}

/// Our poses must equal KDL's to 1e-9 before anything is timed.
template <typename Traj>
double kdl_difference(const Traj& ours, KDL::Trajectory_Segment& kdl, const char* what) {
  if (std::abs(ours.duration() - kdl.Duration()) > 1e-9) {
    std::fprintf(stderr, "motion_bench: %s duration %.12f s differs from KDL's %.12f s\n", what,
                 ours.duration(), kdl.Duration());
    std::abort();
  }
  double worst = 0;
  for (int k = 0; k <= 2000; ++k) {
    const double t = ours.duration() * k / 2000;
    const Posed T = ours.pose(t);
    const KDL::Frame F = kdl.Pos(t);
    for (int i = 0; i < 3; ++i) {
      worst = std::max(worst, std::abs(T(i, 3) - F.p(i)));
      for (int j = 0; j < 3; ++j) worst = std::max(worst, std::abs(T(i, j) - F.M(i, j)));
    }
    const CartesianSampled s = ours.sample(t);
    const KDL::Twist V = kdl.Vel(t);
    for (int i = 0; i < 3; ++i) {
      worst = std::max(worst, std::abs(s.twist.linear()(i) - V.vel(i)));
      worst = std::max(worst, std::abs(s.twist.angular()(i) - V.rot(i)));
    }
  }
  if (!(worst <= 1e-9)) {
    std::fprintf(stderr, "motion_bench: %s poses/twists differ from KDL's by %.3g (> 1e-9): not timing\n",
                 what, worst);
    std::abort();
  }
  std::printf("KDL agreement: %-6s max |ours - KDL| over 2001 poses and twists = %.2e (duration %.6f s)\n",
              what, worst, ours.duration());
  return worst;
}

const bool kdl_checked = [] {
  auto l = kdl_line();
  auto a = kdl_arc();
  kdl_difference(line(), *l, "line");
  kdl_difference(arc(), *a, "arc");
  return true;
}();

void BM_Kdl_LinePos(benchmark::State& state) {
  auto traj = kdl_line();
  const std::vector<double> t = times(traj->Duration());
  std::size_t i = 0;
  for (auto _ : state) {
    KDL::Frame F = traj->Pos(t[i++ & 1023]);
    benchmark::DoNotOptimize(F);
  }
}
BENCHMARK(BM_Kdl_LinePos);

void BM_Kdl_ArcPos(benchmark::State& state) {
  auto traj = kdl_arc();
  const std::vector<double> t = times(traj->Duration());
  std::size_t i = 0;
  for (auto _ : state) {
    KDL::Frame F = traj->Pos(t[i++ & 1023]);
    benchmark::DoNotOptimize(F);
  }
}
BENCHMARK(BM_Kdl_ArcPos);

void BM_Kdl_LinePosVelAcc(benchmark::State& state) {
  auto traj = kdl_line();
  const std::vector<double> t = times(traj->Duration());
  std::size_t i = 0;
  for (auto _ : state) {
    const double ti = t[i++ & 1023];
    KDL::Frame F = traj->Pos(ti);
    KDL::Twist V = traj->Vel(ti), A = traj->Acc(ti);
    benchmark::DoNotOptimize(F);
    benchmark::DoNotOptimize(V);
    benchmark::DoNotOptimize(A);
  }
}
BENCHMARK(BM_Kdl_LinePosVelAcc);

/// A whole segment at 1 kHz the KDL way: Pos(t) per sample into a preallocated vector.
void kdl_whole(benchmark::State& state, KDL::Trajectory_Segment& traj) {
  const double T = traj.Duration();
  const auto n = static_cast<std::size_t>(std::ceil(T / kPeriod - 1e-9)) + 1;
  std::vector<KDL::Frame> out(n);
  for (auto _ : state) {
    for (std::size_t k = 0; k < n; ++k) out[k] = traj.Pos(k + 1 == n ? T : static_cast<double>(k) * kPeriod);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * n));
}
void BM_Kdl_LineWholeSegment1kHz(benchmark::State& state) { kdl_whole(state, *kdl_line()); }
void BM_Kdl_ArcWholeSegment1kHz(benchmark::State& state) { kdl_whole(state, *kdl_arc()); }
BENCHMARK(BM_Kdl_LineWholeSegment1kHz);
BENCHMARK(BM_Kdl_ArcWholeSegment1kHz);
#endif

void BM_Stackpick_LinePose(benchmark::State& state) {
  const auto& traj = line();
  const std::vector<double> t = times(traj.duration());
  std::size_t i = 0;
  for (auto _ : state) {
    Posed T = traj.pose(t[i++ & 1023]);
    benchmark::DoNotOptimize(T);
  }
}
BENCHMARK(BM_Stackpick_LinePose);

void BM_Stackpick_ArcPose(benchmark::State& state) {
  const auto& traj = arc();
  const std::vector<double> t = times(traj.duration());
  std::size_t i = 0;
  for (auto _ : state) {
    Posed T = traj.pose(t[i++ & 1023]);
    benchmark::DoNotOptimize(T);
  }
}
BENCHMARK(BM_Stackpick_ArcPose);

void BM_Stackpick_LineSample(benchmark::State& state) {
  const auto& traj = line();
  const std::vector<double> t = times(traj.duration());
  std::size_t i = 0;
  for (auto _ : state) {
    CartesianSampled s = traj.sample(t[i++ & 1023]);
    benchmark::DoNotOptimize(s);
  }
}
BENCHMARK(BM_Stackpick_LineSample);

template <typename Traj>
void ours_whole(benchmark::State& state, const Traj& traj) {
  const std::size_t n = traj.sample_count(kPeriod);
  std::vector<Posed> out(n);
  for (auto _ : state) {
    SampleResult r = traj.sample_poses(kPeriod, out.data(), out.size());
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * n));
}
void BM_Stackpick_LineWholeSegment1kHz(benchmark::State& state) { ours_whole(state, line()); }
void BM_Stackpick_ArcWholeSegment1kHz(benchmark::State& state) { ours_whole(state, arc()); }
BENCHMARK(BM_Stackpick_LineWholeSegment1kHz);
BENCHMARK(BM_Stackpick_ArcWholeSegment1kHz);

/// The same segment with full samples (pose, twist, acceleration) into caller storage.
void BM_Stackpick_ArcWholeSegmentFullSamples1kHz(benchmark::State& state) {
  const auto& traj = arc();
  const std::size_t n = traj.sample_count(kPeriod);
  std::vector<CartesianSampled> out(n);
  for (auto _ : state) {
    SampleResult r = traj.sample_all(kPeriod, out.data(), out.size());
    benchmark::DoNotOptimize(r);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * n));
}
BENCHMARK(BM_Stackpick_ArcWholeSegmentFullSamples1kHz);

struct QuaternionPairs {
  std::vector<Eigen::Quaterniond> a, b;
  std::vector<double> t;
  QuaternionPairs() {
    std::mt19937_64 g(3);
    std::normal_distribution<double> n;
    std::uniform_real_distribution<double> u(0, 1);
    for (int i = 0; i < 1024; ++i) {
      a.emplace_back(Eigen::Vector4d(n(g), n(g), n(g), n(g)).normalized());
      b.emplace_back(Eigen::Vector4d(n(g), n(g), n(g), n(g)).normalized());
      t.push_back(u(g));
    }
  }
};
const QuaternionPairs& pairs() {
  static const QuaternionPairs p;
  return p;
}

void BM_Eigen_Slerp(benchmark::State& state) {
  const QuaternionPairs& p = pairs();
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i++ & 1023;
    Eigen::Quaterniond q = p.a[k].slerp(p.t[k], p.b[k]);
    benchmark::DoNotOptimize(q);
  }
}
BENCHMARK(BM_Eigen_Slerp);

void BM_Stackpick_Slerp(benchmark::State& state) {
  const QuaternionPairs& p = pairs();
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i++ & 1023;
    Eigen::Quaterniond q = slerp(p.a[k], p.b[k], p.t[k]);
    benchmark::DoNotOptimize(q);
  }
}
BENCHMARK(BM_Stackpick_Slerp);

/// One precomputed interpolator evaluated at varying t (what a segment does per sample).
void BM_Stackpick_SlerpInterpolatorAt(benchmark::State& state) {
  const QuaternionPairs& p = pairs();
  const SlerpInterpolatord interp(p.a[0], p.b[0]);
  std::size_t i = 0;
  for (auto _ : state) {
    Eigen::Quaterniond q = interp.at(p.t[i++ & 1023]);
    benchmark::DoNotOptimize(q);
  }
}
BENCHMARK(BM_Stackpick_SlerpInterpolatorAt);

void BM_Eigen_SlerpFixedPair(benchmark::State& state) {
  const QuaternionPairs& p = pairs();
  std::size_t i = 0;
  for (auto _ : state) {
    Eigen::Quaterniond q = p.a[0].slerp(p.t[i++ & 1023], p.b[0]);
    benchmark::DoNotOptimize(q);
  }
}
BENCHMARK(BM_Eigen_SlerpFixedPair);

}  // namespace

STACKPICK_BENCH_RATIO("line, one pose: KDL Trajectory_Segment::Pos / ours", "BM_Kdl_LinePos",
                      "BM_Stackpick_LinePose");
STACKPICK_BENCH_RATIO("arc, one pose: KDL Trajectory_Segment::Pos / ours", "BM_Kdl_ArcPos",
                      "BM_Stackpick_ArcPose");
STACKPICK_BENCH_RATIO("line, pose+twist+acc: KDL Pos+Vel+Acc / ours sample()", "BM_Kdl_LinePosVelAcc",
                      "BM_Stackpick_LineSample");
STACKPICK_BENCH_RATIO("line, whole segment at 1 kHz: KDL Pos loop / ours", "BM_Kdl_LineWholeSegment1kHz",
                      "BM_Stackpick_LineWholeSegment1kHz");
STACKPICK_BENCH_RATIO("arc, whole segment at 1 kHz: KDL Pos loop / ours", "BM_Kdl_ArcWholeSegment1kHz",
                      "BM_Stackpick_ArcWholeSegment1kHz");
STACKPICK_BENCH_RATIO("slerp: Eigen Quaternion::slerp / ours (thesis form)", "BM_Eigen_Slerp",
                      "BM_Stackpick_Slerp");
STACKPICK_BENCH_RATIO("slerp, fixed pair: Eigen / ours SlerpInterpolator::at", "BM_Eigen_SlerpFixedPair",
                      "BM_Stackpick_SlerpInterpolatorAt");
STACKPICK_BENCH_MAIN()
