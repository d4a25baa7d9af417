/**
 * @file
 * @brief An intercept plan refused when its descent's swept fixed jaw meets the moving
 * notch plate: plan_intercept() (pick/intercept.hpp) followed by the clearance of
 * descent_notch_clearance() (pick/synchronised_approach.hpp) over the descent the cell
 * will execute, with status InterceptStatus::JawMeetsLine instead of a plan that collides.
 *
 * Why a check at planning time: the thesis's fixed-point descent (chapter 5, step 7)
 * descends at a fixed world point standoff = thickness/2 + behind_clearance upstream of
 * where the notch will be at t1, so the notch, travelling downstream at the belt speed,
 * sweeps through the jaw's footprint while the jaw is already below the notch's top edge
 * (pick/synchronised_approach.hpp gives the closed form). A belt-synchronised descent keeps
 * behind_clearance. The check takes the notch moving at the estimated belt velocity, and
 * optionally at the estimate ± velocity_sigmas·σ_v along the belt: a notch running faster
 * or slower than estimated closes or opens the along-belt gap by that error times the time
 * the jaw spends beside the plate (the last touchdown_depth / down_speed of the descent,
 * 0.4 s by default; above the plate's top edge the jaw is clear whatever the gap).
 */
#pragma once

#include <algorithm>
#include <cmath>

#include "stackpick/core/error.hpp"
#include "stackpick/packing/envelope.hpp"
#include "stackpick/pick/intercept.hpp"
#include "stackpick/pick/synchronised_approach.hpp"
#include "stackpick/pick/types.hpp"

namespace stackpick {

/// Parameters of the descent check (pick/descent_check.hpp).
template <typename Scalar_>
struct DescentCheckParams {
  using Scalar = Scalar_;
  /// The descent the cell executes: the check is of that path.
  DescentMode mode = DescentMode::BeltSynchronised;
  /// m, refuse when the certified lower bound of the jaw–notch clearance is ≤ this
  /// (default 0: refuse contact; a touching jaw is contact).
  Scalar min_clearance = Scalar(0);
  /// Also check the notch moving at the estimate ± this many σ_v along the belt (0: the
  /// estimate only).
  Scalar velocity_sigmas = Scalar(0);
  JawPlate<Scalar> jaw;  ///< the fixed jaw's plate
  int samples = 2001;    ///< sampled times over the descent (1 ms over the 2 s default)
};

STACKPICK_DOUBLE_ALIAS(DescentCheckParams);

/**
 * @brief Checks the descent parameters.
 * @throws InvalidArgument ("descent_check.min_clearance", "descent_check.velocity_sigmas",
 * "descent_check.jaw", "descent_check.samples") for non-finite or negative values, a jaw
 * plate without positive sizes, or fewer than 2 samples.
 */
template <typename Scalar>
void validate(const DescentCheckParams<Scalar>& p) {
  STACKPICK_CHECK(std::isfinite(p.min_clearance), "descent_check.min_clearance", "must be finite");
  STACKPICK_CHECK(std::isfinite(p.velocity_sigmas) && p.velocity_sigmas >= Scalar(0),
                  "descent_check.velocity_sigmas", "must be finite and >= 0");
  STACKPICK_CHECK(std::isfinite(p.jaw.thickness) && p.jaw.thickness > Scalar(0) &&
                      std::isfinite(p.jaw.width) && p.jaw.width > Scalar(0) && std::isfinite(p.jaw.length) &&
                      p.jaw.length > Scalar(0),
                  "descent_check.jaw", "sizes must be finite and > 0");
  STACKPICK_CHECK(p.samples >= 2, "descent_check.samples", "must be >= 2");
}

/**
 * @brief The jaw–notch clearance of @p plan's descent; a plan whose certified clearance
 * is ≤ min_clearance gets status JawMeetsLine. A plan that is not Ok is left as it is.
 * @param[in,out] plan     a plan of plan_intercept()
 * @param[in]     conveyor the belt estimate the plan was made with (velocity and σ_v)
 * @param[in]     dp       check parameters
 * @param[in]     ip       the intercept parameters the plan was made with (protrusion direction)
 * @param[in]     env      envelope and notch sizes
 * @return the smallest clearance over the checked belt velocities (default-constructed,
 *   infinite, when the plan was not Ok).
 * @throws InvalidArgument for invalid @p dp or @p env.
 */
template <typename Scalar>
DescentClearance<Scalar> check_descent(InterceptPlan<Scalar>& plan, const ConveyorEstimate<Scalar>& conveyor,
                                       const DescentCheckParams<Scalar>& dp = {},
                                       const InterceptParams<Scalar>& ip = {},
                                       const EnvelopeGeometry<Scalar>& env = {}) {
  validate(dp);
  validate(env);
  DescentClearance<Scalar> worst;
  if (plan.status != InterceptStatus::Ok) return worst;
  const SynchronisedDescent<Scalar> d = plan_descent(plan, dp.mode);
  const Vector3<Scalar> along = plan.world_R_A.col(1);
  const Scalar k = dp.velocity_sigmas * conveyor.velocity_std;
  const int n = k > Scalar(0) ? 3 : 1;
  for (int i = 0; i < n; ++i) {
    const Scalar dv = i == 0 ? Scalar(0) : (i == 1 ? k : -k);
    const Vector3<Scalar> v = conveyor.velocity + dv * along;
    const DescentClearance<Scalar> c = descent_notch_clearance(
        d, plan.notch_at_t1, v, ip.protrusion_direction, plan.slice_sign, env, dp.jaw, dp.samples);
    if (i == 0 || c.lower_bound < worst.lower_bound) worst = c;
  }
  if (!(worst.lower_bound > dp.min_clearance)) plan.status = InterceptStatus::JawMeetsLine;
  return worst;
}

/**
 * @brief plan_intercept(), then check_descent(): the plan of the given notch refused with
 * JawMeetsLine when the descent the cell executes (dp.mode) brings the fixed jaw into the
 * moving notch plate. Never throws for data.
 * @param[in]  notch        the notch of the stack to pick
 * @param[in]  conveyor     belt velocity in W
 * @param[in]  now          s, planning time, same clock as notch.time
 * @param[in]  current_tool world_T_tool now (start of the hover move)
 * @param[in]  ip           intercept parameters
 * @param[in]  dp           check parameters
 * @param[in]  env          envelope dimensions
 * @param[out] clearance    when not null: the descent's clearance (infinite when the plan
 *                          was refused before the check)
 * @throws InvalidArgument for invalid @p ip, @p dp or @p env (configuration errors).
 */
template <typename Scalar>
InterceptPlan<Scalar> plan_checked_intercept(const NotchObservation<Scalar>& notch,
                                             const ConveyorEstimate<Scalar>& conveyor, Scalar now,
                                             const Pose<Scalar>& current_tool,
                                             const InterceptParams<Scalar>& ip = {},
                                             const DescentCheckParams<Scalar>& dp = {},
                                             const EnvelopeGeometry<Scalar>& env = {},
                                             DescentClearance<Scalar>* clearance = nullptr) {
  InterceptPlan<Scalar> plan = plan_intercept(notch, conveyor, now, current_tool, ip, env);
  const DescentClearance<Scalar> c = check_descent(plan, conveyor, dp, ip, env);
  if (clearance != nullptr) *clearance = c;
  return plan;
}

}  // namespace stackpick
