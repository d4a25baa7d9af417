/**
 * @file
 * @brief The thesis's conveyor velocity estimate (section 6.2.2): per-frame differences of
 * consecutive notch positions, averaged over a window. Kept as the baseline that
 * ConveyorEstimator is measured against (docs/tracking.md).
 */
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "stackpick/core/scalar.hpp"
#include "stackpick/tracking/conveyor_estimator.hpp"

namespace stackpick {

/**
 * @brief Parameters of the thesis's method (ConsecutiveFrameVelocity).
 */
template <typename Scalar_>
struct ConsecutiveFrameParams {
  using Scalar = Scalar_;
  /// Averaging window (s) of the per-frame velocities. The thesis gives no window
  /// (section 6.2.2 plots per-frame values); the tracking tests quote its error over 1 s.
  double window = 1.0;
  Scalar moving_threshold = Scalar(5);                        ///< as ConveyorEstimatorParams
  Vector3<Scalar> belt_direction = Vector3<Scalar>::UnitY();  ///< as ConveyorEstimatorParams
  Vector3<Scalar> belt_normal = Vector3<Scalar>::UnitZ();     ///< as ConveyorEstimatorParams
};
STACKPICK_DOUBLE_ALIAS(ConsecutiveFrameParams);

/**
 * @brief The thesis's velocity estimate (section 6.2.2), kept as the baseline: each
 * frame, the mean over notches seen in this and the previous frame of
 * (p_now − p_prev)/(t_now − t_prev); the estimate is the mean of those per-frame
 * velocities over the last `window` seconds, its covariance their sample variance / n.
 * Reported like ConveyorEstimator's (shared code): in the belt plane, the normal
 * component in ConveyorVelocity::normal_velocity; the mean itself is the thesis's.
 *
 * Uses the same tracker's associations (confirmed tracks) as ConveyorEstimator so that
 * the comparison measures the estimator only.
 *
 * @note Never allocates or throws in update(); keeps at most kCapacity frames.
 */
template <typename Scalar_>
class ConsecutiveFrameVelocity {
 public:
  using Scalar = Scalar_;
  using Vector3Type = Vector3<Scalar>;
  using Params = ConsecutiveFrameParams<Scalar>;
  static constexpr std::size_t kCapacity = 1024;  ///< per-frame velocities kept

  /// @throws InvalidArgument naming the offending member of @p params
  explicit ConsecutiveFrameVelocity(const Params& params = Params()) : params_(params) {
    STACKPICK_CHECK(std::isfinite(params.window) && params.window > 0.0, "params.window",
                    "must be finite and > 0");
    STACKPICK_CHECK(std::isfinite(params.moving_threshold) && params.moving_threshold > Scalar(0),
                    "params.moving_threshold", "must be finite and > 0");
    detail::validate_belt_frame(params.belt_direction, params.belt_normal);
  }

  /**
   * @brief Adds one frame's tracked notches (usually tracker.associations()).
   * @return Ok, NonFiniteTimestamp, NonIncreasingTimestamp, NullMeasurements,
   *         TooManyMeasurements or NonFiniteMeasurement (frame rejected, nothing changed)
   */
  TrackingStatus update(double timestamp, const TrackedNotch<Scalar>* notches, std::size_t count) noexcept {
    if (!std::isfinite(timestamp)) return TrackingStatus::NonFiniteTimestamp;
    if (has_prev_ && !(timestamp > prev_t_)) return TrackingStatus::NonIncreasingTimestamp;
    if (count > 0 && notches == nullptr) return TrackingStatus::NullMeasurements;
    if (count > kMaxNotches) return TrackingStatus::TooManyMeasurements;
    for (std::size_t i = 0; i < count; ++i)
      if (!detail::all_finite(notches[i].measurement.world)) return TrackingStatus::NonFiniteMeasurement;
    Vector3Type sum = Vector3Type::Zero();
    std::size_t n = 0;
    if (has_prev_) {
      const Scalar dt = Scalar(timestamp - prev_t_);
      for (std::size_t i = 0; i < count; ++i) {
        if (!notches[i].confirmed) continue;
        for (std::size_t j = 0; j < prev_count_; ++j)
          if (prev_[j].id == notches[i].track_id) {
            sum += (notches[i].measurement.world - prev_[j].p) / dt;
            ++n;
          }
      }
    }
    prev_count_ = 0;
    for (std::size_t i = 0; i < count; ++i)
      if (notches[i].confirmed)
        prev_[prev_count_++] = Prev{notches[i].track_id, notches[i].measurement.world};
    prev_t_ = timestamp;
    has_prev_ = true;
    if (n > 0) {
      if (size_ == kCapacity) {
        head_ = (head_ + 1) % kCapacity;
        --size_;
      }
      ring_[(head_ + size_++) % kCapacity] = Entry{timestamp, Vector3Type(sum / Scalar(n))};
    }
    publish(timestamp);
    return TrackingStatus::Ok;
  }

  /// Convenience: the tracker's last accepted frame.
  TrackingStatus update(const NotchTracker<Scalar>& tracker) noexcept {
    return update(tracker.last_timestamp(), tracker.associations(), tracker.association_count());
  }

  /// The velocity of the most recent frame pair (the thesis's raw, per-frame value).
  const std::optional<Vector3Type>& last_frame_velocity() const noexcept { return last_; }
  /// The windowed mean, or nullopt before two per-frame velocities exist.
  const std::optional<ConveyorVelocity<Scalar>>& velocity() const noexcept { return estimate_; }

 private:
  static constexpr std::size_t kMaxNotches = NotchTracker<Scalar>::kMaxMeasurements;
  struct Prev {
    std::uint32_t id = 0;
    Vector3Type p = Vector3Type::Zero();
  };
  struct Entry {
    double t = 0.0;
    Vector3Type v = Vector3Type::Zero();
  };

  void publish(double t) noexcept {
    last_.reset();
    if (size_ > 0 && ring_[(head_ + size_ - 1) % kCapacity].t == t)
      last_ = ring_[(head_ + size_ - 1) % kCapacity].v;
    Vector3Type mean = Vector3Type::Zero();
    std::size_t n = 0;
    double first = t;
    for (std::size_t k = size_; k-- > 0;) {
      const Entry& e = ring_[(head_ + k) % kCapacity];
      if (e.t < t - params_.window) break;
      mean += e.v;
      first = e.t;
      ++n;
    }
    if (n < 2) {
      estimate_.reset();
      return;
    }
    mean /= Scalar(n);
    Vector3Type var = Vector3Type::Zero();
    for (std::size_t k = size_ - n; k < size_; ++k)
      var += (ring_[(head_ + k) % kCapacity].v - mean).array().square().matrix();
    var /= Scalar(n - 1) * Scalar(n);
    ConveyorVelocity<Scalar> out;
    out.timestamp = t;
    out.span = t - first;
    const Matrix3<Scalar> cov = var.asDiagonal();
    detail::finish_velocity(out, mean, cov, params_.belt_direction, params_.belt_normal,
                            params_.moving_threshold);
    estimate_ = out;
  }

  Params params_;
  std::array<Prev, kMaxNotches> prev_{};
  std::size_t prev_count_ = 0;
  double prev_t_ = 0.0;
  bool has_prev_ = false;
  std::array<Entry, kCapacity> ring_{};
  std::size_t head_ = 0, size_ = 0;
  std::optional<Vector3Type> last_;
  std::optional<ConveyorVelocity<Scalar>> estimate_;
};

STACKPICK_DOUBLE_ALIAS(ConsecutiveFrameVelocity);
}  // namespace stackpick
