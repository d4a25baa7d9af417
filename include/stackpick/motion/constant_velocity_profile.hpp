/**
 * @file
 * @brief The thesis's time scaling, s = t/T (ch. 5: P(t) = P_start + (P_end − P_start) t/T).
 */
#pragma once

#include <cstddef>

#include "stackpick/core/scalar.hpp"
#include "stackpick/motion/time_scaling.hpp"

namespace stackpick {

/**
 * @brief Constant path speed: s(t) = t/T on [0, T].
 *
 * This is what thesis ch. 5 uses for both lines and arcs (θ_t = ω t with ω = θ/T).
 * The speed jumps from 0 to 1/T at t = 0 and back at T: the acceleration is unbounded
 * there (reported as 0), which is why the thesis executed its paths through Pilz's
 * trapezoidal timing; use TrapezoidalProfile or DoubleSProfile for a real arm.
 */
template <typename Scalar_>
class ConstantVelocityProfile {
 public:
  using Scalar = Scalar_;

  /// @param[in] T duration (s), finite and > 0, and long enough for its speed 1/T to be
  /// finite (a subnormal T such as 1e-310 s would sample ∞). @throws InvalidArgument ("T") otherwise.
  explicit ConstantVelocityProfile(Scalar T) : T_(T) {
    detail::check_positive(T, "T");
    rate_ = Scalar(1) / T;
    STACKPICK_CHECK(std::isfinite(rate_), "T", "is too short: its speed 1/T overflows");
  }

  /// The shortest duration (s) whose speed 1/T stays within @p v_max (1/s).
  /// @throws InvalidArgument ("v_max") unless v_max is finite and > 0.
  static Scalar minimum_duration(Scalar v_max) {
    detail::check_positive(v_max, "v_max");
    return Scalar(1) / v_max;
  }

  /// The fastest profile for the normalised speed limit @p v_max (1/s).
  static ConstantVelocityProfile fastest(Scalar v_max) {
    return ConstantVelocityProfile(minimum_duration(v_max));
  }

  /// A profile of the given @p duration (s) with speed ≤ @p v_max.
  /// @throws InvalidArgument ("duration") when it is shorter than 1/v_max.
  static ConstantVelocityProfile stretched(Scalar v_max, Scalar duration) {
    detail::check_duration(duration, minimum_duration(v_max));
    return ConstantVelocityProfile(duration);
  }

  Scalar duration() const noexcept { return T_; }
  /// The constant speed 1/T (1/s).
  Scalar velocity() const noexcept { return rate_; }

  /// s only, at t_j = (k0 + j) · period for j < m (the fixed-period samplers' path).
  void positions(std::size_t k0, Scalar period, std::size_t m, Scalar* s) const noexcept {
    for (std::size_t j = 0; j < m; ++j) s[j] = evaluate(static_cast<Scalar>(k0 + j) * period).s;
  }

  /// s and its derivatives at time @p t (s); clamped outside [0, T]. Never throws.
  ScalingSample<Scalar> evaluate(Scalar t) const noexcept {
    ScalingSample<Scalar> out;
    if (!(t > Scalar(0))) return out;  // also catches NaN: hold the start
    if (t >= T_) {
      out.s = Scalar(1);
      return out;
    }
    out.s = t * rate_;
    out.s_dot = rate_;
    return out;
  }

 private:
  Scalar T_;
  Scalar rate_;
};

STACKPICK_SCALAR_ALIASES(ConstantVelocityProfile);

}  // namespace stackpick
