/**
 * @file
 * @brief One Cartesian velocity servo step for a serial chain (thesis ch. 5, "Cartesian
 * velocity control", steps 1–4): twist frame change, damped least squares, singularity
 * deceleration with hysteresis, joint velocity and position limits, input rejection.
 *
 * Configure a Servo once (ServoParams; invalid parameters throw), then call step() every
 * control cycle with the measured joint angles, the commanded twist, the pose of the
 * twist's frame and the cycle time. step() is noexcept, allocation free and returns a
 * plain ServoResult with a ServoStatus; non-finite input is rejected, never passed on.
 * See docs/servo.md for the laws, the defaults and how this differs from moveit_servo.
 *
 * One header above the usual size: the step's stages (measure, damping, probe, scaling,
 * limits) share the servo's hysteresis state and run in one noexcept call; the linear
 * algebra is in dls.hpp and extreme_eigen.hpp.
 */
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "stackpick/core/check.hpp"
#include "stackpick/core/error.hpp"
#include "stackpick/core/scalar.hpp"
#include "stackpick/geometry/twist.hpp"
#include "stackpick/geometry/types.hpp"
#include "stackpick/kinematics/serial_chain.hpp"
#include "stackpick/servo/dls.hpp"
#include "stackpick/servo/extreme_eigen.hpp"

