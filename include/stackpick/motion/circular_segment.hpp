/**
 * @file
 * @brief A circular-arc Cartesian segment in any plane, with slerp orientation
 * (thesis ch. 5, corrected), built from a centre or from an interim point like Pilz CIRC.
 */
#pragma once

#include <cmath>
#include <cstddef>
#include <string>
#include <type_traits>

#include "stackpick/core/scalar.hpp"
#include "stackpick/core/error.hpp"
#include "stackpick/geometry/pose.hpp"
#include "stackpick/motion/cartesian_sample.hpp"
#include "stackpick/motion/slerp.hpp"
#include "stackpick/motion/time_scaling.hpp"

namespace stackpick {

namespace detail {

/// Default |‖end − centre‖ − ‖start − centre‖| accepted in centre mode (m).
template <typename Scalar>
constexpr Scalar default_radius_tolerance() {
  return std::is_same<Scalar, float>::value ? Scalar(1e-5) : Scalar(1e-6);
}
/// sin of the angle below which three points count as collinear (no plane).
template <typename Scalar>
constexpr Scalar collinear_tolerance() {
  return std::is_same<Scalar, float>::value ? Scalar(1e-4) : Scalar(1e-9);
}
/// Largest |cos| between a given normal and the radius vectors.
template <typename Scalar>
constexpr Scalar normal_tolerance() {
  return std::is_same<Scalar, float>::value ? Scalar(1e-3) : Scalar(1e-6);
}

}  // namespace detail

/**
 * @brief The TCP moves on a circular arc about a centre, in the plane with normal n,
 * counter-clockwise about n by the arc angle α ∈ (0, 2π); the orientation follows the
 * slerp from start to end orientation with the same parameter s.
 *
 * Position: P(s) = C + cos(αs) u + sin(αs) (n × u), with u = P_start − C. This is the
 * rotation of u about n by αs (Rodrigues with u ⟂ n). Thesis ch. 5 writes
 * P(t) = P_center + r · R_z(θ_t) (P_start − P_center): the factor r is a typo (the
 * rotated vector already has length r; with it the arc has radius r², off the circle
 * unless r = 1), and R_z limits it to horizontal arcs turning counter-clockwise about +z.
 * For such arcs our P(s) equals the thesis's formula without the r (tested).
 *
 * Construction (the two ways Pilz CIRC accepts, plus an explicit plane):
 * - from_centre(start, end, centre): the short arc (α < π) in the plane of the three
 *   points; a half circle (start, centre, end collinear) has no unique plane and is
 *   refused unless the normal is given;
 * - from_centre(start, end, centre, normal): counter-clockwise about the given normal,
 *   any α ∈ (0, 2π) including ≥ 180°;
 * - from_interim(start, interim, end): the circle through three points, travelled from
 *   start through interim to end; any α ∈ (0, 2π).
 * At s ≤ 0 and s ≥ 1 the start and end poses are returned bit for bit.
 */
template <typename Scalar_>
class CircularSegment {
 public:
  using Scalar = Scalar_;
  /// Number of angles whose cos/sin a sample needs: the slerp's and the arc's.
  static constexpr int angle_count = 2;

