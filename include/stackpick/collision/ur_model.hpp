/**
 * @file
 * @brief The UR10's links as capsules, the thesis's gripper and the held stack as
 * oriented boxes, posed from joint angles through the DH frames of `stackpick::ur10()`.
 *
 * Link capsules are attached to standard-DH frames k = 0…5 (frame k turns with joints
 * 1…k; frame 0 is the base). Their sizes come from published UR geometry:
 *  - offsets along the joint axes: ROS ur_description's UR10 (CB3) kinematics,
 *    shoulder_offset 0.220941 m (upper arm plane from the base axis) and elbow_offset
 *    −0.1719 m (forearm plane 0.049041 m from the base axis); with wrist_1_length 0.1149 m
 *    these sum to the DH d4 = 0.163941 m;
 *  - radii: MuJoCo Menagerie's hand-fitted UR10e capsules (google-deepmind/
 *    mujoco_menagerie, universal_robots_ur10e/ur10e.xml; same joint sizes as the CB3
 *    UR10: size 4 base/shoulder, size 3 elbow, size 2 wrists): shoulder and shoulder-lift
 *    housings 0.078 m, upper-arm tube 0.060 m, elbow housing 0.058 m, forearm tube 0.043 m,
 *    wrist 1 0.050 m, wrists 2 and 3 0.046 m.
 * The capsules enclose the housings along their axes (a capsule adds its radius past each
 * core end). docs/collision.md lists every capsule.
 *
 * Gripper (thesis chapter 3, docs/pick.md tool convention): tool z along the jaws (down at
 * the pick), tool y from the fixed jaw toward the moving jaw, the TCP on the fixed jaw's
 * gripping face at its tip and leading edge. Units: metres, radians.
 */
#pragma once

#include <array>
#include <cmath>

#include "stackpick/collision/shapes.hpp"
#include "stackpick/core/error.hpp"
#include "stackpick/kinematics/serial_chain.hpp"

