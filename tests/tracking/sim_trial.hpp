// Conveyor tracking on rendered RGB-D sequences, shared by
// tests/tracking/test_sim_sequences.cpp and examples/11_tracking_on_sim.cpp.
//
// Two steps, so one rendering serves several estimator runs:
// 1. render_sequence(): the simulator renders the reference cell (30 fps, its default
//    D455-like depth noise, optionally the D455-like plumb_bob lens) and
//    HardwareNotchDetector finds the notches in every colour/depth pair alone; each
//    detection is matched to the simulator's ground-truth notch. Only plain data is kept.
// 2. run_sim_trial(): ConveyorEstimator (and the thesis's consecutive-frame method,
//    section 6.2.2, on the same tracks) run on those detections; at each checkpoint the
//    speed and every confirmed notch's prediction `horizon` s ahead are scored against
//    the truth (the scene's belt velocity; the notch's true position, which moves with it).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <stackpick/sim/renderer.hpp>
#include <stackpick/tracking/conveyor_estimator.hpp>
#include <stackpick/tracking/consecutive_frame_velocity.hpp>
#include <stackpick/vision/hardware_notch_detector.hpp>

namespace stackpick::sim_trial {

constexpr double kFps = 30.0;  ///< the reference camera's frame rate

/// The D455-like plumb_bob lens of tests/detect/test_sim_harder.cpp.
inline CameraIntrinsicsd intrinsics(bool distortion) {
  CameraIntrinsicsd k;  // the reference colour camera (docs/cell-model.md)
  if (distortion) {
    k.model = DistortionModel::PlumbBob;
    k.coeffs = {{-0.055, 0.065, 0.0005, 0.0008, -0.021}};
  }
  return k;
}

/// One rendered sequence: belt speed, lens, seed (noise and the notch phase).
struct Scenario {
  double speed = 0.019;     ///< belt speed, m/s (+y_W)
  bool distortion = false;  ///< D455-like lens distortion
  std::uint64_t seed = 1;   ///< sensor noise and where the notches are at t = 0
  /// Stacks in the line and a shift of its leading end (m, +y_W). The reference line (8
  /// stacks) stays inside the view for seconds; a longer line shifted downstream runs
  /// through both image borders, so notches enter and leave the view.
  int stacks = 8;
  double leading_shift = 0.0;
  /// How the depth sensor sees the notches (the renderer's default: not at all).
  ThinProtrusionDepth protrusions = DepthSensorParams{}.protrusions;
};

/// One detection with the ground-truth notch it belongs to.
struct Detection {
  Eigen::Vector3d world = Eigen::Vector3d::Zero();        ///< detector output, W, m
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();        ///< its pixel
  int truth = -1;                                         ///< ground-truth notch index, -1: false detection
  Eigen::Vector3d truth_world = Eigen::Vector3d::Zero();  ///< that notch's true position now
};

/// One frame: its time, the truth's belt velocity and the detections.
struct Frame {
  double t = 0;
  Eigen::Vector3d belt_velocity = Eigen::Vector3d::Zero();
  int truth_notches = 0;  ///< notches the simulator says are visible
  std::vector<Detection> detections;
};

/// The truth notch nearest along the belt to p, within 10 mm; -1 for none.
inline int match(const FrameTruth& truth, const Eigen::Vector3d& p) {
  int best = -1;
  double d = 0.010;
  for (const NotchTruth& n : truth.notches)
    if (std::abs(n.world.y() - p.y()) < d) {
      d = std::abs(n.world.y() - p.y());
      best = n.index;
    }
  return best;
}

/// Renders and detects `frames` frames of @p s (the first at t = 0).
inline std::vector<Frame> render_sequence(const Scenario& s, int frames) {
  CellScene scene;
  scene.belt.speed = s.speed;
  scene.line.stacks = s.stacks;
  scene.line.leading_y += s.leading_shift;
  // A seed-dependent notch phase: where the notches are in the image at t = 0.
  scene.line.leading_y += 0.155 * double((s.seed * 2654435761u) % 1000u) / 1000.0;
  DepthSensorParams depth;
  depth.protrusions = s.protrusions;
  const RgbdRenderer renderer(intrinsics(s.distortion), CameraFile::default_world_T_camera(),
                              ColorSensorParams{}, depth);
  HardwareNotchDetectord detector(renderer.color_camera(), renderer.world_T_camera(),
                                  renderer.depth_sensor().depth_scale);
  NotchDetectiond det;
  RgbdFrame rgbd;
  std::vector<Frame> out(static_cast<std::size_t>(std::max(frames, 0)));
  for (int i = 0; i < frames; ++i) {
    Frame& f = out[static_cast<std::size_t>(i)];
    f.t = double(i) / kFps;
    renderer.render(scene, f.t, s.seed * 100000u + std::uint64_t(i), rgbd);
    detector.detect(rgbd.color, rgbd.depth, det);
    f.belt_velocity = rgbd.truth.belt_velocity;
    f.truth_notches = int(rgbd.truth.notches.size());
    for (const Notchd& n : det.notches) {
      Detection d;
      d.world = n.world;
      d.pixel = n.pixel;
      d.truth = match(rgbd.truth, n.world);
      for (const NotchTruth& tn : rgbd.truth.notches)
        if (tn.index == d.truth) d.truth_world = tn.world;
      f.detections.push_back(d);
    }
  }
  return out;
}

/// The scores at one checkpoint.
struct Checkpoint {
  double time = 0;  ///< s of frames fed (first frame at t = 0)
  bool has_ours = false, has_thesis = false, moving = false;
  double speed = 0, speed_std = 0;        ///< ours, m/s
  double ours_rel = 0;                    ///< |speed − truth| / truth (absolute m/s for a stopped belt)
  double vy = 0, vy_std = 0;              ///< along-belt component and its σ, m/s
  double vz = 0, vz_std = 0;              ///< the fitted normal (vertical) component, kept apart
  double thesis_rel = 0, thesis_std = 0;  ///< the thesis's method, 1-s average
  double pred_err = 0;                    ///< worst horizontal |predicted − true| `horizon` s ahead, m
  double pred_z = 0;                      ///< worst horizontal error / predicted σ (per axis, larger)
  int predictions = 0;                    ///< confirmed notches predicted
};

/// A trial: the checkpoints and the detector's along-belt error over all frames fed.
struct Trial {
  std::vector<Checkpoint> checkpoints;
  double det_bias = 0, det_std = 0;  ///< detector's along-belt error per matched detection, m
  int detections = 0, missed = 0, false_detections = 0;
};

/**
 * Runs the estimator and the thesis's method over @p frames up to the last checkpoint
 * (checkpoint times in s, increasing). Frames the estimator rejects are skipped (none are
 * expected: the timestamps increase and the detector's positions are finite).
 */
inline Trial run_sim_trial(const std::vector<Frame>& frames, const std::vector<double>& checkpoints,
                           const ConveyorEstimatorParamsd& params = ConveyorEstimatorParamsd(),
                           double horizon = 2.0) {
  ConveyorEstimatord est(params);
  ConsecutiveFrameVelocityd thesis;  // 1-s average, the window the targets are quoted over
  std::vector<NotchMeasurementd> meas;
  Trial out;
  double sum = 0, sum2 = 0;
  std::size_t next = 0;
  for (const Frame& f : frames) {
    if (next == checkpoints.size()) break;
    meas.clear();
    for (const Detection& d : f.detections) {
      NotchMeasurementd m;
      m.world = d.world;  // sigma 0: the estimator's defaults
      meas.push_back(m);
      if (d.truth < 0) {
        ++out.false_detections;
        continue;
      }
      const double e = d.world.y() - d.truth_world.y();
      sum += e;
      sum2 += e * e;
      ++out.detections;
    }
    out.missed += std::max(0, f.truth_notches - int(f.detections.size()));
    NotchFramed nf;
    nf.timestamp = f.t;
    nf.measurements = meas.empty() ? nullptr : meas.data();
    nf.count = meas.size();
    if (est.update(nf) != TrackingStatus::Ok) continue;
    thesis.update(est.tracker());
    if (f.t < checkpoints[next] - 0.5 / kFps) continue;

    Checkpoint c;
    c.time = checkpoints[next++];
    const double truth = f.belt_velocity.norm();
    const double denom = truth > 0 ? truth : 1.0;
    if (const auto& e = est.estimate()) {
      const ConveyorVelocityd& v = e->velocity;
      c.has_ours = true;
      c.speed = v.speed;
      c.speed_std = v.speed_std;
      c.moving = v.moving;
      c.ours_rel = std::abs(v.speed - truth) / denom;
      c.vy = v.velocity.y();
      c.vy_std = std::sqrt(v.covariance(1, 1));
      c.vz = v.normal_velocity;
      c.vz_std = v.normal_velocity_std;
      const auto& tr = est.tracker();
      for (std::size_t a = 0; a < tr.association_count(); ++a) {
        const TrackedNotch<double>& tn = tr.associations()[a];
        if (!tn.confirmed) continue;
        const Detection* d = nullptr;
        for (const Detection& x : f.detections)
          if (x.world == tn.measurement.world) d = &x;
        if (d == nullptr || d->truth < 0) continue;
        const auto p = est.predict(tn.track_id, f.t + horizon);
        if (!p) continue;
        // The notch rides on the belt: its true position later is now + v·horizon.
        const Eigen::Vector3d err = p->position - (d->truth_world + f.belt_velocity * horizon);
        c.pred_err = std::max(c.pred_err, std::hypot(err.x(), err.y()));
        c.pred_z =
            std::max(c.pred_z, std::max(std::abs(err.x()) / p->sigma.x(), std::abs(err.y()) / p->sigma.y()));
        ++c.predictions;
      }
    }
    if (const auto& b = thesis.velocity()) {
      c.has_thesis = true;
      c.thesis_rel = std::abs(b->speed - truth) / denom;
      c.thesis_std = b->speed_std;
    }
    out.checkpoints.push_back(c);
  }
  if (out.detections > 0) {
    out.det_bias = sum / out.detections;
    out.det_std = std::sqrt(std::max(0.0, sum2 / out.detections - out.det_bias * out.det_bias));
  }
  return out;
}

}  // namespace stackpick::sim_trial
