/**
 * @file
 * @brief Pneumatic gripper sizing (thesis section 3.1): weight, friction, safety
 * factor, minimum piston bore, and the next standard ISO 15552 / ISO 6432 bore.
 *
 * F = M·g, F_n = F/μ, F_grip = S·F_n, P·π·(D/2)² = F_grip ⇒ D = sqrt(4·F_grip / (π·P)).
 * The thesis's numbers: 19.62 N, 32.7 N, 65.4 N, D = 0.0154 m → a 16 mm bore.
 *
 * @note The free-body diagram (thesis Figure 3.1) has two friction contacts (the fixed
 * and the moving jaw), each giving μ·F_n, so the physical minimum is F/(2μ) = 16.35 N.
 * The thesis's F_n = F/μ counts one contact: an extra factor 2 of margin on top of S.
 * We keep the thesis's formula so its numbers are reproduced; see docs/packing.md.
 */
#pragma once

#include <array>
#include <cmath>
#include <optional>

#include "stackpick/core/check.hpp"
#include "stackpick/core/error.hpp"
#include "stackpick/core/scalar.hpp"

namespace stackpick {

/// Parameters of the gripper force analysis; defaults are the thesis's (section 3.1).
template <typename Scalar_>
struct GripperSizingParams {
  using Scalar = Scalar_;
  Scalar stack_mass = Scalar(2.0);     ///< kg, M: 200 envelopes of at most 10 g (section 3.1)
  Scalar gravity = Scalar(9.81);       ///< m/s², g (section 3.1)
  Scalar friction = Scalar(0.6);       ///< μ, jaw-envelope friction with silicone pads (sections 3.1, 3.2)
  Scalar safety_factor = Scalar(2.0);  ///< S, "simple pick and place operations" (section 3.1)
  Scalar pressure = Scalar(350000);    ///< Pa, P: 3.5 bar operating pressure (section 3.1)
};

/// Result of size_gripper(): the chain of forces and the bore it calls for.
template <typename Scalar_>
struct GripperSizing {
  using Scalar = Scalar_;
  Scalar weight = Scalar(0);        ///< N, F = M·g (the thesis's F_po)
  Scalar normal_force = Scalar(0);  ///< N, F_n = F/μ, the minimum normal force against slip
  Scalar grip_force = Scalar(0);    ///< N, F_grip = S·F_n, what the cylinder must deliver
  Scalar force_per_d2 = Scalar(0);  ///< N/m², P·π/4: F_act = force_per_d2 · D² (274889.357 in the thesis)
  Scalar min_bore = Scalar(0);      ///< m, D = sqrt(4·F_grip / (π·P))
  std::optional<Scalar> standard_bore;  ///< m, the smallest standard bore ≥ min_bore; empty above 100 mm
};

STACKPICK_DOUBLE_ALIAS(GripperSizingParams);
STACKPICK_DOUBLE_ALIAS(GripperSizing);

/**
 * @brief The standard cylinder bores, in millimetres: ISO 6432 (8–25 mm) followed by
 * the ISO 15552 series (32–100 mm). Larger ISO 15552 bores exist (125…320 mm) but are
 * far beyond any envelope gripper.
 */
inline constexpr std::array<int, 12> standard_bores_mm = {8, 10, 12, 16, 20, 25, 32, 40, 50, 63, 80, 100};

/**
 * @brief The smallest standard bore (metres) that is at least @p min_bore metres.
 * @param[in] min_bore required bore, m (finite, ≥ 0)
 * @return the bore in metres, or empty when @p min_bore exceeds 100 mm.
 * @throws InvalidArgument naming "min_bore" for a negative or non-finite value.
 * @note A bore that equals a standard size to within 1 nm is taken as that size (so a
 * computed 0.016000000001 m still selects 16 mm).
 */
template <typename Scalar>
std::optional<Scalar> next_standard_bore(Scalar min_bore) {
  STACKPICK_CHECK(std::isfinite(min_bore) && min_bore >= Scalar(0), "min_bore", "must be finite and >= 0");
  for (int mm : standard_bores_mm) {
    const Scalar bore = Scalar(mm) / Scalar(1000);
    if (bore >= min_bore - Scalar(1e-9)) return bore;
  }
  return std::nullopt;
}

/**
 * @brief Sizes the gripper's pneumatic cylinder (thesis section 3.1).
 * @param[in] p masses, friction, safety factor and pressure (SI units)
 * @return the force chain, the minimum bore and the next standard bore
 * @throws InvalidArgument naming the field ("stack_mass", "gravity", "friction",
 * "safety_factor", "pressure") when it is non-finite or not positive, or a safety factor < 1.
 */
template <typename Scalar>
GripperSizing<Scalar> size_gripper(const GripperSizingParams<Scalar>& p = {}) {
  stackpick::check_positive(p.stack_mass, "stack_mass");
  stackpick::check_positive(p.gravity, "gravity");
  stackpick::check_positive(p.friction, "friction");
  STACKPICK_CHECK(std::isfinite(p.safety_factor) && p.safety_factor >= Scalar(1), "safety_factor",
                  "must be finite and >= 1");
  stackpick::check_positive(p.pressure, "pressure");
  GripperSizing<Scalar> r;
  r.weight = p.stack_mass * p.gravity;
  r.normal_force = r.weight / p.friction;
  r.grip_force = p.safety_factor * r.normal_force;
  r.force_per_d2 = p.pressure * pi<Scalar> / Scalar(4);
  r.min_bore = std::sqrt(r.grip_force / r.force_per_d2);
  r.standard_bore = next_standard_bore(r.min_bore);
  return r;
}

}  // namespace stackpick
