/**
 * @file
 * @brief Closed-form inverse kinematics of the Universal Robots arms: all (up to 8)
 * solutions, and the one nearest a seed with joint angles chosen modulo 2π.
 *
 * The thesis (ch. 5) solved IK with KDL's iterative ChainIkSolverPos_NR_JL, which
 * returns one solution that depends on the seed and can fail to converge. The UR
 * geometry (three parallel middle axes, a1 = a4 = a5 = a6 = 0, d2 = d3 = 0,
 * α = (π/2, 0, 0, π/2, −π/2, 0)) has a closed form (K. P. Hawkins, "Analytic inverse
 * kinematics for the Universal Robots UR-5/UR-10 arms", 2013; ROS ur_kinematics),
 * re-derived here in the base frame of the standard DH table (docs/kinematics.md):
 *
 * - θ1 from p5 · z1 = d4, where p5 = p − d6·z6 is the wrist-2 origin and
 *   z1 = (sin θ1, −cos θ1, 0) the shoulder axis: θ1 = atan2(p5y, p5x) + asin(d4/r) or
 *   atan2(p5y, p5x) + π − asin(d4/r), r = ‖p5xy‖ (shoulder "left"/"right").
 * - θ5 = ±acos(z6 · z1) (wrist "up"/"down"), computed as atan2(±‖(z1 · x6, z1 · y6)‖, z6 · z1).
 * - θ6 = atan2(−(z1 · y6)/s5, (z1 · x6)/s5), since z1 = (s5 c6, −s5 s6, c5) in flange axes.
 * - θ2, θ3, θ4 from the planar 2R problem in frame 1: T14 = A1⁻¹ · T · A6⁻¹ · A5⁻¹,
 *   c3 = (x² + y² − a2² − a3²) / (2 a2 a3) (elbow "up"/"down"), θ4 = θ234 − θ2 − θ3.
 *
 * Hawkins's paper writes the same relations in the inverted transform T60 and frame 1's
 * x–z plane; the ones above are his after moving to the base frame.
 *
 * Wrist singularity (sin θ5 ≈ 0): the wrist-3 axis is then parallel to the shoulder,
 * elbow and wrist-1 axes, and the solutions form a one-parameter family. The choice
 * documented and used here: q6 = the caller's hint (ik_nearest passes the seed's q6)
 * and q2, q3, q4 are solved for it, so a path through the singularity does not spin
 * joint 6. If that hint leaves the 2R sub-chain out of reach (only near the workspace
 * boundary), that branch yields no solution.
 */
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>

#include "stackpick/core/error.hpp"
#include "stackpick/core/scalar.hpp"
#include "stackpick/geometry/types.hpp"
#include "stackpick/kinematics/serial_chain.hpp"

namespace stackpick {

/**
 * @brief Up to 8 joint solutions of one IK query, in a fixed-capacity array (no heap).
 *
 * Solution k is q[k] for k < count. branch[k] tells which of the closed form's three
 * binary choices produced it (bit values kShoulder, kWrist, kElbow); the numbering is
 * stable for a given target, so a caller can follow one branch along a path.
 */
template <typename Scalar_>
struct IkSolutions {
  using Scalar = Scalar_;                           ///< float or double
  using JointVector = Eigen::Matrix<Scalar, 6, 1>;  ///< joint angles (rad)
  static constexpr int capacity = 8;                ///< at most 8 solutions
  static constexpr std::uint8_t kShoulder = 1;  ///< θ1 = φ + π − asin(d4/r) instead of φ + asin(d4/r)
  static constexpr std::uint8_t kWrist = 2;     ///< θ5 = −acos(·) instead of +acos(·)
  static constexpr std::uint8_t kElbow = 4;     ///< θ3 = −acos(·) instead of +acos(·)

  std::array<JointVector, capacity> q;          ///< the solutions (rad), each within the joint limits
  std::array<std::uint8_t, capacity> branch{};  ///< branch bits of each solution
  int count = 0;                                ///< number of valid entries in q

