/**
 * @file
 * @brief Conveyor velocity from notch tracks alone: a robust windowed least-squares fit
 * over all tracks jointly (one shared velocity, one offset per track), its uncertainty,
 * convergence, and the prediction of any notch's position at a future time (thesis
 * chapter 5, steps 4–7; section 6.2.2). The thesis's own method, velocity from
 * consecutive-frame differences, is the baseline in consecutive_frame_velocity.hpp.
 *
 * Why not the thesis's method: a difference of two positions 33 ms apart has the
 * velocity noise √2·σ/Δt (≈ 0.013 m/s for σ = 0.3 mm, as large as the belt speed), and
 * averaging N such differences over a window telescopes to (p_last − p_first)/T: only
 * the two end frames count. A least-squares line through every sample of the window
 * uses all of them; its noise is σ·√12/(√N·T) per track, ≈ √N/2.5 times lower.
 *
 * Eigen and the standard library only.
 * Storage is allocated once in the constructor; update() never allocates or throws.
 *
 * One header a little above the usual size: the fit, its robust reweighting and the
 * prediction share the windowed sample store; the types are in conveyor_types.hpp.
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

#include "stackpick/core/error.hpp"
#include "stackpick/core/scalar.hpp"
#include "stackpick/geometry/types.hpp"
#include "stackpick/tracking/conveyor_types.hpp"
#include "stackpick/tracking/notch_tracker.hpp"

namespace stackpick {

/**
 * @brief Tracks notches and estimates the conveyor velocity from them.
 *
 * Model: every confirmed track i is a point moving with the one belt velocity v,
 * p_i(t) = a_i + v·t, measured with per-axis noise σ. Over the last `window` seconds of
 * samples (all tracks, including ones that left the view but are still in the window),
 * v and the a_i are the weighted least-squares solution, per axis in closed form
 * (v = Σᵢ Σₖ wₖ(tₖ − t̄ᵢ)(pₖ − p̄ᵢ) / Σᵢ Σₖ wₖ(tₖ − t̄ᵢ)²). Robustness:
 * - samples whose normalised residual exceeds outlier_threshold robust σ (1.4826·MAD)
 *   are dropped on that axis and the fit repeated (false associations, glitches);
 * - a track whose own slope disagrees with v by more than track_threshold σ is excluded
 *   (static clutter that got confirmed, the arm, a notch sliding on the belt);
 * - a speed change (the recent residuals all on one side) cuts the window back to the
 *   last change_window seconds, so a belt that starts or stops is followed within ~0.3 s.
 * var(v) = scale²/Σ wₖ(tₖ − t̄ᵢ)², scale² blending the sigmas with the residuals
 * (prior_dof). Time stamps are referred to the newest frame before they are narrowed to
 * Scalar, and positions to each track's first sample, so float keeps its precision.
 *
 * The velocity fed back to the tracker makes the gate follow the belt across dropped
 * frames and long occlusions.
 *
 * Capacity: NotchTracker::kMaxTracks live tracks, kMaxHistories histories (live plus
 * recently deleted) of kHistoryCapacity samples each.
 *
 * @note Real-time: update() never allocates or throws; a rejected frame (see
 * TrackingStatus) changes nothing. Cost grows with the samples in the window (~6 tracks
 * × 150 frames at the defaults): a few tens of microseconds per frame.
 */
template <typename Scalar_>
class ConveyorEstimator {
 public:
  using Scalar = Scalar_;
  using Vector3Type = Vector3<Scalar>;
  using Params = ConveyorEstimatorParams<Scalar>;
  using Frame = NotchFrame<Scalar>;
  using Tracker = NotchTracker<Scalar>;
  using Estimate = ConveyorFitResult<Scalar>;
  using Prediction = NotchPrediction<Scalar>;

  static constexpr std::size_t kMaxHistories = 2 * Tracker::kMaxTracks;  ///< live + recently deleted tracks
  static constexpr std::size_t kHistoryCapacity = 256;                   ///< samples kept per track