namespace stackpick {

template <int N, typename Scalar_>
class Servo;

namespace detail {
/// @brief Test access: run @p servo's singularity measure and direction probe with the
/// full eigenvalue solver (the reference the certified fast path is compared with).
template <int N, typename Scalar>
void use_reference_measure(Servo<N, Scalar>& servo, bool on) noexcept;
}  // namespace detail

/// @brief How the DLS damping λ is chosen each cycle.
enum class DampingMode {
  Fixed,           ///< constant λ = ServoParams::lambda (the thesis's formula, ch. 5 step 3)
  SigmaMin,        ///< Chiaverini: λ² = (1 − (σ_min/ε)²)·λ_max² below ε, else 0 (KDL wdls's law)
  Manipulability,  ///< Nakamura–Hanafusa: λ = λ_max·(1 − w/w₀)² below w₀, else 0
};

/**
 * @brief What the commanded twist means (both are offered; they agree when ω = 0).
 *
 * - ToolPoint: the tool's velocity with the TCP as reference point, components in
 *   frame X's axes (moveit_servo's meaning; geometry's rotate_twist()). "Move the TCP at
 *   0.019 m/s along A_y" is exactly this.
 * - FrameOrigin: a twist of the tool referenced at X's origin, moved to the base with
 *   the full adjoint V_base = Ad(base_T_X)·V_X (the thesis's step 1); the servo then
 *   takes the TCP point's velocity v + ω × p_tcp, since the Jacobian relates q̇ to it.
 *   An angular velocity then swings the TCP about X's origin.
 */
enum class TwistReference { ToolPoint, FrameOrigin };

/// @brief What happens to motion toward a joint limit inside its margin.
enum class JointMarginPolicy {
  /// Stop every joint (status HaltedAtJointLimit). The TCP stops: no Cartesian
  /// direction error is ever made, at the price of not moving at all.
  Halt,
  /// Lock the offending joints and re-solve the DLS with the others: the TCP keeps moving
  /// with the least-squares closest velocity the free joints can make, so its direction
  /// changes (it loses the component only the locked joints could produce).
  LockJoint,
};

/// @brief Outcome of one servo step, most severe first in this order of precedence:
/// RejectedInput > HaltedAtJointLimit > HaltedAtSingularity >
/// DeceleratingForSingularity > VelocityLimited > Ok.
enum class ServoStatus {
  Ok,                          ///< the command was followed as solved
  VelocityLimited,             ///< uniformly scaled down to respect joint speed limits
  DeceleratingForSingularity,  ///< scaled down (0 < scale < 1) near a singularity
  HaltedAtSingularity,         ///< zero command: approaching past the hard-stop condition number
  HaltedAtJointLimit,          ///< zero command: a joint would move toward its limit inside the margin
  RejectedInput,  ///< NaN/Inf in q, twist or pose, dt ≤ 0, or q outside the position limits: zero command
};

/// @brief A short name for a status ("ok", "decelerating_for_singularity", ...).
inline const char* to_string(ServoStatus s) noexcept {
  switch (s) {
    case ServoStatus::Ok: return "ok";
    case ServoStatus::VelocityLimited: return "velocity_limited";
    case ServoStatus::DeceleratingForSingularity: return "decelerating_for_singularity";
    case ServoStatus::HaltedAtSingularity: return "halted_at_singularity";
    case ServoStatus::HaltedAtJointLimit: return "halted_at_joint_limit";
    case ServoStatus::RejectedInput: return "rejected_input";
  }
  return "unknown";
}

/**
 * @brief Servo configuration. The thesis (ch. 5) gives the DLS formula but no values;
 * the singularity thresholds and the joint margin are moveit_servo's defaults (the
 * package the thesis ran), the damping values are chosen for the UR10 (docs/servo.md).
 *
 * Lengths are metres. The singularity measure is the condition number κ = σ_max/σ_min
 * of the unit-consistent Jacobian W·J, W = diag(1, 1, 1, L, L, L) (see dls.hpp);
 * σ's of W·J are lengths (m per rad).
 */
template <typename Scalar_ = double>
struct ServoParams {
  using Scalar = Scalar_;                       ///< float or double
  DampingMode damping = DampingMode::SigmaMin;  ///< damping law
  /// Fixed λ (m) for DampingMode::Fixed (> 0). 0.02 m costs 1 % of the command at σ = 0.2.
  Scalar lambda = Scalar(0.02);
  /// λ_max (m) of the adaptive laws (> 0): damping at σ_min = 0 (or w = 0). With ε it
  /// bounds the gain along the weakest direction, σ/(σ² + λ²) ≤ max(1/ε, 1/(2λ_max)) =
  /// 25 rad per metre of weighted twist (see chiaverini_damping_sq()).
  Scalar lambda_max = Scalar(0.05);
  /// ε (m) of the Chiaverini law (> 0): σ_min below which damping starts. 0.04 m is
  /// κ ≈ 35–40 for the UR10 in the belt workspace, just past the hard stop on approach,
  /// so damping is active when leaving a singularity or with scaling off.
  Scalar sigma_epsilon = Scalar(0.04);
  /// w₀ (m⁶ for a 6-joint arm) of the manipulability law (> 0).
  Scalar manipulability_threshold = Scalar(1e-4);
  /// Characteristic length L (m) weighting the angular rows (> 0); 1 gives the thesis's
  /// unweighted formula. 0.5 m: about the distance from the wrist to the gripper jaws.
  Scalar characteristic_length = Scalar(0.5);
  /// Decelerate near singularities (false: DLS damping alone, never scaled or halted).
  bool singularity_scaling = true;
  /// κ above which the command is scaled down (moveit_servo lower_singularity_threshold: 17).
  Scalar lower_singularity_threshold = Scalar(17);
  /// κ at which motion toward the singularity halts (moveit_servo hard_stop_singularity_threshold: 30).
  Scalar hard_stop_singularity_threshold = Scalar(30);
  /// Leaving hysteresis (moveit_servo leaving_singularity_threshold_multiplier: 2, > 1):
  /// when moving away the scale falls to zero only at κ_low + m·(κ_stop − κ_low) (43), and
  /// from κ ≥ κ_stop the motion away starts at 1 − 1/m of the command (0.5).
  Scalar leaving_singularity_threshold_multiplier = Scalar(2);
  /// Largest rise of the singularity scale per second (1/s, > 0, may be +inf): a halted or
  /// slowed arm ramps back up instead of jumping (0 → 1 in 0.5 s). Decreases are immediate.
  Scalar scale_recovery_rate = Scalar(2);
  /// Joint-space length (rad, > 0) of the probe step that tells approaching from leaving.
  Scalar direction_probe_step = Scalar(1e-3);
  /// Change of 1/κ over the probe step below which the direction keeps its last value
  /// (≥ 0; the Schmitt-trigger band that keeps tangent motion from flickering).
  Scalar direction_deadband = std::is_same<Scalar_, float>::value ? Scalar(1e-5) : Scalar(1e-9);
  /// Margin (rad, ≥ 0) inside each joint's position limits (moveit_servo joint_limit_margin: 0.1).
  Scalar joint_margin = Scalar(0.1);
  JointMarginPolicy margin_policy = JointMarginPolicy::Halt;   ///< see JointMarginPolicy
  TwistReference twist_reference = TwistReference::ToolPoint;  ///< see TwistReference
  /// Compute the exact σ_min and κ every cycle (the certified extremes of
  /// extreme_eigen.hpp, to ~512 ε) even far from singularities, for logging. Off: far from singularities only bounds are reported.
  bool exact_measure = false;
};
STACKPICK_SCALAR_ALIASES(ServoParams);

/// @brief The plain result of one servo step.
template <int N, typename Scalar_ = double>
struct ServoResult {
  using Scalar = Scalar_;                            ///< float or double
  using JointVector = Eigen::Matrix<Scalar, N, 1>;   ///< joint positions (rad) or speeds (rad/s)
  JointVector joint_velocity = JointVector::Zero();  ///< q̇ command (rad/s), always finite
  /// q + q̇·dt (rad): the position command for position-controlled drives. On
  /// rejected_input: the last accepted q (zero before the first accepted step).
  JointVector next_position = JointVector::Zero();
  ServoStatus status = ServoStatus::RejectedInput;  ///< see ServoStatus
  bool velocity_limited = false;    ///< the joint speed limits scaled the command (any status)
  std::uint64_t locked_joints = 0;  ///< bit i set: joint i was stopped at its margin (lock_joint policy)
  /// σ_min of W·J (m). Exact when measure_exact; otherwise a certified lower bound.
  Scalar sigma_min = Scalar(0);
  /// κ = σ_max/σ_min of W·J (+inf at a singularity). Exact when measure_exact;
  /// otherwise a certified upper bound (below lower_singularity_threshold).
  Scalar condition = std::numeric_limits<Scalar>::infinity();
  bool measure_exact = false;                           ///< see sigma_min, condition
  Scalar damping = Scalar(0);                           ///< λ used (m)
  Scalar singularity_scale = Scalar(0);                 ///< singularity deceleration factor in [0, 1]
  Scalar velocity_scale = Scalar(0);                    ///< joint-speed-limit factor in (0, 1]
  Vector6<Scalar> tcp_twist = Vector6<Scalar>::Zero();  ///< target (v_tcp; ω) in the base frame
  Pose<Scalar> base_T_tool = Pose<Scalar>::Identity();  ///< forward kinematics at q
};

/**
 * @brief A Cartesian velocity servo for an N-joint SerialChain.
 *
 * Per step(): (1) reject non-finite input; (2) FK and Jacobian at q; (3) the TCP twist
 * in the base frame (TwistReference); (4) the unit-consistent measure σ_min, κ of W·J —
 * far from singularities certified by one extra 6×6 Cholesky, near one the extreme
 * eigenvalues to ~512 ε, certified by Cholesky and Kato–Temple tests (extreme_eigen.hpp;
 * the full eigenvalue solver only when those are inconclusive); (5) damping λ (DampingMode); (6) DLS q̇ = (JᵀW²J + λ²I)⁻¹JᵀW²V;
 * (7) singularity deceleration with hysteresis; (8) one uniform scale factor for the
 * joint speed limits, which keeps the Cartesian direction; (9) joint position margins.
 *
 * The servo keeps a little state between steps (the singularity scale, whether the
 * motion approaches or leaves, the last accepted q): use one Servo per arm and call
 * reset() after a pause.
 *
 * @tparam N       number of joints
 * @tparam Scalar_ float or double
 */
template <int N, typename Scalar_ = double>
class Servo {
  static_assert(N >= 1 && N <= 64, "Servo supports 1 to 64 joints");

