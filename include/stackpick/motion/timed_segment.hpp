/**
 * @file
 * @brief A path segment paired with a time-scaling profile: sampling at any time and at
 * a fixed period (1 kHz servo rate, Pilz's 0.1 s), without allocation.
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <type_traits>
#include <utility>

#include "stackpick/core/scalar.hpp"
#include "stackpick/core/error.hpp"
#include "stackpick/motion/batch_trig.hpp"
#include "stackpick/motion/cartesian_sample.hpp"
#include "stackpick/motion/constant_velocity_profile.hpp"
#include "stackpick/motion/double_s_profile.hpp"
#include "stackpick/motion/time_scaling.hpp"
#include "stackpick/motion/trapezoidal_profile.hpp"

namespace stackpick {

/**
 * @brief Cartesian limits of the TCP: translation along the path and rotation about the
 * slerp axis. Each applies to the path's own (tangential) motion; the centripetal
 * acceleration v²/r of an arc is not part of them (as in Pilz CIRC and KDL).
 *
 * The thesis names no numbers (ch. 6 reports that its velocity and acceleration scaling
 * factors were kept low and could be raised); the defaults are cautious values for a UR10
 * carrying a ~2 kg stack in a pneumatic gripper (§3.1 sizing), to be tuned per cell.
 */
template <typename Scalar_>
struct CartesianLimits {
  using Scalar = Scalar_;
  Scalar linear_velocity = Scalar(0.25);      ///< m/s
  Scalar linear_acceleration = Scalar(0.5);   ///< m/s²
  Scalar linear_jerk = Scalar(5.0);           ///< m/s³ (DoubleSProfile only)
  Scalar angular_velocity = Scalar(0.5);      ///< rad/s
  Scalar angular_acceleration = Scalar(1.0);  ///< rad/s²
  Scalar angular_jerk = Scalar(10.0);         ///< rad/s³ (DoubleSProfile only)
};

STACKPICK_SCALAR_ALIASES(CartesianLimits);

/// Limits on the path parameter s (1/s, 1/s², 1/s³) that keep both translation and rotation
/// within their CartesianLimits.
template <typename Scalar_>
struct ScalingLimits {
  using Scalar = Scalar_;
  Scalar velocity = Scalar(0);
  Scalar acceleration = Scalar(0);
  Scalar jerk = Scalar(0);
};

/**
 * @brief The normalised limits for @p path: each is min(linear limit / translation length,
 * angular limit / rotation angle), over the parts that move.
 *
 * Translation and rotation share one s(t), so ṡ L_trans ≤ v_lin and ṡ L_rot ≤ v_ang must
 * both hold: the smaller quotient binds. The slower of the two motions therefore sets the
 * duration (the duration is at least the longer of the two single-motion durations).
 * With angular limits = linear limits / eqradius this is exactly KDL's Path_Line /
 * Path_Circle path length max(distance, eqradius · angle).
 * @throws InvalidArgument ("limits.<field>") for a limit that is not finite and > 0 (only
 *         the jerks are allowed to be left at any value when @p need_jerk is false), and
 *         ("path") when the path neither translates nor rotates.
 */
template <typename Path>
ScalingLimits<typename Path::Scalar> scaling_limits(const Path& path,
                                                    const CartesianLimits<typename Path::Scalar>& limits,
                                                    bool need_jerk = false) {
  using Scalar = typename Path::Scalar;
  detail::check_positive(limits.linear_velocity, "limits.linear_velocity");
  detail::check_positive(limits.linear_acceleration, "limits.linear_acceleration");
  detail::check_positive(limits.angular_velocity, "limits.angular_velocity");
  detail::check_positive(limits.angular_acceleration, "limits.angular_acceleration");
  if (need_jerk) {
    detail::check_positive(limits.linear_jerk, "limits.linear_jerk");
    detail::check_positive(limits.angular_jerk, "limits.angular_jerk");
  }
  const Scalar L = path.translation_length(), A = path.rotation_angle();
  STACKPICK_CHECK(L > Scalar(0) || A > Scalar(0), "path",
                  "neither translates nor rotates: only a given duration can time it");
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  ScalingLimits<Scalar> out{inf, inf, inf};
  if (L > Scalar(0)) {
    out.velocity = limits.linear_velocity / L;
    out.acceleration = limits.linear_acceleration / L;
    out.jerk = limits.linear_jerk / L;
  }
  if (A > Scalar(0)) {
    out.velocity = std::min(out.velocity, limits.angular_velocity / A);
    out.acceleration = std::min(out.acceleration, limits.angular_acceleration / A);
    out.jerk = std::min(out.jerk, limits.angular_jerk / A);
  }
  return out;
}

