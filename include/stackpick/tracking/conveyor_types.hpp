/**
 * @file
 * @brief The conveyor estimate's plain types: a belt velocity with its uncertainty, the
 * fit's diagnostics, a notch prediction, and the estimator's parameters with their checks
 * (thesis chapter 5, steps 4–7; section 6.2.2). Shared by ConveyorEstimator and the
 * thesis baseline ConsecutiveFrameVelocity.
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

#include "stackpick/core/check.hpp"
#include "stackpick/core/error.hpp"
#include "stackpick/core/scalar.hpp"
#include "stackpick/geometry/types.hpp"
#include "stackpick/tracking/notch_tracker.hpp"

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
STACKPICK_DOUBLE_ALIAS(ConveyorVelocity);

/**
 * @brief The estimator's result: the velocity plus convergence and fit bookkeeping.
 */
template <typename Scalar_>
struct ConveyorFitResult {
  using Scalar = Scalar_;
  ConveyorVelocity<Scalar> velocity;  ///< the estimate
  /// speed_std ≤ max(converged_speed_std, converged_relative_std·|speed|) and the data
  /// span at least min_span: the current state, re-evaluated every frame.
  bool converged = false;
  /// Seconds from the start of the estimate (first frame with notches, or the last
  /// detected speed change, or reset()) to the first frame that was converged.
  std::optional<double> convergence_time;
  double epoch_start = 0.0;         ///< start of the current estimate (s)
  bool speed_change = false;        ///< a speed change was detected in this frame
  std::size_t tracks = 0;           ///< tracks in the fit
  std::size_t rejected_tracks = 0;  ///< confirmed tracks excluded as not moving with the belt
  std::size_t samples = 0;          ///< samples in the fit (per track, per frame)
  std::size_t outliers = 0;         ///< of these, rejected on at least one axis
  int iterations = 0;               ///< robust-fit rounds run in this frame
};
STACKPICK_DOUBLE_ALIAS(ConveyorFitResult);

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
STACKPICK_DOUBLE_ALIAS(NotchPrediction);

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
STACKPICK_DOUBLE_ALIAS(ConveyorEstimatorParams);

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
  stackpick::check_positive(p.window, "params.window");
  STACKPICK_CHECK(std::isfinite(p.outlier_threshold) && p.outlier_threshold > Scalar(1),
                  "params.outlier_threshold", "must be finite and > 1");
  STACKPICK_CHECK(p.max_iterations >= 1, "params.max_iterations", "must be >= 1");
  stackpick::check_positive(p.track_threshold, "params.track_threshold");
  STACKPICK_CHECK(std::isfinite(p.change_window) && p.change_window > 0.0 && p.change_window < p.window,
                  "params.change_window", "must be finite, > 0 and < window");
  STACKPICK_CHECK(std::isfinite(p.change_threshold) && p.change_threshold > Scalar(0),
                  "params.change_threshold", "must be finite and > 0");
  STACKPICK_CHECK(std::isfinite(p.prior_dof) && p.prior_dof >= Scalar(0), "params.prior_dof",
                  "must be finite and >= 0");
  STACKPICK_CHECK(std::isfinite(p.converged_speed_std) && p.converged_speed_std > Scalar(0),
                  "params.converged_speed_std", "must be finite and > 0");
  STACKPICK_CHECK(std::isfinite(p.converged_relative_std) && p.converged_relative_std >= Scalar(0),
                  "params.converged_relative_std", "must be finite and >= 0");
  STACKPICK_CHECK(std::isfinite(p.min_span) && p.min_span >= 0.0, "params.min_span",
                  "must be finite and >= 0");
  STACKPICK_CHECK(std::isfinite(p.moving_threshold) && p.moving_threshold > Scalar(0),
                  "params.moving_threshold", "must be finite and > 0");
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

}  // namespace stackpick
