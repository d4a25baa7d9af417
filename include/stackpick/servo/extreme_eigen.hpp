/**
 * @file
 * @brief The smallest and largest eigenvalues of a small symmetric positive definite
 * matrix (the servo's Gram matrix), each certified by a Cholesky test, without a full
 * eigen decomposition (thesis ch. 5, the singularity measure of the Cartesian servo).
 *
 * Rayleigh quotients μ bound λ_min from above and λ_max from below. The other side:
 * the Kato–Temple inequality, λ_min ≥ μ − ρ²/(b − μ) for a lower bound b on the second
 * eigenvalue (from trace(A⁻¹) of a factor already computed) and λ_max ≤ μ + ρ²/(μ − b)
 * for an upper bound b on the second largest (from ‖G‖_F), ρ the residual; failing
 * that, Sylvester's law of inertia: a Cholesky factorisation of G − sI succeeds iff
 * λ_min(G) > s, one of hI − G iff λ_max(G) < h. The vectors come from inverse steps
 * with the given factor (λ_min), repeated squaring G^32 (λ_max), then shifted inverse
 * iteration. A value is accepted only when its bracket is within a relative 512 ε
 * (a Cholesky test: or twice its own rounding, 2K·ε·λ_max). When that cannot be shown
 * (clustered extreme eigenvalues, no convergence within three passes) compute() says
 * so and the caller computes all eigenvalues instead. Costs: docs/servo.md.
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "stackpick/servo/dls.hpp"

namespace stackpick {
namespace detail {

/**
 * @brief Certified extreme eigenpairs of a K×K symmetric positive definite matrix G.
 *
 * After a successful compute(): λ_min(G) ≤ lambda_min() ≤ λ_min(G) + w and
 * λ_max(G) − w ≤ lambda_max() ≤ λ_max(G), w ≤ max(512 ε·λ, 4K·ε·u), u the given upper
 * bound on λ_max(G) (up to the rounding of the Rayleigh quotient itself); the vectors are unit approximations of the eigenvectors,
 * reusable as warm starts for a nearby matrix (the direction probe). Allocation free.
 * @tparam Scalar float or double
 * @tparam K      matrix size (≤ 6 in the servo)
 */
template <typename Scalar, int K>
class ExtremeEigen {
 public:
  using Matrix = Eigen::Matrix<Scalar, K, K>;  ///< the symmetric matrix
  using Vector = Eigen::Matrix<Scalar, K, 1>;  ///< an eigenvector

  /**
   * @brief Brackets both extreme eigenvalues of @p G.
   * @param[in] G     symmetric positive definite (full storage)
   * @param[in] upper an upper bound on λ_max(G) (e.g. min(trace, ‖G‖∞)), sets the rounding floor
   * @param[in] warm  start from the vectors of the previous compute() (a nearby matrix)
   * @param[in] factor optional Cholesky factor of G + shift·I (saves one factorisation)
   * @param[in] shift  the shift ≥ 0 of @p factor
   * @return false when the brackets could not be certified; the values are then unusable.
   */
  bool compute(const Matrix& G, Scalar upper, bool warm, const FixedCholesky<Scalar, K>* factor = nullptr,
               Scalar shift = Scalar(0)) noexcept {
    const Scalar eps = std::numeric_limits<Scalar>::epsilon();
    noise_ = Scalar(2 * K) * eps * upper;
    upper_ = upper;
    factorisations_ = 0;
    if (!warm) start(G);
    FixedCholesky<Scalar, K> own;
    if (!factor) {
      ++factorisations_;
      if (!own.compute(G)) return false;
      factor = &own;
      shift = Scalar(0);
    }
    return smallest(G, *factor, shift) && largest(G);
  }

  /// @brief λ_min(G) (an upper bound within the certified width).
  Scalar lambda_min() const noexcept { return mu_min_; }
  /// @brief λ_max(G) (a lower bound within the certified width).
  Scalar lambda_max() const noexcept { return mu_max_; }
  /// @brief Unit approximation of the eigenvector of λ_min.
  const Vector& v_min() const noexcept { return v_min_; }
  /// @brief Unit approximation of the eigenvector of λ_max.
  const Vector& v_max() const noexcept { return v_max_; }
  /// @brief Cholesky factorisations the last compute() ran (its cost, for tests and benchmarks).
  int factorisations() const noexcept { return factorisations_; }

