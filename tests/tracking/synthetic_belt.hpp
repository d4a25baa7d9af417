// Seeded synthetic notch measurements of the reference cell (docs/cell-model.md): notches
// every 0.155 m on a belt moving along +y_W, seen in a ~0.9 m field of view at 30 fps,
// with a detector's errors: along-belt Gaussian noise plus 1/8-px quantisation,
// cross-belt noise, depth noise from the stereo model σ = z²·s/(f·B), timestamp jitter,
// missed detections, dropped frames and false detections. Truth is exact.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <stackpick/tracking/notch_tracker.hpp>

namespace stackpick::test {

struct BeltScenario {
  double speed = 0.019;                                  // m/s (Table 6.2 speeds)
  Eigen::Vector3d direction = Eigen::Vector3d::UnitY();  // unit, in W
  double start_time = -1e9;                              // belt stopped before this (s)
  double fps = 30.0;
  double spacing = 0.155;                   // m between notches
  double fov_half = 0.45;                   // along-belt half view (m)
  double notch_x = 0.80 - 0.1205 - 0.0075;  // mid of the protruding part
  double notch_z = 0.105;                   // stack top
  double camera_height = 1.0;
  double sigma_along = 0.0003, sigma_across = 0.0003;         // m
  double pixel_m = 0.00156, quantum_px = 0.125;               // along-belt quantisation
  double depth_s = 0.08, baseline = 0.095, focal_px = 640.0;  // depth noise model
  double jitter = 0.002;                                      // ± s, uniform
  double p_miss = 0.02, p_drop = 0.01, p_false = 0.02;        // per notch / frame / frame
  bool report_sigma = true;                                   // fill NotchMeasurement::sigma
  std::vector<Eigen::Vector3d> static_clutter;                // fixed false detections
  double sigma_height() const {
    const double z = camera_height - notch_z;
    return z * z * depth_s / (focal_px * baseline);
  }
};

// Truth index of a false detection (real notches have small indices of either sign).
constexpr int kFalseDetection = -1000000;

struct SynthFrame {
  double timestamp = 0;  // as reported (jittered)
  double true_time = 0;  // when the positions were true
  std::vector<NotchMeasurementd> notches;
  std::vector<int> truth;  // notch index (any sign), kFalseDetection for a false one
};

class BeltGenerator {
 public:
  BeltGenerator(const BeltScenario& s, std::uint64_t seed) : s_(s), gen_(seed) {
    phase_ = std::uniform_real_distribution<double>(0.0, s.spacing)(gen_);
  }

  // Along-belt travel since t = 0 (m).
  double travel(double t) const { return s_.speed * std::max(0.0, t - std::max(0.0, s_.start_time)); }
  double along(int k, double t) const { return phase_ - k * s_.spacing + travel(t); }
  Eigen::Vector3d truth(int k, double t) const {
    return Eigen::Vector3d(s_.notch_x, 0.0, s_.notch_z) + along(k, t) * s_.direction;
  }
  Eigen::Vector3d velocity(double t) const { return (t >= s_.start_time ? s_.speed : 0.0) * s_.direction; }

  // Frames with nominal times 0, 1/fps, ... up to duration (dropped frames left out).
  std::vector<SynthFrame> sequence(double duration) {
    std::vector<SynthFrame> out;
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    std::normal_distribution<double> n01(0.0, 1.0);
    const int frames = static_cast<int>(std::floor(duration * s_.fps + 1e-9)) + 1;
    for (int i = 0; i < frames; ++i) {
      const double t = i / s_.fps;
      const bool dropped = u01(gen_) < s_.p_drop;
      SynthFrame f;
      f.true_time = t;
      f.timestamp = t + (2.0 * u01(gen_) - 1.0) * s_.jitter;
      for (int k = -40; k < 200; ++k) {
        const double a = along(k, t);
        if (a < -s_.fov_half || a > s_.fov_half) continue;
        if (u01(gen_) < s_.p_miss) continue;
        f.notches.push_back(measure(truth(k, t), n01));
        f.truth.push_back(k);
      }
      for (const Eigen::Vector3d& c : s_.static_clutter)
        if (u01(gen_) < 0.9) {
          f.notches.push_back(measure(c, n01));
          f.truth.push_back(kFalseDetection);
        }
      if (u01(gen_) < s_.p_false) {
        const Eigen::Vector3d p(s_.notch_x + 0.12 * (2 * u01(gen_) - 1), s_.fov_half * (2 * u01(gen_) - 1),
                                s_.notch_z * u01(gen_));
        f.notches.push_back(measure(p, n01));
        f.truth.push_back(kFalseDetection);
      }
      if (!dropped) out.push_back(std::move(f));
    }
    return out;
  }

  const BeltScenario& scenario() const { return s_; }

 private:
  NotchMeasurementd measure(const Eigen::Vector3d& p, std::normal_distribution<double>& n01) {
    NotchMeasurementd m;
    const double q = s_.quantum_px * s_.pixel_m;
    const double y = std::round(p.y() / q) * q;
    m.world = Eigen::Vector3d(p.x() + s_.sigma_across * n01(gen_), y + s_.sigma_along * n01(gen_),
                              p.z() + s_.sigma_height() * n01(gen_));
    if (s_.report_sigma)
      m.sigma = Eigen::Vector3d(s_.sigma_across, std::sqrt(s_.sigma_along * s_.sigma_along + q * q / 12.0),
                                s_.sigma_height());
    return m;
  }

  BeltScenario s_;
  std::mt19937_64 gen_;
  double phase_ = 0.0;
};

// The frame as the estimator takes it (a view of f's measurements).
inline NotchFramed view(const SynthFrame& f) {
  NotchFramed v;
  v.timestamp = f.timestamp;
  v.measurements = f.notches.data();
  v.count = f.notches.size();
  return v;
}

}  // namespace stackpick::test
