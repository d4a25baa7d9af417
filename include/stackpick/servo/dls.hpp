/**
 * @file
 * @brief Damped least squares (DLS) for Cartesian velocity servoing (thesis ch. 5,
 * "Cartesian velocity control", steps 3–4), the unit-consistent weighting of a
 * Jacobian, and the two adaptive damping laws.
 *
 * The thesis servos with q̇ = J⁺V, J⁺ = (JᵀJ + λ²I)⁻¹Jᵀ. dls_solve() evaluates exactly
 * that, by forming the normal equations and factoring them with a fixed-size Cholesky
 * (detail::FixedCholesky, an unrolled LLT): a 6×6 factor and solve cost about 70 ns, a fixed-size JacobiSVD of the
 * same Jacobian costs more than KDL's whole solve. For a redundant chain (N > 6) the
 * equivalent 6×6 form Jᵀ(JJᵀ + λ²I)⁻¹V is used, so the factored matrix is never larger
 * than 6×6 and λ = 0 gives the minimum-norm solution.
 *
 * Units. J's top rows map rad/s to m/s, its bottom rows rad/s to rad/s, so the thesis's
 * JᵀJ + λ²I adds quantities of different units and its singular values depend on
 * whether lengths are in metres or millimetres. weight_jacobian() multiplies the
 * angular rows by a characteristic length L (m): W = diag(1, 1, 1, L, L, L). Every row
 * of W·J is then a velocity in m/s per rad/s, σ(W·J) are lengths, and λ is a length
 * too. Solving dls_solve(W·J, W·V, λ) minimises ‖W(J q̇ − V)‖² + λ²‖q̇‖²; with L = 1 m
 * it is the thesis's formula unchanged.
 */
#pragma once

#include <cmath>
#include <type_traits>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "stackpick/core/scalar.hpp"
#include "stackpick/geometry/types.hpp"

// Full unrolling of the small fixed-trip loops below: GCC does not unroll these nested
// loops (inner bound depends on the outer index) by itself; unrolled, the whole UR10
// servo step went from about 600 to 425 ns.
#if defined(__clang__)
#define STACKPICK_UNROLL _Pragma("unroll")
#elif defined(__GNUC__)
#define STACKPICK_UNROLL _Pragma("GCC unroll 8")
#else
#define STACKPICK_UNROLL
#endif

namespace stackpick {
namespace detail {

/**
 * @brief Cholesky factorisation A = LLᵀ of a small fixed-size SPD matrix, written out
 * with compile-time trip counts so that the compiler unrolls it completely.
 *
 * Same arithmetic as Eigen::LLT (and the same test: it fails iff a pivot is not > 0,
 * i.e. iff A is not numerically positive definite), but Eigen's LLT runs its generic
 * blocked code with run-time loop bounds even for a 6×6 matrix: measured, 6×6 factor
 * and solve take 68 ns here against 168 ns with Eigen::LLT (docs/servo.md).
 */
template <typename Scalar, int K>
class FixedCholesky {
 public:
  using Matrix = Eigen::Matrix<Scalar, K, K>;
  using Vector = Eigen::Matrix<Scalar, K, 1>;

  /// Factors @p A (only its lower triangle is read). Returns false when A is not
  /// numerically positive definite (or holds NaN); the factor is then unusable.
  bool compute(const Matrix& A) noexcept {
    STACKPICK_UNROLL
    for (int j = 0; j < K; ++j) {
      Scalar d = A(j, j);
      STACKPICK_UNROLL
      for (int k = 0; k < j; ++k) d -= L_(j, k) * L_(j, k);
      if (!(d > Scalar(0))) return false;
      const Scalar ljj = std::sqrt(d);
      inv_diag_(j) = Scalar(1) / ljj;
      STACKPICK_UNROLL
      for (int i = j + 1; i < K; ++i) {
        Scalar s = A(i, j);
        STACKPICK_UNROLL
        for (int k = 0; k < j; ++k) s -= L_(i, k) * L_(j, k);
        L_(i, j) = s * inv_diag_(j);
      }
    }
    return true;
  }

  /// Solves A x = b in place (after a successful compute()).
  void solve_in_place(Vector& b) const noexcept {
    STACKPICK_UNROLL
    for (int i = 0; i < K; ++i) {
      Scalar s = b(i);
      STACKPICK_UNROLL
      for (int k = 0; k < i; ++k) s -= L_(i, k) * b(k);
      b(i) = s * inv_diag_(i);
    }
    STACKPICK_UNROLL
    for (int i = K - 1; i >= 0; --i) {
      Scalar s = b(i);
      STACKPICK_UNROLL
      for (int k = i + 1; k < K; ++k) s -= L_(k, i) * b(k);
      b(i) = s * inv_diag_(i);
    }
  }

