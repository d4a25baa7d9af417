/**
 * @file
 * @brief Serial revolute chains from Denavit–Hartenberg parameters: forward kinematics
 * and the geometric Jacobian, fixed size, no allocation.
 *
 * Thesis chapter 5 servos the arm with q̇ = J⁺·V, where J is the geometric Jacobian of
 * the tool point in the robot's base frame. The thesis took J from KDL
 * (ChainJntToJacSolver); here the chain is a fixed-size value type whose FK and
 * Jacobian are one pass over the joints with 3-vector column updates, so the servo
 * step does not allocate and costs a fraction of KDL's (see docs/kinematics.md).
 *
 * Frames: the base frame is the chain's frame 0 (the robot base, `W` in
 * docs/cell-model.md); the flange is the last DH frame; the tool frame is
 * flange · flange_T_tool. Units: metres, radians.
 */
#pragma once

#include <array>
#include <cmath>
#include <string>

#include "stackpick/core/error.hpp"
#include "stackpick/core/scalar.hpp"
#include "stackpick/geometry/pose.hpp"
#include "stackpick/geometry/types.hpp"

namespace stackpick {

/**
 * @brief Which Denavit–Hartenberg convention a parameter table follows.
 *
 * - Standard (distal, Denavit–Hartenberg 1955, the one Universal Robots publish):
 *   `{i-1}_T_{i} = Rz(θᵢ) · Tz(dᵢ) · Tx(aᵢ) · Rx(αᵢ)`; joint i turns about z_{i−1}.
 * - Modified (proximal, Craig 1986): `{i-1}_T_{i} = Rx(αᵢ₋₁) · Tx(aᵢ₋₁) · Rz(θᵢ) · Tz(dᵢ)`;
 *   joint i turns about zᵢ. Row i of a modified table holds (aᵢ₋₁, αᵢ₋₁, dᵢ, θᵢ offset),
 *   i.e. the link length and twist that *precede* joint i, as Craig prints them.
 *
 * In both, the joint angle enters as θᵢ = qᵢ + theta_offsetᵢ.
 */
enum class DhConvention { Standard, Modified };

/**
 * @brief One row of a DH table (one revolute joint).
 * @note For DhConvention::Modified, @c a and @c alpha are the preceding link's
 * (aᵢ₋₁, αᵢ₋₁); see DhConvention.
 */
template <typename Scalar_>
struct DhParameters {
  Scalar_ a;             ///< link length along x (m)
  Scalar_ alpha;         ///< link twist about x (rad)
  Scalar_ d;             ///< link offset along z (m)
  Scalar_ theta_offset;  ///< added to the joint angle: θ = q + theta_offset (rad)
};
STACKPICK_SCALAR_ALIASES(DhParameters);

/**
 * @brief Joint position and velocity limits of an N-joint chain.
 *
 * Invariants checked by SerialChain's constructor: all finite, lower ≤ upper,
 * max_velocity > 0.
 */
template <int N, typename Scalar_ = double>
struct JointLimits {
  Eigen::Matrix<Scalar_, N, 1> lower;         ///< lowest joint position (rad)
  Eigen::Matrix<Scalar_, N, 1> upper;         ///< highest joint position (rad)
  Eigen::Matrix<Scalar_, N, 1> max_velocity;  ///< largest joint speed |q̇| (rad/s), > 0
};

namespace detail::kin {

/// Cold throw with a run-time argument name such as "dh[2].alpha".
[[noreturn]]
#if defined(__GNUC__) || defined(__clang__)
__attribute__((noinline, cold))
#endif
inline void
throw_invalid_field(const std::string& argument, const std::string& reason) {
  throw InvalidArgument(argument, reason);
}

inline std::string indexed(const char* base, int i, const char* field = "") {
  return std::string(base) + "[" + std::to_string(i) + "]" + field;
}

}  // namespace detail::kin

/**
 * @brief An N-joint serial chain of revolute joints described by a DH table, with
 * joint limits and a tool transform.
 *
 * Forward kinematics and the Jacobian are noexcept, fixed size and allocation free:
 * they are meant for the servo loop (thesis ch. 5). They do not check @p q: pass
 * finite joint angles (the servo rejects non-finite input before calling them).
 *
 * Class invariant: every DH entry is finite, the limits satisfy JointLimits'
 * invariants and flange_T_tool is rigid (enforced by the constructor and set_tool()).
 *
 * @tparam N       number of joints (all revolute)
 * @tparam Scalar_ float or double
 */
template <int N, typename Scalar_ = double>
class SerialChain {
  static_assert(N >= 1, "a chain needs at least one joint");
  static_assert(std::is_floating_point<Scalar_>::value, "Scalar must be a floating-point type");

 public:
  using Scalar = Scalar_;                           ///< float or double
  static constexpr int dof = N;                     ///< number of joints
  using JointVector = Eigen::Matrix<Scalar, N, 1>;  ///< joint positions (rad) or speeds (rad/s)
  /// Geometric Jacobian: rows (v; ω), v = velocity of the tool point, ω = angular velocity.
  using Jacobian = Eigen::Matrix<Scalar, 6, N>;
  using Limits = JointLimits<N, Scalar>;                ///< this chain's limits type
  using DhTable = std::array<DhParameters<Scalar>, N>;  ///< one DH row per joint