  /// @throws InvalidArgument for invalid @p params (see validate()).
  explicit ConveyorEstimator(const Params& params = Params())
      : params_(checked(params)),
        tracker_(params_.tracker),
        samples_(kMaxHistories * kHistoryCapacity),
        scratch_(3 * kMaxHistories * kHistoryCapacity),
        median_(kMaxHistories * kHistoryCapacity) {}

  /**
   * @brief Processes one detector frame: association, then the velocity fit.
   * @return TrackingStatus::Ok, or why the frame was rejected (nothing changed)
   */
  TrackingStatus update(const Frame& frame) noexcept {
    Vector3Type v_pred = Vector3Type::Zero();
    Scalar u = params_.tracker.max_speed;
    if (estimate_) {
      v_pred = estimate_->velocity.velocity;
      const Scalar sd = std::sqrt(estimate_->velocity.covariance.diagonal().maxCoeff());
      u = std::min(params_.tracker.max_speed, Scalar(4) * sd + params_.gate_speed_margin);
    }
    const TrackingStatus status = tracker_.update(frame, v_pred, u);
    if (status != TrackingStatus::Ok) return status;
    const double t = frame.timestamp;
    t_now_ = t;
    record(t);
    if (!epoch_started_ && tracker_.association_count() > 0) {
      epoch_started_ = true;
      epoch_start_ = t;
      convergence_time_.reset();
    }
    bool change = false;
    if (fit(t) && detect_change(t)) {
      change = true;
      const double keep_from = t - params_.change_window;
      for (History& h : hist_) {
        if (h.id == 0) continue;
        while (h.size > 0 && sample(h, 0).t < keep_from) pop_front(h);
        for (std::size_t k = 0; k < h.size; ++k) sample(h, k).inlier = kAllAxes;
        h.in_fit = true;
        if (h.size == 0 && !h.alive) h = History();
      }
      epoch_start_ = keep_from;
      convergence_time_.reset();
      fit(t);
    }
    publish(t, change);
    return TrackingStatus::Ok;
  }

  /// The current estimate, or nullopt before a confirmed track spans two frames.
  const std::optional<Estimate>& estimate() const noexcept { return estimate_; }

