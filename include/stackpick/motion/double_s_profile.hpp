/**
 * @file
 * @brief Jerk-limited "double S" time scaling, Biagiotti–Melchiorri, "Trajectory
 * Planning for Automatic Machines and Robots" (Springer 2008), §3.4.
 */
#pragma once

#include <cstddef>

#include <algorithm>
#include <cmath>

#include "stackpick/core/scalar.hpp"
#include "stackpick/motion/time_scaling.hpp"

namespace stackpick {

/**
 * @brief Rest-to-rest s(t) with bounded velocity, acceleration and jerk (seven phases).
 *
 * The book's §3.4 procedure for q0 = 0, q1 = 1, v0 = v1 = 0 (so T_j1 = T_j2, T_a = T_d):
 * - a_max is reached iff v_max j_max ≥ a_max²: T_j = a_max/j_max, T_a = T_j + v_max/a_max,
 *   else T_j = sqrt(v_max/j_max), T_a = 2 T_j (eq. 3.19);
 * - T_v = 1/v_max − T_a (eq. 3.18 with h = 1); if T_v < 0, v_max is not reached:
 *   T_v = 0, T_j = a_max/j_max, T_a = (a_max²/j_max + sqrt(a_max⁴/j_max² + 4 a_max))/(2 a_max)
 *   (eq. 3.25a with v0 = v1 = 0), and if then T_a < 2 T_j a_max is not reached either —
 *   the book lowers a_max iteratively; for rest-to-rest the answer is closed-form:
 *   T_j = cbrt(1/(2 j_max)), T_a = 2 T_j.
 * Evaluation follows eqs. 3.30a–g; the deceleration half is the mirror image
 * s(t) = 1 − s_acc(T − t). A stretched profile is the fastest one slowed down uniformly,
 * s(t) = s₀(λt) with λ = T₀/T ≤ 1, which scales ṡ, s̈, s⃛ by λ, λ², λ³.
 *
 * Limits are normalised (1/s, 1/s², 1/s³), see time_scaling.hpp.
 */
template <typename Scalar_>
class DoubleSProfile {
 public:
  using Scalar = Scalar_;

  /// The fastest profile for the normalised limits.
  /// @throws InvalidArgument ("v_max", "a_max", "j_max") unless each is finite and > 0.
  DoubleSProfile(Scalar v_max, Scalar a_max, Scalar j_max) {
    detail::check_positive(v_max, "v_max");
    detail::check_positive(a_max, "a_max");
    detail::check_positive(j_max, "j_max");
    j_ = j_max;
    // Ratios instead of products: v·j and a² overflow for limits near 1e300, which made
    // the duration infinite.
    if (v_max / a_max >= a_max / j_max) {
      tj_ = a_max / j_max;
      ta_ = tj_ + v_max / a_max;
    } else {
      tj_ = std::sqrt(v_max / j_max);
      ta_ = Scalar(2) * tj_;
    }
    tv_ = Scalar(1) / v_max - ta_;
    if (tv_ > Scalar(0)) {
      vlim_ = v_max;
    } else {
      tv_ = Scalar(0);
      tj_ = a_max / j_max;
      // T_a = (a²/j + sqrt(a⁴/j² + 4a)) / 2a, written without a⁴ (eq. 3.26 with q1 − q0 = 1)
      const Scalar h = a_max / (Scalar(2) * j_max);
      ta_ = h + std::sqrt(h * h + Scalar(1) / a_max);
      if (ta_ < Scalar(2) * tj_) {
        tj_ = std::cbrt(Scalar(1) / (Scalar(2) * j_max));
        ta_ = Scalar(2) * tj_;
      }
      vlim_ = j_max * tj_ * (ta_ - tj_);  // = a_lim (T_a − T_j), eq. 3.29a
    }
    alim_ = j_max * tj_;
    T0_ = Scalar(2) * ta_ + tv_;
    T_ = T0_;
  }

