/**
 * @file
 * @brief Does the held stack stay held? The stack's inertial load along a sampled motion
 * (gravity plus acceleration, in the gripper's frame) against the friction grip of thesis
 * section 3.1, and the stack's thickness against the gripper's stroke.
 *
 * Thesis section 3.1: a stack of M = 200 envelopes of at most m = 10 g (2 kg), friction
 * μ = 0.6 (silicone pads), normal force F_n = M·g/μ = 32.7 N, with safety factor S = 2 a
 * grip force F_grip = 65.4 N (the 16 mm bore at 3.5 bar delivers it). The thesis counts
 * one friction contact (F_n = F/μ); the free-body diagram has two (fixed and moving jaw),
 * so the default keeps the thesis's one and `friction_contacts = 2` gives the physical
 * capacity (packing/gripper_sizing.hpp discusses the factor 2).
 *
 * Model: the jaws' faces are normal to tool y; the stack needs the force
 * f = R_toolᵀ·M·(a_com + g·z_W) (tool frame; a_com the acceleration of its centre of mass).
 * The in-plane part √(f_x² + f_z²) must be carried by friction; the normal part f_y is
 * carried by the fixed jaw (f_y > 0, toward the moving jaw) or must be pushed by the
 * pneumatic moving jaw (f_y < 0), which leaves F_grip − |f_y| pressing the contacts.
 * Capacity = contacts·μ·(F_grip − max(0, −f_y)); grip margin = capacity / in-plane load
 * (∞ for no in-plane load; ≤ 0 when the moving jaw is pushed open). Holding still with the
 * jaws vertical, the margin is exactly the thesis's S = 2. Rotational (torque) slip about
 * the jaw normal is not modelled. Units: kg, m, s, N.
 */
#pragma once

#include <cmath>
#include <limits>
#include <vector>

#include "stackpick/core/error.hpp"
#include "stackpick/geometry/types.hpp"
#include "stackpick/kinematics/serial_chain.hpp"