  /**
   * @brief Predicts where notch @p track_id will be (or was) at @p time.
   *
   * v is the in-plane velocity (ConveyorVelocity::velocity): a notch on the belt does not
   * move along the belt normal. For a track in the fit: p̄ᵢ + v·(time − t̄ᵢ) with per-axis
   * variance scale²/Σwᵢ + bias² + (time − t̄ᵢ)²·var(v) (the offset at the track's weighted
   * mean time and v are uncorrelated; bias = params().position_bias, which more samples do
   * not reduce). Otherwise (tentative, excluded from the fit as not moving with the belt,
   * or left the view): the same line through the median of the track's own samples
   * moved with v, pₖ − v·(tₖ − t̄), with variance (1.2533·s)²/n + bias² + (time − t̄)²·var(v),
   * s the larger of the samples' σ and their robust spread. The median, not the last
   * sample: a track is excluded precisely when a run of its samples is off (a detector
   * glitch while the notch crosses part of the image), and its last sample may be one.
   * Assumes the belt keeps its speed.
   * @param[in] track_id a live track's ID, or a deleted one still in the window
   * @param[in] time     any time (s), on the clock of the frame timestamps
   * @return nullopt when the ID is unknown or no velocity estimate exists yet
   */
  std::optional<Prediction> predict(std::uint32_t track_id, double time) const noexcept {
    if (!estimate_ || track_id == 0 || !std::isfinite(time)) return std::nullopt;
    const ConveyorVelocity<Scalar>& ve = estimate_->velocity;
    const Vector3Type var_v = ve.covariance.diagonal();
    const Array3 bias2 = params_.position_bias.array().square();
    Prediction p;
    p.track_id = track_id;
    p.time = time;
    for (const History& h : hist_) {
      if (h.id != track_id || !h.in_fit || !h.fitted || !(h.W.array() > Scalar(0)).all()) continue;
      for (int a = 0; a < 3; ++a) {
        const Scalar dt = Scalar(time - t_fit_) - h.tm[a];
        p.position[a] = h.ref[a] + h.pm[a] + ve.velocity[a] * dt;
        p.sigma[a] = std::sqrt(scale2_[a] / h.W[a] + bias2[a] + dt * dt * var_v[a]);
      }
      p.from_fit = true;
      return p;
    }
    const History* h = find_history(track_id);
    if (h == nullptr || h->size == 0) return std::nullopt;
    const std::size_t n = h->size;
    double t_mean = 0.0;
    for (std::size_t k = 0; k < n; ++k) t_mean += sample(*h, k).t - sample(*h, 0).t;
    t_mean = sample(*h, 0).t + t_mean / double(n);
    std::array<Scalar, kHistoryCapacity> off;
    const Scalar dt = Scalar(time - t_mean);
    for (int a = 0; a < 3; ++a) {
      Scalar sigma2 = Scalar(0);
      for (std::size_t k = 0; k < n; ++k) {
        const Sample& s = sample(*h, k);
        off[k] = s.p[a] - h->ref[a] - ve.velocity[a] * Scalar(s.t - t_mean);
        sigma2 += Scalar(1) / s.w[a];
      }
      const Scalar med = detail::median_in_place(off.data(), n);
      for (std::size_t k = 0; k < n; ++k) off[k] = std::abs(off[k] - med);
      const Scalar spread = n >= 3 ? Scalar(1.4826) * detail::median_in_place(off.data(), n) : Scalar(0);
      const Scalar s_a = std::max(std::sqrt(sigma2 / Scalar(n)), spread);
      p.position[a] = h->ref[a] + med + ve.velocity[a] * dt;
      p.sigma[a] =
          std::sqrt(detail::square(Scalar(1.2533) * s_a) / Scalar(n) + bias2[a] + dt * dt * var_v[a]);
    }
    p.from_fit = false;
    return p;
  }

  /// The tracker (tracks, IDs, the last frame's associations).
  const Tracker& tracker() const noexcept { return tracker_; }
  const Params& params() const noexcept { return params_; }

  /// Forgets all tracks, samples and the estimate (e.g. after the belt was re-loaded).
  void reset() noexcept {
    tracker_.reset();
    for (History& h : hist_) h = History();
    estimate_.reset();
    epoch_started_ = false;
    convergence_time_.reset();
  }

 private:
  static constexpr std::uint8_t kAllAxes = 7;
  using Array3 = Eigen::Array<Scalar, 3, 1>;

  struct Sample {
    double t = 0.0;
    Vector3Type p = Vector3Type::Zero();
    Vector3Type w = Vector3Type::Zero();  // 1/σ² per axis
    std::uint8_t inlier = kAllAxes;       // bit a: inlier on axis a
  };
  struct History {
    std::uint32_t id = 0;  // 0: free
    bool alive = false, confirmed = false, in_fit = false, fitted = false;
    std::size_t head = 0, size = 0;
    std::size_t base = 0;  // offset of this history's ring in samples_
    Vector3Type ref = Vector3Type::Zero();
    Array3 W = Array3::Zero(), tm = Array3::Zero(), pm = Array3::Zero();
    Array3 stt = Array3::Zero(), stp = Array3::Zero();
  };

  static const Params& checked(const Params& p) {
    validate(p);
    return p;
  }

  Sample& sample(History& h, std::size_t k) noexcept {
    return samples_[h.base + (h.head + k) % kHistoryCapacity];
  }
  const Sample& sample(const History& h, std::size_t k) const noexcept {
    return samples_[h.base + (h.head + k) % kHistoryCapacity];
  }
  void pop_front(History& h) noexcept {
    h.head = (h.head + 1) % kHistoryCapacity;
    --h.size;
  }
  const History* find_history(std::uint32_t id) const noexcept {
    for (const History& h : hist_)
      if (h.id == id) return &h;
    return nullptr;
  }