  /**
   * @brief The short arc (< 180°) about @p centre from start to end.
   * @param[in] start,end        base_T_tcp at the ends; their positions must be at the same
   *                             distance from the centre
   * @param[in] centre           circle centre (m, base frame)
   * @param[in] radius_tolerance largest accepted radius mismatch (m); default 1e-6 (double)
   * @throws InvalidArgument "start"/"end" (not rigid), "centre" (coincides with start),
   *         "end" (radius mismatch, or on the start), "normal" (a half circle: the plane is
   *         ambiguous; use the overload with a normal).
   */
  template <typename Dc>
  static CircularSegment from_centre(const Pose<Scalar>& start, const Pose<Scalar>& end,
                                     const Eigen::MatrixBase<Dc>& centre,
                                     Scalar radius_tolerance = detail::default_radius_tolerance<Scalar>()) {
    const Vector3<Scalar> c = centre;
    const Vector3<Scalar> u = check_centre(start, end, c, radius_tolerance);
    const Vector3<Scalar> v = end.translation() - c;
    const Vector3<Scalar> uxv = u.cross(v);
    const Scalar r2 = u.norm() * v.norm();
    if (uxv.norm() <= detail::collinear_tolerance<Scalar>() * r2) {
      STACKPICK_CHECK(u.dot(v) < Scalar(0), "end",
                      "coincides with the start on the circle: a zero-length arc");
      STACKPICK_CHECK(false, "normal",
                      "start, centre and end are collinear (a half circle): the arc's plane is ambiguous; "
                      "give the plane normal");
    }
    const Vector3<Scalar> n = uxv.normalized();
    return CircularSegment(start, end, c, u, n, std::atan2(uxv.norm(), u.dot(v)));
  }

  /**
   * @brief The arc about @p centre turning counter-clockwise about @p normal (any angle
   * in (0, 2π), so half circles and arcs of more than 180° are possible).
   * @param[in] start  start pose (base frame); its position lies on the circle
   * @param[in] end    end pose; its position at the same radius from @p centre
   * @param[in] centre circle centre (m, base frame)
   * @param[in] normal plane normal (any length > 0); must be perpendicular to start − centre
   *                   and end − centre within 1e-6 (double) / 1e-3 (float) in cosine
   * @param[in] radius_tolerance largest accepted difference of the start and end radii (m)
   * @throws InvalidArgument as the other overload, and "normal" when it is zero,
   *         non-finite or not perpendicular to the arc plane.
   */
  template <typename Dc, typename Dn>
  static CircularSegment from_centre(const Pose<Scalar>& start, const Pose<Scalar>& end,
                                     const Eigen::MatrixBase<Dc>& centre, const Eigen::MatrixBase<Dn>& normal,
                                     Scalar radius_tolerance = detail::default_radius_tolerance<Scalar>()) {
    const Vector3<Scalar> c = centre;
    const Vector3<Scalar> u = check_centre(start, end, c, radius_tolerance);
    const Vector3<Scalar> v = end.translation() - c;
    STACKPICK_CHECK(detail::all_finite(normal), "normal", "has non-finite entries");
    Vector3<Scalar> n = normal;
    STACKPICK_CHECK(n.norm() > Scalar(0), "normal", "is the zero vector");
    n.normalize();
    const Scalar tol = detail::normal_tolerance<Scalar>();
    STACKPICK_CHECK(std::abs(n.dot(u)) <= tol * u.norm() && std::abs(n.dot(v)) <= tol * v.norm(), "normal",
                    "is not perpendicular to the plane of start, centre and end");
    n = (n - n.dot(u) / u.squaredNorm() * u).normalized();  // exactly ⟂ u: the arc stays a circle
    return CircularSegment(start, end, c, u, n, ccw_angle(u, v, n));
  }