 public:
  using Scalar = Scalar_;                           ///< float or double
  using Chain = SerialChain<N, Scalar>;             ///< the kinematic model
  using JointVector = Eigen::Matrix<Scalar, N, 1>;  ///< joint positions / speeds
  using Jacobian = Eigen::Matrix<Scalar, 6, N>;     ///< 6×N geometric Jacobian
  using Params = ServoParams<Scalar>;               ///< configuration
  using Result = ServoResult<N, Scalar>;            ///< per-step result
  static constexpr int K = N <= 6 ? N : 6;          ///< size of the factored Gram matrix
  using Gram = GramMatrix<Scalar, N>;               ///< K×K

  /**
   * @brief Configures the servo (configuration time: checks and throws).
   * @param[in] chain  the arm (copied); its limits() give the joint speed and position limits
   * @param[in] params see ServoParams
   * @throws InvalidArgument naming the field ("params.lambda", ...) when a parameter is
   *   non-finite or out of range, or "params.joint_margin" when twice the margin does not
   *   fit inside some joint's range.
   */
  explicit Servo(const Chain& chain, const Params& params = Params()) : chain_(chain), params_(params) {
    const Params& p = params;
    check_non_negative(p.lambda, "params.lambda");
    STACKPICK_CHECK(p.damping != DampingMode::Fixed || p.lambda > Scalar(0), "params.lambda",
                    "must be > 0 with DampingMode::Fixed (lambda = 0 is the undamped inverse)");
    check_positive(p.lambda_max, "params.lambda_max");
    check_positive(p.sigma_epsilon, "params.sigma_epsilon");
    check_positive(p.manipulability_threshold, "params.manipulability_threshold");
    check_positive(p.characteristic_length, "params.characteristic_length");
    STACKPICK_CHECK(
        std::isfinite(p.lower_singularity_threshold) && p.lower_singularity_threshold >= Scalar(1),
        "params.lower_singularity_threshold", "must be finite and >= 1 (a condition number)");
    STACKPICK_CHECK(std::isfinite(p.hard_stop_singularity_threshold) &&
                        p.hard_stop_singularity_threshold > p.lower_singularity_threshold,
                    "params.hard_stop_singularity_threshold",
                    "must be finite and > lower_singularity_threshold");
    STACKPICK_CHECK(std::isfinite(p.leaving_singularity_threshold_multiplier) &&
                        p.leaving_singularity_threshold_multiplier > Scalar(1),
                    "params.leaving_singularity_threshold_multiplier", "must be finite and > 1");
    STACKPICK_CHECK(!std::isnan(p.scale_recovery_rate) && p.scale_recovery_rate > Scalar(0),
                    "params.scale_recovery_rate", "must be > 0 (may be +inf)");
    check_positive(p.direction_probe_step, "params.direction_probe_step");
    check_non_negative(p.direction_deadband, "params.direction_deadband");
    check_non_negative(p.joint_margin, "params.joint_margin");
    for (int i = 0; i < N; ++i)
      STACKPICK_CHECK(
          Scalar(2) * p.joint_margin < chain.limits().upper(i) - chain.limits().lower(i),
          "params.joint_margin",
          "twice the margin does not fit inside joint " + std::to_string(i) + "'s position range");
    reset();
  }