  /**
   * @brief Builds and validates a chain.
   * @param[in] dh            DH table, one row per joint, base to flange (m, rad)
   * @param[in] convention    how @p dh is to be read (see DhConvention)
   * @param[in] limits        joint position (rad) and velocity (rad/s) limits
   * @param[in] flange_T_tool the tool frame (TCP) in the flange frame (default identity)
   * @throws InvalidArgument naming the field: "dh[i].a" / ".alpha" / ".d" /
   *   ".theta_offset" when not finite; "limits.lower[i]" / "limits.upper[i]" when not
   *   finite; "limits.upper[i]" when lower > upper; "limits.max_velocity[i]" when not
   *   finite or ≤ 0; "flange_T_tool" when not rigid.
   */
  SerialChain(const DhTable& dh, DhConvention convention, const Limits& limits,
              const Pose<Scalar>& flange_T_tool = Pose<Scalar>::Identity())
      : dh_(dh), convention_(convention), limits_(limits), flange_T_tool_(Pose<Scalar>::Identity()) {
    for (int i = 0; i < N; ++i) {
      const DhParameters<Scalar>& p = dh[static_cast<std::size_t>(i)];
      if (!std::isfinite(p.a))
        detail::kin::throw_invalid_field(detail::kin::indexed("dh", i, ".a"), "not finite");
      if (!std::isfinite(p.alpha))
        detail::kin::throw_invalid_field(detail::kin::indexed("dh", i, ".alpha"), "not finite");
      if (!std::isfinite(p.d))
        detail::kin::throw_invalid_field(detail::kin::indexed("dh", i, ".d"), "not finite");
      if (!std::isfinite(p.theta_offset))
        detail::kin::throw_invalid_field(detail::kin::indexed("dh", i, ".theta_offset"), "not finite");
      cos_alpha_[static_cast<std::size_t>(i)] = std::cos(p.alpha);
      sin_alpha_[static_cast<std::size_t>(i)] = std::sin(p.alpha);
    }
    for (int i = 0; i < N; ++i) {
      const Scalar lo = limits.lower(i), hi = limits.upper(i), v = limits.max_velocity(i);
      if (!std::isfinite(lo))
        detail::kin::throw_invalid_field(detail::kin::indexed("limits.lower", i), "not finite");
      if (!std::isfinite(hi))
        detail::kin::throw_invalid_field(detail::kin::indexed("limits.upper", i), "not finite");
      if (!(lo <= hi))
        detail::kin::throw_invalid_field(
            detail::kin::indexed("limits.upper", i),
            "lower limit " + std::to_string(lo) + " > upper limit " + std::to_string(hi));
      if (!std::isfinite(v) || !(v > Scalar(0)))
        detail::kin::throw_invalid_field(detail::kin::indexed("limits.max_velocity", i),
                                         "must be finite and > 0 (got " + std::to_string(v) + ")");
    }
    set_tool(flange_T_tool);
  }

  /**
   * @brief Forward kinematics: the tool frame in the base frame, base_T_tool.
   * @param[in] q joint angles (rad), finite
   */
  Pose<Scalar> forward(const JointVector& q) const noexcept { return forward_flange(q) * flange_T_tool_; }

  /// @brief Forward kinematics to the flange (last DH frame), base_T_flange, ignoring the tool.
  Pose<Scalar> forward_flange(const JointVector& q) const noexcept {
    Matrix3<Scalar> R = Matrix3<Scalar>::Identity();
    Vector3<Scalar> p = Vector3<Scalar>::Zero();
    for (int i = 0; i < N; ++i) step(i, q(i), R, p, nullptr, nullptr);
    Pose<Scalar> T = Pose<Scalar>::Identity();
    T.linear() = R;
    T.translation() = p;
    return T;
  }

  /**
   * @brief Forward kinematics and the geometric Jacobian in one pass.
   * @param[in]  q           joint angles (rad), finite
   * @param[out] base_T_tool the tool frame in the base frame
   * @param[out] J_base      geometric Jacobian, components in the base frame's axes,
   *   reference point the tool point: (v_tool; ω) = J_base · q̇ — the same quantity
   *   KDL's ChainJntToJacSolver returns for a chain ending at the tool.
   */
  void forward_and_jacobian(const JointVector& q, Pose<Scalar>& base_T_tool,
                            Jacobian& J_base) const noexcept {
    Matrix3<Scalar> R = Matrix3<Scalar>::Identity();
    Vector3<Scalar> p = Vector3<Scalar>::Zero();
    std::array<Vector3<Scalar>, N> axis, origin;
    for (int i = 0; i < N; ++i)
      step(i, q(i), R, p, &axis[static_cast<std::size_t>(i)], &origin[static_cast<std::size_t>(i)]);
    const Vector3<Scalar> p_tool = p + R * flange_T_tool_.translation();
    base_T_tool.setIdentity();
    base_T_tool.linear() = R * flange_T_tool_.linear();
    base_T_tool.translation() = p_tool;
    for (int i = 0; i < N; ++i) {
      const Vector3<Scalar>& z = axis[static_cast<std::size_t>(i)];
      J_base.template block<3, 1>(0, i) = z.cross(p_tool - origin[static_cast<std::size_t>(i)]);
      J_base.template block<3, 1>(3, i) = z;
    }
  }

