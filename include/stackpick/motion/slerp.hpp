/**
 * @file
 * @brief Quaternion slerp as thesis chapter 5 spells it, its angular velocity, and a
 * precomputed interpolator for segments that evaluate one slerp many times.
 *
 * Thesis ch. 5 ("Linear and circular trajectories"): cos θ = q1·q2; if it is negative,
 * q2 ← −q2 (the shortest path); sin θ = sqrt(1 − cos²θ); θ = atan2(sin θ, cos θ);
 * slerp = sin((1 − t)θ)/sin θ · q1 + sin(tθ)/sin θ · q2. Here θ is the half angle of
 * the rotation from q1 to q2 (θ ∈ [0, π/2] after the sign flip), so the formula is well
 * conditioned everywhere except where sin θ → 0; there (quaternions nearly parallel) we
 * take the normalised lerp, whose error against slerp is O(θ³), far below rounding at
 * the threshold used.
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <type_traits>

#include "stackpick/core/scalar.hpp"
#include "stackpick/geometry/types.hpp"

namespace stackpick {

namespace detail {

/// sin θ below which slerp() falls back to the normalised lerp. nlerp deviates from
/// slerp by about θ³/12: 1e-19 for double at 1e-6, 1e-10 for float at 1e-3.
template <typename Scalar>
constexpr Scalar slerp_parallel_sin() {
  return std::is_same<Scalar, float>::value ? Scalar(1e-3) : Scalar(1e-6);
}

/// (1 − t) q1 + t q2, normalised. q1·q2 ≥ 0 assumed (nearly parallel), so the norm is ≈ 1.
template <typename Scalar>
Quaternion<Scalar> nlerp_unit(const Quaternion<Scalar>& q1, const Quaternion<Scalar>& q2, Scalar t) noexcept {
  Eigen::Matrix<Scalar, 4, 1> c = (Scalar(1) - t) * q1.coeffs() + t * q2.coeffs();
  c /= c.norm();
  return Quaternion<Scalar>(c);
}

/// Rotation vector (rad, in the frame q1 and q2 are expressed in) of q2 ⊗ q1*, assuming
/// q1·q2 ≥ 0: the constant spatial angular velocity per unit of the slerp parameter.
template <typename Scalar>
Vector3<Scalar> slerp_rotation_vector(const Quaternion<Scalar>& q1, const Quaternion<Scalar>& q2) noexcept {
  const Quaternion<Scalar> d = q2 * q1.conjugate();
  const Vector3<Scalar> v = d.vec();
  const Scalar sn = v.norm();  // sin θ
  const Scalar w = d.w();      // cos θ ≥ 0
  if (sn < Scalar(1e-8)) {     // 2θ/sin θ → 2/cos θ · (1 + sin²θ/(3cos²θ)); w ≈ 1
    return (Scalar(2) / w * (Scalar(1) + sn * sn / (Scalar(3) * w * w))) * v;
  }
  return (Scalar(2) * std::atan2(sn, w) / sn) * v;
}

}  // namespace detail

/**
 * @brief Spherical linear interpolation of unit quaternions, thesis ch. 5 step by step.
 *
 * @param[in] q1 start orientation (unit quaternion)
 * @param[in] q2 end orientation (unit quaternion); −q2 is used when q1·q2 < 0 (step 2,
 *               the shortest path), so slerp(q1, q2, 1) may be −q2 (the same rotation)
 * @param[in] t  interpolation parameter, 0 ≤ t ≤ 1 (values outside extrapolate along
 *               the same great circle)
 * @return the unit quaternion a fraction @p t of the way from q1 to q2 along the
 *         shortest great circle; the normalised lerp when sin θ < 1e-6 (double) or
 *         1e-3 (float). Never NaN for unit input.
 * @note sin θ = sqrt(1 − cos²θ) is evaluated as sqrt((1 − c)(1 + c)), the same value
 *       with one rounding less, and clamped at 0 when rounding puts |q1·q2| above 1
 *       (the classic NaN of a literal transcription).
 */