  /**
   * @brief One servo cycle.
   * @param[in] q        measured joint angles (rad), inside the chain's position limits
   * @param[in] twist_X  commanded twist (m/s, rad/s) in frame X; meaning per
   *                     ServoParams::twist_reference
   * @param[in] base_T_X pose of frame X in the base frame (rigid; only finiteness is
   *                     checked here, check rigidity once with validate_pose())
   * @param[in] dt       cycle time (s), > 0: used for next_position, the margin check
   *                     and the scale's rate limit
   * @return the joint command and status; never throws, never allocates.
   */
  Result step(const JointVector& q, const Twist<Scalar>& twist_X, const Pose<Scalar>& base_T_X,
              Scalar dt) noexcept {
    Result r;  // the only result object: returned by name on every path (no copy)
    if (!(dt > Scalar(0)) || !std::isfinite(dt) || !detail::all_finite(q) ||
        !detail::all_finite(twist_X.coeffs()) || !detail::all_finite(base_T_X.linear()) ||
        !detail::all_finite(base_T_X.translation()) || !within_limits(q)) {
      reject(r);
      return r;
    }
    Jacobian J;
    chain_.forward_and_jacobian(q, r.base_T_tool, J);

    // (3) the TCP point's twist in the base frame.
    const Matrix3<Scalar> R = base_T_X.linear();
    const Vector3<Scalar> w = R * twist_X.angular();
    Vector3<Scalar> v = R * twist_X.linear();
    if (params_.twist_reference == TwistReference::FrameOrigin)
      v += w.cross(Vector3<Scalar>(r.base_T_tool.translation() - base_T_X.translation()));
    r.tcp_twist << v, w;

    const Scalar L = params_.characteristic_length;
    const Jacobian Jw = weight_jacobian(J, L);
    const Vector6<Scalar> Vw = weight_twist(r.tcp_twist, L);
    const Gram G = gram(Jw);

    // (4) measure, (5) damping, (6) DLS. The Gram matrix is factored once with the
    // tentative damping (λ for the fixed law, 0 for the adaptive ones); the factor gives
    // a free certificate for the measure and is reused for the solve when the damping
    // stays at its tentative value, which is every cycle away from singularities.
    const Scalar lambda0_sq =
        params_.damping == DampingMode::Fixed ? params_.lambda * params_.lambda : Scalar(0);
    Gram A = G;
    A.diagonal().array() += lambda0_sq;
    detail::FixedCholesky<Scalar, K> factor;
    const bool factored = factor.compute(A);
    measure(G, factored ? &factor : nullptr, lambda0_sq, r);
    Scalar lambda_sq = lambda0_sq;
    if (params_.damping == DampingMode::SigmaMin) {
      lambda_sq = chiaverini_damping_sq(r.sigma_min, params_.sigma_epsilon, params_.lambda_max);
    } else if (params_.damping == DampingMode::Manipulability) {
      const Scalar wm = factored ? factor.sqrt_determinant() : Scalar(0);
      lambda_sq = manipulability_damping_sq(wm, params_.manipulability_threshold, params_.lambda_max);
    }
    JointVector qdot = JointVector::Zero();
    const bool solved = (factored && lambda_sq == lambda0_sq) ? back_substitute(factor, Jw, Vw, qdot)
                                                              : solve(Jw, G, Vw, lambda_sq, 0, qdot);
    if (!solved) {  // only when the twist is so large that q̇ overflows
      reject(r);
      return r;
    }
    r.damping = std::sqrt(lambda_sq);

    // (7) singularity deceleration.
    Scalar target = Scalar(1);
    if (params_.singularity_scaling && !(r.condition <= params_.lower_singularity_threshold)) {
      update_direction(q, qdot, r);
      target = approaching_ ? approach_scale(r.condition) : leave_scale(r.condition);
    }
    const Scalar s = std::min(target, scale_ + params_.scale_recovery_rate * dt);
    scale_ = s;
    r.singularity_scale = s;

    // (8) speed limits and (9) position margins.
    std::uint64_t locked = 0;
    JointVector cmd = s * qdot;
    r.velocity_scale = limit_velocity(cmd);
    std::uint64_t offending = margin_violations(q, cmd, dt);
    bool joint_halt = false;
    if (offending != 0) {
      if (params_.margin_policy == JointMarginPolicy::Halt) {
        cmd.setZero();
        joint_halt = true;
      } else {
        for (int iter = 0; iter < N && offending != 0; ++iter) {
          locked |= offending;
          JointVector q_locked = JointVector::Zero();
          if (!solve(Jw, G, Vw, lambda_sq, locked, q_locked)) q_locked.setZero();
          cmd = s * q_locked;
          r.velocity_scale = limit_velocity(cmd);
          offending = margin_violations(q, cmd, dt) & ~locked;
        }
        if (offending != 0) cmd.setZero();  // cannot happen: every joint locked gives cmd = 0
        joint_halt = cmd.isZero(Scalar(0));
      }
    }
    r.locked_joints = locked;
    r.velocity_limited = r.velocity_scale < Scalar(1);
    if (!detail::all_finite(cmd)) {
      reject(r);
      return r;
    }

    r.joint_velocity = cmd;
    r.next_position = q + cmd * dt;
    last_q_ = q;
    if (joint_halt)
      r.status = ServoStatus::HaltedAtJointLimit;
    else if (s <= Scalar(0))
      r.status = ServoStatus::HaltedAtSingularity;
    else if (s < Scalar(1))
      r.status = ServoStatus::DeceleratingForSingularity;
    else if (r.velocity_limited)
      r.status = ServoStatus::VelocityLimited;
    else
      r.status = ServoStatus::Ok;
    return r;
  }

