// Per-frame cost of conveyor tracking (thesis section 6.2.2): ConveyorEstimator::update
// (association + robust windowed joint fit) against the thesis's consecutive-frame
// method (the same tracker + one difference per notch) and against a constant-velocity
// Kalman filter over all tracks (tests/tracking/kalman_reference.hpp), in steady state:
// 6 notches in view, a full 5 s window, noise as in docs/tracking.md.
#include <cmath>
#include <random>
#include <vector>

#include <stackpick/tracking/conveyor_estimator.hpp>
#include <stackpick/tracking/consecutive_frame_velocity.hpp>

#include "../tests/tracking/kalman_reference.hpp"
#include "bench_main.hpp"

namespace {
using namespace stackpick;

// 300 s of frames at 30 fps on a belt that moves exactly 36 notch spacings in that time,
// so replaying them with the timestamps shifted by 300 s continues the same motion.
struct Sequence {
  static constexpr int kFrames = 9000;
  static constexpr double kPeriod = 300.0;
  std::vector<std::vector<NotchMeasurementd>> frames;
  std::vector<double> times;
  Sequence() {
    const double spacing = 0.155, speed = 36 * spacing / kPeriod;  // 0.0186 m/s
    std::mt19937_64 g(42);
    std::normal_distribution<double> n(0.0, 1.0);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < kFrames; ++i) {
      const double t = i / 30.0;
      std::vector<NotchMeasurementd> f;
      const double travel = std::fmod(speed * t, spacing);
      for (int k = -3; k <= 3; ++k) {
        const double y = travel + k * spacing;
        if (std::abs(y) > 0.45 || u(g) < 0.02) continue;
        NotchMeasurementd m;
        m.world = Eigen::Vector3d(0.672 + 0.0003 * n(g), y + 0.0003 * n(g), 0.105 + 0.0013 * n(g));
        m.sigma = Eigen::Vector3d(0.0003, 0.0003, 0.0013);
        f.push_back(m);
      }
      frames.push_back(f);
      times.push_back(t + 0.002 * (2 * u(g) - 1));
    }
  }
  NotchFramed frame(std::size_t i) const {
    const std::size_t k = i % kFrames;
    return NotchFramed{times[k] + kPeriod * static_cast<double>(i / kFrames), frames[k].data(),
                       frames[k].size()};
  }
};
const Sequence& sequence() {
  static const Sequence s;
  return s;
}
constexpr std::size_t kWarmup = 300;  // 10 s: window full, all tracks confirmed

void BM_Ours_ConveyorEstimatorUpdate(benchmark::State& state) {
  const Sequence& s = sequence();
  ConveyorEstimatord est;
  std::size_t i = 0;
  for (; i < kWarmup; ++i) est.update(s.frame(i));
  for (auto _ : state) {
    benchmark::DoNotOptimize(est.update(s.frame(i++)));
    benchmark::DoNotOptimize(est.estimate());
  }
}
BENCHMARK(BM_Ours_ConveyorEstimatorUpdate);

void BM_Ours_ConveyorEstimatorUpdateFloat(benchmark::State& state) {
  const Sequence& s = sequence();
  std::vector<std::vector<NotchMeasurement<float>>> ff;
  for (const auto& f : s.frames) {
    std::vector<NotchMeasurement<float>> g;
    for (const auto& m : f)
      g.push_back(NotchMeasurement<float>{m.world.cast<float>(), m.sigma.cast<float>()});
    ff.push_back(g);
  }
  ConveyorEstimator<float> est;
  std::size_t i = 0;
  auto frame = [&](std::size_t j) {
    const NotchFramed d = s.frame(j);
    const auto& g = ff[j % Sequence::kFrames];
    return NotchFrame<float>{d.timestamp, g.data(), g.size()};
  };
  for (; i < kWarmup; ++i) est.update(frame(i));
  for (auto _ : state) {
    benchmark::DoNotOptimize(est.update(frame(i++)));
    benchmark::DoNotOptimize(est.estimate());
  }
}
BENCHMARK(BM_Ours_ConveyorEstimatorUpdateFloat);

void BM_Thesis_ConsecutiveFrameUpdate(benchmark::State& state) {
  const Sequence& s = sequence();
  NotchTrackerd tracker;
  ConsecutiveFrameVelocityd thesis;
  auto step = [&](std::size_t j) {
    const auto& v = thesis.velocity();
    const Eigen::Vector3d pred = v ? v->velocity : Eigen::Vector3d::Zero();
    tracker.update(s.frame(j), pred, v ? 0.01 : tracker.params().max_speed);
    return thesis.update(tracker);
  };
  std::size_t i = 0;
  for (; i < kWarmup; ++i) step(i);
  for (auto _ : state) {
    benchmark::DoNotOptimize(step(i++));
    benchmark::DoNotOptimize(thesis.velocity());
  }
}
BENCHMARK(BM_Thesis_ConsecutiveFrameUpdate);

void BM_Tracker_AssociationOnly(benchmark::State& state) {
  const Sequence& s = sequence();
  NotchTrackerd tracker;
  const Eigen::Vector3d v(0, 0.0186, 0);
  std::size_t i = 0;
  for (; i < kWarmup; ++i) tracker.update(s.frame(i), v, 0.005);
  for (auto _ : state) benchmark::DoNotOptimize(tracker.update(s.frame(i++), v, 0.005));
}
BENCHMARK(BM_Tracker_AssociationOnly);

void BM_Kalman_JointConstantVelocity(benchmark::State& state) {
  const Sequence& s = sequence();
  test::KalmanReference kf(0.0);
  std::size_t i = 0;
  for (; i < kWarmup; ++i) kf.update(s.frame(i));
  for (auto _ : state) {
    benchmark::DoNotOptimize(kf.update(s.frame(i++)));
    benchmark::DoNotOptimize(kf.velocity());
  }
}
BENCHMARK(BM_Kalman_JointConstantVelocity);

}  // namespace

STACKPICK_BENCH_RATIO("per-frame update: thesis consecutive-frame / ours", "BM_Thesis_ConsecutiveFrameUpdate",
                      "BM_Ours_ConveyorEstimatorUpdate");
STACKPICK_BENCH_RATIO("per-frame update: joint CV Kalman (17 states/axis) / ours",
                      "BM_Kalman_JointConstantVelocity", "BM_Ours_ConveyorEstimatorUpdate");
STACKPICK_BENCH_RATIO("per-frame update: ours double / ours float", "BM_Ours_ConveyorEstimatorUpdate",
                      "BM_Ours_ConveyorEstimatorUpdateFloat");
STACKPICK_BENCH_MAIN()
