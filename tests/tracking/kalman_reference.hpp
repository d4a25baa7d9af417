// The usual alternative: a constant-velocity Kalman filter over all tracks
// jointly, per axis state [v, p_1 … p_16] (shared velocity, one position per track
// slot), velocity random walk with spectral density q ((m/s)²/s), 4σ innovation gate.
// Test-only: it exists to measure the choice made in ConveyorEstimator
// (docs/tracking.md, "Why a windowed fit and not a Kalman filter"). It drives its own
// NotchTracker with its own velocity, exactly as ConveyorEstimator does.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include <stackpick/tracking/notch_tracker.hpp>

namespace stackpick::test {

class KalmanReference {
 public:
  static constexpr int kSlots = static_cast<int>(NotchTrackerd::kMaxTracks);
  static constexpr int kN = kSlots + 1;
  using Vec = Eigen::Matrix<double, kN, 1>;
  using Mat = Eigen::Matrix<double, kN, kN>;

  explicit KalmanReference(double q, double initial_speed_std = 0.05) : q_(q) {
    for (Axis& a : axes_) {
      a.x.setZero();
      a.P.setZero();
      a.P(0, 0) = initial_speed_std * initial_speed_std;
    }
    ids_.fill(0);
  }

  TrackingStatus update(const NotchFramed& frame) {
    const Eigen::Vector3d v(axes_[0].x(0), axes_[1].x(0), axes_[2].x(0));
    const double sd = std::sqrt(std::max({axes_[0].P(0, 0), axes_[1].P(0, 0), axes_[2].P(0, 0)}));
    const TrackingStatus st = tracker_.update(frame, v, std::min(0.05, 4 * sd + 0.005));
    if (st != TrackingStatus::Ok) return st;
    const double dt = has_t_ ? frame.timestamp - t_ : 0.0;
    t_ = frame.timestamp;
    has_t_ = true;
    for (Axis& a : axes_) {  // predict: p_i += v dt, v random walk
      for (int i = 1; i < kN; ++i) a.x(i) += a.x(0) * dt;
      Mat F = Mat::Identity();
      F.block(1, 0, kSlots, 1).setConstant(dt);
      a.P = F * a.P * F.transpose();
      a.P(0, 0) += q_ * dt;
    }
    for (int s = 0; s < kSlots; ++s)  // free slots of deleted tracks
      if (ids_[s] != 0 && tracker_.find(ids_[s]) == nullptr) release(s);
    for (std::size_t i = 0; i < tracker_.association_count(); ++i) {
      const TrackedNotch<double>& m = tracker_.associations()[i];
      if (!m.confirmed) continue;
      int s = slot(m.track_id);
      if (s < 0) {
        s = claim(m.track_id);
        if (s < 0) continue;
        release(s);
        ids_[s] = m.track_id;
        for (int k = 0; k < 3; ++k) {  // first sample: the position, independent of v
          Axis& a = axes_[k];
          a.x(s + 1) = m.measurement.world[k];
          a.P(s + 1, s + 1) = m.measurement.sigma[k] * m.measurement.sigma[k];
        }
        continue;
      }
      for (int k = 0; k < 3; ++k) {
        Axis& a = axes_[k];
        const int j = s + 1;
        const double y = m.measurement.world[k] - a.x(j);
        const double S = a.P(j, j) + m.measurement.sigma[k] * m.measurement.sigma[k];
        if (y * y > 16.0 * S) continue;  // 4σ gate
        const Vec K = a.P.col(j) / S;
        a.x += K * y;
        a.P -= K * a.P.row(j);
      }
    }
    return TrackingStatus::Ok;
  }

  Eigen::Vector3d velocity() const { return Eigen::Vector3d(axes_[0].x(0), axes_[1].x(0), axes_[2].x(0)); }
  double speed() const { return velocity().norm(); }
  double speed_std() const {
    const Eigen::Vector3d v = velocity();
    const Eigen::Vector3d d = v.norm() > 0 ? Eigen::Vector3d(v.normalized()) : Eigen::Vector3d::UnitY();
    double var = 0;
    for (int k = 0; k < 3; ++k) var += d[k] * d[k] * axes_[k].P(0, 0);
    return std::sqrt(var);
  }
  const NotchTrackerd& tracker() const { return tracker_; }

 private:
  struct Axis {
    Vec x;
    Mat P;
  };
  int slot(std::uint32_t id) const {
    for (int s = 0; s < kSlots; ++s)
      if (ids_[s] == id) return s;
    return -1;
  }
  int claim(std::uint32_t id) {
    for (int s = 0; s < kSlots; ++s)
      if (ids_[s] == 0) {
        ids_[s] = id;
        return s;
      }
    return -1;
  }
  void release(int s) {
    ids_[s] = 0;
    for (Axis& a : axes_) {
      a.x(s + 1) = 0;
      a.P.row(s + 1).setZero();
      a.P.col(s + 1).setZero();
    }
  }

  double q_;
  NotchTrackerd tracker_;
  std::array<Axis, 3> axes_;
  std::array<std::uint32_t, kSlots> ids_;
  double t_ = 0;
  bool has_t_ = false;
};

}  // namespace stackpick::test
