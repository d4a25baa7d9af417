/**
 * @file
 * @brief The two collision primitives of stackpick::collision: capsules (the arm's links)
 * and oriented boxes (gripper jaws, held stack, every object of the cell), in the world
 * frame W.
 *
 * A capsule is the set of points within @c radius of the segment [p0, p1] (a sphere when
 * p0 = p1). An oriented box (OBB) is centre + R·u with |u_i| ≤ half_extents_i: R's columns
 * are the box's axes in W. Units: metres.
 */
#pragma once

#include <cmath>

#include "stackpick/core/error.hpp"
#include "stackpick/core/scalar.hpp"
#include "stackpick/geometry/types.hpp"

namespace stackpick {

/// @brief A capsule in W: all points within @c radius (m) of the segment [p0, p1] (m).
template <typename Scalar_>
struct Capsule {
  using Scalar = Scalar_;
  Vector3<Scalar> p0 = Vector3<Scalar>::Zero();  ///< m, W: one end of the core segment
  Vector3<Scalar> p1 = Vector3<Scalar>::Zero();  ///< m, W: the other end
  Scalar radius = Scalar(0);                     ///< m, ≥ 0

  /// The support point of the core segment in direction @p d (p0 or p1).
  Vector3<Scalar> core_support(const Vector3<Scalar>& d) const noexcept {
    return d.dot(p1 - p0) >= Scalar(0) ? p1 : p0;
  }
};

/// @brief An oriented box in W: centre + rotation·u, |u_i| ≤ half_extents_i.
template <typename Scalar_>
struct Obb {
  using Scalar = Scalar_;
  Vector3<Scalar> center = Vector3<Scalar>::Zero();        ///< m, W
  Matrix3<Scalar> rotation = Matrix3<Scalar>::Identity();  ///< world_R_box: columns are the box axes in W
  Vector3<Scalar> half_extents = Vector3<Scalar>::Zero();  ///< m, half the edge lengths, ≥ 0

  /// The support point in direction @p d: the corner farthest along it.
  Vector3<Scalar> support(const Vector3<Scalar>& d) const noexcept {
    const Vector3<Scalar> dl = rotation.transpose() * d;
    Vector3<Scalar> u;
    for (int i = 0; i < 3; ++i) u(i) = dl(i) >= Scalar(0) ? half_extents(i) : -half_extents(i);
    return center + rotation * u;
  }
  /// The box moved rigidly: world_T_new · (this box).
  Obb transformed(const Pose<Scalar>& T) const noexcept {
    Obb b;
    b.center = T * center;
    b.rotation = T.linear() * rotation;
    b.half_extents = half_extents;
    return b;
  }
  /// The box shifted by @p offset (m, W).
  Obb translated(const Vector3<Scalar>& offset) const noexcept {
    Obb b = *this;
    b.center += offset;
    return b;
  }
};

using Capsuled = Capsule<double>;  ///< double precision
using Capsulef = Capsule<float>;   ///< single precision
using Obbd = Obb<double>;          ///< double precision
using Obbf = Obb<float>;           ///< single precision

/**
 * @brief An axis-aligned box from its lower and upper corners.
 * @param[in] lo lower corner (m, W)
 * @param[in] hi upper corner (m, W), hi ≥ lo componentwise
 * @throws InvalidArgument ("box") when a corner is not finite or hi < lo.
 */
template <typename Scalar>
Obb<Scalar> aabb_box(const Vector3<Scalar>& lo, const Vector3<Scalar>& hi) {
  STACKPICK_CHECK(detail::all_finite(lo) && detail::all_finite(hi) && (hi - lo).minCoeff() >= Scalar(0),
                  "box", "corners must be finite with hi >= lo");
  Obb<Scalar> b;
  b.center = (lo + hi) / Scalar(2);
  b.half_extents = (hi - lo) / Scalar(2);
  return b;
}

/**
 * @brief An oriented box from a pose and full edge lengths.
 * @param[in] world_T_box box centre and axes in W
 * @param[in] size        full edge lengths along the box axes (m), each ≥ 0
 * @throws InvalidArgument ("size") for a negative or non-finite edge.
 */
template <typename Scalar>
Obb<Scalar> make_obb(const Pose<Scalar>& world_T_box, const Vector3<Scalar>& size) {
  STACKPICK_CHECK(detail::all_finite(size) && size.minCoeff() >= Scalar(0), "size",
                  "edges must be finite and >= 0");
  Obb<Scalar> b;
  b.center = world_T_box.translation();
  b.rotation = world_T_box.linear();
  b.half_extents = size / Scalar(2);
  return b;
}

}  // namespace stackpick
