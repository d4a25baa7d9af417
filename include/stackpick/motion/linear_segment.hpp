/**
 * @file
 * @brief A straight-line Cartesian segment with slerp orientation (thesis ch. 5).
 */
#pragma once

#include <cmath>
#include <cstddef>

#include "stackpick/core/scalar.hpp"
#include "stackpick/geometry/pose.hpp"
#include "stackpick/motion/cartesian_sample.hpp"
#include "stackpick/motion/slerp.hpp"
#include "stackpick/motion/time_scaling.hpp"

namespace stackpick {

/**
 * @brief The TCP moves on the straight line from start to end while its orientation
 * follows the slerp, both driven by the same path parameter s ∈ [0, 1].
 *
 * Thesis ch. 5: P(t) = P_start + (P_end − P_start) t/T with slerp(q1, q2, t/T); here
 * s replaces t/T so that any profile (time_scaling.hpp) can drive it. The position is
 * evaluated as (1 − s) P_start + s P_end, which is the thesis's formula with one rounding
 * less and gives P_end exactly at s = 1. At s ≤ 0 and s ≥ 1 the start and end poses are
 * returned bit for bit.
 *
 * Zero translation is allowed (a rotation on the spot); unlike KDL's Path_Line, whose
 * path length is max(distance, eqradius · angle) and which silently drops the rotation
 * when both distance and eqradius are 0, the rotation is always executed and timed by
 * the angular limits. Zero rotation is allowed too. Identical poses make a valid
 * (dwell) segment that only a given duration can time.
 */
template <typename Scalar_>
class LinearSegment {
 public:
  using Scalar = Scalar_;
  /// Number of angles whose cos/sin a sample needs (the slerp's).
  static constexpr int angle_count = 1;

  /// @param[in] start base_T_tcp at s = 0; @param[in] end base_T_tcp at s = 1.
  /// @throws InvalidArgument ("start" / "end") when a pose is not rigid or not finite.
  LinearSegment(const Pose<Scalar>& start, const Pose<Scalar>& end) : start_(start), end_(end) {
    validate_pose(start, "start");
    validate_pose(end, "end");
    p0_ = start.translation();
    p1_ = end.translation();
    delta_ = p1_ - p0_;
    length_ = delta_.norm();
    slerp_ = SlerpInterpolator<Scalar>(Quaternion<Scalar>(start.linear()).normalized(),
                                       Quaternion<Scalar>(end.linear()).normalized());
  }

  const Pose<Scalar>& start() const noexcept { return start_; }
  const Pose<Scalar>& end() const noexcept { return end_; }
  /// Distance travelled by the TCP (m).
  Scalar translation_length() const noexcept { return length_; }
  /// Rotation angle from start to end orientation (rad, in [0, π]).
  Scalar rotation_angle() const noexcept { return slerp_.angle(); }
  /// The orientation interpolator (quaternions on one hemisphere, rotation vector).
  const SlerpInterpolator<Scalar>& orientation() const noexcept { return slerp_; }

  /// base_T_tcp at path parameter @p s (clamped to [0, 1]). One sin/cos pair.
  Pose<Scalar> pose(Scalar s) const noexcept {
    if (!(s > Scalar(0))) return start_;
    if (s >= Scalar(1)) return end_;
    Scalar c[1], sn[1];
    const Scalar a = s * slerp_.half_angle();
    c[0] = std::cos(a);
    sn[0] = std::sin(a);
    return pose_from_trig(s, c, sn);
  }

  /// Pose, twist and acceleration for the path state @p st (time left 0).
  CartesianSample<Scalar> sample(const ScalingSample<Scalar>& st) const noexcept {
    const Scalar a = st.s * slerp_.half_angle();
    const Scalar c[1] = {std::cos(a)}, sn[1] = {std::sin(a)};
    CartesianSample<Scalar> out;
    sample_from_trig(st, c, sn, out);
    return out;
  }

  /// @name Hooks for the fixed-period samplers (TimedSegment)
  /// Angle k of a sample at s is rate[k] · s; the samplers compute cos/sin in batches.
  ///@{
  void angle_rates(Scalar* rate) const noexcept { rate[0] = slerp_.half_angle(); }

  Pose<Scalar> pose_from_trig(Scalar s, const Scalar* c, const Scalar* sn) const noexcept {
    Pose<Scalar> T;
    write_pose(s, c, sn, T);
    return T;
  }

  /// Writes the pose at @p s straight into @p out (the samplers' path: no temporaries).
  void write_pose(Scalar s, const Scalar* c, const Scalar* sn, Pose<Scalar>& out) const noexcept {
    if (!(s > Scalar(0))) {
      out = start_;
    } else if (s >= Scalar(1)) {
      out = end_;
    } else {
      Scalar q[4];
      slerp_.from_trig(s, c[0], sn[0], q);
      detail::write_pose(q, Vector3<Scalar>((Scalar(1) - s) * p0_ + s * p1_), out);
    }
  }

  /// Writes the poses at s[j], j < m ≤ detail::kSampleBlock, into out[j], with c/sn[a][j] the cos/sin of
  /// angle a (the fixed-period samplers' path; the per-sample work vectorises).
  void write_pose_block(const Scalar* s, const Scalar* const* c, const Scalar* const* sn, std::size_t m,
                        Pose<Scalar>* out) const noexcept {
    constexpr std::size_t B = detail::kSampleBlock;
    Scalar qx[B], qy[B], qz[B], qw[B], px[B], py[B], pz[B];
    slerp_.from_trig_block(s, c[0], sn[0], m, qx, qy, qz, qw);
    for (std::size_t j = 0; j < m; ++j) {
      const Scalar a = Scalar(1) - s[j], b = s[j];
      px[j] = a * p0_.x() + b * p1_.x();
      py[j] = a * p0_.y() + b * p1_.y();
      pz[j] = a * p0_.z() + b * p1_.z();
    }
    detail::finish_pose_block(qx, qy, qz, qw, px, py, pz, s, m, start_, end_, out);
  }

  void sample_from_trig(const ScalingSample<Scalar>& st, const Scalar* c, const Scalar* sn,
                        CartesianSample<Scalar>& out) const noexcept {
    write_pose(st.s, c, sn, out.pose);
    out.twist.linear() = delta_ * st.s_dot;
    out.twist.angular() = slerp_.rotation_vector() * st.s_dot;
    out.acceleration.linear() = delta_ * st.s_ddot;
    out.acceleration.angular() = slerp_.rotation_vector() * st.s_ddot;
  }
  ///@}

 private:
  Pose<Scalar> start_, end_;
  Vector3<Scalar> p0_, p1_, delta_;
  Scalar length_ = Scalar(0);
  SlerpInterpolator<Scalar> slerp_;
};

STACKPICK_SCALAR_ALIASES(LinearSegment);

}  // namespace stackpick