  /// @brief True when the target has no solution within the joint limits.
  bool empty() const noexcept { return count == 0; }
  /// @brief Number of solutions.
  int size() const noexcept { return count; }
  /// @brief Solution @p k (k < count).
  const JointVector& operator[](int k) const noexcept { return q[static_cast<std::size_t>(k)]; }
  /// @brief Iteration over the valid solutions.
  const JointVector* begin() const noexcept { return q.data(); }
  /// @brief End of the valid solutions.
  const JointVector* end() const noexcept { return q.data() + count; }
};
STACKPICK_SCALAR_ALIASES(IkSolutions);

namespace detail::kin {

/// Numerical thresholds of the closed form, per Scalar.
template <typename Scalar>
struct UrIkTolerance {
  /// |cos| arguments up to 1 + reach() are clamped (targets on the workspace boundary,
  /// such as a straight elbow, come back from FK a few ulps outside).
  static constexpr Scalar reach() {
    return std::is_same<Scalar, float>::value ? Scalar(1e-5) : Scalar(1e-10);
  }
  /// |sin θ5| below this is the wrist singularity: q6 is taken from the hint.
  static constexpr Scalar singular() {
    return std::is_same<Scalar, float>::value ? Scalar(1e-6) : Scalar(1e-12);
  }
  /// Solutions closer than this (rad, every joint, modulo 2π) are duplicates.
  static constexpr Scalar duplicate() {
    return std::is_same<Scalar, float>::value ? Scalar(1e-4) : Scalar(1e-9);
  }
};

/// Standard-DH link transform Rz(θ) Tz(d) Tx(a) Rx(α) from cos/sin of α and of θ (the
/// closed form has those at hand, which saves the trigonometric calls).
template <typename Scalar>
Pose<Scalar> dh_standard(Scalar a, Scalar ca, Scalar sa, Scalar d, Scalar ct, Scalar st) noexcept {
  Pose<Scalar> T = Pose<Scalar>::Identity();
  T.linear() << ct, -st * ca, st * sa, st, ct * ca, -ct * sa, Scalar(0), sa, ca;
  T.translation() << a * ct, a * st, d;
  return T;
}

/// @p x wrapped to [−π, π) by one multiply and a floor (std::remainder costs ~10× more,
/// and the duplicate check calls this up to 168 times a query).
template <typename Scalar>
Scalar wrap_to_pi(Scalar x) noexcept {
  const Scalar two_pi = Scalar(2) * pi<Scalar>;
  return x - two_pi * std::floor(x * (Scalar(1) / two_pi) + Scalar(0.5));
}

/// The value in [lo, hi] equal to @p theta modulo 2π and nearest @p target; nullopt when
/// the limits leave no such value.
template <typename Scalar>
std::optional<Scalar> nearest_equivalent(Scalar theta, Scalar target, Scalar lo, Scalar hi) noexcept {
  const Scalar two_pi = Scalar(2) * pi<Scalar>;
  const Scalar k_min = std::ceil((lo - theta) / two_pi);
  const Scalar k_max = std::floor((hi - theta) / two_pi);
  if (k_min > k_max) return std::nullopt;
  const Scalar k = std::min(k_max, std::max(k_min, std::round((target - theta) / two_pi)));
  Scalar v = theta + k * two_pi;
  // Guard the rounding of k·2π at the limits themselves.
  if (v < lo) v = lo;
  if (v > hi) v = hi;
  return v;
}

}  // namespace detail::kin

/**
 * @brief Closed-form IK for a UR-shaped SerialChain<6>: holds a copy of the chain (DH,
 * limits, tool) and answers queries without throwing or allocating.
 *
 * Construct it once (configuration time); solve() and nearest() are the real-time
 * calls.
 */
template <typename Scalar_>
class UrInverseKinematics {
 public:
  using Scalar = Scalar_;                           ///< float or double
  using Chain = SerialChain<6, Scalar>;             ///< the chain type it solves
  using JointVector = typename Chain::JointVector;  ///< joint angles (rad)
  using Solutions = IkSolutions<Scalar>;            ///< all solutions of one query

