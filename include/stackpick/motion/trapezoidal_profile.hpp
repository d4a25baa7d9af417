/**
 * @file
 * @brief Trapezoidal time scaling (velocity and acceleration limited), with the
 * triangular fallback, as Pilz LIN/CIRC and KDL's VelocityProfile_Trap time their paths.
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "stackpick/core/scalar.hpp"
#include "stackpick/motion/time_scaling.hpp"

namespace stackpick {

/**
 * @brief Rest-to-rest s(t) with constant acceleration a, cruise at v, constant deceleration a.
 *
 * The fastest profile accelerates at a_max to v_max, cruises, and brakes at a_max. When
 * the path is too short to reach v_max (v_max² > a_max in normalised units) it is a
 * triangle: accelerate for sqrt(1/a_max), then brake. A stretched profile keeps a_max and
 * lowers the cruise speed to the root of T = 1/v + v/a (Biagiotti–Melchiorri,
 * "Trajectory Planning for Automatic Machines and Robots", §3.2.2 with a given
 * duration), so the acceleration phases stay as short as the limits allow.
 *
 * Limits are normalised: (m/s)/(path length m) = 1/s, see time_scaling.hpp.
 * Invariants: 0 ≤ ṡ ≤ v ≤ v_max, |s̈| ≤ a_max, s(0) = 0, s(T) = 1.
 */
template <typename Scalar_>
class TrapezoidalProfile {
 public:
  using Scalar = Scalar_;

  /// The fastest profile for @p v_max (1/s) and @p a_max (1/s²).
  /// @throws InvalidArgument ("v_max", "a_max") unless both are finite and > 0.
  TrapezoidalProfile(Scalar v_max, Scalar a_max) {
    detail::check_positive(v_max, "v_max");
    detail::check_positive(a_max, "a_max");
    a_ = a_max;
    if (v_max * v_max >= a_max) {  // triangle: the peak speed sqrt(a) stays below v_max
      ta_ = std::sqrt(Scalar(1) / a_max);
      v_ = a_max * ta_;
      T_ = Scalar(2) * ta_;
    } else {
      v_ = v_max;
      ta_ = v_max / a_max;
      T_ = Scalar(1) / v_max + ta_;
    }
  }

  /// A profile of exactly @p duration (s) within the limits: a_max kept, cruise lowered.
  /// @throws InvalidArgument ("duration") when it is shorter than minimum_duration().
  TrapezoidalProfile(Scalar v_max, Scalar a_max, Scalar duration) : TrapezoidalProfile(v_max, a_max) {
    detail::check_duration(duration, T_);
    if (duration <= T_) return;
    // v² − a T v + a = 0, the smaller root in the cancellation-free form.
    const Scalar aT = a_ * duration;
    const Scalar disc = std::max(Scalar(0), aT * aT - Scalar(4) * a_);
    v_ = Scalar(2) * a_ / (aT + std::sqrt(disc));
    ta_ = v_ / a_;
    T_ = duration;
  }

  /// The shortest rest-to-rest duration (s) for the normalised limits.
  static Scalar minimum_duration(Scalar v_max, Scalar a_max) {
    return TrapezoidalProfile(v_max, a_max).duration();
  }

  Scalar duration() const noexcept { return T_; }
  /// Cruise (peak) speed ṡ (1/s).
  Scalar cruise_velocity() const noexcept { return v_; }
  /// |s̈| during the ramps (1/s²).
  Scalar acceleration() const noexcept { return a_; }
  /// Length of each ramp (s); equals duration()/2 for a triangle.
  Scalar ramp_time() const noexcept { return ta_; }

  /// s only, at t_j = (k0 + j) · period for j < m (the fixed-period samplers' path). A
  /// block inside one phase runs as one branch-free, vectorisable loop; otherwise per sample.
  void positions(std::size_t k0, Scalar period, std::size_t m, Scalar* s) const noexcept {
    if (m == 0) return;
    const Scalar first = static_cast<Scalar>(k0) * period, last = static_cast<Scalar>(k0 + m - 1) * period;
    if (first >= Scalar(0) && last < ta_) {
      const Scalar h = Scalar(0.5) * a_;
      for (std::size_t j = 0; j < m; ++j) {
        const Scalar t = static_cast<Scalar>(k0 + j) * period;
        s[j] = h * t * t;
      }
    } else if (first >= ta_ && last <= T_ - ta_) {
      const Scalar half = Scalar(0.5) * ta_;
      for (std::size_t j = 0; j < m; ++j) s[j] = v_ * (static_cast<Scalar>(k0 + j) * period - half);
    } else if (first > T_ - ta_ && last < T_) {
      const Scalar h = Scalar(0.5) * a_;
      for (std::size_t j = 0; j < m; ++j) {
        const Scalar u = T_ - static_cast<Scalar>(k0 + j) * period;
        s[j] = Scalar(1) - h * u * u;
      }
    } else {
      for (std::size_t j = 0; j < m; ++j) s[j] = evaluate(static_cast<Scalar>(k0 + j) * period).s;
    }
  }

  /// s and its derivatives at time @p t (s); clamped outside [0, T]. Never throws.
  ScalingSample<Scalar> evaluate(Scalar t) const noexcept {
    ScalingSample<Scalar> out;
    if (!(t > Scalar(0))) return out;
    if (t >= T_) {
      out.s = Scalar(1);
      return out;
    }
    if (t < ta_) {
      out.s = Scalar(0.5) * a_ * t * t;
      out.s_dot = a_ * t;
      out.s_ddot = a_;
    } else if (t <= T_ - ta_) {
      out.s = v_ * (t - Scalar(0.5) * ta_);
      out.s_dot = v_;
    } else {
      const Scalar u = T_ - t;
      out.s = Scalar(1) - Scalar(0.5) * a_ * u * u;
      out.s_dot = a_ * u;
      out.s_ddot = -a_;
    }
    return out;
  }

 private:
  Scalar a_ = Scalar(0), v_ = Scalar(0), ta_ = Scalar(0), T_ = Scalar(0);
};

STACKPICK_SCALAR_ALIASES(TrapezoidalProfile);

}  // namespace stackpick
