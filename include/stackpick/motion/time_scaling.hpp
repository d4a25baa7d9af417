/**
 * @file
 * @brief The common currency of the time-scaling profiles: s(t) and its derivatives.
 *
 * A path is parametrised by s ∈ [0, 1] (thesis ch. 5: P(t) = P_start + (P_end − P_start)
 * t/T is the path at s = t/T). A profile maps time to s and is independent of the path,
 * so any profile times any segment. Profiles work in normalised units: velocity limits
 * in 1/s, accelerations in 1/s², jerks in 1/s³ (a limit in m/s divided by the path
 * length in m). scaling_limits() in timed_segment.hpp does that division for a segment.
 */
#pragma once

#include <cmath>
#include <limits>
#include <string>

#include "stackpick/core/scalar.hpp"
#include "stackpick/core/error.hpp"

namespace stackpick {

/**
 * @brief The path parameter and its time derivatives at one instant.
 *
 * Before t = 0 every profile holds s = 0 at rest; after its duration, s = 1 at rest.
 */
template <typename Scalar_>
struct ScalingSample {
  using Scalar = Scalar_;
  Scalar s = Scalar(0);        ///< path parameter, in [0, 1]
  Scalar s_dot = Scalar(0);    ///< ds/dt (1/s)
  Scalar s_ddot = Scalar(0);   ///< d²s/dt² (1/s²)
  Scalar s_dddot = Scalar(0);  ///< d³s/dt³ (1/s³): the jerk; 0 between the jumps of a trapezoid
};

STACKPICK_SCALAR_ALIASES(ScalingSample);

namespace detail {

/// Throws InvalidArgument(name) unless @p value is finite and > 0.
template <typename Scalar>
void check_positive(Scalar value, const char* name) {
  STACKPICK_CHECK(std::isfinite(value) && value > Scalar(0), name,
                  "must be positive and finite (got " + std::to_string(value) + ")");
}

/// Throws InvalidArgument("duration") unless it is finite and not shorter than @p minimum.
template <typename Scalar>
void check_duration(Scalar duration, Scalar minimum) {
  check_positive(duration, "duration");
  // A relative slack of a few ulps: a duration computed from the same limits must pass.
  STACKPICK_CHECK(duration >= minimum * (Scalar(1) - Scalar(16) * std::numeric_limits<Scalar>::epsilon()),
                  "duration",
                  "shorter than the minimum " + std::to_string(minimum) + " s that the limits allow");
}

}  // namespace detail
}  // namespace stackpick
