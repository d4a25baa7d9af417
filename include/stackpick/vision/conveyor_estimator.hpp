/**
 * @file
 * @brief Conveyor velocity from notch tracks alone: a robust windowed least-squares fit
 * over all tracks jointly (one shared velocity, one offset per track), its uncertainty,
 * convergence, and the prediction of any notch's position at a future time (thesis
 * chapter 5, steps 4–7; section 6.2.2). Also the thesis's own method, velocity from
 * consecutive-frame differences, kept as the baseline it is measured against.
 *
 * Why not the thesis's method: a difference of two positions 33 ms apart has the
 * velocity noise √2·σ/Δt (≈ 0.013 m/s for σ = 0.3 mm, as large as the belt speed), and
 * averaging N such differences over a window telescopes to (p_last − p_first)/T: only
 * the two end frames count. A least-squares line through every sample of the window
 * uses all of them; its noise is σ·√12/(√N·T) per track, ≈ √N/2.5 times lower.
 *
 * Eigen and the standard library only (no OpenCV), although it lives under vision/.
 * Storage is allocated once in the constructor; update() never allocates or throws.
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
#include "stackpick/pick/types.hpp"
#include "stackpick/vision/notch_tracker.hpp"

namespace stackpick {

/**
 * @brief A belt velocity with its uncertainty (world frame W).
 *
 * The belt moves in its own plane (docs/cell-model.md: the plane z = 0, normal
 * belt_normal = +z_W), so the reported @ref velocity is the fitted velocity's in-plane
 * component and @ref covariance its in-plane block; @ref moving, @ref speed,
 * @ref speed_std, @ref direction and the estimator's convergence use only these. The
 * fitted component along the normal is kept in @ref normal_velocity for diagnostics: a
 * notch on the belt does not move along the normal, and the detector's height error is
 * common to all notches of a frame (one stack-top plane per frame), so that component is
 * correlated across tracks and its σ understated (docs/tracking.md).
 *
 * @note Both estimators fit the axes of W independently (per-axis measurement sigmas);
 * with the default normal the covariance is diag(σx², σy², 0), with a tilted normal it is
 * the in-plane projection P·diag·P (P = I − n·nᵀ) and not diagonal.
 */
template <typename Scalar_>
struct ConveyorVelocity {
  using Scalar = Scalar_;
  /// m/s, in W: the in-plane belt velocity (normal component removed), P·v_fit
  Vector3<Scalar> velocity = Vector3<Scalar>::Zero();
  /// (m/s)², covariance of the velocity above: the fit covariance's in-plane block, P·Σ·P (rank 2)
  Matrix3<Scalar> covariance = Matrix3<Scalar>::Zero();
  /// Fitted velocity along the belt normal, n·v_fit (m/s): diagnostics only, not part of
  /// @ref velocity (its σ from the fit is too small, see the struct's description).
  Scalar normal_velocity = Scalar(0);
  Scalar normal_velocity_std = Scalar(0);  ///< 1σ of @ref normal_velocity as fitted (m/s)
  /// Unit direction the speed is measured along: velocity/|velocity| while moving,
  /// the configured belt direction (default +y_W) while not.
  Vector3<Scalar> direction = Vector3<Scalar>::UnitY();
  /// Speed along @ref direction (m/s): |velocity| while moving; near a stop it is the
  /// signed component along the belt direction, so a stopped belt reads 0 ± speed_std.
  Scalar speed = Scalar(0);
  Scalar speed_std = Scalar(0);  ///< 1σ of @ref speed (m/s)
  /// The in-plane velocity differs from zero significantly (Mahalanobis test on the 2-D
  /// in-plane velocity and covariance, moving_threshold σ).
  bool moving = false;
  double timestamp = 0.0;  ///< time of the last frame used (s)
  double span = 0.0;       ///< time covered by the data used (s)
};
using ConveyorVelocityd = ConveyorVelocity<double>;  ///< double precision
using ConveyorVelocityf = ConveyorVelocity<float>;   ///< single precision

/**
 * @brief The estimator's result: the velocity plus convergence and fit bookkeeping.
 */