namespace stackpick {

/// @brief One link capsule: core segment in DH frame @c frame (m), radius (m).
struct LinkCapsule {
  int frame = 0;                                 ///< DH frame 0…5 the capsule is rigid with
  Eigen::Vector3d p0 = Eigen::Vector3d::Zero();  ///< m, core end in that frame
  Eigen::Vector3d p1 = Eigen::Vector3d::Zero();  ///< m, other core end in that frame
  double radius = 0.0;                           ///< m
  const char* name = "";                         ///< for reports ("upper_arm", ...)
};

/// Number of link capsules of the UR model.
inline constexpr int ur_link_count = 9;

/**
 * @brief The UR10 (CB3) link capsules in its DH frames (sources in the file comment).
 * @param[in] chain a UR10 chain (`ur10()`): its DH a and d place the capsules
 */
inline std::array<LinkCapsule, ur_link_count> ur10_link_capsules(const SerialChain<6, double>& chain) {
  const auto& dh = chain.dh();
  const double d1 = dh[0].d, a2 = dh[1].a, a3 = dh[2].a, d4 = dh[3].d, d5 = dh[4].d, d6 = dh[5].d;
  constexpr double shoulder_offset = 0.220941;         // ur_description UR10
  constexpr double forearm_plane = 0.220941 - 0.1719;  // shoulder_offset + elbow_offset
  using V = Eigen::Vector3d;
  return {{
      {0, V(0, 0, 0.0), V(0, 0, d1), 0.078, "base"},
      {1, V(0, 0, 0.09), V(0, 0, shoulder_offset + 0.03), 0.078, "shoulder"},
      {2, V(-a2, 0, shoulder_offset), V(0, 0, shoulder_offset), 0.060, "upper_arm"},
      {2, V(0, 0, forearm_plane + 0.015), V(0, 0, shoulder_offset - 0.02), 0.058, "elbow"},
      {3, V(-a3, 0, forearm_plane), V(0, 0, forearm_plane), 0.043, "forearm"},
      {3, V(0, 0, forearm_plane - 0.01), V(0, 0, d4), 0.050, "wrist_1"},
      {4, V(0, 0, -0.015), V(0, 0, d5 - 0.02), 0.046, "wrist_2"},
      {5, V(0, 0, -0.015), V(0, 0, d6 - 0.046), 0.046, "wrist_3"},
      // The flange adapter between wrist 3 and the gripper body (ours: Ø 0.09 m disc).
      {5, V(0, 0, d6 - 0.046), V(0, 0, d6 - 0.045), 0.046, "flange"},
  }};
}

/**
 * @brief The thesis's gripper (chapter 3) and the held stack, in the tool frame.
 *
 * Fixed jaw: y ∈ [−jaw_thickness, 0] (behind the gripping face), z ∈ [−jaw_length, 0],
 * x from the leading edge (x = 0) away from the slicing direction over jaw_width. The
 * moving jaw is the same plate with its gripping face at y = opening. The body (the
 * 20 mm extrusion frame carrying the rodless cylinder, Figure 3.2) spans the stroke
 * above the jaws up to the flange. The held stack (envelopes 0.241 × 0.105, thickness
 * along tool y) is centred across the leading edge (after slice and slide the edge is on
 * the envelopes' centre line) with its top grasp_depth above the TCP.
 */
struct GripperGeometry {
  double jaw_thickness = 0.004;  ///< m: ≈ 2 mm jaw plate (docs/cell-sim.md) + 2 mm silicone (thesis 3.2)
  double jaw_width = 0.07;       ///< m along tool x: the 7 cm × 7 cm contact square (thesis 3.3)
  double jaw_length = 0.15;      ///< m along tool z, tip to body (ours: > grasp depth 0.07 + rails)
  double tool_length = 0.25;     ///< m, flange to TCP along tool z (the cell simulation's, ours)
  double stroke = 0.2;           ///< m, jaw opening range of the rodless cylinder (thesis 1, 3.1; cell model)
  double body_margin = 0.03;     ///< m, body beyond the jaws along tool y at both ends (ours)
  double body_half_width = 0.04;  ///< m, half the body across tool x (ours: two 20 mm extrusions + cylinder)
  /// +1 when slicing goes along +tool x, −1 along −tool x (the reference cell: −1, see
  /// pick/types.hpp slice_sign()); the jaw extends opposite to it from the leading edge.
  double slice_sign = -1.0;
  double envelope_width = 0.241;   ///< m, held stack along tool x (cell model)
  double envelope_height = 0.105;  ///< m, held stack along tool z (cell model)
  double grasp_depth = 0.07;       ///< m, TCP below the stack's top edge (packing PlaceParams::grasp_depth)
  /// m, where the flange axis crosses the tool frame's x–y plane (tool x): 0 puts the
  /// flange over the TCP (the default, compact model); thesis_gripper() centres it on the
  /// body. flange_T_tool() turns it into the arm's tool transform.
  double flange_x = 0.0;
  double flange_y = 0.0;  ///< m, the same along tool y (toward the moving jaw)
};

/**
 * @brief The thesis's gripper after Figure 3.2: the top flange on the 20 mm extrusion frame
 * that carries the rodless cylinder, centred over the frame (across the jaws' width and
 * the stroke), the jaws hanging below the frame.
 *
 * Sizes: jaw_length 0.32 m (ours: the wrist and the body must stay above the box rim while
 * the TCP is at the placing depth, 0.35 m rim − (floor_clearance 0.005 + envelope height
 * 0.105 − grasp_depth 0.07) = 0.31 m, plus 0.01 m), tool_length 0.40 m (ours: the frame,
 * the cylinder of 16 mm bore and the printed flange, 0.08 m above the jaws); the flange
 * over the body's centre: flange_x = −slice_sign·jaw_width/2, flange_y = stroke/2. The
 * thesis gives no dimensions of the jaws or the frame (chapter 3).
 */
inline GripperGeometry thesis_gripper() {
  GripperGeometry g;
  g.jaw_length = 0.32;
  g.tool_length = 0.40;
  g.flange_x = -g.slice_sign * g.jaw_width / 2.0;
  g.flange_y = g.stroke / 2.0;
  return g;
}

/**
 * @brief Checks the gripper geometry.
 * @throws InvalidArgument naming the field ("gripper.jaw_thickness", ...) for a
 * non-positive or non-finite size, a slice_sign other than ±1, or a grasp depth outside
 * (0, envelope_height).
 */
inline void validate(const GripperGeometry& g) {
  auto pos = [](double x) { return std::isfinite(x) && x > 0.0; };
  STACKPICK_CHECK(pos(g.jaw_thickness), "gripper.jaw_thickness", "must be finite and > 0");
  STACKPICK_CHECK(pos(g.jaw_width), "gripper.jaw_width", "must be finite and > 0");
  STACKPICK_CHECK(pos(g.jaw_length), "gripper.jaw_length", "must be finite and > 0");
  STACKPICK_CHECK(pos(g.tool_length) && g.tool_length > g.jaw_length, "gripper.tool_length",
                  "must be finite and longer than jaw_length");
  STACKPICK_CHECK(pos(g.stroke), "gripper.stroke", "must be finite and > 0");
  STACKPICK_CHECK(std::isfinite(g.body_margin) && g.body_margin >= 0.0, "gripper.body_margin",
                  "must be >= 0");
  STACKPICK_CHECK(pos(g.body_half_width), "gripper.body_half_width", "must be finite and > 0");
  STACKPICK_CHECK(g.slice_sign == 1.0 || g.slice_sign == -1.0, "gripper.slice_sign", "must be +1 or -1");
  STACKPICK_CHECK(pos(g.envelope_width), "gripper.envelope_width", "must be finite and > 0");
  STACKPICK_CHECK(pos(g.envelope_height), "gripper.envelope_height", "must be finite and > 0");
  STACKPICK_CHECK(pos(g.grasp_depth) && g.grasp_depth < g.envelope_height, "gripper.grasp_depth",
                  "must be in (0, envelope_height)");
  // the flange is mounted on the body: its axis must cross the body's top face
  const double xc = -g.slice_sign * g.jaw_width / 2.0;
  STACKPICK_CHECK(std::isfinite(g.flange_x) && std::abs(g.flange_x - xc) <= g.body_half_width + 1e-12,
                  "gripper.flange_x", "must lie over the body");
  STACKPICK_CHECK(std::isfinite(g.flange_y) && g.flange_y >= -g.jaw_thickness - g.body_margin - 1e-12 &&
                      g.flange_y <= g.stroke + g.jaw_thickness + g.body_margin + 1e-12,
                  "gripper.flange_y", "must lie over the body");
}

/**
 * @brief The arm's tool transform for gripper @p g: the TCP (fixed jaw's tip, leading
 * edge) tool_length along the flange z below the flange and (−flange_x, −flange_y) across
 * it, tool axes parallel to the flange's.
 * @param[in] g gripper geometry
 * @throws InvalidArgument as validate().
 */
inline Posed flange_T_tool(const GripperGeometry& g) {
  validate(g);
  Posed T = Posed::Identity();
  T.translation() = Eigen::Vector3d(-g.flange_x, -g.flange_y, g.tool_length);
  return T;
}

/// The gripper's and stack's boxes, indices into UrBodies::tool.
enum class ToolPart { FixedJaw = 0, MovingJaw = 1, Body = 2, HeldStack = 3 };
/// Number of tool boxes.
inline constexpr int tool_part_count = 4;

/// A short name of a tool part ("fixed_jaw", ...).
inline const char* to_string(ToolPart p) noexcept {
  switch (p) {
    case ToolPart::FixedJaw: return "fixed_jaw";
    case ToolPart::MovingJaw: return "moving_jaw";
    case ToolPart::Body: return "gripper_body";
    case ToolPart::HeldStack: return "held_stack";
  }
  return "unknown";
}

/**
 * @brief The tool boxes in the tool frame (tool_T_part as an Obb in tool coordinates).
 * @param[in] g               gripper geometry (validated)
 * @param[in] opening         m, moving jaw's gripping face from the fixed one, in (0, stroke]
 * @param[in] stack_thickness m, held stack along tool y (used for HeldStack)
 * @throws InvalidArgument for invalid @p g, "opening" outside (0, stroke], or
 * "stack_thickness" not in (0, opening].
 */
inline std::array<Obbd, tool_part_count> tool_boxes(const GripperGeometry& g, double opening,
                                                    double stack_thickness) {
  validate(g);
  STACKPICK_CHECK(std::isfinite(opening) && opening > 0.0 && opening <= g.stroke + 1e-12, "opening",
                  "must be in (0, stroke]");
  STACKPICK_CHECK(
      std::isfinite(stack_thickness) && stack_thickness > 0.0 && stack_thickness <= opening + 1e-12,
      "stack_thickness", "must be in (0, opening]");
  const double xc = -g.slice_sign * g.jaw_width / 2.0;  // jaw centre across: away from the slice
  std::array<Obbd, tool_part_count> b;
  b[0] = aabb_box<double>({xc - g.jaw_width / 2, -g.jaw_thickness, -g.jaw_length},
                          {xc + g.jaw_width / 2, 0.0, 0.0});
  b[1] = aabb_box<double>({xc - g.jaw_width / 2, opening, -g.jaw_length},
                          {xc + g.jaw_width / 2, opening + g.jaw_thickness, 0.0});
  b[2] =
      aabb_box<double>({xc - g.body_half_width, -g.jaw_thickness - g.body_margin, -g.tool_length},
                       {xc + g.body_half_width, g.stroke + g.jaw_thickness + g.body_margin, -g.jaw_length});
  b[3] = aabb_box<double>({-g.envelope_width / 2, 0.0, -g.grasp_depth},
                          {g.envelope_width / 2, stack_thickness, g.envelope_height - g.grasp_depth});
  return b;
}

/// @brief Every body of the arm at one configuration, in W.
struct UrBodies {
  std::array<Capsuled, ur_link_count> links;  ///< link capsules, in ur10_link_capsules() order
  std::array<Obbd, tool_part_count> tool;     ///< tool boxes, indexed by ToolPart
  Posed world_T_tool = Posed::Identity();     ///< the TCP
};

/**
 * @brief The arm's collision geometry: link capsules + tool boxes posed from joint angles,
 * and the per-joint displacement bounds the swept check needs.
 *
 * Displacement bound: when the joints move from q to q' along any path on which each
 * |q_i(s) − q_i| ≤ |Δq_i|, every point of a body rigid with DH frame k moves by at most
 * Σ_{i≤k} |Δq_i|·ρ_i, where ρ_i bounds the point's distance from joint i's axis over all
 * configurations: the chain length from joint i's origin to frame k (Σ sqrt(a_j² + d_j²))
 * plus the body's farthest point from frame k's origin (a triangle inequality, so valid
 * in every configuration; docs/collision.md).
 */
class UrCollisionModel {
 public:
  /**
   * @brief Builds the model.
   * @param[in] chain           the arm (its DH and flange_T_tool; `ur10()` for the capsule sizes)
   * @param[in] gripper         gripper geometry; the chain's tool should be flange_T_tool(gripper)
   * @param[in] opening         m, moving-jaw opening (see tool_boxes())
   * @param[in] stack_thickness m, held stack thickness along tool y
   * @throws InvalidArgument as tool_boxes(), or "chain" when its convention is not standard DH.
   */
  explicit UrCollisionModel(const SerialChain<6, double>& chain, const GripperGeometry& gripper = {},
                            double opening = 0.2, double stack_thickness = 0.155)
      : chain_(chain), gripper_(gripper) {
    STACKPICK_CHECK(chain.convention() == DhConvention::Standard, "chain",
                    "needs standard DH (the UR presets)");
    links_ = ur10_link_capsules(chain);
    set_tool_state(opening, stack_thickness);
  }