/// Outcome of a fixed-period sampling call (real-time path: no exceptions).
enum class SampleStatus {
  Ok,                ///< all samples written
  InvalidPeriod,     ///< period not finite and > 0, or more than 1e8 samples
  CapacityTooSmall,  ///< the output holds fewer than the needed count; nothing written
};

/// What a fixed-period sampler did: the status and the number of samples (needed or written).
struct SampleResult {
  SampleStatus status = SampleStatus::Ok;
  std::size_t count = 0;
};

/**
 * @brief A path (LinearSegment, CircularSegment) driven by a profile (ConstantVelocity,
 * Trapezoidal, DoubleS): the pose, twist and acceleration at any time.
 *
 * Times before 0 give the start at rest, times after duration() the end at rest. Every
 * evaluation is noexcept and allocation-free.
 *
 * Fixed-period sampling writes the samples at t_k = k · period for k = 0 … K − 1 and the
 * last one at t_K = duration() exactly (K = ⌈duration/period⌉, a remainder shorter than
 * 1e-9 periods is merged into the last step). It evaluates the profile per sample and the
 * trigonometry in blocks (batch_trig.hpp: one libm call per block, vectorised polynomials
 * for the rest), so it costs a fraction of calling sample() in a loop; results agree with
 * pose()/sample() to a few ulps.
 */
template <typename Path, typename Profile>
class TimedSegment {
 public:
  using Scalar = typename Path::Scalar;
  using PathType = Path;
  using ProfileType = Profile;
  static_assert(std::is_same<Scalar, typename Profile::Scalar>::value,
                "path and profile must share the Scalar");

  TimedSegment(Path path, Profile profile) : path_(std::move(path)), profile_(std::move(profile)) {}

  const Path& path() const noexcept { return path_; }
  const Profile& profile() const noexcept { return profile_; }
  /// Duration (s).
  Scalar duration() const noexcept { return profile_.duration(); }

  /// base_T_tcp at time @p t (s).
  Pose<Scalar> pose(Scalar t) const noexcept { return path_.pose(profile_.evaluate(t).s); }

  /// Pose, twist and acceleration at time @p t (s). See CartesianSample for the frames.
  CartesianSample<Scalar> sample(Scalar t) const noexcept {
    CartesianSample<Scalar> out = path_.sample(profile_.evaluate(t));
    out.time = t;
    return out;
  }

  /// Number of samples at @p period including both ends; 0 for an invalid period.
  std::size_t sample_count(Scalar period) const noexcept {
    const Scalar T = duration();
    if (!(std::isfinite(period) && period > Scalar(0))) return 0;
    const Scalar q = T / period;
    if (!(q <= Scalar(1e8))) return 0;
    const auto K = static_cast<std::size_t>(std::ceil(q - Scalar(1e-9)));
    return std::max<std::size_t>(K, 1) + 1;
  }