template <typename Scalar_>
struct ConveyorFitResult {
  using Scalar = Scalar_;
  ConveyorVelocity<Scalar> velocity;   ///< the estimate
  /// speed_std ≤ max(converged_speed_std, converged_relative_std·|speed|) and the data
  /// span at least min_span: the current state, re-evaluated every frame.
  bool converged = false;
  /// Seconds from the start of the estimate (first frame with notches, or the last
  /// detected speed change, or reset()) to the first frame that was converged.
  std::optional<double> convergence_time;
  double epoch_start = 0.0;          ///< start of the current estimate (s)
  bool speed_change = false;         ///< a speed change was detected in this frame
  std::size_t tracks = 0;            ///< tracks in the fit
  std::size_t rejected_tracks = 0;   ///< confirmed tracks excluded as not moving with the belt
  std::size_t samples = 0;           ///< samples in the fit (per track, per frame)
  std::size_t outliers = 0;          ///< of these, rejected on at least one axis
  int iterations = 0;                ///< robust-fit rounds run in this frame
};
using ConveyorFitResultd = ConveyorFitResult<double>;  ///< double precision
using ConveyorFitResultf = ConveyorFitResult<float>;   ///< single precision

/**
 * @brief A notch's predicted position at some time, with its uncertainty.
 */
template <typename Scalar_>
struct NotchPrediction {
  using Scalar = Scalar_;
  std::uint32_t track_id = 0;                          ///< the track
  double time = 0.0;                                   ///< the time predicted for (s)
  Vector3<Scalar> position = Vector3<Scalar>::Zero();  ///< m, in W
  Vector3<Scalar> sigma = Vector3<Scalar>::Zero();     ///< per-axis 1σ (m)
  bool from_fit = false;  ///< from the track's fitted line (else its last measurement)
};
using NotchPredictiond = NotchPrediction<double>;  ///< double precision
using NotchPredictionf = NotchPrediction<float>;   ///< single precision

/**
 * @brief Parameters of ConveyorEstimator. The thesis gives none (it measured the belt by
 * hand, section 6.2.2); the defaults follow from the reference cell's noise and the
 * servo's needs and are explained in docs/tracking.md.
 */
template <typename Scalar_>
struct ConveyorEstimatorParams {
  using Scalar = Scalar_;
  NotchTrackerParams<Scalar> tracker;  ///< association, confirmation, deletion
  /// Length of the fit window (s). Longer is more accurate on a steady belt; a speed
  /// change is detected and cuts the window (change_window). The window is also capped
  /// at kHistoryCapacity samples per track (8.5 s at 30 fps, 2.8 s at 90 fps).
  double window = 5.0;
  /// A sample is an outlier on an axis when its normalised residual exceeds this many
  /// robust (MAD) standard deviations.
  Scalar outlier_threshold = Scalar(4);
  /// Reweighting rounds of the robust fit per frame.
  int max_iterations = 5;
  /// A confirmed track whose own slope differs from the shared velocity by more than
  /// this many of its standard deviations is excluded (clutter, an object not on the belt).
  Scalar track_threshold = Scalar(5);
  /// Recent time span (s) tested for a speed change, and kept when one is detected.
  double change_window = 0.3;
  /// A speed change is declared when the mean clipped normalised residual of the recent
  /// samples is this many of its standard deviations away from 0.
  Scalar change_threshold = Scalar(6);
  /// Weight (in degrees of freedom) of the measurements' own sigmas in the residual
  /// scale: scale² = (χ² + prior_dof)/(dof + prior_dof). Small windows lean on the
  /// sigmas, long ones on the residuals (which absorb timestamp jitter, mis-set sigmas).
  Scalar prior_dof = Scalar(10);
  /// Absolute convergence bound of speed_std (m/s): 0.05 mm/s, i.e. 0.1 mm of drift
  /// over the 2 s the gripper needs to close (thesis section 5, step 11).
  Scalar converged_speed_std = Scalar(5e-5);
  /// Relative convergence bound of speed_std (fraction of the speed).
  Scalar converged_relative_std = Scalar(0.0025);
  /// Minimum data span (s) before the estimate can count as converged.
  double min_span = 0.2;
  /// Moving when vᵀΣ⁻¹v of the in-plane velocity (2 dof) exceeds moving_threshold² (5σ:
  /// a stopped belt is called moving about once in 10⁵ frames).
  Scalar moving_threshold = Scalar(5);
  /// Belt direction in W for the speed while the belt is not moving (cell-model: +y_W);
  /// its component in the belt plane is used. Must not be parallel to belt_normal.
  Vector3<Scalar> belt_direction = Vector3<Scalar>::UnitY();
  /// Normal of the belt plane in W (normalised on use; cell-model: the belt is the plane
  /// z = 0, so +z_W). The velocity is constrained to the plane: its normal component is
  /// reported apart (ConveyorVelocity::normal_velocity) and used nowhere else.
  Vector3<Scalar> belt_normal = Vector3<Scalar>::UnitZ();
  /// Added to 4·σ_v when widening the tracker's gate with the estimated velocity (m/s):
  /// room for the belt to speed up between frames.
  Scalar gate_speed_margin = Scalar(0.005);
  /// Per-axis 1σ (m, W axes) of the detector's slowly varying, position-dependent
  /// localisation error: the part that does not average out over frames (a notch keeps
  /// much the same error while it crosses a few pixels). Defaults: the hardware
  /// detector's accuracy bars (docs/detection.md): 0.5 mm across the belt, 0.3 mm mean
  /// along it, 1 mm in height. A predicted position (predict()) is never reported more
  /// certain than this, however many samples its track has. Zero: the white-noise model.
  Vector3<Scalar> position_bias = Vector3<Scalar>(Scalar(0.0005), Scalar(0.0003), Scalar(0.001));
};
using ConveyorEstimatorParamsd = ConveyorEstimatorParams<double>;  ///< double precision
using ConveyorEstimatorParamsf = ConveyorEstimatorParams<float>;   ///< single precision