  /**
   * @brief Checks that @p chain has the UR geometry and prepares the closed form.
   * @param[in] chain a standard-DH six-joint chain with a1 = a4 = a5 = a6 = 0,
   *   d2 = d3 = 0, α = (π/2, 0, 0, π/2, −π/2, 0) (within 1e-12, float 1e-5), a2, a3,
   *   d4 ≠ 0; any d1, d5, d6, θ offsets, limits and tool. ur3() … ur10e() qualify.
   * @throws InvalidArgument ("chain") naming the DH entry that breaks the UR geometry.
   */
  explicit UrInverseKinematics(const Chain& chain) : chain_(chain) {
    STACKPICK_CHECK(chain.convention() == DhConvention::Standard, "chain",
                    "closed-form UR IK needs a standard-DH table");
    const auto& dh = chain.dh();
    const Scalar tol = Tolerance<Scalar>::epsilon();
    const Scalar hp = pi<Scalar> / Scalar(2);
    const Scalar alpha[6] = {hp, Scalar(0), Scalar(0), hp, -hp, Scalar(0)};
    for (int i = 0; i < 6; ++i) {
      const auto& r = dh[static_cast<std::size_t>(i)];
      STACKPICK_CHECK(
          std::abs(r.alpha - alpha[i]) <= tol, "chain",
          "dh[" + std::to_string(i) + "].alpha differs from the UR geometry (pi/2, 0, 0, pi/2, -pi/2, 0)");
      if (i != 1 && i != 2)
        STACKPICK_CHECK(std::abs(r.a) <= tol, "chain",
                        "dh[" + std::to_string(i) + "].a must be 0 for the UR geometry");
      if (i == 1 || i == 2)
        STACKPICK_CHECK(std::abs(r.d) <= tol, "chain",
                        "dh[" + std::to_string(i) + "].d must be 0 for the UR geometry");
    }
    STACKPICK_CHECK(std::abs(dh[1].a) > tol && std::abs(dh[2].a) > tol, "chain",
                    "dh[1].a and dh[2].a (upper arm, forearm) must be non-zero");
    STACKPICK_CHECK(std::abs(dh[3].d) > tol, "chain", "dh[3].d (shoulder offset d4) must be non-zero");
    d1_ = dh[0].d;
    a2_ = dh[1].a;
    a3_ = dh[2].a;
    d4_ = dh[3].d;
    d5_ = dh[4].d;
    d6_ = dh[5].d;
    for (int i = 0; i < 6; ++i) offset_(i) = dh[static_cast<std::size_t>(i)].theta_offset;
    tool_T_flange_ = chain.flange_T_tool().inverse(Eigen::Isometry);
  }

  /// @brief The chain (copy) this solver was built from.
  const Chain& chain() const noexcept { return chain_; }

  /**
   * @brief Replaces the tool transform of the solver's chain copy.
   * @throws InvalidArgument ("flange_T_tool") when not rigid.
   */
  void set_tool(const Pose<Scalar>& flange_T_tool) {
    chain_.set_tool(flange_T_tool);
    tool_T_flange_ = flange_T_tool.inverse(Eigen::Isometry);
  }

  /**
   * @brief All solutions q with FK(q) = @p base_T_tool, each joint wrapped into its
   * limits (the 2π-equivalent value nearest 0 that lies within them); solutions with a
   * joint that cannot be wrapped into its limits are dropped, duplicates (at
   * singularities) are listed once.
   * @param[in] base_T_tool      target tool pose in the base frame (rigid; not checked)
   * @param[in] q6_when_singular q6 (rad) to use at the wrist singularity, where only
   *                             q4 + q6 is determined
   * @return up to 8 solutions; 8 for a generic reachable pose with UR's ±2π limits;
   *   empty when the target is out of reach, within the shoulder cylinder r < d4, or
   *   non-finite.
   */
  Solutions solve(const Pose<Scalar>& base_T_tool, Scalar q6_when_singular = Scalar(0)) const noexcept {
    return solve_near(base_T_tool, JointVector::Zero(), q6_when_singular);
  }

