// 08: conveyor velocity from notch tracks alone (thesis section 6.2.2, chapter 5 steps 4-7).
//
// A synthetic detector watches notches every 0.155 m on a belt moving at 0.019 m/s
// along +y_W (docs/cell-model.md): 30 fps, 0.3 mm along- and cross-belt noise with
// 1/8-px quantisation, 1.3 mm depth noise, ±2 ms timestamp jitter, 2 % missed
// detections, dropped frames and false detections. ConveyorEstimator tracks the notches
// and fits one velocity to all of them; the thesis's consecutive-frame method runs on
// the same tracks for comparison. After 3 s the example predicts every tracked notch
// 2 s ahead (where the intercept planner will send the gripper) and compares with the
// truth. Run it with no arguments; it exits 0 when the speed error is below 0.5 % and
// every prediction is within 1 mm.
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <stackpick/tracking/conveyor_estimator.hpp>
#include <stackpick/tracking/consecutive_frame_velocity.hpp>

namespace {

constexpr double kSpeed = 0.019, kSpacing = 0.155, kFps = 30.0, kFovHalf = 0.45;
constexpr double kNotchX = 0.672, kNotchZ = 0.105;

// True position of notch k at time t.
Eigen::Vector3d truth(int k, double t, double phase) {
  return Eigen::Vector3d(kNotchX, phase - k * kSpacing + kSpeed * t, kNotchZ);
}

}  // namespace

int main() {
  using namespace stackpick;
  std::mt19937_64 rng(2024);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double phase = kSpacing * u(rng);  // where the notches are at t = 0
  const double quantum = 0.00156 / 8;      // 1/8 px at ~1.56 mm per px

  ConveyorEstimatord estimator;      // defaults: the reference cell
  ConsecutiveFrameVelocityd thesis;  // the thesis's method, 1-s average
  std::vector<NotchMeasurementd> detections;
  std::vector<int> index;  // which notch each detection is (for the truth check only)

  std::printf("belt speed %.4f m/s, 30 fps; estimate every 0.25 s:\n", kSpeed);
  std::printf("   t (s) | tracks | speed (m/s) +- std      | error   | converged | thesis method error\n");
  double t_last = 0;
  for (int i = 0; i <= 90; ++i) {
    const double t = i / kFps;
    if (i % 37 == 20) continue;  // a dropped frame now and then
    detections.clear();
    index.clear();
    for (int k = -2; k < 10; ++k) {
      const Eigen::Vector3d p = truth(k, t, phase);
      if (std::abs(p.y()) > kFovHalf || u(rng) < 0.02) continue;  // out of view, or missed
      NotchMeasurementd m;
      m.world = Eigen::Vector3d(p.x() + 0.0003 * noise(rng),
                                std::round(p.y() / quantum) * quantum + 0.0003 * noise(rng),
                                p.z() + 0.0013 * noise(rng));
      m.sigma = Eigen::Vector3d(0.0003, 0.0003, 0.0013);
      detections.push_back(m);
      index.push_back(k);
    }
    if (u(rng) < 0.03) {  // a false detection somewhere on the belt
      NotchMeasurementd m;
      m.world = Eigen::Vector3d(0.6 + 0.2 * u(rng), kFovHalf * (2 * u(rng) - 1), 0.1 * u(rng));
      detections.push_back(m);
      index.push_back(-1000);
    }
    const double stamp = t + 0.002 * (2 * u(rng) - 1);  // timestamp jitter
    const TrackingStatus status = estimator.update(NotchFramed{stamp, detections.data(), detections.size()});
    if (status != TrackingStatus::Ok) {
      std::printf("frame rejected: %s\n", to_string(status));
      return 1;
    }
    thesis.update(estimator.tracker());
    t_last = stamp;
    const auto& e = estimator.estimate();
    if (i % 8 != 0 || !e) continue;
    const ConveyorVelocityd& v = e->velocity;
    const auto& b = thesis.velocity();
    std::printf("  %6.3f |   %zu    | %.6f +- %.6f    | %+6.3f%% | %-9s | %s%+.3f%%\n", t, e->tracks, v.speed,
                v.speed_std, 100 * (v.speed - kSpeed) / kSpeed, e->converged ? "yes" : "no", b ? "" : "n/a ",
                b ? 100 * (b->speed - kSpeed) / kSpeed : 0.0);
  }

  const ConveyorFitResultd& e = *estimator.estimate();
  const double err = std::abs(e.velocity.speed - kSpeed) / kSpeed;
  std::printf("\nafter 3 s: speed %.6f m/s (error %.3f %%), std %.6f m/s, converged after %.2f s\n",
              e.velocity.speed, 100 * err, e.velocity.speed_std,
              e.convergence_time ? *e.convergence_time : -1.0);
  std::printf("velocity (W) = (%+.6f, %+.6f, %+.6f) m/s\n", e.velocity.velocity.x(), e.velocity.velocity.y(),
              e.velocity.velocity.z());

  // Intercept planning (thesis chapter 5, steps 5-7): where will each notch be in 2 s?
  // The sigma includes ConveyorEstimatorParams::position_bias (0.3 mm along the belt): a
  // real detector's slowly varying error, which more frames do not average out. This
  // synthetic detector has none, so here the sigma is conservative.
  std::printf("\nprediction 2 s ahead (t = %.3f s):\n", t_last + 2.0);
  std::printf("  track | predicted y (m) +- sigma (mm) | true y (m) | error (mm)\n");
  double worst = 0;
  const auto& tracker = estimator.tracker();
  for (std::size_t i = 0; i < tracker.association_count(); ++i) {
    const auto& a = tracker.associations()[i];
    if (!a.confirmed) continue;
    int k = -1000;
    for (std::size_t j = 0; j < detections.size(); ++j)
      if (detections[j].world == a.measurement.world) k = index[j];
    if (k == -1000) continue;
    const auto p = estimator.predict(a.track_id, t_last + 2.0);
    if (!p) continue;
    const Eigen::Vector3d real = truth(k, t_last + 2.0, phase);
    const double d = std::hypot(p->position.x() - real.x(), p->position.y() - real.y());
    worst = std::max(worst, d);
    std::printf("  %5u | %+.5f +- %.3f              | %+.5f   | %.3f\n", a.track_id, p->position.y(),
                1000 * p->sigma.y(), real.y(), 1000 * d);
  }
  const bool ok = err < 0.005 && worst < 0.001 && e.converged;
  std::printf("\n%s: speed error %.3f %% (< 0.5 %%), worst prediction error %.3f mm (< 1 mm)\n",
              ok ? "PASS" : "FAIL", 100 * err, 1000 * worst);
  return ok ? 0 : 1;
}