  /// ‖L⁻¹‖²_F = trace(A⁻¹) = Σ 1/λᵢ(A) (after a successful compute()). Its inverse is
  /// a lower bound on λ_min(A), within a factor K: a free certificate that A is far
  /// from singular (K³/6 multiply-adds, no division: the pivots' reciprocals are kept).
  Scalar inverse_frobenius_sq() const noexcept {
    Scalar sum = Scalar(0);
    STACKPICK_UNROLL
    for (int j = 0; j < K; ++j) {
      Vector x = Vector::Zero();  // column j of L⁻¹
      x(j) = inv_diag_(j);
      sum += x(j) * x(j);
      STACKPICK_UNROLL
      for (int i = j + 1; i < K; ++i) {
        Scalar s = Scalar(0);
        STACKPICK_UNROLL
        for (int k = j; k < i; ++k) s -= L_(i, k) * x(k);
        x(i) = s * inv_diag_(i);
        sum += x(i) * x(i);
      }
    }
    return sum;
  }

  /// Π Lᵢᵢ = √det A (after a successful compute()).
  Scalar sqrt_determinant() const noexcept {
    Scalar p = Scalar(1);
    STACKPICK_UNROLL
    for (int i = 0; i < K; ++i) p /= inv_diag_(i);
    return p;
  }

