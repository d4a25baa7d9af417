/**
 * @file
 * @brief Internal: cos/sin of many nearby angles at once, for the fixed-period samplers.
 *
 * A block of angles φ_k close to an anchor φ_0 (|φ_k − φ_0| ≤ 0.3 rad) costs one libm
 * sin/cos pair for the anchor and, per angle, two short polynomials in δ = φ_k − φ_0
 * (degree 9/10 when the block spans ≤ 0.07 rad, 13/14 up to 0.3 rad)
 * plus one 2-D rotation: cos φ_k = cos φ_0 cos δ − sin φ_0 sin δ, and so on. The loop has
 * no branches, so the compiler vectorises it. Truncation error of the polynomials on
 * |δ| ≤ 0.3 is below 1e-20; each result is within a few ulps of libm's. Blocks that span
 * more than 0.3 rad (coarse periods such as Pilz's 0.1 s on a fast segment) use libm per
 * angle instead.
 */
#pragma once

#include <cmath>
#include <cstddef>

namespace stackpick::detail {

/// Largest |δ| handed to the polynomials.
template <typename Scalar>
constexpr Scalar batch_trig_reach() {
  return Scalar(0.3);
}

/// cos δ and sin δ for |δ| ≤ 0.3 (Taylor to δ¹⁴ and δ¹³; remainder < 1e-20).
template <typename Scalar>
inline void small_sincos(Scalar d, Scalar& c, Scalar& s) noexcept {
  const Scalar x2 = d * d;
  s = d * (Scalar(1) + x2 * (Scalar(-1.0 / 6) +
                             x2 * (Scalar(1.0 / 120) + x2 * (Scalar(-1.0 / 5040) +
                                                             x2 * (Scalar(1.0 / 362880) +
                                                                   x2 * (Scalar(-1.0 / 39916800) +
                                                                         x2 * Scalar(1.0 / 6227020800)))))));
  c = Scalar(1) +
      x2 * (Scalar(-0.5) +
            x2 * (Scalar(1.0 / 24) +
                  x2 * (Scalar(-1.0 / 720) +
                        x2 * (Scalar(1.0 / 40320) +
                              x2 * (Scalar(-1.0 / 3628800) +
                                    x2 * (Scalar(1.0 / 479001600) + x2 * Scalar(-1.0 / 87178291200)))))));
}

/// cos δ and sin δ for |δ| ≤ 0.07 (Taylor to δ¹⁰ and δ⁹; remainder < 1e-20): the usual
/// case at 1 kHz, where a block of 32 samples spans a few hundredths of a radian.
template <typename Scalar>
inline void tiny_sincos(Scalar d, Scalar& c, Scalar& s) noexcept {
  const Scalar x2 = d * d;
  s = d * (Scalar(1) + x2 * (Scalar(-1.0 / 6) + x2 * (Scalar(1.0 / 120) + x2 * (Scalar(-1.0 / 5040) +
                                                                                x2 * Scalar(1.0 / 362880)))));
  c = Scalar(1) +
      x2 * (Scalar(-0.5) +
            x2 * (Scalar(1.0 / 24) +
                  x2 * (Scalar(-1.0 / 720) + x2 * (Scalar(1.0 / 40320) + x2 * Scalar(-1.0 / 3628800)))));
}

/// Largest |δ| handed to tiny_sincos().
template <typename Scalar>
constexpr Scalar batch_trig_tiny_reach() {
  return Scalar(0.07);
}

/// c[k] = cos(rate · s[k]), sn[k] = sin(rate · s[k]) for k < n, s[] nondecreasing.
template <typename Scalar>
inline void batch_sincos(Scalar rate, const Scalar* s, std::size_t n, Scalar* c, Scalar* sn) noexcept {
  if (n == 0) return;
  const Scalar phi0 = rate * s[0];
  const Scalar span = std::abs(rate * (s[n - 1] - s[0]));
  if (!(span <= batch_trig_reach<Scalar>())) {
    for (std::size_t k = 0; k < n; ++k) {
      const Scalar a = rate * s[k];
      c[k] = std::cos(a);
      sn[k] = std::sin(a);
    }
    return;
  }
  const Scalar c0 = std::cos(phi0), s0 = std::sin(phi0);
  const Scalar s_first = s[0];
  if (span <= batch_trig_tiny_reach<Scalar>()) {
    for (std::size_t k = 0; k < n; ++k) {
      Scalar cd, sd;
      tiny_sincos(rate * (s[k] - s_first), cd, sd);
      c[k] = c0 * cd - s0 * sd;
      sn[k] = s0 * cd + c0 * sd;
    }
    return;
  }
  for (std::size_t k = 0; k < n; ++k) {
    Scalar cd, sd;
    small_sincos(rate * (s[k] - s_first), cd, sd);
    c[k] = c0 * cd - s0 * sd;
    sn[k] = s0 * cd + c0 * sd;
  }
}

}  // namespace stackpick::detail