  /**
   * @brief Changes the jaw opening and the held stack's thickness (rebuilds the tool boxes
   * and their displacement bounds).
   * @param[in] opening         m, in (0, stroke]
   * @param[in] stack_thickness m, in (0, opening]
   * @throws InvalidArgument as tool_boxes().
   */
  void set_tool_state(double opening, double stack_thickness) {
    tool_local_ = tool_boxes(gripper_, opening, stack_thickness);
    compute_bounds();
  }

  /// The arm's kinematic chain.
  const SerialChain<6, double>& chain() const noexcept { return chain_; }
  /// The gripper geometry.
  const GripperGeometry& gripper() const noexcept { return gripper_; }
  /// Link capsules in their DH frames.
  const std::array<LinkCapsule, ur_link_count>& link_capsules() const noexcept { return links_; }
  /// Tool boxes in the tool frame.
  const std::array<Obbd, tool_part_count>& tool_boxes_local() const noexcept { return tool_local_; }

  /// ρ_i (m/rad) of link capsule @p link: the displacement bound per radian of joint i.
  const Eigen::Matrix<double, 6, 1>& link_rho(int link) const noexcept {
    return link_rho_[static_cast<std::size_t>(link)];
  }
  /// ρ_i (m/rad) of the tool boxes (one bound for all of them).
  const Eigen::Matrix<double, 6, 1>& tool_rho() const noexcept { return tool_rho_; }

