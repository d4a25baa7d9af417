/**
 * @file
 * @brief Notch tracks across frames: gated nearest-neighbour association by predicted
 * position, stable track IDs, confirmation and deletion rules (thesis section 6.2.2).
 *
 * The detector delivers, per frame, a timestamp and the world-frame positions of the
 * notches it found (the notch's top edge, docs/cell-model.md). The tracker gives each
 * physical notch one ID for as long as it stays in view, through missed detections,
 * dropped frames (gaps in the timestamps), timestamp jitter and occasional false
 * detections. The conveyor velocity (stackpick::ConveyorEstimator, which owns a
 * tracker) is what makes the prediction good; the tracker alone, fed a zero velocity,
 * still works because the belt moves at most a few millimetres between frames and
 * notches are ~0.155 m apart.
 *
 * Eigen and the standard library only (no OpenCV), although it lives under vision/.
 * No heap allocation: the track table has a fixed capacity of
 * NotchTracker::kMaxTracks tracks, a frame at most NotchTracker::kMaxMeasurements
 * measurements.
 */
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "stackpick/core/error.hpp"
#include "stackpick/core/scalar.hpp"
#include "stackpick/geometry/types.hpp"

namespace stackpick {

/**
 * @brief One notch as the detector reports it in one frame.
 *
 * @note Time stamps are always `double` seconds (a float time stamp of a long run loses
 * milliseconds); positions use Scalar_.
 */
template <typename Scalar_>
struct NotchMeasurement {
  using Scalar = Scalar_;
  /// Position of the notch's top edge in the world frame W (m), docs/cell-model.md.
  Vector3<Scalar> world = Vector3<Scalar>::Zero();
  /// Per-axis standard deviation of @ref world in W's axes (m). An axis given as 0 takes
  /// NotchTrackerParams::default_sigma; negative or non-finite values reject the frame.
  Vector3<Scalar> sigma = Vector3<Scalar>::Zero();
};
STACKPICK_DOUBLE_ALIAS(NotchMeasurement);

/**
 * @brief One detector frame: its time stamp and a view of its measurements (not owned).
 */
template <typename Scalar_>
struct NotchFrame {
  double timestamp = 0.0;                                   ///< s, strictly increasing
  const NotchMeasurement<Scalar_>* measurements = nullptr;  ///< may be null when count == 0
  std::size_t count = 0;                                    ///< number of measurements
};
STACKPICK_DOUBLE_ALIAS(NotchFrame);

/**
 * @brief Result of a per-frame update. Anything but Ok means the whole frame was
 * rejected and the tracker (and estimator) state is exactly as before the call.
 */
enum class TrackingStatus : std::uint8_t {
  Ok = 0,                  ///< frame accepted
  NonFiniteTimestamp,      ///< timestamp is NaN or infinite
  NonIncreasingTimestamp,  ///< timestamp ≤ the last accepted one
  NullMeasurements,        ///< count > 0 with a null pointer
  TooManyMeasurements,     ///< count > NotchTracker::kMaxMeasurements
  NonFiniteMeasurement,    ///< a measurement's position is NaN or infinite
  InvalidSigma,            ///< a measurement's sigma is negative or non-finite
};

/// A short English description of @p status (for logs; never allocates).
inline const char* to_string(TrackingStatus status) noexcept {
  switch (status) {
    case TrackingStatus::Ok: return "ok";
    case TrackingStatus::NonFiniteTimestamp: return "frame rejected: non-finite timestamp";
    case TrackingStatus::NonIncreasingTimestamp: return "frame rejected: timestamp does not increase";
    case TrackingStatus::NullMeasurements: return "frame rejected: null measurement pointer with count > 0";
    case TrackingStatus::TooManyMeasurements:
      return "frame rejected: more measurements than the tracker's capacity";
    case TrackingStatus::NonFiniteMeasurement: return "frame rejected: non-finite notch position";
    case TrackingStatus::InvalidSigma: return "frame rejected: negative or non-finite sigma";
  }
  return "unknown status";
}

/// Life stage of a track.
enum class TrackState : std::uint8_t {
  Tentative,  ///< seen fewer than confirm_hits times; may be a false detection
  Confirmed,  ///< a notch: used for the velocity fit and for prediction
};

/**
 * @brief Tracker configuration. Defaults are for the reference cell (docs/cell-model.md,
 * camera 1 m above the belt looking down, 30 fps) and the thesis's belts
 * (0.014–0.024 m/s, Table 6.2).
 */
template <typename Scalar_>
struct NotchTrackerParams {
  using Scalar = Scalar_;
  /// Per-axis 1σ (m, W axes) assumed when a measurement gives 0: x across the belt and
  /// y along it ≈ 0.3 mm (sub-pixel localisation at 1 m, 1 px ≈ 1.56 mm), z from the
  /// depth model σ = z²·s/(f·B) with z = 1 m, s = 0.08 px, f = 640 px, B = 0.095 m.
  Vector3<Scalar> default_sigma = Vector3<Scalar>(Scalar(0.0003), Scalar(0.0003), Scalar(0.0013));
  /// Gate radius (m) around a track's predicted position. Must cover the detector's
  /// error (thesis Table 6.1: up to 6 mm) and stay below half the notch spacing
  /// (0.155 / 2 m), or neighbouring notches could swap IDs.
  Scalar gate_radius = Scalar(0.02);
  /// Upper bound of the belt speed (m/s), used to widen the gate by max_speed·Δt while
  /// the velocity is unknown: twice the thesis's fastest belt (0.024 m/s, Table 6.2).
  Scalar max_speed = Scalar(0.05);
  /// Hits before a tentative track is confirmed (3 frames = 0.1 s at 30 fps).
  int confirm_hits = 3;
  /// Consecutive misses after which a tentative track is deleted.
  int tentative_max_misses = 2;
  /// A confirmed track unseen for longer than this (s) is deleted: it left the view or
  /// stays occluded (e.g. by the arm) for too long. Its ID is never reused.
  double max_coast = 1.0;
};
STACKPICK_DOUBLE_ALIAS(NotchTrackerParams);

/**
 * @brief Checks tracker parameters.
 * @throws InvalidArgument naming the offending member ("params.gate_radius", ...).
 */
template <typename Scalar>
void validate(const NotchTrackerParams<Scalar>& p) {
  STACKPICK_CHECK(detail::all_finite(p.default_sigma) && (p.default_sigma.array() > Scalar(0)).all(),
                  "params.default_sigma", "must be finite and > 0 on every axis");
  STACKPICK_CHECK(std::isfinite(p.gate_radius) && p.gate_radius > Scalar(0), "params.gate_radius",
                  "must be finite and > 0");
  STACKPICK_CHECK(std::isfinite(p.max_speed) && p.max_speed >= Scalar(0), "params.max_speed",
                  "must be finite and >= 0");
  STACKPICK_CHECK(p.confirm_hits >= 1, "params.confirm_hits", "must be >= 1");
  STACKPICK_CHECK(p.tentative_max_misses >= 0, "params.tentative_max_misses", "must be >= 0");
  STACKPICK_CHECK(std::isfinite(p.max_coast) && p.max_coast > 0.0, "params.max_coast",
                  "must be finite and > 0");
}

/**
 * @brief One track: a notch followed across frames.
 */
template <typename Scalar_>
struct NotchTrack {
  using Scalar = Scalar_;
  std::uint32_t id = 0;                                ///< stable ID, ≥ 1; 0 marks a free slot
  TrackState state = TrackState::Tentative;            ///< tentative or confirmed
  Vector3<Scalar> position = Vector3<Scalar>::Zero();  ///< last measured position (m, W)
  Vector3<Scalar> sigma = Vector3<Scalar>::Zero();     ///< its per-axis 1σ (defaults applied)
  double first_seen = 0.0;                             ///< timestamp of the first hit (s)
  double last_seen = 0.0;                              ///< timestamp of the last hit (s)
  int hits = 0;                                        ///< frames with a detection
  int misses = 0;                                      ///< accepted frames since the last hit
};

/**
 * @brief A measurement of the last frame with the track it was given to.
 */
template <typename Scalar_>
struct TrackedNotch {
  std::uint32_t track_id = 0;             ///< ID of the track (≥ 1)
  bool confirmed = false;                 ///< the track is confirmed (after this frame)
  bool new_track = false;                 ///< the track was started by this measurement
  NotchMeasurement<Scalar_> measurement;  ///< the measurement, sigma defaults applied
  std::size_t measurement_index = 0;      ///< its index in the frame's measurements
};

/// Counts of what the last accepted frame did.
struct TrackerFrameSummary {
  std::size_t matched = 0;   ///< measurements given to an existing track
  std::size_t spawned = 0;   ///< measurements that started a new tentative track
  std::size_t clutter = 0;   ///< measurements dropped as duplicates of a gated track
  std::size_t unplaced = 0;  ///< measurements dropped because the table was full
  std::size_t deleted = 0;   ///< tracks deleted in this frame
};

/**
 * @brief Follows notches across frames with gated global-nearest-neighbour association.
 *
 * Each frame, every live track predicts its position as last position + v·Δt (v: the
 * belt velocity the caller passes, Δt since the track's last hit) and accepts
 * measurements within `gate_radius + u·Δt` (u: the caller's bound of the velocity error,
 * max_speed when the velocity is unknown). Pairs are assigned greedily by increasing
 * distance, which is the optimal assignment whenever gates do not overlap, as here
 * (gates ≪ notch spacing). An unassigned measurement within a track's gate is a
 * duplicate and dropped; any other starts a tentative track.
 *
 * Rules: confirmed after `confirm_hits` hits; a tentative track dies after
 * `tentative_max_misses` consecutive misses; a confirmed one after `max_coast` seconds
 * without a hit (time, not frames, so dropped frames count by their duration). IDs are
 * 1, 2, 3… in order of creation and never reused.
 *
 * @note Real-time: update() never throws and never allocates; a bad frame is rejected
 * with a TrackingStatus and changes nothing. Only the constructor throws.
 */
template <typename Scalar_>
class NotchTracker {
 public:
  using Scalar = Scalar_;
  using Vector3Type = Vector3<Scalar>;
  using Measurement = NotchMeasurement<Scalar>;
  using Frame = NotchFrame<Scalar>;
  using Track = NotchTrack<Scalar>;
  using Params = NotchTrackerParams<Scalar>;

