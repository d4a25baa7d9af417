/**
 * @file
 * @brief Universal Robots presets: UR3, UR5, UR10 (CB3) and UR10e as standard-DH
 * SerialChain<6>.
 *
 * DH values are Universal Robots' published table ("DH parameters for calculations of
 * kinematics and dynamics", the same numbers as ROS's ur_description and
 * ur_kinematics): a = (0, a2, a3, 0, 0, 0), d = (d1, 0, 0, d4, d5, d6),
 * α = (π/2, 0, 0, π/2, −π/2, 0), no θ offsets, so q = 0 is UR's "zero" pose (arm
 * stretched out along −x of the base). The thesis's cell uses a UR10 (thesis ch. 3.1).
 *
 * Limits: ±2π on every joint (the controller's default) and the joint speed limits of
 * each model's data sheet.
 */
#pragma once

#include "stackpick/kinematics/serial_chain.hpp"

namespace stackpick {
namespace detail::kin {

template <typename Scalar>
SerialChain<6, Scalar> make_ur(double d1, double a2, double a3, double d4, double d5, double d6,
                               const std::array<double, 6>& max_velocity_deg_s) {
  const Scalar hp = pi<Scalar> / Scalar(2);
  const std::array<DhParameters<Scalar>, 6> dh = {{
      {Scalar(0), hp, Scalar(d1), Scalar(0)},
      {Scalar(a2), Scalar(0), Scalar(0), Scalar(0)},
      {Scalar(a3), Scalar(0), Scalar(0), Scalar(0)},
      {Scalar(0), hp, Scalar(d4), Scalar(0)},
      {Scalar(0), -hp, Scalar(d5), Scalar(0)},
      {Scalar(0), Scalar(0), Scalar(d6), Scalar(0)},
  }};
  JointLimits<6, Scalar> limits;
  limits.upper.setConstant(Scalar(2) * pi<Scalar>);
  limits.lower = -limits.upper;
  for (int i = 0; i < 6; ++i)
    limits.max_velocity(i) =
        Scalar(max_velocity_deg_s[static_cast<std::size_t>(i)] * 3.141592653589793238 / 180.0);
  return SerialChain<6, Scalar>(dh, DhConvention::Standard, limits);
}

}  // namespace detail::kin

/**
 * @brief UR3 (CB3): d1 0.1519, a2 −0.24365, a3 −0.21325, d4 0.11235, d5 0.08535,
 * d6 0.0819 m; 180°/s on base, shoulder, elbow and 360°/s on the wrists; tool = flange.
 */
template <typename Scalar = double>
SerialChain<6, Scalar> ur3() {
  return detail::kin::make_ur<Scalar>(0.1519, -0.24365, -0.21325, 0.11235, 0.08535, 0.0819,
                                      {180, 180, 180, 360, 360, 360});
}

/**
 * @brief UR5 (CB3): d1 0.089159, a2 −0.425, a3 −0.39225, d4 0.10915, d5 0.09465,
 * d6 0.0823 m; 180°/s on every joint; tool = flange.
 */
template <typename Scalar = double>
SerialChain<6, Scalar> ur5() {
  return detail::kin::make_ur<Scalar>(0.089159, -0.425, -0.39225, 0.10915, 0.09465, 0.0823,
                                      {180, 180, 180, 180, 180, 180});
}

/**
 * @brief UR10 (CB3), the thesis's arm (ch. 3.1): d1 0.1273, a2 −0.612, a3 −0.5723,
 * d4 0.163941, d5 0.1157, d6 0.0922 m; 120°/s on base and shoulder, 180°/s on the
 * others; tool = flange.
 */
template <typename Scalar = double>
SerialChain<6, Scalar> ur10() {
  return detail::kin::make_ur<Scalar>(0.1273, -0.612, -0.5723, 0.163941, 0.1157, 0.0922,
                                      {120, 120, 180, 180, 180, 180});
}

/**
 * @brief UR10e: d1 0.1807, a2 −0.6127, a3 −0.57155, d4 0.17415, d5 0.11985,
 * d6 0.11655 m; 120°/s on base and shoulder, 180°/s on the others; tool = flange.
 */
template <typename Scalar = double>
SerialChain<6, Scalar> ur10e() {
  return detail::kin::make_ur<Scalar>(0.1807, -0.6127, -0.57155, 0.17415, 0.11985, 0.11655,
                                      {120, 120, 180, 180, 180, 180});
}

}  // namespace stackpick
