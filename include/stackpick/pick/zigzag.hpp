/**
 * @file
 * @brief Zig-zag retract after placing (thesis chapter 5, Figures 5.7 and 5.8; Table
 * 6.3): a slow, constant retract along Z with a constant-speed X velocity whose
 * direction alternates, so the envelope touching the fixed jaw is not dragged out.
 *
 * The twist is expressed in the retract frame R, inclined with the box: R_z = B_z (out
 * of the box along its walls), R_x = B_y (along the envelope faces, horizontal across
 * the box), R_y = R_z × R_x = −B_x; origin at the tool point where the stack was released.
 * Both motions stay in the jaw's plane, parallel to the envelope faces.
 *
 * X position is a triangle wave of amplitude A about the release point: +X for the first
 * quarter period, then alternating half periods, period T = 4A / X_speed. Defaults:
 * X 0.05 m/s, Z 0.01 m/s (Table 6.3's best), A 5 mm (T = 0.4 s).
 */
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "stackpick/core/scalar.hpp"
#include "stackpick/core/error.hpp"
#include "stackpick/packing/inclined_box.hpp"
#include "stackpick/pick/types.hpp"

namespace stackpick {

/// One trial of Table 6.3 (thesis 6.3.3): speeds and how far the touching envelope was
/// displaced after the retract; a failed trial (envelope pulled out of the stack) has
/// no displacement.
struct RetractTrial {
  double x_speed;          ///< m/s
  double z_speed;          ///< m/s
  double displacement_cm;  ///< cm (the thesis's unit); meaningful only when succeeded
  bool succeeded;          ///< false: the envelope was isolated from the stack ("-")
};

/// Table 6.3 verbatim. The best successful trial is X 0.05 m/s, Z 0.01 m/s (0.3 cm).
inline constexpr std::array<RetractTrial, 8> thesis_table_6_3 = {{
    {0.03, 0.01, 0.5, true},
    {0.05, 0.01, 0.3, true},
    {0.10, 0.01, 2.0, true},
    {0.20, 0.01, 0.0, false},
    {0.03, 0.005, 0.45, true},
    {0.05, 0.015, 5.0, true},
    {0.05, 0.02, 1.7, true},
    {0.10, 0.02, 4.0, true},
}};

/// Zig-zag parameters; speeds from Table 6.3, the rest ours.
template <typename Scalar_>
struct ZigzagParams {
  using Scalar = Scalar_;
  Scalar x_speed = Scalar(0.05);  ///< m/s, |v_x| (Table 6.3's best)
  Scalar z_speed = Scalar(0.01);  ///< m/s, v_z out of the box (Table 6.3's best)
  /// m, half the peak-to-peak X travel. Ours (the thesis shows the pattern, Figure 5.8,
  /// without numbers): 5 mm, a period of 0.4 s at 0.05 m/s.
  Scalar amplitude = Scalar(0.005);
  /// m, retract travel along R_z: the 0.07 m the jaw is inside the stack plus 0.03 m. Ours.
  Scalar distance = Scalar(0.10);