  /**
   * @brief Like solve(), but each joint of each solution is the 2π-equivalent value
   * within the limits nearest @p reference (instead of nearest 0).
   */
  Solutions solve_near(const Pose<Scalar>& base_T_tool, const JointVector& reference,
                       Scalar q6_when_singular) const noexcept {
    using Tol = detail::kin::UrIkTolerance<Scalar>;
    Solutions out;
    if (!detail::all_finite(base_T_tool.matrix()) || !detail::all_finite(reference) ||
        !std::isfinite(q6_when_singular))
      return out;
    const Pose<Scalar> T = base_T_tool * tool_T_flange_;  // base_T_flange
    const Vector3<Scalar> x6 = T.linear().col(0), y6 = T.linear().col(1), z6 = T.linear().col(2);
    const Vector3<Scalar> p5 = T.translation() - d6_ * z6;
    const Scalar r = std::hypot(p5.x(), p5.y());
    if (!(r >= std::abs(d4_) * (Scalar(1) - Tol::reach()))) return out;
    const Scalar phi = std::atan2(p5.y(), p5.x());
    const Scalar asin_arg = std::min(Scalar(1), std::max(Scalar(-1), d4_ / r));
    const Scalar beta = std::asin(asin_arg);
    for (int ib1 = 0; ib1 < 2; ++ib1) {
      const Scalar th1 = ib1 == 0 ? phi + beta : phi + pi<Scalar> - beta;
      const Scalar s1 = std::sin(th1), c1 = std::cos(th1);
      const Vector3<Scalar> z1(s1, -c1, Scalar(0));
      // z1 in flange axes is (s5 c6, −s5 s6, c5): |s5| from the x/y components keeps
      // full precision at the wrist singularity, where acos(c5) would lose half the digits.
      const Scalar c5 = z6.dot(z1), zx = z1.dot(x6), zy = z1.dot(y6);
      const Scalar abs_s5 = std::hypot(zx, zy);
      const Pose<Scalar> A1inv =
          detail::kin::dh_standard<Scalar>(Scalar(0), Scalar(0), Scalar(1), d1_, c1, s1)
              .inverse(Eigen::Isometry);
      for (int ib5 = 0; ib5 < 2; ++ib5) {
        const Scalar s5 = ib5 == 0 ? abs_s5 : -abs_s5;
        const Scalar th5 = std::atan2(s5, c5);
        Scalar th6, c6, s6;
        if (abs_s5 < Tol::singular()) {
          th6 = q6_when_singular + offset_(5);
          c6 = std::cos(th6);
          s6 = std::sin(th6);
        } else {
          c6 = zx / s5;
          s6 = -zy / s5;
          th6 = std::atan2(s6, c6);
        }
        const Pose<Scalar> A5 =
            detail::kin::dh_standard<Scalar>(Scalar(0), Scalar(0), Scalar(-1), d5_, c5, s5);
        const Pose<Scalar> A6 =
            detail::kin::dh_standard<Scalar>(Scalar(0), Scalar(1), Scalar(0), d6_, c6, s6);
        const Pose<Scalar> T14 = A1inv * T * (A5 * A6).inverse(Eigen::Isometry);
        const Scalar px = T14.translation().x(), py = T14.translation().y();
        const Scalar c3 = (px * px + py * py - a2_ * a2_ - a3_ * a3_) / (Scalar(2) * a2_ * a3_);
        if (!(std::abs(c3) <= Scalar(1) + Tol::reach())) continue;
        const Scalar c3c = std::min(Scalar(1), std::max(Scalar(-1), c3));
        const Scalar abs_s3 = std::sqrt(Scalar(1) - c3c * c3c);
        const Scalar th234 = std::atan2(T14.linear()(1, 0), T14.linear()(0, 0));
        const Scalar phi2 = std::atan2(py, px);
        for (int ib3 = 0; ib3 < 2; ++ib3) {
          const Scalar s3 = ib3 == 0 ? abs_s3 : -abs_s3;
          const Scalar th3 = std::atan2(s3, c3c);
          const Scalar th2 = phi2 - std::atan2(a3_ * s3, a2_ + a3_ * c3c);
          const Scalar th4 = th234 - th2 - th3;
          const Scalar theta[6] = {th1, th2, th3, th4, th5, th6};
          JointVector q;
          bool ok = true;
          for (int i = 0; i < 6 && ok; ++i) {
            const std::optional<Scalar> v = detail::kin::nearest_equivalent<Scalar>(
                detail::kin::wrap_to_pi(theta[i] - offset_(i)), reference(i), chain_.limits().lower(i),
                chain_.limits().upper(i));
            if (v)
              q(i) = *v;
            else
              ok = false;
          }
          if (!ok || is_duplicate(out, q)) continue;
          out.q[static_cast<std::size_t>(out.count)] = q;
          out.branch[static_cast<std::size_t>(out.count)] =
              static_cast<std::uint8_t>((ib1 ? Solutions::kShoulder : 0) | (ib5 ? Solutions::kWrist : 0) |
                                        (ib3 ? Solutions::kElbow : 0));
          ++out.count;
        }
      }
    }
    return out;
  }

