// Capsule and box distances against closed-form geometry and against FCL.
#include <cmath>
#include <cstdio>

#include <stackpick/collision/distance.hpp>
#include <stackpick/geometry/so3.hpp>

#include "catch.hpp"
#include "fcl_peer.hpp"
#include "random.hpp"

using namespace stackpick;

namespace {

template <typename S>
Capsule<S> capsule(const Vector3<S>& a, const Vector3<S>& b, S r) {
  Capsule<S> c;
  c.p0 = a;
  c.p1 = b;
  c.radius = r;
  return c;
}

template <typename S>
Obb<S> box(const Vector3<S>& c, const Matrix3<S>& R, const Vector3<S>& half) {
  Obb<S> b;
  b.center = c;
  b.rotation = R;
  b.half_extents = half;
  return b;
}

template <typename S>
Vector3<S> v3(double x, double y, double z) {
  return Vector3<S>(S(x), S(y), S(z));
}

template <typename S>
Matrix3<S> rot(S angle, const Vector3<S>& axis) {
  return Eigen::AngleAxis<S>(angle, axis.normalized()).toRotationMatrix();
}

}  // namespace

TEMPLATE_TEST_CASE("capsule-capsule distances match closed forms", "[collision][distance]", float, double) {
  using S = TestType;
  const double tol = std::is_same<S, float>::value ? 1e-5 : 1e-12;
  // Parallel, side by side: 1 − 0.1 − 0.2.
  auto r = distance(capsule<S>(v3<S>(0, 0, 0), v3<S>(1, 0, 0), S(0.1)),
                    capsule<S>(v3<S>(0, 1, 0), v3<S>(1, 1, 0), S(0.2)));
  CHECK_THAT(double(r.distance), WithinAbs(0.7, tol));
  // Skew, perpendicular, crossing above each other 1 apart.
  r = distance(capsule<S>(v3<S>(-1, 0, 0), v3<S>(1, 0, 0), S(0.05)),
               capsule<S>(v3<S>(0, -1, 1), v3<S>(0, 1, 1), S(0.05)));
  CHECK_THAT(double(r.distance), WithinAbs(0.9, tol));
  CHECK_THAT(double(r.point_a.z()), WithinAbs(0.05, tol));
  CHECK_THAT(double(r.point_b.z()), WithinAbs(0.95, tol));
  // End to end along a line: gap 0.5 between the cores.
  r = distance(capsule<S>(v3<S>(0, 0, 0), v3<S>(1, 0, 0), S(0.1)),
               capsule<S>(v3<S>(1.5, 0, 0), v3<S>(3, 0, 0), S(0.1)));
  CHECK_THAT(double(r.distance), WithinAbs(0.3, tol));
  // Endpoint to interior: (2, 1) to the x axis segment [0, 3].
  r = distance(capsule<S>(v3<S>(0, 0, 0), v3<S>(3, 0, 0), S(0)),
               capsule<S>(v3<S>(2, 1, 0), v3<S>(2, 4, 0), S(0)));
  CHECK_THAT(double(r.distance), WithinAbs(1.0, tol));
  // Spheres (degenerate segments).
  r = distance(capsule<S>(v3<S>(0, 0, 0), v3<S>(0, 0, 0), S(0.5)),
               capsule<S>(v3<S>(3, 4, 0), v3<S>(3, 4, 0), S(0.5)));
  CHECK_THAT(double(r.distance), WithinAbs(4.0, tol));
  // Overlapping: reported ≤ 0.
  r = distance(capsule<S>(v3<S>(0, 0, 0), v3<S>(1, 0, 0), S(0.3)),
               capsule<S>(v3<S>(0.5, 0.4, 0), v3<S>(0.5, 2, 0), S(0.3)));
  CHECK(r.colliding());
  CHECK_THAT(double(r.distance), WithinAbs(-0.2, tol));
}