  static constexpr std::size_t kMaxTracks = 16;        ///< capacity of the track table
  static constexpr std::size_t kMaxMeasurements = 32;  ///< measurements per frame, at most

  /// @throws InvalidArgument for invalid @p params (see validate()).
  explicit NotchTracker(const Params& params = Params()) : params_(params) { validate(params_); }

  /**
   * @brief Processes one frame.
   * @param[in] frame        timestamp and measurements (world frame, m)
   * @param[in] velocity     predicted belt velocity (m/s, W); zero when unknown
   * @param[in] velocity_err bound of the error of @p velocity (m/s), widens the gate by
   *                         velocity_err·Δt; pass params().max_speed when unknown
   * @return TrackingStatus::Ok, or the reason the frame was rejected (nothing changed)
   */
  template <typename Derived>
  TrackingStatus update(const Frame& frame, const Eigen::MatrixBase<Derived>& velocity,
                        Scalar velocity_err) noexcept {
    const TrackingStatus check = check_frame(frame);
    if (check != TrackingStatus::Ok) return check;
    const Vector3Type v = velocity;
    const bool v_ok = detail::all_finite(v) && std::isfinite(velocity_err) && velocity_err >= Scalar(0);
    const Vector3Type v_use = v_ok ? v : Vector3Type::Zero();
    const Scalar u = v_ok ? velocity_err : params_.max_speed;
    associate(frame, v_use, u);
    has_time_ = true;
    last_time_ = frame.timestamp;
    return TrackingStatus::Ok;
  }

