/**
 * @file
 * @brief Exact distances between capsules and oriented boxes: capsule–capsule in closed
 * form (closest points of two segments), capsule–box and box–box by GJK on the
 * Minkowski difference (Gilbert, Johnson, Keerthi 1988), which for these polytope cores
 * terminates on the exact closest feature pair.
 *
 * A distance is the separation of the two solids (m). A value ≤ 0 means the solids touch
 * or overlap; it is then a bound, not a penetration depth (capsule cores apart: core
 * distance − radii; cores or boxes overlapping: −(sum of the capsule radii), or 0 for two
 * boxes). Closest points are reported on the solids' surfaces when they are apart.
 *
 * All functions are noexcept and allocation free; they expect finite input (a NaN gives
 * an unspecified, non-throwing result). FCL (the MoveIt default checker) is the peer these
 * are tested and benchmarked against: tests/collision, benchmarks/collision_bench.cpp.
 */
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <type_traits>
#include <utility>

#include "stackpick/collision/shapes.hpp"
#include "stackpick/core/scalar.hpp"

namespace stackpick {

/// @brief The result of a distance query between two solids A and B.
template <typename Scalar_>
struct DistanceResult {
  using Scalar = Scalar_;
  /// m: the separation when > 0; ≤ 0 when the solids touch or overlap (a bound, not a depth)
  Scalar distance = Scalar(0);
  Vector3<Scalar> point_a = Vector3<Scalar>::Zero();  ///< m, W: closest point on A
  Vector3<Scalar> point_b = Vector3<Scalar>::Zero();  ///< m, W: closest point on B
  /// True when the solids touch or overlap.
  bool colliding() const noexcept { return distance <= Scalar(0); }
};

using DistanceResultd = DistanceResult<double>;  ///< double precision
using DistanceResultf = DistanceResult<float>;   ///< single precision

namespace detail::gjk {

/// Separations below this (m) count as touching: 1 nm in double, 10 µm in float.
template <typename Scalar>
constexpr Scalar touch_tolerance() {
  return std::is_same<Scalar, float>::value ? Scalar(1e-5) : Scalar(1e-9);
}

template <typename Scalar>
struct Vertex {
  Vector3<Scalar> w, a, b;  // w = a − b, a on A, b on B
};

template <typename Scalar>
struct Simplex {
  std::array<Vertex<Scalar>, 4> v;
  std::array<Scalar, 4> lambda{};  // barycentric weights of the closest point
  int n = 0;
};

// Closest point of segment v[i]v[j] to the origin; reduces s to the supporting vertices.
template <typename Scalar>
Vector3<Scalar> closest_segment(Simplex<Scalar>& s, int i, int j) noexcept {
  const Vertex<Scalar> A = s.v[static_cast<std::size_t>(i)], B = s.v[static_cast<std::size_t>(j)];
  const Vector3<Scalar> ab = B.w - A.w;
  const Scalar den = ab.squaredNorm();
  const Scalar t = den > Scalar(0) ? -A.w.dot(ab) / den : Scalar(0);
  if (t <= Scalar(0)) {
    s.v[0] = A;
    s.lambda[0] = Scalar(1);
    s.n = 1;
    return A.w;
  }
  if (t >= Scalar(1)) {
    s.v[0] = B;
    s.lambda[0] = Scalar(1);
    s.n = 1;
    return B.w;
  }
  s.v[0] = A;
  s.v[1] = B;
  s.lambda[0] = Scalar(1) - t;
  s.lambda[1] = t;
  s.n = 2;
  return A.w + t * ab;
}

// Closest point of triangle v[i]v[j]v[k] to the origin (Ericson, Real-Time Collision
// Detection 5.1.5, with p = 0); reduces s to the supporting vertices.
template <typename Scalar>
Vector3<Scalar> closest_triangle(Simplex<Scalar>& s, int i, int j, int k) noexcept {
  const Vertex<Scalar> A = s.v[static_cast<std::size_t>(i)], B = s.v[static_cast<std::size_t>(j)],
                       C = s.v[static_cast<std::size_t>(k)];
  const Vector3<Scalar> ab = B.w - A.w, ac = C.w - A.w;
  const Scalar d1 = -ab.dot(A.w), d2 = -ac.dot(A.w);
  if (d1 <= Scalar(0) && d2 <= Scalar(0)) {
    s.v[0] = A, s.lambda[0] = Scalar(1), s.n = 1;
    return A.w;
  }
  const Scalar d3 = -ab.dot(B.w), d4 = -ac.dot(B.w);
  if (d3 >= Scalar(0) && d4 <= d3) {
    s.v[0] = B, s.lambda[0] = Scalar(1), s.n = 1;
    return B.w;
  }
  const Scalar vc = d1 * d4 - d3 * d2;
  if (vc <= Scalar(0) && d1 >= Scalar(0) && d3 <= Scalar(0)) {
    const Scalar t = d1 / (d1 - d3);
    s.v[0] = A, s.v[1] = B, s.lambda[0] = Scalar(1) - t, s.lambda[1] = t, s.n = 2;
    return A.w + t * ab;
  }
  const Scalar d5 = -ab.dot(C.w), d6 = -ac.dot(C.w);
  if (d6 >= Scalar(0) && d5 <= d6) {
    s.v[0] = C, s.lambda[0] = Scalar(1), s.n = 1;
    return C.w;
  }
  const Scalar vb = d5 * d2 - d1 * d6;
  if (vb <= Scalar(0) && d2 >= Scalar(0) && d6 <= Scalar(0)) {
    const Scalar t = d2 / (d2 - d6);
    s.v[0] = A, s.v[1] = C, s.lambda[0] = Scalar(1) - t, s.lambda[1] = t, s.n = 2;
    return A.w + t * ac;
  }
  const Scalar va = d3 * d6 - d5 * d4;
  if (va <= Scalar(0) && (d4 - d3) >= Scalar(0) && (d5 - d6) >= Scalar(0)) {
    const Scalar t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    s.v[0] = B, s.v[1] = C, s.lambda[0] = Scalar(1) - t, s.lambda[1] = t, s.n = 2;
    return B.w + t * (C.w - B.w);
  }
  const Scalar sum = va + vb + vc;
  if (!(sum > Scalar(0))) {
    // Degenerate (collinear) triangle: the best of its edges.
    Simplex<Scalar> s1 = s, s2 = s, s3 = s;
    Vector3<Scalar> p1 = closest_segment(s1, i, j), p2 = closest_segment(s2, j, k),
                    p3 = closest_segment(s3, i, k);
    const Scalar n1 = p1.squaredNorm(), n2 = p2.squaredNorm(), n3 = p3.squaredNorm();
    if (n1 <= n2 && n1 <= n3) {
      s = s1;
      return p1;
    }
    if (n2 <= n3) {
      s = s2;
      return p2;
    }
    s = s3;
    return p3;
  }
  const Scalar v = vb / sum, w = vc / sum;
  s.v[0] = A, s.v[1] = B, s.v[2] = C;
  s.lambda[0] = Scalar(1) - v - w, s.lambda[1] = v, s.lambda[2] = w;
  s.n = 3;
  return A.w + v * ab + w * ac;
}

// Closest point of the simplex to the origin. Returns false when the origin is inside a
// tetrahedron (the sets overlap).
template <typename Scalar>
bool closest_point(Simplex<Scalar>& s, Vector3<Scalar>& v) noexcept {
  switch (s.n) {
    case 1:
      s.lambda[0] = Scalar(1);
      v = s.v[0].w;
      return true;
    case 2: v = closest_segment(s, 0, 1); return true;
    case 3: v = closest_triangle(s, 0, 1, 2); return true;
    default: break;
  }
  // Tetrahedron: the origin is outside each face whose plane separates it from the
  // opposite vertex (a degenerate, flat tetrahedron makes every face a candidate).
  static constexpr int faces[4][4] = {{0, 1, 2, 3}, {0, 2, 3, 1}, {0, 3, 1, 2}, {1, 3, 2, 0}};
  bool any = false;
  Scalar best = std::numeric_limits<Scalar>::infinity();
  Simplex<Scalar> best_s;
  Vector3<Scalar> best_v = Vector3<Scalar>::Zero();
  for (const auto& f : faces) {
    const Vector3<Scalar>& a = s.v[static_cast<std::size_t>(f[0])].w;
    const Vector3<Scalar> n =
        (s.v[static_cast<std::size_t>(f[1])].w - a).cross(s.v[static_cast<std::size_t>(f[2])].w - a);
    const Scalar side_origin = -a.dot(n);
    const Scalar side_opposite = (s.v[static_cast<std::size_t>(f[3])].w - a).dot(n);
    const Scalar scale = n.norm() * (s.v[static_cast<std::size_t>(f[3])].w - a).norm();
    const bool flat = std::abs(side_opposite) <= std::numeric_limits<Scalar>::epsilon() * Scalar(16) * scale;
    if (!(flat || side_origin * side_opposite < Scalar(0))) continue;
    any = true;
    Simplex<Scalar> t = s;
    const Vector3<Scalar> p = closest_triangle(t, f[0], f[1], f[2]);
    const Scalar d = p.squaredNorm();
    if (d < best) {
      best = d;
      best_s = t;
      best_v = p;
    }
  }
  if (!any) return false;
  s = best_s;
  v = best_v;
  return true;
}

/// Support of a box, a segment, or a point (a segment with p0 = p1).
template <typename Scalar>
struct SegmentShape {
  Vector3<Scalar> p0, p1;
  Vector3<Scalar> support(const Vector3<Scalar>& d) const noexcept {
    return d.dot(p1 - p0) >= Scalar(0) ? p1 : p0;
  }
  Vector3<Scalar> center() const noexcept { return (p0 + p1) / Scalar(2); }
};

template <typename Scalar>
struct BoxShape {
  const Obb<Scalar>* box;
  Vector3<Scalar> support(const Vector3<Scalar>& d) const noexcept { return box->support(d); }
  Vector3<Scalar> center() const noexcept { return box->center; }
};

/// GJK distance between two convex sets given by support maps. Returns the distance
/// (0 when overlapping or touching) and the closest points on each.
template <typename Scalar, typename ShapeA, typename ShapeB>
Scalar distance(const ShapeA& A, const ShapeB& B, Vector3<Scalar>& pa, Vector3<Scalar>& pb) noexcept {
  const Scalar eps = std::numeric_limits<Scalar>::epsilon() * Scalar(128);
  const Scalar touch2 = square(touch_tolerance<Scalar>());
  Simplex<Scalar> s;
  Vector3<Scalar> d = A.center() - B.center();
  if (d.squaredNorm() <= Scalar(0)) d = Vector3<Scalar>::UnitX();
  s.v[0].a = A.support(-d);
  s.v[0].b = B.support(d);
  s.v[0].w = s.v[0].a - s.v[0].b;
  s.lambda[0] = Scalar(1);
  s.n = 1;
  Vector3<Scalar> v = s.v[0].w;
  bool overlap = false;
  for (int iter = 0; iter < 128; ++iter) {
    const Scalar vv = v.squaredNorm();
    if (vv <= touch2) {
      overlap = true;
      break;
    }
    Vertex<Scalar> nv;
    nv.a = A.support(-v);
    nv.b = B.support(v);
    nv.w = nv.a - nv.b;
    if (vv - v.dot(nv.w) <= eps * vv) break;  // no support point closer: converged
    bool repeated = false;
    for (int i = 0; i < s.n; ++i)
      if ((s.v[static_cast<std::size_t>(i)].w - nv.w).squaredNorm() <= eps * eps * vv) repeated = true;
    if (repeated) break;
    const Simplex<Scalar> previous = s;
    s.v[static_cast<std::size_t>(s.n)] = nv;
    ++s.n;
    Vector3<Scalar> nvv;
    if (!closest_point(s, nvv)) {
      overlap = true;
      break;
    }
    if (nvv.squaredNorm() >= vv) {  // rounding: no progress, keep the previous simplex
      s = previous;
      break;
    }
    v = nvv;
  }
  pa.setZero();
  pb.setZero();
  for (int i = 0; i < s.n; ++i) {
    pa += s.lambda[static_cast<std::size_t>(i)] * s.v[static_cast<std::size_t>(i)].a;
    pb += s.lambda[static_cast<std::size_t>(i)] * s.v[static_cast<std::size_t>(i)].b;
  }
  return overlap ? Scalar(0) : v.norm();
}

/// Closest points of segments [p1, q1] and [p2, q2] (Ericson 5.1.9): parameters s, t.
template <typename Scalar>
Scalar segment_segment(const Vector3<Scalar>& p1, const Vector3<Scalar>& q1, const Vector3<Scalar>& p2,
                       const Vector3<Scalar>& q2, Vector3<Scalar>& c1, Vector3<Scalar>& c2) noexcept {
  const Vector3<Scalar> d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const Scalar a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  const Scalar tiny = std::numeric_limits<Scalar>::min() * Scalar(1e6);
  Scalar s = Scalar(0), t = Scalar(0);
  auto clamp01 = [](Scalar x) { return x < Scalar(0) ? Scalar(0) : (x > Scalar(1) ? Scalar(1) : x); };
  if (a <= tiny && e <= tiny) {
    s = t = Scalar(0);
  } else if (a <= tiny) {
    t = clamp01(f / e);
  } else {
    const Scalar c = d1.dot(r);
    if (e <= tiny) {
      s = clamp01(-c / a);
    } else {
      const Scalar b = d1.dot(d2);
      const Scalar denom = a * e - b * b;
      s = denom > std::numeric_limits<Scalar>::epsilon() * a * e ? clamp01((b * f - c * e) / denom)
                                                                 : Scalar(0);
      t = (b * s + f) / e;
      if (t < Scalar(0)) {
        t = Scalar(0);
        s = clamp01(-c / a);
      } else if (t > Scalar(1)) {
        t = Scalar(1);
        s = clamp01((b - c) / a);
      }
    }
  }
  c1 = p1 + d1 * s;
  c2 = p2 + d2 * t;
  return (c1 - c2).norm();
}

// Moves closest core points out to the solids' surfaces (radius ra on A, rb on B).
template <typename Scalar>
DistanceResult<Scalar> inflate(Scalar core, const Vector3<Scalar>& ca, const Vector3<Scalar>& cb, Scalar ra,
                               Scalar rb) noexcept {
  DistanceResult<Scalar> r;
  r.distance = core - ra - rb;
  r.point_a = ca;
  r.point_b = cb;
  if (core > Scalar(0) && r.distance > Scalar(0)) {
    const Vector3<Scalar> u = (cb - ca) / core;
    r.point_a = ca + ra * u;
    r.point_b = cb - rb * u;
  }
  return r;
}

}  // namespace detail::gjk

/// @brief Distance between two capsules (closed form: closest points of the core segments).
template <typename Scalar>
DistanceResult<Scalar> distance(const Capsule<Scalar>& a, const Capsule<Scalar>& b) noexcept {
  Vector3<Scalar> ca, cb;
  const Scalar core = detail::gjk::segment_segment(a.p0, a.p1, b.p0, b.p1, ca, cb);
  return detail::gjk::inflate(core, ca, cb, a.radius, b.radius);
}

/// @brief Distance between a capsule and an oriented box (GJK on the core segment and the box).
template <typename Scalar>
DistanceResult<Scalar> distance(const Capsule<Scalar>& a, const Obb<Scalar>& b) noexcept {
  Vector3<Scalar> ca, cb;
  const Scalar core = detail::gjk::distance<Scalar>(detail::gjk::SegmentShape<Scalar>{a.p0, a.p1},
                                                    detail::gjk::BoxShape<Scalar>{&b}, ca, cb);
  return detail::gjk::inflate(core, ca, cb, a.radius, Scalar(0));
}

/// @brief Distance between an oriented box and a capsule (see the capsule–box overload).
template <typename Scalar>
DistanceResult<Scalar> distance(const Obb<Scalar>& a, const Capsule<Scalar>& b) noexcept {
  DistanceResult<Scalar> r = distance(b, a);
  std::swap(r.point_a, r.point_b);
  return r;
}

/// @brief Distance between two oriented boxes (GJK).
template <typename Scalar>
DistanceResult<Scalar> distance(const Obb<Scalar>& a, const Obb<Scalar>& b) noexcept {
  Vector3<Scalar> ca, cb;
  const Scalar core = detail::gjk::distance<Scalar>(detail::gjk::BoxShape<Scalar>{&a},
                                                    detail::gjk::BoxShape<Scalar>{&b}, ca, cb);
  return detail::gjk::inflate(core, ca, cb, Scalar(0), Scalar(0));
}

/**
 * @brief Signed distance of two axis-aligned boxes given by corners (m): the separation
 * when apart, minus the smallest overlap along an axis when they overlap (the depth of the
 * shallowest axis-aligned push that separates them). Closed form.
 * @param[in] lo_a lower corner of A
 * @param[in] hi_a upper corner of A
 * @param[in] lo_b lower corner of B
 * @param[in] hi_b upper corner of B
 */
template <typename Scalar>
Scalar signed_distance_aabb(const Vector3<Scalar>& lo_a, const Vector3<Scalar>& hi_a,
                            const Vector3<Scalar>& lo_b, const Vector3<Scalar>& hi_b) noexcept {
  Vector3<Scalar> gap;
  for (int i = 0; i < 3; ++i) gap(i) = std::max(lo_b(i) - hi_a(i), lo_a(i) - hi_b(i));
  if (gap.maxCoeff() > Scalar(0)) return gap.cwiseMax(Scalar(0)).norm();
  return gap.maxCoeff();
}

}  // namespace stackpick