  /// @brief step() with the twist already in the base frame (base_T_X = identity).
  Result step(const JointVector& q, const Twist<Scalar>& twist_base, Scalar dt) noexcept {
    return step(q, twist_base, Pose<Scalar>::Identity(), dt);
  }

  /// @brief Forgets the history: full scale, direction "approaching", no accepted q.
  void reset() noexcept {
    scale_ = Scalar(1);
    approaching_ = true;
    last_q_.setZero();
  }

  /// @brief The kinematic model.
  const Chain& chain() const noexcept { return chain_; }
  /// @brief The configuration.
  const Params& params() const noexcept { return params_; }
  /// @brief The current singularity scale (the hysteresis state), in [0, 1].
  Scalar singularity_scale() const noexcept { return scale_; }

  /// @brief Deceleration on approach: 1 below κ_low, linear to 0 at κ_stop.
  Scalar approach_scale(Scalar condition) const noexcept {
    const Scalar lo = params_.lower_singularity_threshold, hi = params_.hard_stop_singularity_threshold;
    if (!(condition > lo)) return Scalar(1);
    if (!(condition < hi)) return Scalar(0);
    return Scalar(1) - (condition - lo) / (hi - lo);
  }
  /// @brief Deceleration when leaving: 1 below κ_low, linear toward 0 at κ_low + m(κ_stop − κ_low),
  /// held at its κ_stop value 1 − 1/m beyond κ_stop so that leaving is always possible.
  Scalar leave_scale(Scalar condition) const noexcept {
    const Scalar lo = params_.lower_singularity_threshold, hi = params_.hard_stop_singularity_threshold;
    if (!(condition > lo)) return Scalar(1);
    const Scalar c = condition < hi ? condition : hi;  // also catches +inf
    return Scalar(1) - (c - lo) / (params_.leaving_singularity_threshold_multiplier * (hi - lo));
  }