template <typename Scalar>
Quaternion<Scalar> slerp(const Quaternion<Scalar>& q1, const Quaternion<Scalar>& q2, Scalar t) noexcept {
  // 1. cos θ = dot(q1, q2)
  Scalar c = q1.dot(q2);
  // 2. shortest path: q2 = −q2, cos θ = −cos θ
  Eigen::Matrix<Scalar, 4, 1> c2 = q2.coeffs();
  if (c < Scalar(0)) {
    c2 = -c2;
    c = -c;
  }
  // 4. sin θ = sqrt(1 − cos²θ), θ = atan2(sin θ, cos θ)
  const Scalar sn = std::sqrt(std::max(Scalar(0), (Scalar(1) - c) * (Scalar(1) + c)));
  if (sn < detail::slerp_parallel_sin<Scalar>()) {
    return detail::nlerp_unit(q1, Quaternion<Scalar>(c2), t);
  }
  const Scalar theta = std::atan2(sn, c);
  const Scalar w1 = std::sin((Scalar(1) - t) * theta) / sn;
  const Scalar w2 = std::sin(t * theta) / sn;
  return Quaternion<Scalar>(Eigen::Matrix<Scalar, 4, 1>(w1 * q1.coeffs() + w2 * c2));
}

/**
 * @brief Angular velocity (rad/s) of slerp(q1, q2, t(time)) when dt/dtime = @p t_dot.
 *
 * The slerp rotates about one fixed axis at a constant rate per unit t, so the angular
 * velocity does not depend on t: ω = ṫ · log(q2 ⊗ q1*) (shortest path), expressed in
 * the frame q1 and q2 are given in (the base frame for poses base_T_tcp).
 * @param[in] q1,q2 unit quaternions as passed to slerp()
 * @param[in] t_dot rate of the interpolation parameter (1/s)
 * @return ω in rad/s; its norm is ṫ times the rotation angle from q1 to q2 (≤ π).
 */
template <typename Scalar>
Vector3<Scalar> slerp_angular_velocity(const Quaternion<Scalar>& q1, const Quaternion<Scalar>& q2,
                                       Scalar t_dot) noexcept {
  Quaternion<Scalar> q2s = q2;
  if (q1.dot(q2) < Scalar(0)) q2s.coeffs() = -q2s.coeffs();
  return t_dot * detail::slerp_rotation_vector(q1, q2s);
}

/**
 * @brief slerp(q1, q2, ·) precomputed for repeated evaluation (one sin/cos pair per call).
 *
 * The thesis's weights rewritten with sin((1 − t)θ) = sin θ cos tθ − cos θ sin tθ give
 * q(t) = cos(tθ) q1 + sin(tθ) q⊥, with q⊥ the unit quaternion orthogonal to q1 in the
 * plane of q1 and q2: the same great circle, one sincos instead of two sines and no
 * division. at() equals slerp() to a few ulps (tested), including its nlerp branch.
 * Batch samplers pass cos(tθ), sin(tθ) computed by their own means to from_trig().
 */
template <typename Scalar_>
class SlerpInterpolator {
 public:
  using Scalar = Scalar_;
  using QuaternionType = Quaternion<Scalar>;

  /// Identity to identity (no rotation).
  SlerpInterpolator() : SlerpInterpolator(QuaternionType::Identity(), QuaternionType::Identity()) {}

  /// @param[in] q1,q2 unit quaternions; q2 is sign-flipped onto q1's hemisphere.
  SlerpInterpolator(const QuaternionType& q1, const QuaternionType& q2) noexcept : q1_(q1), q2_(q2) {
    Scalar c = q1.dot(q2);
    if (c < Scalar(0)) {
      q2_.coeffs() = -q2_.coeffs();
      c = -c;
    }
    const Scalar sn = std::sqrt(std::max(Scalar(0), (Scalar(1) - c) * (Scalar(1) + c)));
    parallel_ = sn < detail::slerp_parallel_sin<Scalar>();
    // θ from the half-angle form, accurate for every angle (no acos/sqrt cancellation).
    theta_ =
        Scalar(2) * std::atan2((q2_.coeffs() - q1_.coeffs()).norm(), (q2_.coeffs() + q1_.coeffs()).norm());
    if (!parallel_) {
      // Gram–Schmidt twice: one pass leaves q1·q⊥ at ε/sin θ, which would show in the norm.
      Eigen::Matrix<Scalar, 4, 1> p = q2_.coeffs() - c * q1_.coeffs();
      p -= q1_.coeffs().dot(p) * q1_.coeffs();
      perp_ = p / p.norm();
    } else {
      perp_.setZero();
    }
    omega_ = detail::slerp_rotation_vector(q1_, q2_);
  }