  /**
   * @brief Writes the poses at a fixed @p period into @p out (caller-provided storage).
   * @param[in]  period   sampling period (s), e.g. 0.001 or Pilz's 0.1
   * @param[out] out      room for @p capacity poses
   * @param[in]  capacity number of poses @p out can hold
   * @return status and count; with capacity_too_small, count is the number needed and
   *         nothing is written. Never throws, never allocates.
   */
  SampleResult sample_poses(Scalar period, Pose<Scalar>* out, std::size_t capacity) const noexcept {
    const SampleResult res = plan_sampling(period, capacity);
    if (res.status != SampleStatus::Ok) return res;
    const std::size_t n = res.count;
    const Scalar T = duration();
    Scalar rate[kAngles];
    path_.angle_rates(rate);
    Scalar s[kBlock], c[kAngles][kBlock], sn[kAngles][kBlock];
    const Scalar* cp[kAngles];
    const Scalar* sp[kAngles];
    for (int a = 0; a < kAngles; ++a) {
      cp[a] = c[a];
      sp[a] = sn[a];
    }
    for (std::size_t k0 = 0; k0 < n; k0 += kBlock) {
      const std::size_t m = std::min(kBlock, n - k0);
      profile_.positions(k0, period, m, s);
      if (k0 + m == n) s[m - 1] = profile_.evaluate(T).s;  // the last sample is at T exactly
      for (int a = 0; a < kAngles; ++a) detail::batch_sincos(rate[a], s, m, c[a], sn[a]);
      path_.write_pose_block(s, cp, sp, m, out + k0);
    }
    return res;
  }

  /**
   * @brief Calls @p f(index, time, pose) for each sample at a fixed @p period.
   * @param[in] period    sampling period (s)
   * @param[in] max_count refuse (capacity_too_small, nothing called) when more samples are
   *                      needed; pass SIZE_MAX for no bound
   * @param[in] f         callable invoked as f(std::size_t index, Scalar time, const Pose<Scalar>& pose)
   */
  template <typename F>
  SampleResult for_each_pose(Scalar period, std::size_t max_count, F&& f) const {
    Pose<Scalar> tmp;
    return run(
        period, max_count,
        [&](std::size_t k, Scalar t, const ScalingSample<Scalar>& st, const Scalar* c, const Scalar* sn) {
          path_.write_pose(st.s, c, sn, tmp);
          f(k, t, static_cast<const Pose<Scalar>&>(tmp));
        });
  }

  /// Writes full samples (pose, twist, acceleration) at a fixed period into @p out.
  SampleResult sample_all(Scalar period, CartesianSample<Scalar>* out, std::size_t capacity) const noexcept {
    return run(
        period, capacity,
        [&](std::size_t k, Scalar t, const ScalingSample<Scalar>& st, const Scalar* c, const Scalar* sn) {
          path_.sample_from_trig(st, c, sn, out[k]);
          out[k].time = t;
        });
  }

  /// Calls @p f(const CartesianSample&) for each sample at a fixed @p period.
  template <typename F>
  SampleResult for_each_sample(Scalar period, std::size_t max_count, F&& f) const {
    CartesianSample<Scalar> tmp;
    return run(
        period, max_count,
        [&](std::size_t, Scalar t, const ScalingSample<Scalar>& st, const Scalar* c, const Scalar* sn) {
          path_.sample_from_trig(st, c, sn, tmp);
          tmp.time = t;
          f(static_cast<const CartesianSample<Scalar>&>(tmp));
        });
  }

 private:
  static constexpr std::size_t kBlock = detail::kSampleBlock;
  static constexpr int kAngles = Path::angle_count;

  // How many samples @p period gives, and whether they fit in @p capacity.
  SampleResult plan_sampling(Scalar period, std::size_t capacity) const noexcept {
    SampleResult res;
    res.count = sample_count(period);
    if (res.count == 0)
      res.status = SampleStatus::InvalidPeriod;
    else if (res.count > capacity)
      res.status = SampleStatus::CapacityTooSmall;
    return res;
  }

