/**
 * @file
 * @brief Adapters from the tracking module's results to the pick planner's inputs
 * (pick/types.hpp, plan_intercept()).
 */
#pragma once

#include <algorithm>
#include <cmath>

#include "stackpick/pick/types.hpp"
#include "stackpick/tracking/conveyor_types.hpp"

namespace stackpick {

/**
 * @brief The velocity as the pick planner takes it (pick/types.hpp, plan_intercept()).
 * @note pick's velocity_std is isotropic; we give the largest per-axis σ of the in-plane
 * covariance, which is conservative along the belt.
 */
template <typename Scalar>
ConveyorEstimate<Scalar> to_conveyor_estimate(const ConveyorVelocity<Scalar>& v) noexcept {
  ConveyorEstimate<Scalar> out;
  out.velocity = v.velocity;
  out.velocity_std = std::sqrt(std::max(Scalar(0), v.covariance.diagonal().maxCoeff()));
  return out;
}

/**
 * @brief A prediction as the pick planner's notch observation (pick/types.hpp).
 * @note The time is narrowed to Scalar as pick stores it; position_std is the largest
 * per-axis σ (isotropic, conservative).
 */
template <typename Scalar>
NotchObservation<Scalar> to_notch_observation(const NotchPrediction<Scalar>& p) noexcept {
  NotchObservation<Scalar> out;
  out.position = p.position;
  out.time = Scalar(p.time);
  out.position_std = p.sigma.maxCoeff();
  return out;
}

}  // namespace stackpick