  // Appends the frame's associations to the track histories; retires and prunes.
  void record(double t) noexcept {
    for (std::size_t i = 0; i < tracker_.association_count(); ++i) {
      const TrackedNotch<Scalar>& a = tracker_.associations()[i];
      History* h = nullptr;
      for (History& c : hist_)
        if (c.id == a.track_id) h = &c;
      if (h == nullptr) h = allocate(a.track_id);
      if (h == nullptr) continue;
      if (h->size == kHistoryCapacity) pop_front(*h);
      if (h->size == 0) h->ref = a.measurement.world;
      Sample& s = sample(*h, h->size++);
      s.t = t;
      s.p = a.measurement.world;
      s.w = a.measurement.sigma.array().square().inverse().matrix();
      s.inlier = kAllAxes;
      if (a.confirmed && !h->confirmed) {
        h->confirmed = true;
        h->in_fit = true;
      }
    }
    const double oldest = t - params_.window;
    for (std::size_t k = 0; k < kMaxHistories; ++k) {
      History& h = hist_[k];
      if (h.id == 0) continue;
      if (h.alive && tracker_.find(h.id) == nullptr) h.alive = false;
      while (h.size > 0 && sample(h, 0).t < oldest) pop_front(h);
      if (!h.alive && (!h.confirmed || h.size == 0)) h = History();
    }
  }