namespace detail {

/// Checks belt_normal (finite, non-zero) and belt_direction (finite, non-zero, not
/// parallel to the normal, so it has a direction in the belt plane).
template <typename Scalar>
void validate_belt_frame(const Vector3<Scalar>& belt_direction, const Vector3<Scalar>& belt_normal) {
  STACKPICK_CHECK(detail::all_finite(belt_direction) && belt_direction.norm() > Scalar(1e-6),
                  "params.belt_direction", "must be finite and non-zero");
  STACKPICK_CHECK(detail::all_finite(belt_normal) && belt_normal.norm() > Scalar(1e-6), "params.belt_normal",
                  "must be finite and non-zero");
  const Vector3<Scalar> d = belt_direction.normalized(), n = belt_normal.normalized();
  STACKPICK_CHECK((d - n * n.dot(d)).norm() > Scalar(1e-3), "params.belt_direction",
                  "must not be parallel to params.belt_normal");
}

}  // namespace detail

/**
 * @brief Checks estimator parameters (and the tracker's).
 * @throws InvalidArgument naming the offending member ("params.window", ...).
 */
template <typename Scalar>
void validate(const ConveyorEstimatorParams<Scalar>& p) {
  validate(p.tracker);
  STACKPICK_CHECK(std::isfinite(p.window) && p.window > 0.0, "params.window", "must be finite and > 0");
  STACKPICK_CHECK(std::isfinite(p.outlier_threshold) && p.outlier_threshold > Scalar(1), "params.outlier_threshold",
                  "must be finite and > 1");
  STACKPICK_CHECK(p.max_iterations >= 1, "params.max_iterations", "must be >= 1");
  STACKPICK_CHECK(std::isfinite(p.track_threshold) && p.track_threshold > Scalar(0), "params.track_threshold",
                  "must be finite and > 0");
  STACKPICK_CHECK(std::isfinite(p.change_window) && p.change_window > 0.0 && p.change_window < p.window,
                  "params.change_window", "must be finite, > 0 and < window");
  STACKPICK_CHECK(std::isfinite(p.change_threshold) && p.change_threshold > Scalar(0), "params.change_threshold",
                  "must be finite and > 0");
  STACKPICK_CHECK(std::isfinite(p.prior_dof) && p.prior_dof >= Scalar(0), "params.prior_dof",
                  "must be finite and >= 0");
  STACKPICK_CHECK(std::isfinite(p.converged_speed_std) && p.converged_speed_std > Scalar(0),
                  "params.converged_speed_std", "must be finite and > 0");
  STACKPICK_CHECK(std::isfinite(p.converged_relative_std) && p.converged_relative_std >= Scalar(0),
                  "params.converged_relative_std", "must be finite and >= 0");
  STACKPICK_CHECK(std::isfinite(p.min_span) && p.min_span >= 0.0, "params.min_span", "must be finite and >= 0");
  STACKPICK_CHECK(std::isfinite(p.moving_threshold) && p.moving_threshold > Scalar(0), "params.moving_threshold",
                  "must be finite and > 0");
  detail::validate_belt_frame(p.belt_direction, p.belt_normal);
  STACKPICK_CHECK(std::isfinite(p.gate_speed_margin) && p.gate_speed_margin >= Scalar(0),
                  "params.gate_speed_margin", "must be finite and >= 0");
  STACKPICK_CHECK(detail::all_finite(p.position_bias) && (p.position_bias.array() >= Scalar(0)).all(),
                  "params.position_bias", "must be finite and >= 0 on every axis");
}