  /**
   * @brief The circle through start, @p interim and end, from start via interim to end
   * (Pilz CIRC's "interim" mode); any arc angle in (0, 2π).
   * @param[in] start   start pose (base frame)
   * @param[in] interim a point on the arc (m, base frame); only its position is used
   * @param[in] end     end pose; orientation is slerped from start's to end's
   * @throws InvalidArgument "start"/"end" (not rigid), "interim" (coincides with start or
   *         end, or the three points are collinear: no circle), "end" (coincides with start).
   */
  template <typename Di>
  static CircularSegment from_interim(const Pose<Scalar>& start, const Eigen::MatrixBase<Di>& interim,
                                      const Pose<Scalar>& end) {
    validate_pose(start, "start");
    validate_pose(end, "end");
    STACKPICK_CHECK(detail::all_finite(interim), "interim", "has non-finite entries");
    const Vector3<Scalar> ps = start.translation();
    const Vector3<Scalar> b = Vector3<Scalar>(interim) - ps;
    const Vector3<Scalar> e = end.translation() - ps;
    STACKPICK_CHECK(b.norm() > Scalar(0), "interim", "coincides with the start");
    STACKPICK_CHECK(e.norm() > Scalar(0), "end", "coincides with the start");
    const Vector3<Scalar> bxe = b.cross(e);
    STACKPICK_CHECK(
        bxe.norm() > detail::collinear_tolerance<Scalar>() * b.norm() * e.norm(), "interim",
        "start, interim and end are collinear (or interim coincides with end): no circle through them");
    // Circumcentre of the triangle (start, interim, end), relative to start.
    const Vector3<Scalar> rel =
        (e.squaredNorm() * bxe.cross(b) + b.squaredNorm() * e.cross(bxe)) / (Scalar(2) * bxe.squaredNorm());
    const Vector3<Scalar> c = ps + rel;
    const Vector3<Scalar> u = ps - c;
    const Vector3<Scalar> n = bxe.normalized();  // start → interim → end turns counter-clockwise about it
    return CircularSegment(start, end, c, u, n, ccw_angle(u, Vector3<Scalar>(end.translation() - c), n));
  }

  const Pose<Scalar>& start() const noexcept { return start_; }
  const Pose<Scalar>& end() const noexcept { return end_; }
  /// Circle centre (m, base frame).
  const Vector3<Scalar>& centre() const noexcept { return c_; }
  /// Unit plane normal; the arc turns counter-clockwise about it.
  const Vector3<Scalar>& normal() const noexcept { return n_; }
  /// Radius ‖P_start − C‖ (m).
  Scalar radius() const noexcept { return r_; }
  /// Arc angle α (rad, in (0, 2π)).
  Scalar arc_angle() const noexcept { return alpha_; }
  /// Arc length r α travelled by the TCP (m).
  Scalar translation_length() const noexcept { return r_ * alpha_; }
  /// Rotation angle from start to end orientation (rad, in [0, π]).
  Scalar rotation_angle() const noexcept { return slerp_.angle(); }
  const SlerpInterpolator<Scalar>& orientation() const noexcept { return slerp_; }

  /// base_T_tcp at path parameter @p s (clamped to [0, 1]). Two sin/cos pairs.
  Pose<Scalar> pose(Scalar s) const noexcept {
    if (!(s > Scalar(0))) return start_;
    if (s >= Scalar(1)) return end_;
    Scalar c[2], sn[2];
    trig(s, c, sn);
    return pose_from_trig(s, c, sn);
  }

  /// Pose, twist and acceleration for the path state @p st (time left 0). The linear
  /// acceleration includes the centripetal term −α² ṡ² (P − C).
  CartesianSample<Scalar> sample(const ScalingSample<Scalar>& st) const noexcept {
    Scalar c[2], sn[2];
    trig(st.s, c, sn);
    CartesianSample<Scalar> out;
    sample_from_trig(st, c, sn, out);
    return out;
  }