  /**
   * @brief The solution nearest @p seed: every solution's joints are moved by multiples
   * of 2π to the values within the limits nearest the seed's, then the solution with
   * the smallest Euclidean joint distance ‖q − seed‖ wins.
   *
   * Along a finely sampled Cartesian path, seeding each query with the previous answer
   * keeps the joints continuous: no 2π wrist flips (the MoveIt complaint), no branch
   * switches away from singularities. At the wrist singularity q6 stays at the seed's.
   * @return nullopt when the target has no solution within the limits, or when the
   *   target or the seed is non-finite.
   */
  std::optional<JointVector> nearest(const Pose<Scalar>& base_T_tool,
                                     const JointVector& seed) const noexcept {
    if (!detail::all_finite(seed)) return std::nullopt;
    const Solutions s = solve_near(base_T_tool, seed, seed(5));
    if (s.empty()) return std::nullopt;
    int best = 0;
    Scalar best_d = (s[0] - seed).squaredNorm();
    for (int k = 1; k < s.count; ++k) {
      const Scalar d = (s[k] - seed).squaredNorm();
      if (d < best_d) best_d = d, best = k;
    }
    return s[best];
  }

 private:
  static bool is_duplicate(const Solutions& s, const JointVector& q) noexcept {
    for (int k = 0; k < s.count; ++k) {
      bool same = true;
      for (int i = 0; i < 6 && same; ++i)
        same = std::abs(detail::kin::wrap_to_pi(s[k](i) - q(i))) <
               detail::kin::UrIkTolerance<Scalar>::duplicate();
      if (same) return true;
    }
    return false;
  }

  Chain chain_;
  Scalar d1_{}, a2_{}, a3_{}, d4_{}, d5_{}, d6_{};
  JointVector offset_ = JointVector::Zero();
  Pose<Scalar> tool_T_flange_ = Pose<Scalar>::Identity();
};

STACKPICK_SCALAR_ALIASES(UrInverseKinematics);

/**
 * @brief All IK solutions of a UR-shaped chain for one target (see
 * UrInverseKinematics::solve()). Convenience form: builds the solver each call.
 * @throws InvalidArgument ("chain") when @p chain does not have the UR geometry.
 */
template <typename Scalar>
IkSolutions<Scalar> ik_solutions(const SerialChain<6, Scalar>& chain, const Pose<Scalar>& base_T_tool,
                                 Scalar q6_when_singular = Scalar(0)) {
  return UrInverseKinematics<Scalar>(chain).solve(base_T_tool, q6_when_singular);
}

/**
 * @brief The IK solution of a UR-shaped chain nearest @p seed (see
 * UrInverseKinematics::nearest()); nullopt when there is none within the limits.
 * Convenience form: builds the solver each call (use UrInverseKinematics in loops).
 * @throws InvalidArgument ("chain") when @p chain does not have the UR geometry.
 */
template <typename Scalar>
std::optional<typename SerialChain<6, Scalar>::JointVector> ik_nearest(
    const SerialChain<6, Scalar>& chain, const Pose<Scalar>& base_T_tool,
    const typename SerialChain<6, Scalar>::JointVector& seed) {
  return UrInverseKinematics<Scalar>(chain).nearest(base_T_tool, seed);
}

}  // namespace stackpick