  /// The quaternion at parameter t ∈ [0, 1]: one sin/cos pair (none when parallel).
  QuaternionType at(Scalar t) const noexcept {
    if (parallel_) return detail::nlerp_unit(q1_, q2_, t);
    const Scalar a = t * theta_;
    return from_trig(t, std::cos(a), std::sin(a));
  }

  /// The quaternion at t given c = cos(t·half_angle()), s = sin(t·half_angle()).
  QuaternionType from_trig(Scalar t, Scalar c, Scalar s) const noexcept {
    if (parallel_) return detail::nlerp_unit(q1_, q2_, t);
    return QuaternionType(Eigen::Matrix<Scalar, 4, 1>(c * q1_.coeffs() + s * perp_));
  }

  /// As from_trig(), writing the coefficients (x, y, z, w) to @p out.
  void from_trig(Scalar t, Scalar c, Scalar s, Scalar* out) const noexcept {
    if (parallel_) {
      const QuaternionType q = detail::nlerp_unit(q1_, q2_, t);
      for (int i = 0; i < 4; ++i) out[i] = q.coeffs()[i];
      return;
    }
    for (int i = 0; i < 4; ++i) out[i] = c * q1_.coeffs()[i] + s * perp_[i];
  }

  /// Quaternions at t[j] for j < m in structure-of-arrays form, given c[j] = cos(t[j]·θ),
  /// s[j] = sin(t[j]·θ). The loop vectorises; the nlerp branch runs per sample.
  void from_trig_block(const Scalar* t, const Scalar* c, const Scalar* s, std::size_t m, Scalar* qx,
                       Scalar* qy, Scalar* qz, Scalar* qw) const noexcept {
    if (parallel_) {
      for (std::size_t j = 0; j < m; ++j) {
        const QuaternionType q = detail::nlerp_unit(q1_, q2_, t[j]);
        qx[j] = q.x();
        qy[j] = q.y();
        qz[j] = q.z();
        qw[j] = q.w();
      }
      return;
    }
    const Scalar ax = q1_.x(), ay = q1_.y(), az = q1_.z(), aw = q1_.w();
    const Scalar bx = perp_[0], by = perp_[1], bz = perp_[2], bw = perp_[3];
    for (std::size_t j = 0; j < m; ++j) {
      qx[j] = c[j] * ax + s[j] * bx;
      qy[j] = c[j] * ay + s[j] * by;
      qz[j] = c[j] * az + s[j] * bz;
      qw[j] = c[j] * aw + s[j] * bw;
    }
  }

  /// θ: half the rotation angle from start to end (rad, in [0, π/2]).
  Scalar half_angle() const noexcept { return theta_; }
  /// The rotation angle from start to end (rad, in [0, π]).
  Scalar angle() const noexcept { return Scalar(2) * theta_; }
  /// Rotation vector of end ⊗ start* (rad): the angular velocity per unit t, spatial frame.
  const Vector3<Scalar>& rotation_vector() const noexcept { return omega_; }
  /// True when the nlerp branch is taken (sin θ below detail::slerp_parallel_sin()).
  bool parallel() const noexcept { return parallel_; }
  const QuaternionType& start() const noexcept { return q1_; }
  /// The end quaternion on the start's hemisphere (may be −q2 as given).
  const QuaternionType& end() const noexcept { return q2_; }

 private:
  QuaternionType q1_, q2_;
  Eigen::Matrix<Scalar, 4, 1> perp_;
  Vector3<Scalar> omega_;
  Scalar theta_ = Scalar(0);
  bool parallel_ = true;
};

STACKPICK_SCALAR_ALIASES(SlerpInterpolator);

}  // namespace stackpick