  /// @brief The geometric Jacobian in the base frame (see forward_and_jacobian()).
  Jacobian jacobian(const JointVector& q) const noexcept {
    Pose<Scalar> T;
    Jacobian J;
    forward_and_jacobian(q, T, J);
    return J;
  }

  /**
   * @brief The geometric Jacobian expressed in the tool frame: same reference point
   * (the tool point), components in the tool frame's axes:
   * J_tool = diag(tool_R_base, tool_R_base) · J_base.
   */
  Jacobian jacobian_tool(const JointVector& q) const noexcept {
    Pose<Scalar> T;
    Jacobian J;
    forward_and_jacobian(q, T, J);
    const Matrix3<Scalar> Rt = T.linear().transpose();
    Jacobian Jt;
    Jt.template topRows<3>() = Rt * J.template topRows<3>();
    Jt.template bottomRows<3>() = Rt * J.template bottomRows<3>();
    return Jt;
  }

  /// @brief Joint position and velocity limits.
  const Limits& limits() const noexcept { return limits_; }
  /// @brief True when lower ≤ q ≤ upper for every joint (false for NaN).
  bool within_limits(const JointVector& q) const noexcept {
    for (int i = 0; i < N; ++i)
      if (!(q(i) >= limits_.lower(i) && q(i) <= limits_.upper(i))) return false;
    return true;
  }
  /// @brief The DH table as given to the constructor.
  const DhTable& dh() const noexcept { return dh_; }
  /// @brief How dh() is to be read.
  DhConvention convention() const noexcept { return convention_; }
  /// @brief The tool frame (TCP) in the flange frame.
  const Pose<Scalar>& flange_T_tool() const noexcept { return flange_T_tool_; }
  /**
   * @brief Replaces the tool transform (a configuration-time change, e.g. a new gripper).
   * @throws InvalidArgument ("flange_T_tool") when @p flange_T_tool is not rigid.
   */
  void set_tool(const Pose<Scalar>& flange_T_tool) {
    validate_pose(flange_T_tool, "flange_T_tool");
    flange_T_tool_ = flange_T_tool;
  }

 private:
  // Applies joint i's DH transform to the running frame (R, p) by column updates
  // (cheaper than a 4×4 product) and, when asked, reports the joint's axis and a
  // point on it in the base frame.
  void step(int i, Scalar qi, Matrix3<Scalar>& R, Vector3<Scalar>& p, Vector3<Scalar>* axis,
            Vector3<Scalar>* origin) const noexcept {
    const std::size_t k = static_cast<std::size_t>(i);
    const DhParameters<Scalar>& dh = dh_[k];
    const Scalar ca = cos_alpha_[k], sa = sin_alpha_[k];
    const Scalar th = qi + dh.theta_offset;
    const Scalar ct = std::cos(th), st = std::sin(th);
    if (convention_ == DhConvention::Standard) {
      // Joint i turns about the incoming z axis at the incoming origin.
      if (axis) {
        *axis = R.col(2);
        *origin = p;
      }
      const Vector3<Scalar> x = ct * R.col(0) + st * R.col(1);  // Rz(θ)
      const Vector3<Scalar> y = ct * R.col(1) - st * R.col(0);
      p += dh.d * R.col(2) + dh.a * x;  // Tz(d) Tx(a)
      const Vector3<Scalar> z = R.col(2);
      R.col(0) = x;  // Rx(α)
      R.col(1) = ca * y + sa * z;
      R.col(2) = ca * z - sa * y;
    } else {
      const Vector3<Scalar> y = ca * R.col(1) + sa * R.col(2);  // Rx(α_{i-1})
      const Vector3<Scalar> z = ca * R.col(2) - sa * R.col(1);
      p += dh.a * R.col(0);                              // Tx(a_{i-1})
      const Vector3<Scalar> x = ct * R.col(0) + st * y;  // Rz(θ)
      R.col(1) = ct * y - st * R.col(0);
      R.col(0) = x;
      R.col(2) = z;
      p += dh.d * z;  // Tz(d)
      // Joint i turns about the new z axis.
      if (axis) {
        *axis = z;
        *origin = p;
      }
    }
  }

  DhTable dh_;
  std::array<Scalar, N> cos_alpha_{}, sin_alpha_{};
  DhConvention convention_;
  Limits limits_;
  Pose<Scalar> flange_T_tool_;
};

using UrChain = SerialChain<6, double>;  ///< a six-joint chain in double (the UR arms)
using UrChainf = SerialChain<6, float>;  ///< a six-joint chain in float

}  // namespace stackpick