  /// update() with an unknown velocity: zero prediction, gate widened by max_speed·Δt.
  TrackingStatus update(const Frame& frame) noexcept {
    return update(frame, Vector3Type::Zero(), params_.max_speed);
  }

  /// Validates a frame without changing anything (the checks update() makes).
  TrackingStatus check_frame(const Frame& frame) const noexcept {
    if (!std::isfinite(frame.timestamp)) return TrackingStatus::NonFiniteTimestamp;
    if (has_time_ && !(frame.timestamp > last_time_)) return TrackingStatus::NonIncreasingTimestamp;
    if (frame.count > 0 && frame.measurements == nullptr) return TrackingStatus::NullMeasurements;
    if (frame.count > kMaxMeasurements) return TrackingStatus::TooManyMeasurements;
    for (std::size_t i = 0; i < frame.count; ++i) {
      if (!detail::all_finite(frame.measurements[i].world)) return TrackingStatus::NonFiniteMeasurement;
      const Vector3Type& s = frame.measurements[i].sigma;
      if (!detail::all_finite(s) || (s.array() < Scalar(0)).any()) return TrackingStatus::InvalidSigma;
    }
    return TrackingStatus::Ok;
  }

  /// Forgets every track and the last timestamp (IDs keep counting up).
  void reset() noexcept {
    for (Track& t : slots_) t = Track();
    assoc_count_ = 0;
    summary_ = TrackerFrameSummary();
    has_time_ = false;
  }