  /// The profile slowed uniformly to @p duration (s).
  /// @throws InvalidArgument ("duration") when it is shorter than minimum_duration().
  DoubleSProfile(Scalar v_max, Scalar a_max, Scalar j_max, Scalar duration)
      : DoubleSProfile(v_max, a_max, j_max) {
    detail::check_duration(duration, T0_);
    if (duration > T0_) {
      lambda_ = T0_ / duration;
      T_ = duration;
    }
  }

  /// The shortest rest-to-rest duration (s) for the normalised limits.
  static Scalar minimum_duration(Scalar v_max, Scalar a_max, Scalar j_max) {
    return DoubleSProfile(v_max, a_max, j_max).duration();
  }

  Scalar duration() const noexcept { return T_; }
  /// Peak ṡ (1/s), after stretching.
  Scalar peak_velocity() const noexcept { return vlim_ * lambda_; }
  /// Peak |s̈| (1/s²), after stretching.
  Scalar peak_acceleration() const noexcept { return alim_ * lambda_ * lambda_; }
  /// Peak |s⃛| (1/s³), after stretching.
  Scalar peak_jerk() const noexcept { return j_ * lambda_ * lambda_ * lambda_; }

  /// s only, at t_j = (k0 + j) · period for j < m (the fixed-period samplers' path).
  void positions(std::size_t k0, Scalar period, std::size_t m, Scalar* s) const noexcept {
    for (std::size_t j = 0; j < m; ++j) s[j] = evaluate(static_cast<Scalar>(k0 + j) * period).s;
  }

  /// s and its derivatives at time @p t (s); clamped outside [0, T]. Never throws.
  ScalingSample<Scalar> evaluate(Scalar t) const noexcept {
    ScalingSample<Scalar> out;
    if (!(t > Scalar(0))) return out;
    if (t >= T_) {
      out.s = Scalar(1);
      return out;
    }
    const Scalar tau = t * lambda_;
    if (tau <= ta_) {
      out = accelerating(tau);
    } else if (tau <= ta_ + tv_) {
      out.s = vlim_ * (Scalar(0.5) * ta_ + (tau - ta_));
      out.s_dot = vlim_;
    } else {
      const ScalingSample<Scalar> m = accelerating(std::max(Scalar(0), T0_ - tau));
      out.s = Scalar(1) - m.s;
      out.s_dot = m.s_dot;
      out.s_ddot = -m.s_ddot;
      out.s_dddot = m.s_dddot;
    }
    out.s = std::min(Scalar(1), std::max(Scalar(0), out.s));
    const Scalar l2 = lambda_ * lambda_;
    out.s_dot *= lambda_;
    out.s_ddot *= l2;
    out.s_dddot *= l2 * lambda_;
    return out;
  }

 private:
  /// The acceleration half, eqs. 3.30a–c with q0 = 0, v0 = 0, at unscaled time tau ∈ [0, T_a].
  ScalingSample<Scalar> accelerating(Scalar tau) const noexcept {
    ScalingSample<Scalar> o;
    if (tau < tj_) {
      o.s = j_ * tau * tau * tau / Scalar(6);
      o.s_dot = Scalar(0.5) * j_ * tau * tau;
      o.s_ddot = j_ * tau;
      o.s_dddot = j_;
    } else if (tau < ta_ - tj_) {
      o.s = alim_ / Scalar(6) * (Scalar(3) * tau * tau - Scalar(3) * tj_ * tau + tj_ * tj_);
      o.s_dot = alim_ * (tau - Scalar(0.5) * tj_);
      o.s_ddot = alim_;
    } else {
      const Scalar u = ta_ - tau;
      o.s = vlim_ * (Scalar(0.5) * ta_ - u) + j_ * u * u * u / Scalar(6);
      o.s_dot = vlim_ - Scalar(0.5) * j_ * u * u;
      o.s_ddot = j_ * u;
      o.s_dddot = -j_;
    }
    return o;
  }

  Scalar j_ = Scalar(0), tj_ = Scalar(0), ta_ = Scalar(0), tv_ = Scalar(0);
  Scalar vlim_ = Scalar(0), alim_ = Scalar(0), T0_ = Scalar(0), T_ = Scalar(0), lambda_ = Scalar(1);
};

STACKPICK_SCALAR_ALIASES(DoubleSProfile);

}  // namespace stackpick