  History* allocate(std::uint32_t id) noexcept {
    std::size_t pick = kMaxHistories;
    double pick_t = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < kMaxHistories; ++k) {
      const History& h = hist_[k];
      if (h.id == 0) {
        pick = k;
        break;
      }
      // Full: reuse the retired history whose newest sample is oldest.
      if (!h.alive && h.size > 0 && sample(h, h.size - 1).t < pick_t) {
        pick = k;
        pick_t = sample(h, h.size - 1).t;
      }
    }
    if (pick == kMaxHistories) return nullptr;
    History& h = hist_[pick];
    h = History();
    h.id = id;
    h.alive = true;
    h.base = pick * kHistoryCapacity;
    return &h;
  }

  // Per-history weighted sums over the inlier samples, referred to time t.
  void accumulate(History& h, double t) const noexcept {
    Array3 W = Array3::Zero(), Wt = Array3::Zero(), Wp = Array3::Zero(), Wtt = Array3::Zero(),
           Wtp = Array3::Zero();
    for (std::size_t k = 0; k < h.size; ++k) {
      const Sample& s = sample(h, k);
      const Scalar tr = Scalar(s.t - t);
      Array3 w = s.w.array();
      for (int a = 0; a < 3; ++a)
        if (!((s.inlier >> a) & 1u)) w[a] = Scalar(0);
      const Array3 d = (s.p - h.ref).array();
      W += w;
      Wt += w * tr;
      Wp += w * d;
      Wtt += w * (tr * tr);
      Wtp += w * tr * d;
    }
    h.W = W;
    for (int a = 0; a < 3; ++a) {
      if (W[a] > Scalar(0)) {
        h.tm[a] = Wt[a] / W[a];
        h.pm[a] = Wp[a] / W[a];
        h.stt[a] = std::max(Scalar(0), Wtt[a] - Wt[a] * h.tm[a]);
        h.stp[a] = Wtp[a] - Wt[a] * h.pm[a];
      } else {
        h.tm[a] = h.pm[a] = h.stt[a] = h.stp[a] = Scalar(0);
      }
    }
    h.fitted = true;
  }

  Array3 residual(const History& h, const Sample& s, double t) const noexcept {
    const Scalar tr = Scalar(s.t - t);
    const Array3 d = (s.p - h.ref).array();
    return (d - h.pm - v_ * (tr - h.tm)) * s.w.array().sqrt();
  }

  // Robust joint fit over the confirmed tracks. Returns false when v is undetermined.
  bool fit(double t) noexcept {
    t_fit_ = t;
    fit_ok_ = false;
    for (History& h : hist_) h.fitted = false;
    for (int iter = 0;; ++iter) {
      iterations_ = iter + 1;
      Array3 Stt = Array3::Zero(), Stp = Array3::Zero();
      std::size_t in_fit = 0;
      for (History& h : hist_) {
        if (h.id == 0 || !h.confirmed || h.size == 0) continue;
        accumulate(h, t);
        if (!h.in_fit) continue;
        Stt += h.stt;
        Stp += h.stp;
        ++in_fit;
      }
      // Re-admit everything if the exclusions left nothing to fit.
      if (in_fit == 0 || !(Stt > Scalar(0)).all()) {
        bool readmitted = false;
        for (History& h : hist_)
          if (h.id != 0 && h.confirmed && h.size > 0 && !h.in_fit) h.in_fit = readmitted = true;
        if (readmitted && iter < params_.max_iterations) continue;
        return false;
      }
      v_ = Stp / Stt;
      stt_ = Stt;
      fit_ok_ = true;
      if (iter >= params_.max_iterations) break;
      // Robust residual scale per axis (MAD of the normalised residuals), one residual pass.
      const std::size_t cap = kMaxHistories * kHistoryCapacity;
      std::size_t n = 0;
      for (const History& h : hist_) {
        if (h.id == 0 || !h.confirmed || !h.in_fit) continue;
        for (std::size_t k = 0; k < h.size; ++k, ++n) {
          const Array3 r = residual(h, sample(h, k), t).abs();
          for (int a = 0; a < 3; ++a) scratch_[static_cast<std::size_t>(a) * cap + n] = r[a];
        }
      }
      if (n == 0) break;
      Array3 scale;
      for (int a = 0; a < 3; ++a) {
        const auto first = scratch_.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(a) * cap);
        std::copy(first, first + static_cast<std::ptrdiff_t>(n), median_.begin());
        const auto mid = median_.begin() + static_cast<std::ptrdiff_t>(n / 2);
        std::nth_element(median_.begin(), mid, median_.begin() + static_cast<std::ptrdiff_t>(n));
        scale[a] = std::max(Scalar(1.4826) * *mid, Scalar(1e-3));
      }
      robust_scale_ = scale;
      bool changed = false;
      const Array3 limit = params_.outlier_threshold * scale;
      n = 0;
      for (History& h : hist_) {
        if (h.id == 0 || !h.confirmed || !h.in_fit) continue;
        for (std::size_t k = 0; k < h.size; ++k, ++n) {
          Sample& s = sample(h, k);
          std::uint8_t mask = 0;
          for (int a = 0; a < 3; ++a)
            if (scratch_[static_cast<std::size_t>(a) * cap + n] <= limit[a])
              mask = static_cast<std::uint8_t>(mask | (1u << a));
          changed = changed || mask != s.inlier;
          s.inlier = mask;
        }
      }
      // Track consistency: exclude the worst disagreeing track, re-admit agreeing ones. On
      // purely statistical σ, deliberately: a genuine notch whose detections carry a
      // position-dependent bias is then excluded too, which measured better than keeping
      // it (docs/tracking.md, "Measured on simulator sequences"); predict() copes with it.
      History* worst = nullptr;
      Scalar worst_z = params_.track_threshold;
      for (History& h : hist_) {
        if (h.id == 0 || !h.confirmed || h.size < 3) continue;
        Scalar z = Scalar(0);
        for (int a = 0; a < 3; ++a)
          if (h.stt[a] > Scalar(0))
            z = std::max(z, std::abs(h.stp[a] / h.stt[a] - v_[a]) * std::sqrt(h.stt[a]) / scale[a]);
        if (!h.in_fit && z <= params_.track_threshold) {
          h.in_fit = true;
          changed = true;
        } else if (h.in_fit && in_fit >= 2 && z > worst_z) {
          worst = &h;
          worst_z = z;
        }
      }
      if (worst != nullptr) {
        worst->in_fit = false;
        changed = true;
      }
      if (!changed) break;
    }
    return fit_ok_;
  }

  // True when the recent samples' residuals sit on one side of the fitted line.
  bool detect_change(double t) const noexcept {
    const double from = t - params_.change_window;
    Array3 sum = Array3::Zero();
    std::size_t n = 0;
    const Scalar clip = params_.outlier_threshold;
    for (const History& h : hist_) {
      if (h.id == 0 || !h.confirmed || !h.in_fit) continue;
      for (std::size_t k = h.size; k-- > 0;) {
        const Sample& s = sample(h, k);
        if (s.t < from) break;
        sum += residual(h, s, t).max(-clip).min(clip);
        ++n;
      }
    }
    if (n < 10) return false;
    const Array3 z = sum.abs() / std::sqrt(Scalar(n));
    return (z > params_.change_threshold).any();
  }

  void publish(double t, bool change) noexcept {
    if (!fit_ok_) {
      // No data left (empty belt for a whole window): the next notches start afresh.
      estimate_.reset();
      epoch_started_ = false;
      convergence_time_.reset();
      return;
    }
    Estimate e;
    Array3 chi2 = Array3::Zero(), dof = Array3::Zero();
    double oldest = t;
    for (const History& h : hist_) {
      if (h.id == 0 || !h.confirmed || h.size == 0) continue;
      if (!h.in_fit) {
        ++e.rejected_tracks;
        continue;
      }
      ++e.tracks;
      oldest = std::min(oldest, sample(h, 0).t);
      for (std::size_t k = 0; k < h.size; ++k) {
        const Sample& s = sample(h, k);
        const Array3 r = residual(h, s, t);
        for (int a = 0; a < 3; ++a)
          if ((s.inlier >> a) & 1u) {
            chi2[a] += r[a] * r[a];
            dof[a] += Scalar(1);
          }
        e.samples += 1;
        e.outliers += s.inlier == kAllAxes ? 0u : 1u;
      }
      for (int a = 0; a < 3; ++a)
        if (h.W[a] > Scalar(0)) dof[a] -= Scalar(1);  // the track's offset
    }
    dof -= Scalar(1);  // the shared velocity
    dof = dof.max(Scalar(0));
    scale2_ = (chi2 + params_.prior_dof) / (dof + params_.prior_dof).max(Scalar(1));
    ConveyorVelocity<Scalar>& ve = e.velocity;
    ve.timestamp = t;
    ve.span = t - oldest;
    const Matrix3<Scalar> cov = (scale2_ / stt_).matrix().asDiagonal();
    detail::finish_velocity(ve, Vector3Type(v_.matrix()), cov, params_.belt_direction, params_.belt_normal,
                            params_.moving_threshold);
    const Scalar tol =
        std::max(params_.converged_speed_std, params_.converged_relative_std * std::abs(ve.speed));
    e.converged = ve.span >= params_.min_span && ve.speed_std <= tol;
    if (e.converged && !convergence_time_) convergence_time_ = t - epoch_start_;
    e.convergence_time = convergence_time_;
    e.epoch_start = epoch_start_;
    e.speed_change = change;
    e.iterations = iterations_;
    estimate_ = e;
  }

  Params params_;
  Tracker tracker_;
  std::array<History, kMaxHistories> hist_{};
  std::vector<Sample> samples_;  // kMaxHistories rings of kHistoryCapacity, allocated once
  std::vector<Scalar> scratch_;  // |normalised residuals| per axis, allocated once
  std::vector<Scalar> median_;   // nth_element workspace, allocated once
  std::optional<Estimate> estimate_;
  std::optional<double> convergence_time_;
  Array3 v_ = Array3::Zero(), stt_ = Array3::Zero(), scale2_ = Array3::Ones(), robust_scale_ = Array3::Ones();
  double t_now_ = 0.0, t_fit_ = 0.0, epoch_start_ = 0.0;
  int iterations_ = 0;
  bool fit_ok_ = false, epoch_started_ = false;
};

STACKPICK_DOUBLE_ALIAS(ConveyorEstimator);
}  // namespace stackpick