  /// The track table; slots with id == 0 are free.
  const std::array<Track, kMaxTracks>& slots() const noexcept { return slots_; }
  /// The live track with ID @p id, or nullptr.
  const Track* find(std::uint32_t id) const noexcept {
    if (id == 0) return nullptr;
    for (const Track& t : slots_)
      if (t.id == id) return &t;
    return nullptr;
  }
  /// Number of live tracks in @p state.
  std::size_t count(TrackState state) const noexcept {
    std::size_t n = 0;
    for (const Track& t : slots_) n += (t.id != 0 && t.state == state) ? 1u : 0u;
    return n;
  }
  /// The measurements of the last accepted frame, each with its track.
  const TrackedNotch<Scalar>* associations() const noexcept { return assoc_.data(); }
  /// Number of entries in associations().
  std::size_t association_count() const noexcept { return assoc_count_; }
  /// What the last accepted frame did.
  const TrackerFrameSummary& summary() const noexcept { return summary_; }
  /// Timestamp of the last accepted frame (s); meaningful once a frame was accepted.
  double last_timestamp() const noexcept { return last_time_; }
  /// True once a frame was accepted.
  bool has_frames() const noexcept { return has_time_; }
  const Params& params() const noexcept { return params_; }

 private:
  struct Pair {
    Scalar d2;
    std::uint8_t track, meas;
  };

  Vector3Type resolved_sigma(const Vector3Type& s) const noexcept {
    Vector3Type r;
    for (int a = 0; a < 3; ++a) r[a] = s[a] > Scalar(0) ? s[a] : params_.default_sigma[a];
    return r;
  }