  template <typename Emit>
  SampleResult run(Scalar period, std::size_t capacity, Emit&& emit) const {
    const SampleResult res = plan_sampling(period, capacity);
    if (res.status != SampleStatus::Ok) return res;
    const std::size_t n = res.count;
    const Scalar T = duration();
    Scalar rate[kAngles];
    path_.angle_rates(rate);
    ScalingSample<Scalar> st[kBlock];
    Scalar s[kBlock], t[kBlock], c[kAngles][kBlock], sn[kAngles][kBlock];
    for (std::size_t k0 = 0; k0 < n; k0 += kBlock) {
      const std::size_t m = std::min(kBlock, n - k0);
      for (std::size_t j = 0; j < m; ++j) {
        const std::size_t k = k0 + j;
        t[j] = k + 1 == n ? T : static_cast<Scalar>(k) * period;
        st[j] = profile_.evaluate(t[j]);
        s[j] = st[j].s;
      }
      for (int a = 0; a < kAngles; ++a) detail::batch_sincos(rate[a], s, m, c[a], sn[a]);
      for (std::size_t j = 0; j < m; ++j) {
        Scalar cj[kAngles], sj[kAngles];
        for (int a = 0; a < kAngles; ++a) {
          cj[a] = c[a][j];
          sj[a] = sn[a][j];
        }
        emit(k0 + j, t[j], st[j], cj, sj);
      }
    }
    return res;
  }

  Path path_;
  Profile profile_;
};

/// @name Timing a path
/// Each returns a TimedSegment; the limits are turned into normalised ones by scaling_limits().
///@{

/// The thesis's timing, s = t/T, for a given duration @p T (s). @throws InvalidArgument ("T").
template <typename Path>
TimedSegment<Path, ConstantVelocityProfile<typename Path::Scalar>> time_constant_velocity(
    const Path& path, typename Path::Scalar T) {
  return {path, ConstantVelocityProfile<typename Path::Scalar>(T)};
}

/// Constant speed at the fastest rate the velocity limits allow (unbounded acceleration
/// at the ends: the thesis's s = t/T with T = minimum).
template <typename Path>
TimedSegment<Path, ConstantVelocityProfile<typename Path::Scalar>> time_constant_velocity(
    const Path& path, const CartesianLimits<typename Path::Scalar>& limits) {
  const auto l = scaling_limits(path, limits);
  return {path, ConstantVelocityProfile<typename Path::Scalar>::fastest(l.velocity)};
}

/// Trapezoidal timing, as fast as the limits allow (triangular when v is not reached).
template <typename Path>
TimedSegment<Path, TrapezoidalProfile<typename Path::Scalar>> time_trapezoidal(
    const Path& path, const CartesianLimits<typename Path::Scalar>& limits) {
  const auto l = scaling_limits(path, limits);
  return {path, TrapezoidalProfile<typename Path::Scalar>(l.velocity, l.acceleration)};
}

/// Trapezoidal timing stretched to @p duration (s). @throws InvalidArgument ("duration")
/// when shorter than the limits allow.
template <typename Path>
TimedSegment<Path, TrapezoidalProfile<typename Path::Scalar>> time_trapezoidal(
    const Path& path, const CartesianLimits<typename Path::Scalar>& limits, typename Path::Scalar duration) {
  const auto l = scaling_limits(path, limits);
  return {path, TrapezoidalProfile<typename Path::Scalar>(l.velocity, l.acceleration, duration)};
}

/// Jerk-limited double-S timing, as fast as the limits allow.
template <typename Path>
TimedSegment<Path, DoubleSProfile<typename Path::Scalar>> time_double_s(
    const Path& path, const CartesianLimits<typename Path::Scalar>& limits) {
  const auto l = scaling_limits(path, limits, true);
  return {path, DoubleSProfile<typename Path::Scalar>(l.velocity, l.acceleration, l.jerk)};
}

/// Double-S timing stretched uniformly to @p duration (s). @throws InvalidArgument ("duration").
template <typename Path>
TimedSegment<Path, DoubleSProfile<typename Path::Scalar>> time_double_s(
    const Path& path, const CartesianLimits<typename Path::Scalar>& limits, typename Path::Scalar duration) {
  const auto l = scaling_limits(path, limits, true);
  return {path, DoubleSProfile<typename Path::Scalar>(l.velocity, l.acceleration, l.jerk, duration)};
}
///@}

}  // namespace stackpick