TEMPLATE_TEST_CASE("capsule-box distances match closed forms", "[collision][distance]", float, double) {
  using S = TestType;
  using V = Vector3<S>;
  const double tol = std::is_same<S, float>::value ? 2e-5 : 1e-10;
  const Obb<S> unit = box<S>(V::Zero(), Matrix3<S>::Identity(), v3<S>(1, 1, 1));
  // Above the top face.
  CHECK_THAT(double(distance(capsule<S>(v3<S>(-3, 0, 2), v3<S>(3, 0.5, 2), S(0.25)), unit).distance),
             WithinAbs(0.75, tol));
  // Vertical segment beside a vertical edge: (2, 2) to the edge (1, 1).
  CHECK_THAT(double(distance(capsule<S>(v3<S>(2, 2, -5), v3<S>(2, 2, 5), S(0.1)), unit).distance),
             WithinAbs(std::sqrt(2.0) - 0.1, tol));
  // Point-like capsule off a corner.
  CHECK_THAT(double(distance(capsule<S>(v3<S>(2, 3, 3), v3<S>(2, 3, 3), S(0)), unit).distance),
             WithinAbs(3.0, tol));
  // Segment piercing the box.
  CHECK(distance(capsule<S>(v3<S>(-2, 0, 0), v3<S>(2, 0.1, 0), S(0.01)), unit).colliding());
  // Segment outside, radius reaching in.
  CHECK(distance(capsule<S>(v3<S>(-2, 0, 1.05), v3<S>(2, 0, 1.05), S(0.1)), unit).colliding());
  // Invariance under a rigid motion of both.
  test::Random rng(11);
  for (int i = 0; i < 50; ++i) {
    const Matrix3<S> R = rng.rotation().template cast<S>();
    const V t = rng.vector(2.0).template cast<S>();
    const Capsule<S> c = capsule<S>(v3<S>(2, 2, -5), v3<S>(2, 2, 5), S(0.1));
    const Obb<S> b = box<S>(t, R, v3<S>(1, 1, 1));
    const Capsule<S> cm = capsule<S>(R * c.p0 + t, R * c.p1 + t, c.radius);
    CHECK_THAT(double(distance(cm, b).distance), WithinAbs(std::sqrt(2.0) - 0.1, 10 * tol));
  }
}

TEMPLATE_TEST_CASE("box-box distances match closed forms", "[collision][distance]", float, double) {
  using S = TestType;
  using V = Vector3<S>;
  const double tol = std::is_same<S, float>::value ? 2e-5 : 1e-10;
  const Obb<S> a = box<S>(V::Zero(), Matrix3<S>::Identity(), v3<S>(1, 1, 1));
  // Face to face.
  CHECK_THAT(
      double(distance(a, box<S>(v3<S>(3, 0.3, -0.2), Matrix3<S>::Identity(), v3<S>(1, 1, 1))).distance),
      WithinAbs(1.0, tol));
  // Corner to face: B's diagonal (1,1,1)/√3 turned onto −x, so its nearest corner is at c − √3.
  const Matrix3<S> Rc =
      Eigen::Quaternion<S>::FromTwoVectors(v3<S>(1, 1, 1).normalized(), v3<S>(-1, 0, 0)).toRotationMatrix();
  CHECK_THAT(double(distance(a, box<S>(v3<S>(4, 0, 0), Rc, v3<S>(1, 1, 1))).distance),
             WithinAbs(3.0 - std::sqrt(3.0), tol));
  // Edge to edge: A turned 45° about z (edge along z at x = √2), B turned 45° about y
  // (edge along y at x = c − √2): the edges cross, c − 2√2 apart.
  const Obb<S> a45 = box<S>(V::Zero(), rot<S>(S(pi<double> / 4), V::UnitZ()), v3<S>(1, 1, 1));
  const Obb<S> b45 = box<S>(v3<S>(4, 0, 0), rot<S>(S(pi<double> / 4), V::UnitY()), v3<S>(1, 1, 1));
  const auto r = distance(a45, b45);
  CHECK_THAT(double(r.distance), WithinAbs(4.0 - 2.0 * std::sqrt(2.0), tol));
  CHECK_THAT(double((r.point_b - r.point_a).norm()), WithinAbs(double(r.distance), tol));
  // Thin plates (the 0.775 mm notch) a hair apart.
  const Obb<S> plate = box<S>(v3<S>(0, 0.0003875, 0), Matrix3<S>::Identity(), v3<S>(0.12, 0.0003875, 0.0525));
  const Obb<S> jaw = box<S>(v3<S>(0, -0.004, 0), Matrix3<S>::Identity(), v3<S>(0.035, 0.002, 0.075));
  CHECK_THAT(double(distance(jaw, plate).distance), WithinAbs(0.002, 10 * tol));
  // Overlap.
  CHECK(distance(a, box<S>(v3<S>(1.5, 0, 0), rot<S>(S(0.3), v3<S>(1, 2, 3)), v3<S>(1, 1, 1))).colliding());
  // Axis-aligned signed distance: apart, and overlapping by 0.1 along x.
  CHECK_THAT(double(signed_distance_aabb<S>(v3<S>(0, 0, 0), v3<S>(1, 1, 1), v3<S>(2, 2, 1), v3<S>(3, 3, 2))),
             WithinAbs(std::sqrt(2.0), tol));
  CHECK_THAT(
      double(signed_distance_aabb<S>(v3<S>(0, 0, 0), v3<S>(1, 1, 1), v3<S>(0.9, 0, 0), v3<S>(3, 3, 2))),
      WithinAbs(-0.1, tol));
}

