/**
 * @file
 * @brief Robust plane fit of a point set (the stack top, thesis section 4.3 step 1; ours):
 * RANSAC for the inlier set, then iteratively reweighted least squares with Huber weights.
 *
 * The thesis takes the depth of one pixel (the bounding-box centroid) as the height of all
 * notches. Fitting the stack top as a plane uses thousands of depth pixels instead, so the
 * 1–2 mm per-pixel noise averages out, holes and flying pixels at the edges are rejected,
 * and a camera that is not exactly level is handled: the notch point is then the
 * intersection of the notch pixel's viewing ray with that plane (deprojection.hpp).
 *
 * Deterministic (a seeded xorshift generator, no global state), allocation-free, noexcept.
 */
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

#include <Eigen/Eigenvalues>

#include "stackpick/core/scalar.hpp"
#include "stackpick/core/error.hpp"
#include "stackpick/geometry/types.hpp"

namespace stackpick {

/// A plane n·p = offset with unit normal n (metres, in the frame of the fitted points).
template <typename Scalar_ = double>
struct Plane {
  using Scalar = Scalar_;
  Vector3<Scalar> normal = Vector3<Scalar>::UnitZ();  ///< unit normal
  Scalar offset = 0;                                  ///< n·p for points on the plane, metres

  /// Signed distance of @p p from the plane, metres (positive on the normal's side).
  Scalar distance(const Vector3<Scalar>& p) const noexcept { return normal.dot(p) - offset; }
};

STACKPICK_DOUBLE_ALIAS(Plane);

/// Parameters of fit_plane(). Defaults suit a stack top seen from ≈ 1 m by a D455.
template <typename Scalar_ = double>
struct PlaneFitParams {
  using Scalar = Scalar_;
  Scalar inlier_threshold = Scalar(0.006);  ///< RANSAC inlier distance, m (≈ 4.5σ of the depth noise at 1 m)
  int ransac_iterations = 64;               ///< hypotheses; 64 give > 1 − 1e-9 success at 30% outliers
  int irls_iterations = 8;                  ///< reweighting passes after RANSAC
  Scalar huber_delta = Scalar(0.002);  ///< Huber threshold, m (≈ 1.5σ at 1 m); cut-off at 3×inlier_threshold
  int min_inliers = 20;                ///< fewer inliers than this is a failed fit
  std::uint32_t seed = 0x5eed6u;       ///< RANSAC sampler seed (fits are reproducible)
};

STACKPICK_DOUBLE_ALIAS(PlaneFitParams);

/// Outcome of a plane fit.
enum class PlaneFitStatus {
  Ok,            ///< plane found
  TooFewPoints,  ///< fewer points (or inliers) than min_inliers
  Degenerate,    ///< the points are (nearly) collinear or coincident
};

/// Result of fit_plane(): the plane, its support and its residual RMS.
template <typename Scalar_ = double>
struct PlaneFitResult {
  using Scalar = Scalar_;
  PlaneFitStatus status = PlaneFitStatus::TooFewPoints;  ///< Ok when plane is valid
  Plane<Scalar> plane{};                                 ///< the fitted plane
  int inliers = 0;  ///< points within inlier_threshold of the final plane
  Scalar rms = 0;   ///< RMS distance of the inliers, m
  /// Standard deviation of the plane's offset (rms/√inliers), m: how well the height is known.
  Scalar offset_sigma = 0;
};

/// @brief Checks fit parameters once, at configuration time.
/// @throws InvalidArgument naming the field ("plane.inlier_threshold", ...).
template <typename Scalar>
void validate_plane_fit_params(const PlaneFitParams<Scalar>& p) {
  STACKPICK_CHECK(std::isfinite(p.inlier_threshold) && p.inlier_threshold > Scalar(0),
                  "plane.inlier_threshold", "must be finite and positive");
  STACKPICK_CHECK(p.ransac_iterations >= 1, "plane.ransac_iterations", "must be at least 1");
  STACKPICK_CHECK(p.irls_iterations >= 0, "plane.irls_iterations", "must be >= 0");
  STACKPICK_CHECK(std::isfinite(p.huber_delta) && p.huber_delta > Scalar(0), "plane.huber_delta",
                  "must be finite and positive");
  STACKPICK_CHECK(p.min_inliers >= 3, "plane.min_inliers", "must be at least 3");
}

namespace detail {

inline std::uint32_t xorshift32(std::uint32_t& s) noexcept {
  s ^= s << 13;
  s ^= s >> 17;
  s ^= s << 5;
  return s;
}

/// Weighted least-squares plane through points with weights w(residual to @p ref).
template <typename Scalar, typename Weight>
bool weighted_plane(const Vector3<Scalar>* pts, std::size_t n, const Weight& weight,
                    Plane<Scalar>& out) noexcept {
  // Accumulate in double: sums of ~1e4 float points would otherwise lose the millimetres.
  // The weights of up to kCache points are kept for the second pass (the same values).
  constexpr std::size_t kCache = 1024;
  double wcache[kCache];
  const bool cached = n <= kCache;
  double sw = 0;
  Eigen::Vector3d s1 = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const double w = static_cast<double>(weight(pts[i]));
    if (cached) wcache[i] = w;
    if (w <= 0) continue;
    sw += w;
    s1 += w * pts[i].template cast<double>();
  }
  if (!(sw > 0)) return false;
  const Eigen::Vector3d c = s1 / sw;
  // The scatter's lower triangle only: the eigensolver reads nothing else.
  double s00 = 0, s10 = 0, s20 = 0, s11 = 0, s21 = 0, s22 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double w = cached ? wcache[i] : static_cast<double>(weight(pts[i]));
    if (w <= 0) continue;
    const Eigen::Vector3d d = pts[i].template cast<double>() - c;
    const double wd0 = w * d(0), wd1 = w * d(1), wd2 = w * d(2);
    s00 += d(0) * wd0;
    s10 += d(0) * wd1;
    s20 += d(0) * wd2;
    s11 += d(1) * wd1;
    s21 += d(1) * wd2;
    s22 += d(2) * wd2;
  }
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  S(0, 0) = s00;
  S(1, 0) = s10;
  S(2, 0) = s20;
  S(1, 1) = s11;
  S(2, 1) = s21;
  S(2, 2) = s22;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(S);
  if (es.info() != Eigen::Success) return false;
  // Degenerate when the two largest spreads do not both dominate the smallest.
  if (!(es.eigenvalues()(1) > 1e-12 * sw)) return false;
  Eigen::Vector3d nrm = es.eigenvectors().col(0);
  if (nrm.dot(out.normal.template cast<double>()) < 0) nrm = -nrm;  // keep the caller's orientation
  out.normal = nrm.cast<Scalar>();
  out.offset = static_cast<Scalar>(nrm.dot(c));
  return true;
}

}  // namespace detail