namespace detail {

/// Fills @p out from the fitted 3-D velocity @p v and its covariance @p cov: the in-plane
/// velocity and covariance (normal component removed), the normal component apart, and
/// direction, speed, speed_std and moving from the in-plane part only. Expects the
/// normal/direction pair validated by validate_belt_frame().
template <typename Scalar>
void finish_velocity(ConveyorVelocity<Scalar>& out, const Vector3<Scalar>& v, const Matrix3<Scalar>& cov,
                     const Vector3<Scalar>& belt_direction, const Vector3<Scalar>& belt_normal,
                     Scalar moving_threshold) noexcept {
  using V3 = Vector3<Scalar>;
  const V3 n = belt_normal.normalized();
  // Orthonormal in-plane basis: e1 along the belt direction, e2 across it.
  const V3 d = belt_direction.normalized();
  const V3 e1 = (d - n * n.dot(d)).normalized();
  const V3 e2 = n.cross(e1);
  const Scalar x = e1.dot(v), y = e2.dot(v);
  const V3 ce1 = cov * e1, ce2 = cov * e2;
  const Scalar tiny = std::numeric_limits<Scalar>::min();
  const Scalar c11 = std::max(e1.dot(ce1), tiny), c22 = std::max(e2.dot(ce2), tiny), c12 = e1.dot(ce2);
  out.velocity = e1 * x + e2 * y;
  const Matrix3<Scalar> cov_b = e1 * e1.transpose() * c11 + e2 * e2.transpose() * c22 +
                                (e1 * e2.transpose() + e2 * e1.transpose()) * c12;
  out.covariance = cov_b;
  out.normal_velocity = n.dot(v);
  out.normal_velocity_std = std::sqrt(std::max(Scalar(0), n.dot(cov * n)));
  // Mahalanobis distance² of the 2-D in-plane velocity.
  const Scalar det = c11 * c22 - c12 * c12;
  const Scalar chi2 = det > Scalar(0) ? (c22 * x * x - Scalar(2) * c12 * x * y + c11 * y * y) / det
                                      : x * x / c11 + y * y / c22;
  const Scalar norm = out.velocity.norm();
  out.moving = chi2 > moving_threshold * moving_threshold && norm > Scalar(0);
  out.direction = out.moving ? V3(out.velocity / norm) : e1;
  out.speed = out.moving ? norm : x;
  out.speed_std = std::sqrt(std::max(Scalar(0), out.direction.dot(out.covariance * out.direction)));
}

/// Median of the first @p n values of @p v (reorders them); n ≥ 1. The mean of the two
/// middle values for even n, so two samples give their mean.
template <typename Scalar>
Scalar median_in_place(Scalar* v, std::size_t n) noexcept {
  const std::size_t mid = n / 2;
  std::nth_element(v, v + mid, v + n);
  const Scalar upper = v[mid];
  if (n % 2 == 1) return upper;
  return (*std::max_element(v, v + mid) + upper) / Scalar(2);
}

}  // namespace detail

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
      : params_(checked(params)), tracker_(params_.tracker),
        samples_(kMaxHistories * kHistoryCapacity), scratch_(3 * kMaxHistories * kHistoryCapacity),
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
      p.sigma[a] = std::sqrt(detail::square(Scalar(1.2533) * s_a) / Scalar(n) + bias2[a] + dt * dt * var_v[a]);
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

  Sample& sample(History& h, std::size_t k) noexcept { return samples_[h.base + (h.head + k) % kHistoryCapacity]; }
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
            if (scratch_[static_cast<std::size_t>(a) * cap + n] <= limit[a]) mask = static_cast<std::uint8_t>(mask | (1u << a));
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
    const Scalar tol = std::max(params_.converged_speed_std, params_.converged_relative_std * std::abs(ve.speed));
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
  std::vector<Sample> samples_;   // kMaxHistories rings of kHistoryCapacity, allocated once
  std::vector<Scalar> scratch_;   // |normalised residuals| per axis, allocated once
  std::vector<Scalar> median_;    // nth_element workspace, allocated once
  std::optional<Estimate> estimate_;
  std::optional<double> convergence_time_;
  Array3 v_ = Array3::Zero(), stt_ = Array3::Zero(), scale2_ = Array3::Ones(), robust_scale_ = Array3::Ones();
  double t_now_ = 0.0, t_fit_ = 0.0, epoch_start_ = 0.0;
  int iterations_ = 0;
  bool fit_ok_ = false, epoch_started_ = false;
};

