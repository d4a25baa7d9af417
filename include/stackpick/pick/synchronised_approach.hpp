/**
 * @file
 * @brief The final descent behind a moving notch, as a time-parametrised tool path: the
 * thesis's descent to a fixed world point (chapter 5, step 7), or a descent in a frame
 * travelling with the belt (conveyor tracking, as the UR, FANUC and ABB controllers do it),
 * and the clearance of the swept fixed jaw to the moving notch plate over either.
 *
 * Why: plan_intercept() puts the touchdown point standoff = thickness/2 + behind_clearance
 * (2.39 mm by default) upstream of where the notch will be at t1 and descends vertically at
 * that fixed world position. The notch, moving downstream at v, sweeps through that spot
 * (and through the jaw's thickness behind it) between t1 − (standoff + thickness/2 +
 * jaw_thickness)/v and t1 − (standoff − thickness/2)/v, when the jaw is already below the
 * notch's top edge: the fixed-point descent meets the notch. In the belt frame the notch
 * stands still, so a descent defined there keeps the gripping face behind_clearance behind
 * the notch's rear face for the whole descent.
 *
 * Both modes reuse the intercept plan: its t1, touchdown pose, down-move duration and belt
 * velocity. The vertical time law is the thesis's linear interpolation over t_down (chapter
 * 5, P(t) = P_start + (P_end − P_start)·t/T); the synchronised mode adds v·(t − t1).
 * Frames: W (z up); the tool axes are frame A's (docs/pick.md). Units: m, s.
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "stackpick/core/error.hpp"
#include "stackpick/packing/envelope.hpp"
#include "stackpick/pick/intercept.hpp"
#include "stackpick/pick/types.hpp"

namespace stackpick {

/// How the final descent is defined.
enum class DescentMode {
  FixedPoint,        ///< the thesis's step 7: a vertical line to a fixed point of W
  BeltSynchronised,  ///< the same line in a frame moving at the estimated belt velocity
};

/// A short name ("fixed_point", "belt_synchronised").
inline const char* to_string(DescentMode m) noexcept {
  return m == DescentMode::FixedPoint ? "fixed_point" : "belt_synchronised";
}

/**
 * @brief A planned descent: the tool pose as a function of time over [t_start, t1].
 *
 * Outside that interval pose_at() holds the end poses (before t_start: the hover pose, moving
 * with the belt in the synchronised mode; after t1: the touchdown pose, likewise).
 */
template <typename Scalar_>
struct SynchronisedDescent {
  using Scalar = Scalar_;
  DescentMode mode = DescentMode::BeltSynchronised;         ///< how the path is defined
  Scalar t_start = Scalar(0);                               ///< s, when the descent starts (t1 − t_down)
  Scalar t1 = Scalar(0);                                    ///< s, touchdown
  Pose<Scalar> touchdown = Pose<Scalar>::Identity();        ///< world_T_tool at t1
  Scalar hover_height = Scalar(0);                          ///< m, TCP above touchdown at t_start
  Vector3<Scalar> belt_velocity = Vector3<Scalar>::Zero();  ///< m/s, W: the estimate the belt frame moves at

  /// s, t_down.
  Scalar duration() const noexcept { return t1 - t_start; }

  /// m, W: the TCP position at time @p t (s).
  Vector3<Scalar> position_at(Scalar t) const noexcept {
    const Scalar T = duration();
    const Scalar s = T > Scalar(0) ? std::clamp((t - t_start) / T, Scalar(0), Scalar(1)) : Scalar(1);
    Vector3<Scalar> p = touchdown.translation();
    p.z() += hover_height * (Scalar(1) - s);
    if (mode == DescentMode::BeltSynchronised) p += belt_velocity * (t - t1);
    return p;
  }
  /// world_T_tool at time @p t (s): orientation fixed (frame A), position_at(t).
  Pose<Scalar> pose_at(Scalar t) const noexcept {
    Pose<Scalar> T = touchdown;
    T.translation() = position_at(t);
    return T;
  }
  /// m/s, W: the TCP velocity at time @p t (s) (one-sided at the ends, the descent's own).
  Vector3<Scalar> velocity_at(Scalar t) const noexcept {
    Vector3<Scalar> v = Vector3<Scalar>::Zero();
    const Scalar T = duration();
    if (T > Scalar(0) && t >= t_start && t <= t1) v.z() = -hover_height / T;
    if (mode == DescentMode::BeltSynchronised) v += belt_velocity;
    return v;
  }
};