  /// The same speeds with the amplitude that gives period @p period (A = X·T/4).
  ZigzagParams with_period(Scalar period) const {
    ZigzagParams q = *this;
    q.amplitude = x_speed * period / Scalar(4);
    return q;
  }
};

STACKPICK_DOUBLE_ALIAS(ZigzagParams);

/// @throws InvalidArgument naming the field ("zigzag.x_speed", ...) unless all are finite
/// and > 0, and "zigzag.amplitude" when it makes more than 10⁶ legs over the retract.
template <typename Scalar>
void validate(const ZigzagParams<Scalar>& p) {
  auto positive = [](Scalar x) { return std::isfinite(x) && x > Scalar(0); };
  STACKPICK_CHECK(positive(p.x_speed), "zigzag.x_speed", "must be finite and > 0");
  STACKPICK_CHECK(positive(p.z_speed), "zigzag.z_speed", "must be finite and > 0");
  STACKPICK_CHECK(positive(p.amplitude), "zigzag.amplitude", "must be finite and > 0");
  STACKPICK_CHECK(positive(p.distance), "zigzag.distance", "must be finite and > 0");
  const Scalar legs = Scalar(2) * (p.distance / p.z_speed) / (Scalar(4) * p.amplitude / p.x_speed);
  STACKPICK_CHECK(std::isfinite(legs) && legs <= Scalar(1e6), "zigzag.amplitude",
                  "too small for the retract: more than 1e6 legs");
}

/// s, T = 4·A / X_speed.
template <typename Scalar>
Scalar zigzag_period(const ZigzagParams<Scalar>& p) noexcept {
  return Scalar(4) * p.amplitude / p.x_speed;
}

/// s, the retract's duration, distance / Z_speed.
template <typename Scalar>
Scalar zigzag_duration(const ZigzagParams<Scalar>& p) noexcept {
  return p.distance / p.z_speed;
}

/**
 * @brief The retract twist in frame R at time @p t (s) since the release.
 * @return (±X_speed, 0, Z_speed; 0, 0, 0) for 0 ≤ t < duration, zero outside (and for NaN t).
 * @pre @p p is valid (validate()). Never throws, never allocates: servo-loop safe.
 */
template <typename Scalar>
Twist<Scalar> zigzag_twist(const ZigzagParams<Scalar>& p, Scalar t) noexcept {
  if (!(t >= Scalar(0) && t < zigzag_duration(p))) return Twist<Scalar>::Zero();
  const Scalar T = zigzag_period(p);
  const Scalar tau = std::fmod(t, T);
  const Scalar vx = (tau < T / Scalar(4) || tau >= Scalar(3) * T / Scalar(4)) ? p.x_speed : -p.x_speed;
  return Twist<Scalar>(Vector3<Scalar>(vx, Scalar(0), p.z_speed), Vector3<Scalar>::Zero());
}

/**
 * @brief The tool point's displacement in frame R at time @p t (the integral of
 * zigzag_twist()): x a triangle wave of amplitude A, z = Z_speed·t; clamped to [0, duration].
 */
template <typename Scalar>
Vector3<Scalar> zigzag_offset(const ZigzagParams<Scalar>& p, Scalar t) noexcept {
  const Scalar D = zigzag_duration(p);
  const Scalar tc = t < Scalar(0) ? Scalar(0) : (t > D ? D : t);
  const Scalar T = zigzag_period(p);
  const Scalar tau = std::fmod(tc, T);
  Scalar x;
  if (tau < T / Scalar(4)) {
    x = p.x_speed * tau;
  } else if (tau < Scalar(3) * T / Scalar(4)) {
    x = p.amplitude - p.x_speed * (tau - T / Scalar(4));
  } else {
    x = -p.amplitude + p.x_speed * (tau - Scalar(3) * T / Scalar(4));
  }
  return Vector3<Scalar>(x, Scalar(0), p.z_speed * tc);
}

/// Number of constant-twist legs: a quarter period, then half periods, the last one cut
/// at the duration.
template <typename Scalar>
int zigzag_leg_count(const ZigzagParams<Scalar>& p) noexcept {
  const Scalar T = zigzag_period(p), D = zigzag_duration(p);
  if (D <= T / Scalar(4)) return 1;
  const Scalar halves = (D - T / Scalar(4)) / (T / Scalar(2));
  // A leg shorter than 1e-6 of a half period is rounding, not motion.
  return 1 + static_cast<int>(std::ceil(halves - Scalar(1e-6)));
}

/**
 * @brief Leg @p k (0-based) of the zig-zag as a twist segment in @p base_T_R.
 * @param[in] p        zig-zag parameters
 * @param[in] k        leg index
 * @param[in] base_T_R the retract frame (zigzag_frame()); each leg keeps it (the twist is
 *            a pure translation, so the frame's origin does not matter)
 * @pre 0 ≤ k < zigzag_leg_count(p); p valid. Never throws, never allocates.
 */
template <typename Scalar>
TwistSegment<Scalar> zigzag_leg(const ZigzagParams<Scalar>& p, int k, const Pose<Scalar>& base_T_R) noexcept {
  const Scalar T = zigzag_period(p), D = zigzag_duration(p);
  const Scalar start = k == 0 ? Scalar(0) : T / Scalar(4) + Scalar(k - 1) * T / Scalar(2);
  const Scalar nominal_end = T / Scalar(4) + Scalar(k) * T / Scalar(2);
  const bool last = k + 1 >= zigzag_leg_count(p);
  TwistSegment<Scalar> seg;
  seg.base_T_frame = base_T_R;
  const Scalar vx = (k % 2 == 0) ? p.x_speed : -p.x_speed;
  seg.twist = Twist<Scalar>(Vector3<Scalar>(vx, Scalar(0), p.z_speed), Vector3<Scalar>::Zero());
  seg.duration = std::max(Scalar(0), (last ? D : std::min(nominal_end, D)) - start);
  return seg;
}

/**
 * @brief The whole retract as a schedule of legs (allocates: planning time only).
 * @throws InvalidArgument for invalid @p p.
 */
template <typename Scalar>
std::vector<TwistSegment<Scalar>> zigzag_schedule(const ZigzagParams<Scalar>& p,
                                                  const Pose<Scalar>& base_T_R) {
  validate(p);
  const int n = zigzag_leg_count(p);
  std::vector<TwistSegment<Scalar>> legs;
  legs.reserve(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) legs.push_back(zigzag_leg(p, k, base_T_R));
  return legs;
}

/**
 * @brief m, the retract travel after which the fixed jaw no longer touches the placed
 * stack: the zig-zag is needed only that far (the thesis's friction problem, Figure 5.6,
 * is the envelope in contact being dragged along the jaw).
 *
 * At the release the jaw's tip (the tool point) is @p grasp_depth below the stack's top
 * edge (PlaceParams::grasp_depth, the depth it went in at the pick) and the jaw lies flat
 * on the last envelope. Both zig-zag motions are parallel to the envelope faces (R_z = B_z
 * along the jaw, R_x across it), so the jaw–envelope overlap is grasp_depth − z(t) and
 * ends at z = grasp_depth, whatever the X oscillation. @p margin covers the touching
 * envelope dragged up before it slips back (Table 6.3: 3 mm at X 0.05, Z 0.01 m/s; ours
 * 5 mm). Beyond it the way out of the box is free space (a position-controlled move).
 * With the default 0.07 m: 0.075 m, 7.5 s at Z = 0.01 m/s, against the 0.10 m default
 * distance (ours, kept for the thesis-timed cycle).
 * @throws InvalidArgument ("grasp_depth", "margin") unless finite, grasp_depth > 0 and
 * margin ≥ 0.
 */
template <typename Scalar>
Scalar zigzag_clear_distance(Scalar grasp_depth, Scalar margin = Scalar(0.005)) {
  STACKPICK_CHECK(std::isfinite(grasp_depth) && grasp_depth > Scalar(0), "grasp_depth",
                  "must be finite and > 0");
  STACKPICK_CHECK(std::isfinite(margin) && margin >= Scalar(0), "margin", "must be finite and >= 0");
  return grasp_depth + margin;
}

/**
 * @brief The retract frame R for a release at @p release_tool (world_T_tool at the
 * place pose): R_x = B_y, R_y = −B_x, R_z = B_z, origin at the tool point.
 */
template <typename Scalar>
Pose<Scalar> zigzag_frame(const InclinedBox<Scalar>& box, const Pose<Scalar>& release_tool) {
  const Matrix3<Scalar> B = box_rotation(box);
  Pose<Scalar> T = Pose<Scalar>::Identity();
  T.linear().col(0) = B.col(1);
  T.linear().col(1) = -B.col(0);
  T.linear().col(2) = B.col(2);
  T.translation() = release_tool.translation();
  return T;
}

}  // namespace stackpick
