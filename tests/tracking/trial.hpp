// One synthetic run through ConveyorEstimator and the thesis's consecutive-frame method,
// scored against the generator's truth. Shared by the tracking tests.
#pragma once

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include <stackpick/tracking/conveyor_estimator.hpp>
#include <stackpick/tracking/consecutive_frame_velocity.hpp>

#include "synthetic_belt.hpp"

namespace stackpick::test {

// The truth notch index of a measurement of frame f (kFalseDetection - 1: not in f).
inline int truth_of(const SynthFrame& f, const NotchMeasurementd& m) {
  for (std::size_t i = 0; i < f.notches.size(); ++i)
    if (f.notches[i].world == m.world) return f.truth[i];
  return kFalseDetection - 1;
}

struct Checkpoint {
  double time = 0;  // nominal seconds of frames fed
  bool has_ours = false, has_thesis = false;
  double ours_rel = 0, ours_std_rel = 0, ours_z = 0;  // |speed error|/speed, std/speed, error/std
  double thesis_rel = 0;                              // thesis method, 1-s window
  double thesis_all_rel = 0;                          // thesis method, window = all frames so far
  double pred_err = 0;                                // worst |predicted − true| 2 s ahead (m)
  double pred_z = 0;                                  // worst along-belt error / predicted sigma
  bool converged = false;
};

struct TrialResult {
  std::vector<Checkpoint> checkpoints;
  double convergence_time = -1;
};

// Feeds gen's frames up to the last checkpoint, evaluating at each checkpoint time.
inline TrialResult run_trial(BeltGenerator& gen, const std::vector<double>& checkpoint_times,
                             const ConveyorEstimatorParamsd& params = ConveyorEstimatorParamsd(),
                             double horizon = 2.0) {
  const double end = checkpoint_times.back();
  const std::vector<SynthFrame> frames = gen.sequence(end);
  ConveyorEstimatord est(params);
  ConsecutiveFrameVelocityd thesis;  // 1-s window, the window the targets are quoted over
  ConsecutiveFrameParamsd all_params;
  all_params.window = 1e9;
  ConsecutiveFrameVelocityd thesis_all(all_params);
  TrialResult out;
  std::size_t next = 0;
  for (std::size_t fi = 0; fi < frames.size(); ++fi) {
    const SynthFrame& f = frames[fi];
    if (est.update(view(f)) != TrackingStatus::Ok) continue;
    thesis.update(est.tracker());
    thesis_all.update(est.tracker());
    const bool last_before =
        fi + 1 == frames.size() || frames[fi + 1].true_time > checkpoint_times[next] + 1e-9;
    if (!(f.true_time <= checkpoint_times[next] + 1e-9 && last_before)) continue;
    Checkpoint c;
    c.time = checkpoint_times[next];
    const double truth_speed = gen.velocity(f.true_time).norm();
    const double denom = truth_speed > 0 ? truth_speed : 1.0;  // absolute error for a stopped belt
    if (const auto& e = est.estimate()) {
      c.has_ours = true;
      const double err = e->velocity.speed - truth_speed;
      c.ours_rel = std::abs(err) / denom;
      c.ours_std_rel = e->velocity.speed_std / denom;
      c.ours_z = err / e->velocity.speed_std;
      c.converged = e->converged;
      const auto& tr = est.tracker();
      for (std::size_t i = 0; i < tr.association_count(); ++i) {
        const auto& a = tr.associations()[i];
        const int k = truth_of(f, a.measurement);
        if (!a.confirmed || k <= kFalseDetection) continue;
        const double t_future = f.timestamp + horizon;
        const auto p = est.predict(a.track_id, t_future);
        if (!p) continue;
        const Eigen::Vector3d d = p->position - gen.truth(k, t_future);
        c.pred_err = std::max(c.pred_err, std::hypot(d.x(), d.y()));
        c.pred_z = std::max(c.pred_z, std::abs(d.y()) / p->sigma.y());
      }
    }
    if (const auto& b = thesis.velocity()) {
      c.has_thesis = true;
      c.thesis_rel = std::abs(b->speed - truth_speed) / denom;
    }
    if (const auto& b = thesis_all.velocity()) c.thesis_all_rel = std::abs(b->speed - truth_speed) / denom;
    out.checkpoints.push_back(c);
    if (++next == checkpoint_times.size()) break;
  }
  if (est.estimate() && est.estimate()->convergence_time)
    out.convergence_time = *est.estimate()->convergence_time;
  return out;
}

struct Stats {
  double mean = 0, worst = 0, p95 = 0;
  static Stats of(std::vector<double> v) {
    Stats s;
    if (v.empty()) return s;
    for (double x : v) s.mean += x;
    s.mean /= static_cast<double>(v.size());
    std::sort(v.begin(), v.end());
    s.worst = v.back();
    s.p95 = v[static_cast<std::size_t>(0.95 * static_cast<double>(v.size() - 1))];
    return s;
  }
};

}  // namespace stackpick::test