 private:
  static constexpr int kPasses = 3;     // shift updates before giving up
  static constexpr int kSolves = 2;     // inverse iterations per shift
  static constexpr int kSquarings = 5;  // G^32 for λ_max
  static constexpr int kPlain = 6;      // inverse steps with the given factor before shifting
  static Scalar tolerance() noexcept { return Scalar(512) * std::numeric_limits<Scalar>::epsilon(); }

  // x unit: μ = xᵀGx, ρ = ‖Gx − μx‖ (some eigenvalue lies within ρ of μ).
  static void rayleigh(const Matrix& G, const Vector& x, Scalar& mu, Scalar& rho) noexcept {
    const Vector y = G * x;
    mu = x.dot(y);
    rho = (y - mu * x).norm();
  }

  static bool normalize(Vector& x) noexcept {
    const Scalar n = x.norm();
    if (!(n > Scalar(0)) || !std::isfinite(n)) return false;
    x /= n;
    return true;
  }

  // Cold start: λ_max from the column with the largest diagonal, λ_min from a fixed
  // full vector (inverse steps follow in smallest()).
  void start(const Matrix& G) noexcept {
    int j = 0;
    for (int i = 1; i < K; ++i)
      if (G(i, i) > G(j, j)) j = i;
    v_max_ = G.col(j);
    normalize(v_max_);
    for (int i = 0; i < K; ++i) v_min_(i) = Scalar(1) + Scalar(0.1) * Scalar(i);
    normalize(v_min_);
  }

  // Kato–Temple: for λ_min ≤ μ < b ≤ λ₂, λ_min ≥ μ − ρ²/(b − μ). The bound b on λ₂
  // from the factor of A = G + sI: Σ_{i≥2} 1/(λᵢ + s) = trace(A⁻¹) − 1/(λ_min + s)
  // ≤ trace(A⁻¹) − 1/(μ + s), and 1/(λ₂ + s) is one of those terms.
  bool temple_min(Scalar mu, Scalar rho, Scalar trace_inv, Scalar shift) noexcept {
    if (!(mu > Scalar(0))) return false;
    const Scalar w = tolerance() * mu;  // no rounding floor: ρ is computed to ε·λ_max
    const Scalar eps = std::numeric_limits<Scalar>::epsilon();
    const Scalar tr = trace_inv * (Scalar(1) + Scalar(8 * K) * eps * (upper_ + shift) / (mu + shift));
    const Scalar rest = tr - Scalar(1) / (mu + noise_ + shift);
    const Scalar b = rest > Scalar(0) ? Scalar(1) / rest - shift : std::numeric_limits<Scalar>::infinity();
    if (b > mu && rho * rho <= w * (b - mu)) {
      mu_min_ = mu;
      return true;
    }
    return false;
  }