 private:
  void reject(Result& r) const noexcept {
    r = Result();
    r.status = ServoStatus::RejectedInput;
    r.next_position = last_q_;
  }

  // σ_min and κ of W·J into r. Far from singularities they need not be known, only
  // certified: λ_min(G) > t, with t chosen so that this means "no damping and no
  // deceleration needed". First certificate, free: 1/‖L⁻¹‖²_F from the factor of
  // G + λ₀²I already computed for the solve (loose by at most K×). Second, exact: one
  // Cholesky of G − tI succeeds iff G − tI is positive definite (Sylvester). When both
  // fail, the extreme eigenvalues themselves: detail::ExtremeEigen (inverse steps with
  // that same factor, repeated squaring, certified brackets), and the full eigenvalue
  // solver only when its brackets are inconclusive. Costs: docs/servo.md.
  void measure(const Gram& G, const detail::FixedCholesky<Scalar, K>* factor, Scalar lambda0_sq,
               Result& r) noexcept {
    fast_valid_ = false;
    const Scalar u = std::min(G.trace(), G.cwiseAbs().rowwise().sum().maxCoeff());  // ≥ λ_max(G)
    Scalar t = Scalar(0);
    if (params_.damping == DampingMode::SigmaMin) t = params_.sigma_epsilon * params_.sigma_epsilon;
    if (params_.singularity_scaling) {
      const Scalar lo = params_.lower_singularity_threshold;
      t = std::max(t, u / (lo * lo));
    }
    if (!params_.exact_measure) {
      if (t > Scalar(0)) {
        Scalar bound = Scalar(0);
        if (factor) bound = Scalar(1) / factor->inverse_frobenius_sq() - lambda0_sq;
        if (!(bound > t)) {
          Gram S = G;
          S.diagonal().array() -= t;
          detail::FixedCholesky<Scalar, K> llt;
          if (llt.compute(S)) bound = t;
        }
        if (bound >= t) {
          r.sigma_min = std::sqrt(bound);
          r.condition = std::sqrt(u / bound);
          r.measure_exact = false;
          return;
        }
      } else {
        r.sigma_min = Scalar(0);
        r.condition = std::numeric_limits<Scalar>::infinity();
        r.measure_exact = false;
        return;
      }
    }
    Scalar smin, smax;
    fast_valid_ = !reference_ && eig_.compute(G, u, false, factor, lambda0_sq);
    if (fast_valid_) {
      smin = std::sqrt(eig_.lambda_min());
      smax = std::sqrt(eig_.lambda_max());
    } else {
      singular_extremes(G, smin, smax);
    }
    r.sigma_min = smin;
    r.condition = smin > Scalar(0) ? smax / smin : std::numeric_limits<Scalar>::infinity();
    r.measure_exact = true;
  }

