/**
 * @file
 * @brief Depth noise of an active-stereo RGB-D sensor and its propagation to a
 * deprojected point (thesis section 4.2 "sensor noise", docs/cell-model.md "Depth").
 *
 * A stereo camera measures disparity d = f·B/z; a subpixel disparity error s (px) gives
 * σ_z = z²·s/(f·B). With the D455's baseline B = 0.095 m, f ≈ 640 px and s ≈ 0.08 px this
 * is ≈ 1.3 mm at 1 m, growing with z² (the 1–2 mm RMS at 1 m of docs/cell-model.md).
 *
 * A deprojected point P = z·(x', y', 1) with x' = (u − cx)/fx then has, to first order,
 * Cov(P) = σ_z²·r rᵀ + (z·σ_u/fx)² e_x e_xᵀ + (z·σ_v/fy)² e_y e_yᵀ, r = (x', y', 1),
 * so σ_X = √(x'²σ_z² + (zσ_u/fx)²), σ_Y likewise, σ_Z = σ_z. In the world frame,
 * Cov_W = R·Cov·Rᵀ with R the rotation of world_T_camera. The distortion Jacobian is left
 * out of the pixel term: it changes σ by the local magnification, under 2% for a D455.
 */
#pragma once

#include <cmath>

#include "stackpick/core/scalar.hpp"
#include "stackpick/core/error.hpp"
#include "stackpick/geometry/types.hpp"

namespace stackpick {

/**
 * @brief Error model of an active-stereo depth camera. Defaults: a RealSense D455 at the
 * reference cell's 640 px focal length (thesis section 4.2 on sensor noise).
 */
template <typename Scalar_ = double>
struct StereoNoiseModel {
  using Scalar = Scalar_;
  Scalar subpixel = Scalar(0.08);   ///< RMS disparity error, pixels (D4xx datasheet class value)
  Scalar baseline = Scalar(0.095);  ///< stereo baseline B, metres (D455)
  Scalar focal_px = Scalar(640);    ///< focal length of the depth imager, pixels
  Scalar pixel_sigma = Scalar(0);   ///< RMS error of the pixel position (u and v), pixels; 0 = exact pixel
};

STACKPICK_DOUBLE_ALIAS(StereoNoiseModel);

/// @brief Checks a noise model once, at configuration time.
/// @throws InvalidArgument naming the field ("noise.baseline", ...) for non-positive or non-finite values.
template <typename Scalar>
void validate_noise_model(const StereoNoiseModel<Scalar>& m) {
  STACKPICK_CHECK(std::isfinite(m.subpixel) && m.subpixel >= Scalar(0), "noise.subpixel",
                  "must be finite and >= 0");
  STACKPICK_CHECK(std::isfinite(m.baseline) && m.baseline > Scalar(0), "noise.baseline",
                  "must be finite and positive");
  STACKPICK_CHECK(std::isfinite(m.focal_px) && m.focal_px > Scalar(0), "noise.focal_px",
                  "must be finite and positive");
  STACKPICK_CHECK(std::isfinite(m.pixel_sigma) && m.pixel_sigma >= Scalar(0), "noise.pixel_sigma",
                  "must be finite and >= 0");
}

/**
 * @brief Standard deviation of a depth reading, σ_z = z²·s/(f·B).
 * @param[in] m     the sensor model
 * @param[in] depth z, metres (camera frame)
 * @return σ_z in metres (≈ 0.0013 at 1 m with the defaults).
 */
template <typename Scalar>
Scalar depth_sigma(const StereoNoiseModel<Scalar>& m, Scalar depth) noexcept {
  return depth * depth * m.subpixel / (m.focal_px * m.baseline);
}

/**
 * @brief First-order covariance of the camera-frame point z·ray (see the file comment).
 * @param[in] ray     (x', y', 1): the undistorted viewing ray of the pixel, scaled to z = 1
 * @param[in] depth   z, metres
 * @param[in] sigma_z depth standard deviation, metres (depth_sigma(), or a fitted plane's)
 * @param[in] sigma_u pixel position standard deviation along u and v, pixels
 * @param[in] fx, fy  focal lengths, pixels
 * @return 3×3 covariance in the camera frame, m².
 */
template <typename Scalar>
Matrix3<Scalar> point_covariance(const Vector3<Scalar>& ray, Scalar depth, Scalar sigma_z, Scalar sigma_u,
                                 Scalar fx, Scalar fy) noexcept {
  Matrix3<Scalar> C = (sigma_z * sigma_z) * (ray * ray.transpose());
  const Scalar sx = depth * sigma_u / fx, sy = depth * sigma_u / fy;
  C(0, 0) += sx * sx;
  C(1, 1) += sy * sy;
  return C;
}

/// @brief Per-axis standard deviations √diag(C) of a covariance, metres.
template <typename Scalar>
Vector3<Scalar> axis_sigmas(const Matrix3<Scalar>& C) noexcept {
  return C.diagonal().cwiseMax(Scalar(0)).cwiseSqrt();
}

}  // namespace stackpick