  // Shifted inverse iteration toward λ_min: the shift μ − 2ρ lies below λ_min once the
  // vector is close (the factorisation fails otherwise, and so does the step), and the
  // contraction per solve is about 2ρ/(λ₂ − λ_min). The certificate (one more Cholesky)
  // is tried only when the Kato–Temple error ρ²/(λ₂ − μ), with λ₂ ≥ 2μ assumed, is
  // already below the width: a failed certificate costs a factorisation.
  bool smallest(const Matrix& G, const FixedCholesky<Scalar, K>& factor, Scalar shift) noexcept {
    Scalar mu, rho;
    rayleigh(G, v_min_, mu, rho);
    // Inverse steps with the factor already there, certified by Kato–Temple: no further
    // factorisation while λ_min is well separated (every near-singular UR10 pose).
    const Scalar trace_inv = factor.inverse_frobenius_sq();
    for (int k = 0; k < kPlain; ++k) {
      if (temple_min(mu, rho, trace_inv, shift)) return true;
      factor.solve_in_place(v_min_);
      if (!normalize(v_min_)) return false;
      rayleigh(G, v_min_, mu, rho);
    }
    if (temple_min(mu, rho, trace_inv, shift)) return true;
    FixedCholesky<Scalar, K> F;
    for (int pass = 0; pass < kPasses; ++pass) {
      Scalar w = width(mu);
      if (rho * rho > w * mu) {
        Matrix A = G;
        A.diagonal().array() -= std::max(Scalar(0), mu - Scalar(2) * rho - w);
        ++factorisations_;
        if (!F.compute(A)) return false;
        for (int k = 0; k < kSolves; ++k) {
          F.solve_in_place(v_min_);
          if (!normalize(v_min_)) return false;
        }
        rayleigh(G, v_min_, mu, rho);
        w = width(mu);
        if (rho * rho > w * mu) continue;
      }
      Matrix A = G;
      A.diagonal().array() -= mu - w;
      ++factorisations_;
      if (mu > Scalar(0) && F.compute(A)) {  // λ_min ∈ (μ − w, μ]
        mu_min_ = mu;
        return true;
      }
      rho = std::max(rho, std::sqrt(w * mu) * Scalar(2));  // not converged after all: iterate
    }
    return false;
  }

  // λ_max: power steps, certified by the Kato–Temple inequality
  // λ_max ≤ μ + ρ²/(μ − b) for any b ≥ λ₂nd (b from the Frobenius norm:
  // λ₂nd² ≤ ‖G‖²_F − λ_max² ≤ ‖G‖²_F − μ²), so no factorisation is needed when the
  // top eigenvalue is well separated; otherwise shifted inverse steps with hI − G.
  bool largest(const Matrix& G) noexcept {
    const Scalar frob_sq = G.squaredNorm();
    Scalar mu, rho;
    rayleigh(G, v_max_, mu, rho);
    FixedCholesky<Scalar, K> F;
    for (int round = 0; round < 1 + kPasses; ++round) {
      const Scalar w = tolerance() * mu;
      const Scalar second = std::sqrt(std::max(Scalar(0), frob_sq - mu * mu) + Scalar(2) * noise_ * mu);
      if (mu > second && rho * rho <= w * (mu - second)) {  // λ_max ∈ [μ, μ + w]
        mu_max_ = mu;
        return true;
      }
      if (round == 0) {
        // Repeated squaring, (G/‖·‖)^(2^k): throughput-bound products instead of
        // latency-bound matrix-vector steps; λ₂nd/λ_max ≤ 0.8 on the UR10 is 1e-3 after 32.
        const Scalar trace = G.trace();
        if (!(trace > Scalar(0)) || !std::isfinite(trace)) return false;
        Matrix P = G / trace;
        for (int k = 0; k < kSquarings; ++k) {
          const Matrix Q = P * P;
          const Scalar t = Q.trace();  // ≥ λ_max(Q) > 0 unless Q underflowed
          if (!(t > Scalar(0))) return false;
          P = Q / t;
        }
        int j = 0;
        for (int i = 1; i < K; ++i)
          if (P(i, i) > P(j, j)) j = i;
        v_max_ = P.col(j);
        if (!normalize(v_max_)) return false;
      } else {
        Matrix A = -G;
        A.diagonal().array() += mu + Scalar(2) * rho + w;
        ++factorisations_;
        if (!F.compute(A)) return false;
        for (int k = 0; k < kSolves; ++k) {
          F.solve_in_place(v_max_);
          if (!normalize(v_max_)) return false;
        }
      }
      rayleigh(G, v_max_, mu, rho);
    }
    return false;
  }

  // Certified width: relative 512 ε, but never below twice the Cholesky test's rounding.
  Scalar width(Scalar mu) const noexcept { return std::max(tolerance() * mu, Scalar(2) * noise_); }

  Vector v_min_ = Vector::Zero(), v_max_ = Vector::Zero();
  Scalar mu_min_ = Scalar(0), mu_max_ = Scalar(0), noise_ = Scalar(0), upper_ = Scalar(0);
  int factorisations_ = 0;
};

}  // namespace detail
}  // namespace stackpick