namespace stackpick {

/// @brief Grip and stack parameters; defaults: thesis section 3.1 and the cell model.
struct GripParams {
  double envelope_mass = 0.010;          ///< kg, m: "each envelope has a maximum mass of 10 g" (3.1)
  int envelopes = 200;                   ///< N envelopes held (3.1, 6.3.1)
  double envelope_thickness = 0.000775;  ///< m, on the belt (cell model): stack thickness = N·this
  double gravity = 9.81;                 ///< m/s², g (3.1)
  double friction = 0.6;                 ///< μ, jaw–envelope with silicone pads (3.1)
  double grip_force = 65.4;              ///< N, F_grip = S·M·g/μ (3.1)
  /// Friction contacts counted: 1 as the thesis's F_n = F/μ (default), 2 for both jaws.
  int friction_contacts = 1;
  double stroke = 0.2;  ///< m, jaw opening range (thesis ch. 1, 3.1; cell model)
};

/**
 * @brief Checks the grip parameters.
 * @throws InvalidArgument naming the field ("grip.envelope_mass", ...).
 */
inline void validate(const GripParams& p) {
  auto pos = [](double x) { return std::isfinite(x) && x > 0.0; };
  STACKPICK_CHECK(pos(p.envelope_mass), "grip.envelope_mass", "must be finite and > 0");
  STACKPICK_CHECK(p.envelopes > 0, "grip.envelopes", "must be > 0");
  STACKPICK_CHECK(pos(p.envelope_thickness), "grip.envelope_thickness", "must be finite and > 0");
  STACKPICK_CHECK(pos(p.gravity), "grip.gravity", "must be finite and > 0");
  STACKPICK_CHECK(pos(p.friction), "grip.friction", "must be finite and > 0");
  STACKPICK_CHECK(pos(p.grip_force), "grip.grip_force", "must be finite and > 0");
  STACKPICK_CHECK(p.friction_contacts == 1 || p.friction_contacts == 2, "grip.friction_contacts",
                  "must be 1 or 2");
  STACKPICK_CHECK(pos(p.stroke), "grip.stroke", "must be finite and > 0");
}

/// @brief Result of check_grip().
struct GripReport {
  double mass = 0.0;           ///< kg, M = N·m
  double thickness = 0.0;      ///< m, N·envelope thickness
  bool fits_stroke = false;    ///< thickness ≤ stroke
  double stroke_margin = 0.0;  ///< m, stroke − thickness
  /// lowest grip margin over the samples (capacity / needed in-plane force; ≥ 1 holds)
  double min_margin = std::numeric_limits<double>::infinity();
  int index_of_min = 0;      ///< sample where it occurs
  double time_of_min = 0.0;  ///< s, index_of_min·dt
  Eigen::Vector3d force_at_min =
      Eigen::Vector3d::Zero();     ///< N, tool frame: the force the jaws must exert then
  double peak_acceleration = 0.0;  ///< m/s², largest |a_com| over the samples
  bool holds = false;              ///< fits_stroke and min_margin ≥ 1
};

/**
 * @brief Grip margin of one sample.
 * @param[in] world_R_tool the gripper's orientation
 * @param[in] a_com        m/s², W: the stack's centre-of-mass acceleration
 * @param[in] p            grip parameters
 * @param[out] force_tool  N, tool frame: the force the jaws must exert on the stack
 */
inline double grip_margin(const Eigen::Matrix3d& world_R_tool, const Eigen::Vector3d& a_com,
                          const GripParams& p, Eigen::Vector3d& force_tool) noexcept {
  const double M = p.envelope_mass * p.envelopes;
  force_tool = world_R_tool.transpose() * (M * (a_com + Eigen::Vector3d(0, 0, p.gravity)));
  const double in_plane = std::hypot(force_tool.x(), force_tool.z());
  const double pressing = p.grip_force - std::max(0.0, -force_tool.y());
  const double capacity = p.friction_contacts * p.friction * pressing;
  if (pressing <= 0.0) return 0.0;
  return in_plane > 0.0 ? capacity / in_plane : std::numeric_limits<double>::infinity();
}

/**
 * @brief The grip along a sampled tool motion.
 * @param[in] world_T_tool tool poses at a constant step @p dt (e.g. the 500 Hz samples), ≥ 3
 * @param[in] dt           s, sample step, > 0
 * @param[in] tool_p_com   m, the stack's centre of mass in the tool frame (for the held
 *   stack of collision/ur_model.hpp: (0, thickness/2, envelope_height/2 − grasp_depth))
 * @param[in] p            grip parameters
 * @return margins and the stroke check. Accelerations are central second differences of
 *   the centre-of-mass positions (the end samples take their neighbour's).
 * @throws InvalidArgument ("world_T_tool", "dt", "tool_p_com", or a parameter field).
 */
inline GripReport check_grip(const std::vector<Posed>& world_T_tool, double dt,
                             const Eigen::Vector3d& tool_p_com, const GripParams& p = {}) {
  validate(p);
  STACKPICK_CHECK(world_T_tool.size() >= 3, "world_T_tool", "needs at least 3 samples");
  STACKPICK_CHECK(std::isfinite(dt) && dt > 0.0, "dt", "must be finite and > 0");
  STACKPICK_CHECK(detail::all_finite(tool_p_com), "tool_p_com", "must be finite");
  GripReport r;
  r.mass = p.envelope_mass * p.envelopes;
  r.thickness = p.envelopes * p.envelope_thickness;
  r.stroke_margin = p.stroke - r.thickness;
  r.fits_stroke = r.stroke_margin >= 0.0;
  const std::size_t n = world_T_tool.size();
  auto com = [&](std::size_t i) { return Eigen::Vector3d(world_T_tool[i] * tool_p_com); };
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t c = std::min(std::max<std::size_t>(i, 1), n - 2);
    const Eigen::Vector3d a = (com(c + 1) - 2.0 * com(c) + com(c - 1)) / (dt * dt);
    Eigen::Vector3d f;
    const double m = grip_margin(world_T_tool[i].linear(), a, p, f);
    r.peak_acceleration = std::max(r.peak_acceleration, a.norm());
    if (m < r.min_margin) {
      r.min_margin = m;
      r.index_of_min = static_cast<int>(i);
      r.time_of_min = dt * static_cast<double>(i);
      r.force_at_min = f;
    }
  }
  r.holds = r.fits_stroke && r.min_margin >= 1.0;
  return r;
}

/**
 * @brief The grip along sampled joint positions (forward kinematics to the tool first).
 * @param[in] chain      the arm, with its tool
 * @param[in] q          joint samples (rad) at step @p dt, ≥ 3
 * @param[in] dt         s, sample step
 * @param[in] tool_p_com m, the stack's centre of mass in the tool frame
 * @param[in] p          grip parameters
 * @throws InvalidArgument as the pose overload.
 */
inline GripReport check_grip(const SerialChain<6, double>& chain,
                             const std::vector<Eigen::Matrix<double, 6, 1>>& q, double dt,
                             const Eigen::Vector3d& tool_p_com, const GripParams& p = {}) {
  std::vector<Posed> poses;
  poses.reserve(q.size());
  for (const auto& qi : q) poses.push_back(chain.forward(qi));
  return check_grip(poses, dt, tool_p_com, p);
}

}  // namespace stackpick