  // The reference: all eigenvalues of G (tridiagonalisation and QL), the extremes kept.
  static void singular_extremes(const Gram& G, Scalar& smin, Scalar& smax) noexcept {
    Eigen::SelfAdjointEigenSolver<Gram> es;
    es.compute(G, Eigen::EigenvaluesOnly);
    const auto& ev = es.eigenvalues();  // ascending
    smin = std::sqrt(std::max(ev(0), Scalar(0)));
    smax = std::sqrt(std::max(ev(K - 1), Scalar(0)));
  }

  // Approaching or leaving: compare 1/κ at q and one probe step along the solved
  // (unscaled) direction. A Schmitt trigger: inside the dead band the last answer stays,
  // so motion tangent to the singular set cannot flicker between the two curves.
  void update_direction(const JointVector& q, const JointVector& qdot, const Result& r) noexcept {
    const Scalar n = qdot.norm();
    if (!(n > Scalar(0))) return;
    const JointVector qp = q + (params_.direction_probe_step / n) * qdot;
    const Jacobian Jp = weight_jacobian(chain_.jacobian(qp), params_.characteristic_length);
    const Gram Gp = gram(Jp);
    Scalar smin_p, smax_p;
    // Warm start from q's eigenvectors: the probe matrix is 1e-3 rad away.
    detail::ExtremeEigen<Scalar, K> probe = eig_;
    const Scalar up = std::min(Gp.trace(), Gp.cwiseAbs().rowwise().sum().maxCoeff());
    if (!reference_ && probe.compute(Gp, up, fast_valid_)) {
      smin_p = std::sqrt(probe.lambda_min());
      smax_p = std::sqrt(probe.lambda_max());
    } else {
      singular_extremes(Gp, smin_p, smax_p);
    }
    const Scalar inv_p = smax_p > Scalar(0) ? smin_p / smax_p : Scalar(0);
    const Scalar inv_0 = std::isfinite(r.condition) ? Scalar(1) / r.condition : Scalar(0);
    if (inv_p - inv_0 > params_.direction_deadband)
      approaching_ = false;
    else if (inv_0 - inv_p > params_.direction_deadband)
      approaching_ = true;
  }

  // DLS with joints in `locked` held still: their columns are removed from the
  // least-squares problem (zeroed, with a unit diagonal keeping the N×N system regular).
  // G is the Gram matrix of Jw, reused when nothing is locked. A failed factorisation
  // (λ = 0 and rounding at the edge of the certified region, or a locked subset that is
  // rank deficient) is retried once with full damping.
  bool solve(const Jacobian& Jw, const Gram& G, const Vector6<Scalar>& Vw, Scalar lambda_sq,
             std::uint64_t locked, JointVector& qdot) const noexcept {
    if (solve_once(Jw, G, Vw, lambda_sq, locked, qdot)) return true;
    const Scalar full = params_.damping == DampingMode::Fixed ? params_.lambda * params_.lambda
                                                              : params_.lambda_max * params_.lambda_max;
    return lambda_sq < full && solve_once(Jw, G, Vw, full, locked, qdot);
  }