  /**
   * @brief Poses every body at @p q. noexcept, no allocation.
   * @param[in]  q   joint angles (rad), finite
   * @param[out] out the bodies in W
   */
  void pose(const Eigen::Matrix<double, 6, 1>& q, UrBodies& out) const noexcept {
    std::array<Posed, 7> frames;
    dh_frames(q, frames);
    for (int l = 0; l < ur_link_count; ++l) {
      const LinkCapsule& c = links_[static_cast<std::size_t>(l)];
      const Posed& T = frames[static_cast<std::size_t>(c.frame)];
      Capsuled& o = out.links[static_cast<std::size_t>(l)];
      o.p0 = T * c.p0;
      o.p1 = T * c.p1;
      o.radius = c.radius;
    }
    out.world_T_tool = frames[6] * chain_.flange_T_tool();
    for (int p = 0; p < tool_part_count; ++p)
      out.tool[static_cast<std::size_t>(p)] =
          tool_local_[static_cast<std::size_t>(p)].transformed(out.world_T_tool);
  }

  /**
   * @brief The DH frames base_T_k, k = 0…6 (frame 6 is the flange). noexcept.
   * @param[in]  q      joint angles (rad)
   * @param[out] frames base_T_0 (identity) … base_T_6
   */
  void dh_frames(const Eigen::Matrix<double, 6, 1>& q, std::array<Posed, 7>& frames) const noexcept {
    frames[0].setIdentity();
    for (int i = 0; i < 6; ++i) {
      const DhParameters<double>& p = chain_.dh()[static_cast<std::size_t>(i)];
      const double th = q(i) + p.theta_offset, ct = std::cos(th), st = std::sin(th);
      const double ca = std::cos(p.alpha), sa = std::sin(p.alpha);
      Eigen::Matrix4d A;
      A << ct, -st * ca, st * sa, p.a * ct, st, ct * ca, -ct * sa, p.a * st, 0, sa, ca, p.d, 0, 0, 0, 1;
      frames[static_cast<std::size_t>(i + 1)] = frames[static_cast<std::size_t>(i)] * Posed(A);
    }
  }

