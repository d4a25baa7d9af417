/**
 * @file
 * @brief Scalar helpers shared by every module: constants, tolerances, finiteness.
 */
#pragma once

#include <cmath>
#include <limits>
#include <type_traits>

#include <Eigen/Core>

#include "stackpick/core/scalar.hpp"

/**
 * @brief Declares the short aliases of a class template on Scalar: `Named` for double
 * and `Namef` for float (Sophus's and manif's convention). Used where float is a real
 * use: geometry, kinematics, motion, servo and the camera model (per-pixel work).
 */
// NOLINTBEGIN(bugprone-macro-parentheses): Name is a template name, not an expression.
#define STACKPICK_SCALAR_ALIASES(Name) \
  using Name##d = Name<double>;        \
  using Name##f = Name<float>

/**
 * @brief Declares only the double alias `Named` of a class template on Scalar: the
 * application types (cycle, planning, tracking, detection, packing) are used in double;
 * their templates still compile for float, spelled out as `Name<float>`.
 */
#define STACKPICK_DOUBLE_ALIAS(Name) using Name##d = Name<double>
// NOLINTEND(bugprone-macro-parentheses)

namespace stackpick {

/// π in the requested precision.
template <typename Scalar>
constexpr Scalar pi = Scalar(3.141592653589793238462643383279502884L);

/// Default tolerances per Scalar: tight for double, loose enough for float's 24 bits.
template <typename Scalar>
struct Tolerance {
  static_assert(std::is_floating_point<Scalar>::value, "Scalar must be a floating-point type");
  /// Relative tolerance of "equal" in algebra (small-angle branches and the like).
  static constexpr Scalar epsilon() {
    return std::is_same<Scalar, float>::value ? Scalar(1e-5) : Scalar(1e-12);
  }
  /// Max ‖RᵀR − I‖ (and |det R − 1|) accepted as a rotation at the public boundary.
  /// Loose enough for matrices printed to ~8 digits in calibration files.
  static constexpr Scalar rotation() {
    return std::is_same<Scalar, float>::value ? Scalar(1e-4) : Scalar(1e-6);
  }
};

namespace detail {

/// True when every coefficient of @p m is finite (no NaN, no ±Inf). Never allocates.
template <typename Derived>
bool all_finite(const Eigen::DenseBase<Derived>& m) {
  for (Eigen::Index j = 0; j < m.cols(); ++j)
    for (Eigen::Index i = 0; i < m.rows(); ++i)
      if (!std::isfinite(m.coeff(i, j))) return false;
  return true;
}

template <typename Scalar>
constexpr Scalar square(Scalar x) {
  return x * x;
}

}  // namespace detail
}  // namespace stackpick