  void associate(const Frame& frame, const Vector3Type& v, Scalar u) noexcept {
    const double t = frame.timestamp;
    summary_ = TrackerFrameSummary();
    std::array<Vector3Type, kMaxTracks> pred;
    std::array<Scalar, kMaxTracks> gate2;
    for (std::size_t k = 0; k < kMaxTracks; ++k) {
      const Track& tr = slots_[k];
      if (tr.id == 0) continue;
      const Scalar dt = Scalar(t - tr.last_seen);
      pred[k] = tr.position + v * dt;
      gate2[k] = detail::square(params_.gate_radius + u * dt);
    }
    // Every gated (track, measurement) pair, then greedy assignment by distance.
    std::size_t n_pairs = 0;
    for (std::size_t k = 0; k < kMaxTracks; ++k) {
      if (slots_[k].id == 0) continue;
      for (std::size_t m = 0; m < frame.count; ++m) {
        const Scalar d2 = (frame.measurements[m].world - pred[k]).squaredNorm();
        if (d2 <= gate2[k])
          pairs_[n_pairs++] = Pair{d2, static_cast<std::uint8_t>(k), static_cast<std::uint8_t>(m)};
      }
    }
    std::sort(pairs_.begin(), pairs_.begin() + static_cast<std::ptrdiff_t>(n_pairs),
              [](const Pair& a, const Pair& b) { return a.d2 < b.d2; });
    std::array<int, kMaxTracks> track_meas;
    track_meas.fill(-1);
    std::array<int, kMaxMeasurements> meas_track;
    meas_track.fill(-1);
    for (std::size_t i = 0; i < n_pairs; ++i) {
      const Pair& p = pairs_[i];
      if (track_meas[p.track] >= 0 || meas_track[p.meas] >= 0) continue;
      track_meas[p.track] = p.meas;
      meas_track[p.meas] = p.track;
    }
    // Duplicates: unassigned measurements inside some live track's gate.
    std::array<bool, kMaxMeasurements> duplicate;
    duplicate.fill(false);
    for (std::size_t m = 0; m < frame.count; ++m) {
      if (meas_track[m] >= 0) continue;
      for (std::size_t k = 0; k < kMaxTracks; ++k)
        if (slots_[k].id != 0 && (frame.measurements[m].world - pred[k]).squaredNorm() <= gate2[k])
          duplicate[m] = true;
    }
    // Update the matched tracks, age and delete the others.
    for (std::size_t k = 0; k < kMaxTracks; ++k) {
      Track& tr = slots_[k];
      if (tr.id == 0) continue;
      if (track_meas[k] >= 0) {
        const Measurement& m = frame.measurements[static_cast<std::size_t>(track_meas[k])];
        tr.position = m.world;
        tr.sigma = resolved_sigma(m.sigma);
        tr.last_seen = t;
        ++tr.hits;
        tr.misses = 0;
        if (tr.state == TrackState::Tentative && tr.hits >= params_.confirm_hits)
          tr.state = TrackState::Confirmed;
        ++summary_.matched;
      } else {
        ++tr.misses;
        const bool dead = tr.state == TrackState::Tentative ? tr.misses > params_.tentative_max_misses
                                                            : (t - tr.last_seen) > params_.max_coast;
        if (dead) {
          tr = Track();
          ++summary_.deleted;
        }
      }
    }
    // New tentative tracks.
    for (std::size_t m = 0; m < frame.count; ++m) {
      if (meas_track[m] >= 0) continue;
      if (duplicate[m]) {
        ++summary_.clutter;
        continue;
      }
      std::size_t k = 0;
      while (k < kMaxTracks && slots_[k].id != 0) ++k;
      if (k == kMaxTracks) {
        ++summary_.unplaced;
        continue;
      }
      Track& tr = slots_[k];
      tr.id = next_id_;
      next_id_ = next_id_ == UINT32_MAX ? 1u : next_id_ + 1u;
      tr.state = params_.confirm_hits <= 1 ? TrackState::Confirmed : TrackState::Tentative;
      tr.position = frame.measurements[m].world;
      tr.sigma = resolved_sigma(frame.measurements[m].sigma);
      tr.first_seen = tr.last_seen = t;
      tr.hits = 1;
      tr.misses = 0;
      meas_track[m] = static_cast<int>(k);
      ++summary_.spawned;
    }
    // The frame's associations, in measurement order.
    assoc_count_ = 0;
    for (std::size_t m = 0; m < frame.count; ++m) {
      if (meas_track[m] < 0) continue;
      const Track& tr = slots_[static_cast<std::size_t>(meas_track[m])];
      TrackedNotch<Scalar>& a = assoc_[assoc_count_++];
      a.track_id = tr.id;
      a.confirmed = tr.state == TrackState::Confirmed;
      a.new_track = tr.hits == 1 && tr.first_seen == t;
      a.measurement_index = m;
      a.measurement.world = tr.position;
      a.measurement.sigma = tr.sigma;
    }
  }

  Params params_;
  std::array<Track, kMaxTracks> slots_{};
  std::array<Pair, kMaxTracks * kMaxMeasurements> pairs_{};
  std::array<TrackedNotch<Scalar>, kMaxMeasurements> assoc_{};
  std::size_t assoc_count_ = 0;
  TrackerFrameSummary summary_;
  std::uint32_t next_id_ = 1;
  double last_time_ = 0.0;
  bool has_time_ = false;
};

STACKPICK_DOUBLE_ALIAS(NotchTracker);

}  // namespace stackpick