 private:
  void compute_bounds() {
    // Chain length from joint i's origin (frame i−1) to frame k.
    auto chain_length = [this](int i, int k) {
      double s = 0.0;
      for (int j = i; j < k; ++j) {
        const auto& p = chain_.dh()[static_cast<std::size_t>(j)];
        s += std::sqrt(p.a * p.a + p.d * p.d);
      }
      return s;
    };
    for (int l = 0; l < ur_link_count; ++l) {
      const LinkCapsule& c = links_[static_cast<std::size_t>(l)];
      const double reach = std::max(c.p0.norm(), c.p1.norm()) + c.radius;
      Eigen::Matrix<double, 6, 1> rho = Eigen::Matrix<double, 6, 1>::Zero();
      for (int i = 0; i < c.frame; ++i) rho(i) = chain_length(i, c.frame) + reach;
      link_rho_[static_cast<std::size_t>(l)] = rho;
    }
    double reach = 0.0;
    for (const Obbd& b : tool_local_)
      for (int corner = 0; corner < 8; ++corner) {
        Eigen::Vector3d u;
        for (int a = 0; a < 3; ++a) u(a) = (corner >> a) & 1 ? b.half_extents(a) : -b.half_extents(a);
        reach = std::max(reach, (chain_.flange_T_tool() * (b.center + b.rotation * u)).norm());
      }
    for (int i = 0; i < 6; ++i) tool_rho_(i) = chain_length(i, 6) + reach;
  }

  SerialChain<6, double> chain_;
  GripperGeometry gripper_;
  std::array<LinkCapsule, ur_link_count> links_;
  std::array<Obbd, tool_part_count> tool_local_;
  std::array<Eigen::Matrix<double, 6, 1>, ur_link_count> link_rho_;
  Eigen::Matrix<double, 6, 1> tool_rho_ = Eigen::Matrix<double, 6, 1>::Zero();
};

}  // namespace stackpick