TEST_CASE("box-box distance agrees with the exact separating-axis bound on random pairs",
          "[collision][distance]") {
  // Property: for every axis u, the projections' gap is a lower bound of the distance, and
  // the reported closest points lie on the boxes (support test) and are `distance` apart.
  test::Random rng(5);
  for (int i = 0; i < 2000; ++i) {
    const Obbd a = box<double>(
        rng.vector(0.5), rng.rotation(),
        Eigen::Vector3d(rng.uniform(0.001, 0.3), rng.uniform(0.001, 0.3), rng.uniform(0.001, 0.3)));
    const Obbd b = box<double>(
        rng.vector(0.5), rng.rotation(),
        Eigen::Vector3d(rng.uniform(0.001, 0.3), rng.uniform(0.001, 0.3), rng.uniform(0.001, 0.3)));
    const DistanceResultd r = distance(a, b);
    if (r.colliding()) continue;
    const Eigen::Vector3d u = (r.point_b - r.point_a).normalized();
    // Along the witness direction the boxes are separated by exactly the distance.
    const double gap = u.dot(b.support(-u)) - u.dot(a.support(u));
    CHECK_THAT(gap, WithinAbs(r.distance, 1e-9));
    CHECK_THAT((r.point_b - r.point_a).norm(), WithinAbs(r.distance, 1e-9));
    // The witness points lie on the boxes, so `distance` is attained: exact, not a bound.
    const Eigen::Vector3d la = a.rotation.transpose() * (r.point_a - a.center);
    const Eigen::Vector3d lb = b.rotation.transpose() * (r.point_b - b.center);
    CHECK((la.cwiseAbs() - a.half_extents).maxCoeff() <= 1e-9);
    CHECK((lb.cwiseAbs() - b.half_extents).maxCoeff() <= 1e-9);
  }
}

TEST_CASE("capsule-box witness points attain the distance on random pairs", "[collision][distance]") {
  test::Random rng(6);
  int separated = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d c = rng.vector(0.4), d = rng.rotation().col(0) * rng.uniform(0.0, 0.4);
    const Capsuled cap = capsule<double>(c - d / 2, c + d / 2, rng.uniform(0.005, 0.1));
    const Obbd b = box<double>(
        rng.vector(0.4), rng.rotation(),
        Eigen::Vector3d(rng.uniform(0.001, 0.25), rng.uniform(0.001, 0.25), rng.uniform(0.001, 0.25)));
    const DistanceResultd r = distance(cap, b);
    if (r.colliding()) continue;
    ++separated;
    const Eigen::Vector3d u = (r.point_b - r.point_a).normalized();
    // Separation along u: the box's lowest support minus the capsule's highest one.
    const double gap = u.dot(b.support(-u)) - (u.dot(cap.core_support(u)) + cap.radius);
    CHECK_THAT(gap, WithinAbs(r.distance, 1e-9));
    const Eigen::Vector3d lb = b.rotation.transpose() * (r.point_b - b.center);
    CHECK((lb.cwiseAbs() - b.half_extents).maxCoeff() <= 1e-9);
    Eigen::Vector3d ca, cb;
    detail::gjk::segment_segment(cap.p0, cap.p1, r.point_a, r.point_a, ca, cb);
    CHECK((ca - cb).norm() <= cap.radius + 1e-9);
  }
  CHECK(separated > 1000);
}

