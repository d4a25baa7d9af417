/**
 * @file
 * @brief Bounded-acceleration entry into a constant-velocity phase that keeps the
 * phase's duration and displacement: the velocity ramps linearly from where it is to a
 * held value, and the held value is chosen so the phase travels exactly what the
 * constant reference would have travelled.
 *
 * A servo phase of the thesis (chapter 5, steps 9–13) is a constant twist V held for T;
 * entered from a velocity V₀ ≠ V it starts with a step. Here the velocity goes from V₀
 * linearly to W over τ and stays at W until T:
 *
 *     displacement(T) = (V₀ + W)/2 · τ + W · (T − τ) = V · T
 *     ⇒ W = V₀ + (V − V₀) · T / (T − τ/2),
 *
 * and the ramp's rate |W − V₀| / τ equals the limit when τ·(T − τ/2) = s₀·T, where s₀ is
 * the shortest ramp time the limits allow for the reference change V − V₀ (rates are
 * linear in the change, so the same s₀ scales): τ = T − √(T² − 2 s₀ T). The phase then
 * ends at W, which the next phase ramps from; its error W − V is (V − V₀)·τ/(2T − τ),
 * which contracts from phase to phase while τ ≤ T/2 (s₀ ≤ 3T/8). A phase too short for
 * that keeps the acceleration limit and gives up the displacement: the velocity ramps
 * towards V for min(s₀, T) and the shortfall is reported.
 *
 * The same scheme as moveit_servo's AccelerationLimitedPlugin (limit the change between
 * consecutive commands to the acceleration limit) and UR's speedl acceleration argument,
 * plus the displacement compensation that a position-critical phase (the probe's
 * deformation of the notch, the slice across the stack) needs. No allocation, no throw.
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "stackpick/core/scalar.hpp"

namespace stackpick {

/**
 * @brief One phase entered with a bounded-acceleration ramp (see the file comment):
 * velocity start → held over ramp_time, then held until duration.
 * @tparam Scalar_ float or double
 * @tparam K       dimension of the velocity (6 for a twist (v, ω), N for joint speeds)
 */
template <typename Scalar_, int K = 6>
struct PhaseRamp {
  using Scalar = Scalar_;                      ///< float or double
  using Vector = Eigen::Matrix<Scalar, K, 1>;  ///< a velocity (units of the caller's)
  Vector start = Vector::Zero();               ///< velocity at the phase start
  Vector held = Vector::Zero();                ///< velocity from ramp_time to the end
  Vector reference = Vector::Zero();           ///< the constant reference of the phase
  Scalar ramp_time = Scalar(0);                ///< s, τ (0: no ramp, the phase starts at held)
  Scalar duration = Scalar(0);                 ///< s, T (unchanged by the ramp)
  /// true: displacement(duration) equals reference·duration; false: the phase was too
  /// short for the limits (s₀ > 3T/8) and falls short by displacement_error()
  bool preserves_displacement = true;

  /// The velocity at time @p s since the phase start.
  Vector velocity(Scalar s) const noexcept {
    if (!(ramp_time > Scalar(0)) || s >= ramp_time) return held;
    if (s <= Scalar(0)) return start;
    return start + (held - start) * (s / ramp_time);
  }
  /// The displacement from the phase start to time @p s (clamped to [0, duration]).
  Vector displacement(Scalar s) const noexcept {
    const Scalar c = std::min(std::max(s, Scalar(0)), duration);
    return start * c + (held - start) * ramp_integral(c);
  }
  /// The mean velocity over [@p s0, @p s1] (a servo step integrating it travels exactly
  /// the phase's displacement over that step); the velocity at s0 when s1 ≤ s0.
  Vector mean_velocity(Scalar s0, Scalar s1) const noexcept {
    if (!(s1 > s0)) return velocity(s0);
    return start + (held - start) * ((ramp_integral(s1) - ramp_integral(s0)) / (s1 - s0));
  }
  /// displacement(duration) − reference·duration (zero when preserves_displacement).
  Vector displacement_error() const noexcept { return displacement(duration) - reference * duration; }

