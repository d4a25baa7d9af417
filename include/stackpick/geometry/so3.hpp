/**
 * @file
 * @brief SO(3): hat/vee, exponential and logarithm maps of rotations.
 *
 * The logarithm goes through the quaternion (Eigen's Shepperd-style conversion) and
 * atan2, so it stays accurate to ~1e-15 rad for rotations at and near π, where the
 * textbook acos((tr R − 1)/2) loses half its digits.
 */
#pragma once

#include <cmath>

#include "stackpick/core/error.hpp"
#include "stackpick/core/scalar.hpp"
#include "stackpick/geometry/pose.hpp"
#include "stackpick/geometry/types.hpp"

namespace stackpick {

/// The skew-symmetric matrix [w]× with [w]× x = w × x.
template <typename Derived>
Matrix3<typename Derived::Scalar> hat(const Eigen::MatrixBase<Derived>& w) {
  using Scalar = typename Derived::Scalar;
  Matrix3<Scalar> S;
  S << Scalar(0), -w(2), w(1), w(2), Scalar(0), -w(0), -w(1), w(0), Scalar(0);
  return S;
}

/// The vector w of a skew-symmetric matrix [w]× (inverse of hat()).
template <typename Derived>
Vector3<typename Derived::Scalar> vee(const Eigen::MatrixBase<Derived>& S) {
  return Vector3<typename Derived::Scalar>(S(2, 1), S(0, 2), S(1, 0));
}

namespace detail {

/// exp on SO(3) without argument checks (for hot paths whose input is already trusted).
template <typename Scalar>
Matrix3<Scalar> exp_so3_unchecked(const Vector3<Scalar>& w) {
  const Scalar th2 = w.squaredNorm();
  const Matrix3<Scalar> W = hat(w);
  Scalar a, b;               // sin θ / θ and (1 − cos θ) / θ²
  if (th2 < Scalar(1e-8)) {  // Taylor: next terms are below double rounding at this size
    a = Scalar(1) - th2 / Scalar(6) + th2 * th2 / Scalar(120);
    b = Scalar(0.5) - th2 / Scalar(24) + th2 * th2 / Scalar(720);
  } else {
    const Scalar th = std::sqrt(th2);
    a = std::sin(th) / th;
    b = (Scalar(1) - std::cos(th)) / th2;
  }
  return Matrix3<Scalar>::Identity() + a * W + b * W * W;
}

/// log on SO(3) without argument checks: returns w with ‖w‖ ≤ π.
template <typename Scalar>
Vector3<Scalar> log_so3_unchecked(const Matrix3<Scalar>& R) {
  Eigen::Quaternion<Scalar> q(R);
  if (q.w() < Scalar(0)) q.coeffs() = -q.coeffs();  // pick the hemisphere with θ ≤ π
  const Vector3<Scalar> v = q.vec();
  const Scalar sn = v.norm();  // sin(θ/2)
  const Scalar w = q.w();      // cos(θ/2)
  Scalar k;                    // θ / sin(θ/2)
  if (sn < Scalar(1e-8)) {
    // θ ≈ 2 sn / w (1 − sn²/(3 w²)); w ≈ 1 here.
    k = Scalar(2) / w * (Scalar(1) - sn * sn / (Scalar(3) * w * w));
  } else {
    k = Scalar(2) * std::atan2(sn, w) / sn;
  }
  return k * v;
}

}  // namespace detail

/**
 * @brief Exponential map so(3) → SO(3): the rotation by angle ‖w‖ (rad) about w/‖w‖.
 * @throws InvalidArgument ("w") for non-finite input.
 */
template <typename Derived>
Matrix3<typename Derived::Scalar> exp_so3(const Eigen::MatrixBase<Derived>& w) {
  STACKPICK_CHECK(detail::all_finite(w), "w", "rotation vector has non-finite entries");
  return detail::exp_so3_unchecked<typename Derived::Scalar>(w);
}

/**
 * @brief Logarithm SO(3) → so(3): the rotation vector w, ‖w‖ ∈ [0, π] (rad).
 * At exactly π the axis sign is the one Eigen's quaternion conversion picks.
 * @throws InvalidArgument ("R") when R is not a rotation (see validate_rotation()).
 */
template <typename Derived>
Vector3<typename Derived::Scalar> log_so3(const Eigen::MatrixBase<Derived>& R) {
  validate_rotation(R, "R");
  return detail::log_so3_unchecked<typename Derived::Scalar>(R);
}

}  // namespace stackpick