  static bool solve_once(const Jacobian& Jw, const Gram& G, const Vector6<Scalar>& Vw, Scalar lambda_sq,
                         std::uint64_t locked, JointVector& qdot) noexcept {
    const Jacobian* J = &Jw;
    Jacobian Jl;
    Gram A;
    if (locked == 0) {
      A = G;
    } else {
      Jl = Jw;
      for (int i = 0; i < N; ++i)
        if (locked & (std::uint64_t(1) << i)) Jl.col(i).setZero();
      A = gram(Jl);
      if constexpr (N <= 6) {
        for (int i = 0; i < N; ++i)
          if (locked & (std::uint64_t(1) << i)) A(i, i) += Scalar(1);
      }
      J = &Jl;
    }
    A.diagonal().array() += lambda_sq;
    detail::FixedCholesky<Scalar, K> llt;
    if (!llt.compute(A)) {
      qdot.setZero();
      return false;
    }
    return back_substitute(llt, *J, Vw, qdot);
  }

  // q̇ from the factor of (the damped) Gram matrix of J.
  static bool back_substitute(const detail::FixedCholesky<Scalar, K>& llt, const Jacobian& J,
                              const Vector6<Scalar>& Vw, JointVector& qdot) noexcept {
    if constexpr (N <= 6) {
      Eigen::Matrix<Scalar, K, 1> b = J.transpose() * Vw;
      llt.solve_in_place(b);
      qdot = b;
    } else {
      Eigen::Matrix<Scalar, K, 1> b = Vw;
      llt.solve_in_place(b);
      qdot = J.transpose() * b;
    }
    if (!detail::all_finite(qdot)) {
      qdot.setZero();
      return false;
    }
    return true;
  }

  // A measured angle outside the position limits is a fault of the measurement or of the
  // model (a wrapped encoder, the wrong limits), not a place the margin logic can steer
  // back from: the arm cannot be there.
  bool within_limits(const JointVector& q) const noexcept {
    for (int i = 0; i < N; ++i)
      if (q(i) < chain_.limits().lower(i) || q(i) > chain_.limits().upper(i)) return false;
    return true;
  }

  // One uniform factor for all joints: the Cartesian direction is kept.
  Scalar limit_velocity(JointVector& cmd) const noexcept {
    Scalar f = Scalar(1);
    for (int i = 0; i < N; ++i) {
      const Scalar a = std::abs(cmd(i)), vmax = chain_.limits().max_velocity(i);
      if (a * f > vmax) f = vmax / a;
    }
    if (f < Scalar(1)) cmd *= f;
    return f;
  }

  // Joints whose next position would lie inside the margin and whose motion goes toward
  // that limit. Motion away from a limit is never flagged.
  std::uint64_t margin_violations(const JointVector& q, const JointVector& cmd, Scalar dt) const noexcept {
    std::uint64_t bits = 0;
    const Scalar m = params_.joint_margin;
    for (int i = 0; i < N; ++i) {
      const Scalar next = q(i) + cmd(i) * dt;
      const bool up = cmd(i) > Scalar(0) && next > chain_.limits().upper(i) - m;
      const bool down = cmd(i) < Scalar(0) && next < chain_.limits().lower(i) + m;
      if (up || down) bits |= std::uint64_t(1) << i;
    }
    return bits;
  }

  template <int M, typename S>
  friend void detail::use_reference_measure(Servo<M, S>& servo, bool on) noexcept;

  Chain chain_;
  Params params_;
  detail::ExtremeEigen<Scalar, K> eig_;  // this step's certified extremes (warm start for the probe)
  bool fast_valid_ = false;              // eig_ holds this step's values
  bool reference_ = false;               // full eigenvalue solver instead (tests)
  Scalar scale_ = Scalar(1);
  bool approaching_ = true;
  JointVector last_q_ = JointVector::Zero();
};

namespace detail {
template <int N, typename Scalar>
void use_reference_measure(Servo<N, Scalar>& servo, bool on) noexcept {
  servo.reference_ = on;
}
}  // namespace detail

using Servo6d = Servo<6, double>;  ///< six-joint servo in double (the UR arms)
using Servo6f = Servo<6, float>;   ///< six-joint servo in float

}  // namespace stackpick