 private:
  Matrix L_ = Matrix::Zero();
  Vector inv_diag_ = Vector::Zero();
};

}  // namespace detail

/**
 * @brief The square Gram matrix used by DLS and by the singularity measure:
 * JᵀJ (N×N) when N ≤ 6, JJᵀ (6×6) when N > 6. Its eigenvalues are the squares of
 * the min(6, N) singular values of J.
 */
template <typename Scalar, int N>
using GramMatrix = Eigen::Matrix<Scalar, (N <= 6 ? N : 6), (N <= 6 ? N : 6)>;

/**
 * @brief The Gram matrix of @p J (see GramMatrix): JᵀJ for N ≤ 6, JJᵀ for N > 6.
 * @param[in] J a 6×N Jacobian
 */
template <typename Derived>
GramMatrix<typename Derived::Scalar, Derived::ColsAtCompileTime> gram(
    const Eigen::MatrixBase<Derived>& J) noexcept {
  static_assert(Derived::RowsAtCompileTime == 6 && Derived::ColsAtCompileTime > 0,
                "gram expects a fixed-size 6xN matrix");
  using Scalar = typename Derived::Scalar;
  constexpr int N = Derived::ColsAtCompileTime;
  GramMatrix<Scalar, N> G;
  if constexpr (N <= 6)
    G.noalias() = J.transpose() * J;
  else
    G.noalias() = J * J.transpose();
  return G;
}

/**
 * @brief The unit-consistent Jacobian W·J: angular rows multiplied by @p length.
 * @param[in] J      a 6×N Jacobian, rows (v; ω)
 * @param[in] length characteristic length L (m) that turns rad/s into m/s; L = 1
 *                   leaves J unchanged
 */
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 6, Derived::ColsAtCompileTime> weight_jacobian(
    const Eigen::MatrixBase<Derived>& J, typename Derived::Scalar length) noexcept {
  static_assert(Derived::RowsAtCompileTime == 6, "weight_jacobian expects a 6xN matrix");
  Eigen::Matrix<typename Derived::Scalar, 6, Derived::ColsAtCompileTime> Jw = J;
  Jw.template bottomRows<3>() *= length;
  return Jw;
}

/**
 * @brief The unit-consistent twist W·V (angular part times @p length), to go with
 * weight_jacobian().
 */
template <typename Derived>
Vector6<typename Derived::Scalar> weight_twist(const Eigen::MatrixBase<Derived>& V,
                                               typename Derived::Scalar length) noexcept {
  static_assert(Derived::RowsAtCompileTime == 6 && Derived::ColsAtCompileTime == 1,
                "weight_twist expects a 6-vector");
  Vector6<typename Derived::Scalar> Vw = V;
  Vw.template tail<3>() *= length;
  return Vw;
}

/**
 * @brief Damped least squares, the thesis's formula: q̇ = (JᵀJ + λ²I)⁻¹JᵀV (ch. 5,
 * steps 3–4), solved through the normal equations with a fixed-size Cholesky.
 *
 * For N > 6 the identical (for λ > 0) form Jᵀ(JJᵀ + λ²I)⁻¹V is used; for λ = 0 it is
 * the least-squares (N ≤ 6) or minimum-norm (N > 6) solution.
 * The result equals Σᵢ σᵢ/(σᵢ² + λ²) vᵢuᵢᵀV over the SVD J = UΣVᵀ, i.e. KDL's
 * ChainIkSolverVel_wdls when every singular value is damped.
 *
 * @param[in]  J         6×N Jacobian (any row weighting; see weight_jacobian())
 * @param[in]  V         6-vector twist in the same rows' units
 * @param[in]  lambda_sq λ² ≥ 0 (same units as the entries of JᵀJ)
 * @param[out] qdot      the joint velocities; set to zero when the solve fails
 * @return false when the damped Gram matrix is not numerically positive definite
 *   (λ = 0 at or extremely near a singularity) or the result is not finite;
 *   @p qdot is then zero. Never throws, never allocates.
 */
template <typename DJ, typename DV, typename DQ>
bool dls_solve(const Eigen::MatrixBase<DJ>& J, const Eigen::MatrixBase<DV>& V, typename DJ::Scalar lambda_sq,
               const Eigen::MatrixBase<DQ>& qdot) noexcept {
  using Scalar = typename DJ::Scalar;
  constexpr int N = DJ::ColsAtCompileTime;
  static_assert(DJ::RowsAtCompileTime == 6 && N > 0, "dls_solve expects a fixed-size 6xN Jacobian");
  static_assert(DV::RowsAtCompileTime == 6 && DV::ColsAtCompileTime == 1,
                "dls_solve expects a 6-vector twist");
  static_assert(DQ::RowsAtCompileTime == N && DQ::ColsAtCompileTime == 1, "qdot must be an N-vector");
  auto& out = const_cast<Eigen::MatrixBase<DQ>&>(qdot);  // Eigen's documented output idiom
  constexpr int K = N <= 6 ? N : 6;
  GramMatrix<Scalar, N> A = gram(J);
  A.diagonal().array() += lambda_sq;
  detail::FixedCholesky<Scalar, K> llt;
  if (!llt.compute(A)) {
    out.setZero();
    return false;
  }
  if constexpr (N <= 6) {
    Eigen::Matrix<Scalar, K, 1> b = J.transpose() * V;
    llt.solve_in_place(b);
    out = b;
  } else {
    Eigen::Matrix<Scalar, K, 1> b = V;
    llt.solve_in_place(b);
    out = J.transpose() * b;
  }
  if (!detail::all_finite(out)) {
    out.setZero();
    return false;
  }
  return true;
}

/**
 * @brief Chiaverini's adaptive damping, the law KDL's ChainIkSolverVel_wdls uses:
 * λ² = (1 − (σ_min/ε)²)·λ_max² when σ_min < ε, else 0.
 *
 * Continuous in σ_min (λ² → 0 as σ_min → ε), so the command does not jump when the
 * damping switches on. The worst-case gain along the weakest direction,
 * max σ/(σ² + λ²), is bounded by max(1/ε, 1/(2λ_max)).
 * @param[in] sigma_min  smallest singular value (≥ 0)
 * @param[in] epsilon    ε > 0, the σ_min below which damping starts
 * @param[in] lambda_max λ_max, the damping at σ_min = 0
 * @return λ²
 */
template <typename Scalar>
Scalar chiaverini_damping_sq(Scalar sigma_min, Scalar epsilon, Scalar lambda_max) noexcept {
  if (!(sigma_min < epsilon)) return Scalar(0);
  const Scalar r = sigma_min / epsilon;
  return (Scalar(1) - r * r) * lambda_max * lambda_max;
}

/**
 * @brief Nakamura and Hanafusa's manipulability-based damping:
 * λ = λ_max·(1 − w/w₀)² when w < w₀, else 0, with w = √det(JJᵀ) = Π σᵢ (Yoshikawa's
 * manipulability of the weighted Jacobian).
 * @param[in] w          manipulability (≥ 0; m^min(6,N) for a weighted Jacobian)
 * @param[in] w0         threshold w₀ > 0 below which damping starts
 * @param[in] lambda_max damping at w = 0
 * @return λ²
 */
template <typename Scalar>
Scalar manipulability_damping_sq(Scalar w, Scalar w0, Scalar lambda_max) noexcept {
  if (!(w < w0)) return Scalar(0);
  const Scalar r = Scalar(1) - w / w0;
  const Scalar lambda = lambda_max * r * r;
  return lambda * lambda;
}

}  // namespace stackpick