#if defined(STACKPICK_HAVE_FCL)
TEST_CASE("distances and verdicts agree with FCL on seeded random shapes", "[collision][distance][fcl]") {
  test::Random rng(2026);
  auto rand_capsule = [&rng]() {
    const Eigen::Vector3d c = rng.vector(0.4);
    const Eigen::Vector3d d = rng.rotation().col(0) * rng.uniform(0.0, 0.4);
    return capsule<double>(c - d / 2, c + d / 2, rng.uniform(0.005, 0.1));
  };
  auto rand_box = [&rng]() {
    return box<double>(
        rng.vector(0.4), rng.rotation(),
        Eigen::Vector3d(rng.uniform(0.0004, 0.25), rng.uniform(0.0004, 0.25), rng.uniform(0.0004, 0.25)));
  };
  struct Stats {
    int n = 0, verdict_mismatch = 0, separated = 0, within = 0;
    double max_err = 0.0;    // max |FCL − ours|
    double max_below = 0.0;  // max (ours − FCL): FCL reporting less than ours
  } cc, cb, bb;
  auto compare = [](Stats& s, const DistanceResultd& ours, const fcl::CollisionObjectd& fa,
                    const fcl::CollisionObjectd& fb) {
    ++s.n;
    const bool fc = test::fcl_collide(fa, fb);
    if (std::abs(ours.distance) > 1e-6 && fc != ours.colliding()) ++s.verdict_mismatch;
    if (!fc && ours.distance > 1e-6) {
      ++s.separated;
      const double d = test::fcl_distance(fa, fb);
      s.max_err = std::max(s.max_err, std::abs(d - ours.distance));
      s.max_below = std::max(s.max_below, ours.distance - d);
      if (std::abs(d - ours.distance) <= 1e-6) ++s.within;
    }
  };
  const int n = 3000;
  for (int i = 0; i < n; ++i) {
    const Capsuled a = rand_capsule(), b = rand_capsule();
    compare(cc, distance(a, b), test::fcl_object(a), test::fcl_object(b));
    const Capsuled c = rand_capsule();
    const Obbd d = rand_box();
    compare(cb, distance(c, d), test::fcl_object(c), test::fcl_object(d));
    const Obbd e = rand_box(), f = rand_box();
    compare(bb, distance(e, f), test::fcl_object(e), test::fcl_object(f));
  }
  std::printf(
      "FCL agreement (%d pairs each; separated / within 1e-6 m / max |diff| / max FCL below ours / verdict "
      "mismatches): capsule-capsule %d / %d / %.3g / %.3g / %d; capsule-box %d / %d / %.3g / %.3g / %d; "
      "box-box %d / %d / %.3g / %.3g / %d\n",
      n, cc.separated, cc.within, cc.max_err, cc.max_below, cc.verdict_mismatch, cb.separated, cb.within,
      cb.max_err, cb.max_below, cb.verdict_mismatch, bb.separated, bb.within, bb.max_err, bb.max_below,
      bb.verdict_mismatch);
  CHECK(cc.verdict_mismatch == 0);
  CHECK(cb.verdict_mismatch == 0);
  CHECK(bb.verdict_mismatch == 0);
  CHECK(cc.separated > n / 4);
  CHECK(cb.separated > n / 4);
  CHECK(bb.separated > n / 4);
  // FCL's capsule-capsule distance is analytic: agreement to 1e-6 m on every pair.
  CHECK(cc.max_err < 1e-6);
  // Capsule-box and box-box run FCL's libccd GJK, which stops within its 1e-6 tolerance
  // on most pairs and otherwise early, on an upper bound: FCL is then above ours, never
  // below (ours is exact: its witness points lie on the solids, see the test above).
  // libccd on a capsule (a rounded support) stops earlier than on boxes: 91 % within 1e-6 m.
  CHECK(cb.within >= cb.separated * 90 / 100);
  CHECK(bb.within >= bb.separated * 99 / 100);
  CHECK(cb.max_below < 1e-6);
  CHECK(bb.max_below < 1e-6);
}
#endif