/**
 * @brief Fits a plane to @p n points robustly (RANSAC, then Huber IRLS).
 * @param[in] points  the points, metres, any frame (the result is in the same frame)
 * @param[in] n       number of points
 * @param[in] params  thresholds (checked by validate_plane_fit_params(); not re-checked here)
 * @param[in] up      orientation hint: the returned normal has n·up ≥ 0 (e.g. +z_W for a stack top)
 * @return status, plane, inlier count, RMS, offset σ. Never throws, never allocates.
 */
template <typename Scalar>
PlaneFitResult<Scalar> fit_plane(const Vector3<Scalar>* points, std::size_t n,
                                 const PlaneFitParams<Scalar>& params,
                                 const Vector3<Scalar>& up = Vector3<Scalar>::UnitZ()) noexcept {
  PlaneFitResult<Scalar> res;
  const std::size_t min_n = static_cast<std::size_t>(params.min_inliers > 3 ? params.min_inliers : 3);
  if (points == nullptr || n < min_n) return res;
  const Scalar thr = params.inlier_threshold;

  // RANSAC: the three-point hypothesis with the most inliers.
  std::uint32_t state = params.seed ? params.seed : 1u;
  Plane<Scalar> best;
  best.normal = up;
  int best_count = -1;
  // Inliers of a hypothesis, or any count <= best_count once the points left cannot lift
  // it above best_count (only a strictly larger count replaces the best: same result).
  const auto count_inliers = [&](const Plane<Scalar>& pl) {
    int c = 0;
    for (std::size_t i0 = 0; i0 < n; i0 += 128) {
      const std::size_t i1 = n - i0 > 128 ? i0 + 128 : n;
      for (std::size_t i = i0; i < i1; ++i) c += std::abs(pl.distance(points[i])) <= thr ? 1 : 0;
      if (c + static_cast<long long>(n - i1) <= static_cast<long long>(best_count)) return c;
    }
    return c;
  };
  for (int it = 0; it < params.ransac_iterations; ++it) {
    const std::size_t i0 = detail::xorshift32(state) % n, i1 = detail::xorshift32(state) % n,
                      i2 = detail::xorshift32(state) % n;
    if (i0 == i1 || i1 == i2 || i0 == i2) continue;
    const Vector3<Scalar> nrm = (points[i1] - points[i0]).cross(points[i2] - points[i0]);
    const Scalar len = nrm.norm();
    if (!(len > Scalar(1e-12))) continue;
    Plane<Scalar> pl;
    pl.normal = nrm / len;
    if (pl.normal.dot(up) < Scalar(0)) pl.normal = -pl.normal;
    pl.offset = pl.normal.dot(points[i0]);
    const int c = count_inliers(pl);
    if (c > best_count) {
      best_count = c;
      best = pl;
    }
  }
  if (best_count < 0) {
    res.status = PlaneFitStatus::Degenerate;
    return res;
  }
  if (best_count < params.min_inliers) return res;

  // Least squares on the RANSAC inliers, then Huber reweighting with a hard cut-off.
  Plane<Scalar> pl = best;
  if (!detail::weighted_plane(
          points, n,
          [&](const Vector3<Scalar>& p) { return std::abs(best.distance(p)) <= thr ? Scalar(1) : Scalar(0); },
          pl)) {
    res.status = PlaneFitStatus::Degenerate;
    return res;
  }
  const Scalar delta = params.huber_delta, cutoff = Scalar(3) * thr;
  for (int it = 0; it < params.irls_iterations; ++it) {
    const Plane<Scalar> ref = pl;
    if (!detail::weighted_plane(
            points, n,
            [&](const Vector3<Scalar>& p) {
              const Scalar r = std::abs(ref.distance(p));
              return r > cutoff ? Scalar(0) : (r <= delta ? Scalar(1) : delta / r);
            },
            pl)) {
      res.status = PlaneFitStatus::Degenerate;
      return res;
    }
    // A fixed point: the next pass would weight every point as this one did.
    if (pl.normal == ref.normal && pl.offset == ref.offset) break;
  }
  if (pl.normal.dot(up) < Scalar(0)) {
    pl.normal = -pl.normal;
    pl.offset = -pl.offset;
  }
  int inl = 0;
  double ss = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Scalar r = pl.distance(points[i]);
    if (std::abs(r) <= thr) {
      ++inl;
      ss += static_cast<double>(r) * static_cast<double>(r);
    }
  }
  if (inl < params.min_inliers) return res;
  res.status = PlaneFitStatus::Ok;
  res.plane = pl;
  res.inliers = inl;
  res.rms = static_cast<Scalar>(std::sqrt(ss / inl));
  res.offset_sigma = static_cast<Scalar>(std::sqrt(ss / inl) / std::sqrt(static_cast<double>(inl)));
  return res;
}

}  // namespace stackpick