using SynchronisedDescentd = SynchronisedDescent<double>;  ///< double precision
using SynchronisedDescentf = SynchronisedDescent<float>;   ///< single precision

/**
 * @brief The descent of an intercept plan, in the given mode.
 *
 * FixedPoint reproduces the plan's down move exactly (hover → touchdown, a fixed vertical
 * line). BeltSynchronised keeps the touchdown pose at t1 and moves the whole line with the
 * belt: the hover point at t_start is then v·t_down upstream of the plan's, and the arm
 * must arrive there already moving at v (a tracking controller's "synchronise" phase at
 * hover height, where the jaw is 0.08 m above the stack top).
 * @param[in] plan a plan from plan_intercept() (status Ok)
 * @param[in] mode the descent mode
 * @throws InvalidArgument ("plan") when the plan's status is not Ok.
 */
template <typename Scalar>
SynchronisedDescent<Scalar> plan_descent(const InterceptPlan<Scalar>& plan, DescentMode mode) {
  STACKPICK_CHECK(plan.status == InterceptStatus::Ok, "plan",
                  "needs an executable intercept plan (status ok)");
  SynchronisedDescent<Scalar> d;
  d.mode = mode;
  d.t1 = plan.t1;
  d.t_start = plan.t1 - plan.down_move.duration;
  d.touchdown = plan.down_move.end;
  d.hover_height = plan.down_move.start.translation().z() - plan.down_move.end.translation().z();
  d.belt_velocity = plan.belt_speed * plan.world_R_A.col(1);
  return d;
}

/**
 * @brief The fixed jaw as a plate in the tool frame (docs/pick.md tool convention): tool
 * y ∈ [−thickness, 0] behind the gripping face, tool z ∈ [−length, 0] above the tip, tool
 * x from the leading edge away from the slicing direction over width.
 */
template <typename Scalar_>
struct JawPlate {
  using Scalar = Scalar_;
  Scalar thickness = Scalar(0.004);  ///< m: ≈ 2 mm plate (docs/cell-sim.md) + 2 mm silicone (thesis 3.2)
  Scalar width = Scalar(0.07);       ///< m: the 7 cm contact square (thesis 3.3)
  Scalar length = Scalar(0.15);      ///< m (ours, as collision/ur_model.hpp GripperGeometry)
};

using JawPlated = JawPlate<double>;  ///< double precision
using JawPlatef = JawPlate<float>;   ///< single precision

/// @brief The clearance of the fixed jaw to the notch plate over a descent.
template <typename Scalar_>
struct DescentClearance {
  using Scalar = Scalar_;
  /// m: the smallest signed distance sampled (negative: the jaw is inside the notch plate
  /// by that much along the shallowest axis)
  Scalar min_clearance = std::numeric_limits<Scalar>::infinity();
  Scalar time_of_min = Scalar(0);  ///< s, when
  /// m: a certified lower bound of the clearance between samples: min_clearance minus the
  /// largest relative displacement over half a sample step
  Scalar lower_bound = std::numeric_limits<Scalar>::infinity();
  /// s, first sampled time with a negative or zero clearance (NaN when none)
  Scalar first_contact = std::numeric_limits<Scalar>::quiet_NaN();
  int samples = 0;  ///< number of sampled times
};

using DescentClearanced = DescentClearance<double>;  ///< double precision
using DescentClearancef = DescentClearance<float>;   ///< single precision

/**
 * @brief Clearance between the swept fixed jaw and the moving notch plate over the descent.
 *
 * The notch plate is the whole notch envelope: thickness along the belt centred on the
 * notch position, from its top edge (the notch position's height) down to the belt, and
 * across from its outer edge (notch_offset/2 beyond the notch position, toward
 * @p protrusion_direction) over the envelope width into the line. It moves at
 * @p true_belt_velocity and is at @p notch_at_t1 at t1. The jaw follows descent.pose_at().
 * Both are boxes with faces along frame A's axes (the tool's during the pick), so the
 * signed distance at each sample is closed form (per-axis gaps).
 * @param[in] descent              the planned descent
 * @param[in] notch_at_t1          m, W: the notch position (top edge, mid-plane) at t1
 * @param[in] true_belt_velocity   m/s, W: how the notch really moves
 * @param[in] protrusion_direction horizontal direction the notch sticks out to (cell: −x_W)
 * @param[in] slice_sign           the plan's slice_sign (±1): the jaw extends opposite to the slice
 * @param[in] env                  envelope and notch sizes
 * @param[in] jaw                  the fixed jaw's plate
 * @param[in] samples              number of sampled times over [t_start, t1], ≥ 2
 * @throws InvalidArgument ("samples", "slice_sign", "protrusion_direction", or env's fields).
 */