 private:
  /// ∫₀^s min(1, u/τ) du.
  Scalar ramp_integral(Scalar s) const noexcept {
    if (s <= Scalar(0)) return Scalar(0);
    if (!(ramp_time > Scalar(0))) return s;
    return s < ramp_time ? s * s / (Scalar(2) * ramp_time) : s - ramp_time / Scalar(2);
  }
};

/**
 * @brief Plans the ramp into a constant phase (see the file comment).
 * @param[in] start         velocity when the phase starts
 * @param[in] reference     the phase's constant velocity
 * @param[in] duration      s, T (> 0)
 * @param[in] min_ramp_time s, s₀: the shortest ramp the limits allow for the change
 *            reference − start (ramp_time_for()); 0: no ramp; +inf or NaN: no motion
 *            change is allowed (the phase keeps start and reports the shortfall)
 * @return the ramp; a non-positive or non-finite duration gives the reference held
 * without a ramp. Never throws, never allocates.
 */
template <typename Scalar, int K>
PhaseRamp<Scalar, K> plan_phase_ramp(const Eigen::Matrix<Scalar, K, 1>& start,
                                     const Eigen::Matrix<Scalar, K, 1>& reference, Scalar duration,
                                     Scalar min_ramp_time) noexcept {
  PhaseRamp<Scalar, K> r;
  r.start = start;
  r.reference = reference;
  r.held = reference;
  r.duration = duration;
  const Scalar T = duration, s0 = min_ramp_time;
  const bool no_ramp = s0 <= Scalar(0);  // NaN is not: it is "no change allowed"
  if (!(T > Scalar(0)) || !std::isfinite(T) || no_ramp) {
    r.start = reference;
    return r;
  }
  const Eigen::Matrix<Scalar, K, 1> dv = reference - start;
  if (std::isfinite(s0) && s0 <= Scalar(3) * T / Scalar(8)) {
    // τ = T − √(T² − 2 s₀ T), in the form without cancellation for small s₀
    const Scalar tau = Scalar(2) * s0 * T / (T + std::sqrt(T * T - Scalar(2) * s0 * T));
    r.ramp_time = tau;
    r.held = start + dv * (T / (T - tau / Scalar(2)));
    return r;
  }
  r.preserves_displacement = false;
  if (!std::isfinite(s0)) {  // NaN or +inf: nothing may change (a singular Jacobian): keep the velocity
    r.ramp_time = T;
    r.held = start;
    return r;
  }
  r.ramp_time = std::min(s0, T);
  r.held = start + dv * (r.ramp_time / s0);
  return r;
}

/**
 * @brief s, the shortest linear ramp that keeps the limits for a velocity change.
 * @param[in] dv        twist change (m/s; rad/s), tool point, any fixed frame
 * @param[in] dq        the joint-speed change it needs (rad/s; J⁻¹·dv), any size
 * @param[in] linear_acceleration  m/s², limit on the tool point's acceleration (> 0, may be +inf)
 * @param[in] angular_acceleration rad/s², limit on the tool's angular acceleration (> 0, may be +inf)
 * @param[in] joint_acceleration   rad/s², limit on every joint (> 0, may be +inf)
 * @return max(|dv_lin|/a_lin, |dv_ang|/a_ang, maxᵢ|dqᵢ|/a_joint); +inf when dq is not
 * finite (a singular Jacobian).
 */
template <typename Scalar, typename DerivedQ>
Scalar ramp_time_for(const Eigen::Matrix<Scalar, 6, 1>& dv, const Eigen::MatrixBase<DerivedQ>& dq,
                     Scalar linear_acceleration, Scalar angular_acceleration,
                     Scalar joint_acceleration) noexcept {
  if (!dq.allFinite()) return std::numeric_limits<Scalar>::infinity();
  Scalar s = std::max(dv.template head<3>().norm() / linear_acceleration,
                      dv.template tail<3>().norm() / angular_acceleration);
  if (dq.size() > 0) s = std::max(s, dq.cwiseAbs().maxCoeff() / joint_acceleration);
  return s;
}

}  // namespace stackpick