using ConveyorEstimatord = ConveyorEstimator<double>;  ///< double-precision estimator
using ConveyorEstimatorf = ConveyorEstimator<float>;   ///< single-precision estimator

/**
 * @brief Parameters of the thesis's method (ConsecutiveFrameVelocity).
 */
template <typename Scalar_>
struct ConsecutiveFrameParams {
  using Scalar = Scalar_;
  /// Averaging window (s) of the per-frame velocities. The thesis gives no window
  /// (section 6.2.2 plots per-frame values); issue #8 quotes its error "over 1 s".
  double window = 1.0;
  Scalar moving_threshold = Scalar(5);                          ///< as ConveyorEstimatorParams
  Vector3<Scalar> belt_direction = Vector3<Scalar>::UnitY();    ///< as ConveyorEstimatorParams
  Vector3<Scalar> belt_normal = Vector3<Scalar>::UnitZ();       ///< as ConveyorEstimatorParams
};
using ConsecutiveFrameParamsd = ConsecutiveFrameParams<double>;  ///< double precision
using ConsecutiveFrameParamsf = ConsecutiveFrameParams<float>;   ///< single precision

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
    STACKPICK_CHECK(std::isfinite(params.window) && params.window > 0.0, "params.window", "must be finite and > 0");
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
      if (notches[i].confirmed) prev_[prev_count_++] = Prev{notches[i].track_id, notches[i].measurement.world};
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
    if (size_ > 0 && ring_[(head_ + size_ - 1) % kCapacity].t == t) last_ = ring_[(head_ + size_ - 1) % kCapacity].v;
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
    for (std::size_t k = size_ - n; k < size_; ++k) var += (ring_[(head_ + k) % kCapacity].v - mean).array().square().matrix();
    var /= Scalar(n - 1) * Scalar(n);
    ConveyorVelocity<Scalar> out;
    out.timestamp = t;
    out.span = t - first;
    const Matrix3<Scalar> cov = var.asDiagonal();
    detail::finish_velocity(out, mean, cov, params_.belt_direction, params_.belt_normal, params_.moving_threshold);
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

using ConsecutiveFrameVelocityd = ConsecutiveFrameVelocity<double>;  ///< double precision
using ConsecutiveFrameVelocityf = ConsecutiveFrameVelocity<float>;   ///< single precision

/**
 * @brief The velocity as the pick planner takes it (pick/types.hpp, plan_intercept()).
 * @note pick's velocity_std is isotropic; we give the largest per-axis σ of the in-plane
 * covariance, which is conservative along the belt.
 */
template <typename Scalar>
ConveyorEstimate<Scalar> to_conveyor_estimate(const ConveyorVelocity<Scalar>& v) noexcept {
  ConveyorEstimate<Scalar> out;
  out.velocity = v.velocity;
  out.velocity_std = std::sqrt(std::max(Scalar(0), v.covariance.diagonal().maxCoeff()));
  return out;
}

/**
 * @brief A prediction as the pick planner's notch observation (pick/types.hpp).
 * @note The time is narrowed to Scalar as pick stores it; position_std is the largest
 * per-axis σ (isotropic, conservative).
 */
template <typename Scalar>
NotchObservation<Scalar> to_notch_observation(const NotchPrediction<Scalar>& p) noexcept {
  NotchObservation<Scalar> out;
  out.position = p.position;
  out.time = Scalar(p.time);
  out.position_std = p.sigma.maxCoeff();
  return out;
}

}  // namespace stackpick