template <typename Scalar>
DescentClearance<Scalar> descent_notch_clearance(const SynchronisedDescent<Scalar>& descent,
                                                 const Vector3<Scalar>& notch_at_t1,
                                                 const Vector3<Scalar>& true_belt_velocity,
                                                 const Vector3<Scalar>& protrusion_direction,
                                                 Scalar slice_sign, const EnvelopeGeometry<Scalar>& env = {},
                                                 const JawPlate<Scalar>& jaw = {}, int samples = 2001) {
  validate(env);
  STACKPICK_CHECK(samples >= 2, "samples", "must be >= 2");
  STACKPICK_CHECK(slice_sign == Scalar(1) || slice_sign == Scalar(-1), "slice_sign", "must be +1 or -1");
  STACKPICK_CHECK(detail::all_finite(protrusion_direction) && protrusion_direction.norm() > Scalar(1e-6),
                  "protrusion_direction", "must be finite and non-zero");
  STACKPICK_CHECK(detail::all_finite(notch_at_t1) && detail::all_finite(true_belt_velocity), "notch_at_t1",
                  "notch position and belt velocity must be finite");
  const Matrix3<Scalar> R = descent.touchdown.linear();  // world_R_A (= world_R_tool)
  const Matrix3<Scalar> Rt = R.transpose();
  // Jaw box in tool (A) coordinates, relative to the TCP.
  Vector3<Scalar> jaw_lo(slice_sign < Scalar(0) ? Scalar(0) : -jaw.width, -jaw.thickness, -jaw.length);
  Vector3<Scalar> jaw_hi(slice_sign < Scalar(0) ? jaw.width : Scalar(0), Scalar(0), Scalar(0));
  // Notch plate in A coordinates, relative to the notch position. A_z points down, so the
  // plate runs from the top edge (0) to the belt (+height).
  const Vector3<Scalar> pa = Rt * protrusion_direction.normalized();
  const Scalar out_sign = pa.x() >= Scalar(0) ? Scalar(1) : Scalar(-1);  // protrusion along ±A_x
  const Scalar outer = env.notch_offset / Scalar(2), inner = env.width - env.notch_offset / Scalar(2);
  Vector3<Scalar> plate_lo(out_sign > Scalar(0) ? -inner : -outer, -env.thickness / Scalar(2), Scalar(0));
  Vector3<Scalar> plate_hi(out_sign > Scalar(0) ? outer : inner, env.thickness / Scalar(2), env.height);
  DescentClearance<Scalar> r;
  r.samples = samples;
  const Scalar dt = descent.duration() / Scalar(samples - 1);
  for (int i = 0; i < samples; ++i) {
    const Scalar t = descent.t_start + dt * Scalar(i);
    const Vector3<Scalar> tcp = Rt * descent.position_at(t);
    const Vector3<Scalar> notch = Rt * (notch_at_t1 + true_belt_velocity * (t - descent.t1));
    Vector3<Scalar> gap;
    for (int k = 0; k < 3; ++k)
      gap(k) = std::max((notch(k) + plate_lo(k)) - (tcp(k) + jaw_hi(k)),
                        (tcp(k) + jaw_lo(k)) - (notch(k) + plate_hi(k)));
    const Scalar d = gap.maxCoeff() > Scalar(0) ? gap.cwiseMax(Scalar(0)).norm() : gap.maxCoeff();
    if (d < r.min_clearance) {
      r.min_clearance = d;
      r.time_of_min = t;
    }
    if (d <= Scalar(0) && !(r.first_contact == r.first_contact)) r.first_contact = t;
  }
  // Between samples the two boxes move relative to each other by at most
  // |v_jaw − v_notch|·dt/2 from the nearer sample.
  const Scalar rel = (descent.velocity_at(descent.t_start + dt / Scalar(2)) - true_belt_velocity).norm();
  r.lower_bound = r.min_clearance - rel * dt / Scalar(2);
  return r;
}

}  // namespace stackpick
