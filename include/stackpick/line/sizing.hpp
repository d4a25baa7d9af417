/**
 * @file
 * @brief Sizing a packing line: the stack period of a continuous envelope line and the
 * lower bound on the number of arms, ceil(cycle time / stack period).
 *
 * A continuous line delivers a stack every thickness / v seconds (200 × 0.775 mm =
 * 0.155 m: 11.1 s at 0.014 m/s, 6.5 s at 0.024 m/s). N arms packing one stack each per
 * cycle time T pack at most N / T stacks per second, so packing them all needs
 * N ≥ T / period: no dispatch policy can do with fewer.
 */
#pragma once

#include <cmath>

#include "stackpick/core/error.hpp"

namespace stackpick {

/**
 * @brief s between consecutive stacks of a continuous line.
 * @param[in] thickness m, stack length along the belt (0.155 m: 200 × 0.775 mm)
 * @param[in] speed     m/s, belt speed
 * @throws InvalidArgument "thickness" / "speed" when not finite and > 0.
 */
inline double stack_period(double thickness, double speed) {
  STACKPICK_CHECK(std::isfinite(thickness) && thickness > 0, "thickness", "must be finite and > 0");
  STACKPICK_CHECK(std::isfinite(speed) && speed > 0, "speed", "must be finite and > 0");
  return thickness / speed;
}

/**
 * @brief Fewest arms that can keep up: ceil(cycle_time / period), with a relative
 * tolerance of 1e-9 so that a cycle of exactly k periods needs k arms.
 * @param[in] cycle_time s, one arm's cycle (> 0)
 * @param[in] period     s, between stacks (> 0)
 * @throws InvalidArgument "cycle_time" / "period" when not finite and > 0.
 */
inline int arms_bound(double cycle_time, double period) {
  STACKPICK_CHECK(std::isfinite(cycle_time) && cycle_time > 0, "cycle_time", "must be finite and > 0");
  STACKPICK_CHECK(std::isfinite(period) && period > 0, "period", "must be finite and > 0");
  return static_cast<int>(std::ceil(cycle_time / period * (1 - 1e-9)));
}

/// m/s, the highest belt speed @p arms arms with cycle @p cycle_time (s) can keep up
/// with on a continuous line of stacks @p thickness (m) long: arms · thickness / cycle.
/// @throws InvalidArgument for arms < 1 or non-positive inputs.
inline double max_speed_bound(int arms, double cycle_time, double thickness = 0.155) {
  STACKPICK_CHECK(arms >= 1, "arms", "must be >= 1");
  STACKPICK_CHECK(std::isfinite(cycle_time) && cycle_time > 0, "cycle_time", "must be finite and > 0");
  STACKPICK_CHECK(std::isfinite(thickness) && thickness > 0, "thickness", "must be finite and > 0");
  return arms * thickness / cycle_time;
}

}  // namespace stackpick