  /// @name Hooks for the fixed-period samplers (TimedSegment)
  ///@{
  void angle_rates(Scalar* rate) const noexcept {
    rate[0] = slerp_.half_angle();
    rate[1] = alpha_;
  }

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
      detail::write_pose(q, Vector3<Scalar>(c_ + c[1] * u_ + sn[1] * w_), out);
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
      const Scalar a = c[1][j], b = sn[1][j];
      px[j] = c_.x() + a * u_.x() + b * w_.x();
      py[j] = c_.y() + a * u_.y() + b * w_.y();
      pz[j] = c_.z() + a * u_.z() + b * w_.z();
    }
    detail::finish_pose_block(qx, qy, qz, qw, px, py, pz, s, m, start_, end_, out);
  }

  void sample_from_trig(const ScalingSample<Scalar>& st, const Scalar* c, const Scalar* sn,
                        CartesianSample<Scalar>& out) const noexcept {
    write_pose(st.s, c, sn, out.pose);
    const Vector3<Scalar> radial = c[1] * u_ + sn[1] * w_;   // P − C
    const Vector3<Scalar> tangent = c[1] * w_ - sn[1] * u_;  // d(P − C)/dφ = n × (P − C)
    out.twist.linear() = (alpha_ * st.s_dot) * tangent;
    out.twist.angular() = slerp_.rotation_vector() * st.s_dot;
    out.acceleration.linear() =
        (alpha_ * st.s_ddot) * tangent - (alpha_ * alpha_ * st.s_dot * st.s_dot) * radial;
    out.acceleration.angular() = slerp_.rotation_vector() * st.s_ddot;
  }
  ///@}

 private:
  CircularSegment(const Pose<Scalar>& start, const Pose<Scalar>& end, const Vector3<Scalar>& c,
                  const Vector3<Scalar>& u, const Vector3<Scalar>& n, Scalar alpha)
      : start_(start), end_(end), c_(c), u_(u), n_(n), w_(n.cross(u)), r_(u.norm()), alpha_(alpha) {
    slerp_ = SlerpInterpolator<Scalar>(Quaternion<Scalar>(start.linear()).normalized(),
                                       Quaternion<Scalar>(end.linear()).normalized());
  }

  /// Validates the poses and the centre; returns u = P_start − C.
  static Vector3<Scalar> check_centre(const Pose<Scalar>& start, const Pose<Scalar>& end,
                                      const Vector3<Scalar>& c, Scalar radius_tolerance) {
    validate_pose(start, "start");
    validate_pose(end, "end");
    STACKPICK_CHECK(detail::all_finite(c), "centre", "has non-finite entries");
    STACKPICK_CHECK(std::isfinite(radius_tolerance) && radius_tolerance >= Scalar(0), "radius_tolerance",
                    "must be finite and >= 0");
    const Vector3<Scalar> u = start.translation() - c;
    const Scalar rs = u.norm(), re = (end.translation() - c).norm();
    STACKPICK_CHECK(rs > Scalar(0), "centre", "coincides with the start position (zero radius)");
    STACKPICK_CHECK(std::abs(rs - re) <= radius_tolerance, "end",
                    "is not on the circle: |end - centre| = " + std::to_string(re) +
                        " m but |start - centre| = " + std::to_string(rs) + " m");
    return u;
  }

  /// Angle from u to v counter-clockwise about n, in (0, 2π); refuses end == start.
  static Scalar ccw_angle(const Vector3<Scalar>& u, const Vector3<Scalar>& v, const Vector3<Scalar>& n) {
    const Vector3<Scalar> uxv = u.cross(v);
    STACKPICK_CHECK(
        !(uxv.norm() <= detail::collinear_tolerance<Scalar>() * u.norm() * v.norm() && u.dot(v) > Scalar(0)),
        "end", "coincides with the start on the circle: a zero or full-turn arc is ambiguous");
    Scalar a = std::atan2(n.dot(uxv), u.dot(v));
    if (a <= Scalar(0)) a += Scalar(2) * pi<Scalar>;
    return a;
  }

  void trig(Scalar s, Scalar* c, Scalar* sn) const noexcept {
    const Scalar a0 = s * slerp_.half_angle(), a1 = s * alpha_;
    c[0] = std::cos(a0);
    sn[0] = std::sin(a0);
    c[1] = std::cos(a1);
    sn[1] = std::sin(a1);
  }

  Pose<Scalar> start_, end_;
  Vector3<Scalar> c_, u_, n_, w_;
  Scalar r_, alpha_;
  SlerpInterpolator<Scalar> slerp_;
};

STACKPICK_SCALAR_ALIASES(CircularSegment);

}  // namespace stackpick
