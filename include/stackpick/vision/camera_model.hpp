/**
 * @file
 * @brief Pinhole camera with lens distortion: projection of camera-frame points to
 * pixels and deprojection of pixels (with depth) back to rays and points.
 *
 * Frame: the OpenCV camera convention (x right in the image, y down, z along the optical
 * axis), metres. Pixel coordinates (u, v) put the centre of pixel (i, j) at (i, j)
 * (OpenCV and librealsense convention: column u, row v). Thesis section 4.3 writes the
 * undistorted case: x' = (u − cx)/fx, y' = (v − cy)/fy, X = x'z, Y = y'z, Z = z.
 *
 * Distortion models, in normalised image coordinates (on the plane z = 1):
 * - None.
 * - PlumbBob: OpenCV's Brown–Conrady model with coefficients (k1, k2, p1, p2, k3) in
 *   OpenCV's order. It maps undistorted → distorted; projection applies it, deprojection
 *   inverts it iteratively.
 * - InverseBrownConrady: librealsense's RS2_DISTORTION_INVERSE_BROWN_CONRADY (what
 *   RealSense D4xx colour streams report), with the semantics of librealsense's current
 *   *code* (src/rs.cpp rs2_project_point_to_pixel / rs2_deproject_pixel_to_point since
 *   v2.43, PR #8523), not of its documentation: the polynomial maps *undistorted* →
 *   *distorted*, and the tangential terms act on the radially distorted point
 *   ("modified" Brown–Conrady): with r² = x² + y² of the undistorted point,
 *   f = 1 + k1 r² + k2 r⁴ + k3 r⁶, a = x f, b = y f,
 *   x_d = a + 2 p1 a b + p2 (r² + 2a²),  y_d = b + 2 p2 a b + p1 (r² + 2b²).
 *   Projection applies it in closed form, deprojection inverts it by Newton's method.
 *   librealsense's rs_types.h ("undistorts image instead of distorting it"), rsutil.h
 *   ("deproject ... with inverse distortion coefficients") and doc/projection.md say the
 *   opposite direction; see docs/vision-geometry.md for the history and the measurement.
 * - KannalaBrandt: the equidistant fisheye model of OpenCV's cv::fisheye (k1..k4), with
 *   θ_d = θ(1 + k1θ² + k2θ⁴ + k3θ⁶ + k4θ⁸), θ the angle from the optical axis.
 *
 * Every iterative inverse is Newton's method with an analytic 2×2 (or 1×1) Jacobian and
 * is convergence-checked: a pixel it cannot invert (far outside the calibrated field, or
 * where the polynomial folds back) yields an empty optional, never a wrong point.
 * Every method is noexcept and allocation-free; the constructor checks the intrinsics.
 */
#pragma once

#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <type_traits>

#include "stackpick/core/error.hpp"
#include "stackpick/core/scalar.hpp"
#include "stackpick/geometry/types.hpp"

namespace stackpick {

/// Lens distortion models (see the file comment for the exact equations).
enum class DistortionModel { None, PlumbBob, InverseBrownConrady, KannalaBrandt };

/// The name used in camera files: "none", "plumb_bob", "inverse_brown_conrady", "kannala_brandt".
inline const char* to_string(DistortionModel m) noexcept {
  switch (m) {
    case DistortionModel::None: return "none";
    case DistortionModel::PlumbBob: return "plumb_bob";
    case DistortionModel::InverseBrownConrady: return "inverse_brown_conrady";
    case DistortionModel::KannalaBrandt: return "kannala_brandt";
  }
  return "none";
}

/**
 * @brief Parses a distortion model name as written in camera files and ROS camera_info.
 *
 * Accepts the to_string() names and the aliases "equidistant" and "fisheye"
 * (Kannala–Brandt, as ROS and OpenCV spell it) and "brown_conrady" (PlumbBob).
 * @return the model, or an empty optional for an unknown name.
 */
inline std::optional<DistortionModel> distortion_model_from_string(const std::string& name) {
  if (name == "none" || name.empty()) return DistortionModel::None;
  if (name == "plumb_bob" || name == "brown_conrady") return DistortionModel::PlumbBob;
  if (name == "inverse_brown_conrady") return DistortionModel::InverseBrownConrady;
  if (name == "kannala_brandt" || name == "equidistant" || name == "fisheye")
    return DistortionModel::KannalaBrandt;
  return std::nullopt;
}

/**
 * @brief Intrinsic calibration of one camera stream. Defaults: the reference cell's
 * 1280×720 colour stream, fx = fy = 640 px, principal point at the image centre, no
 * distortion (docs/cell-model.md).
 */
template <typename Scalar_ = double>
struct CameraIntrinsics {
  using Scalar = Scalar_;
  int width = 1280;                               ///< image width, pixels
  int height = 720;                               ///< image height, pixels
  Scalar fx = 640;                                ///< focal length along u, pixels
  Scalar fy = 640;                                ///< focal length along v, pixels
  Scalar cx = 640;                                ///< principal point u, pixels
  Scalar cy = 360;                                ///< principal point v, pixels
  DistortionModel model = DistortionModel::None;  ///< lens model
  /// PlumbBob / InverseBrownConrady: (k1, k2, p1, p2, k3); KannalaBrandt: (k1, k2, k3, k4, unused).
  std::array<Scalar, 5> coeffs{};
};

STACKPICK_SCALAR_ALIASES(CameraIntrinsics);

/// @brief The same intrinsics in another scalar type (e.g. a double camera file → float model).
template <typename To, typename From>
CameraIntrinsics<To> cast_intrinsics(const CameraIntrinsics<From>& k) noexcept {
  CameraIntrinsics<To> out;
  out.width = k.width;
  out.height = k.height;
  out.fx = static_cast<To>(k.fx);
  out.fy = static_cast<To>(k.fy);
  out.cx = static_cast<To>(k.cx);
  out.cy = static_cast<To>(k.cy);
  out.model = k.model;
  for (std::size_t i = 0; i < k.coeffs.size(); ++i) out.coeffs[i] = static_cast<To>(k.coeffs[i]);
  return out;
}

namespace detail {

/// Brown–Conrady polynomial d = B(x) in OpenCV's term order, and its Jacobian ∂d/∂x.
template <typename Scalar>
Eigen::Matrix<Scalar, 2, 1> brown_conrady(const std::array<Scalar, 5>& c,
                                          const Eigen::Matrix<Scalar, 2, 1>& p,
                                          Eigen::Matrix<Scalar, 2, 2>* J = nullptr) noexcept {
  const Scalar x = p.x(), y = p.y();
  const Scalar k1 = c[0], k2 = c[1], p1 = c[2], p2 = c[3], k3 = c[4];
  const Scalar r2 = x * x + y * y;
  const Scalar radial = Scalar(1) + r2 * (k1 + r2 * (k2 + r2 * k3));
  const Scalar dx = x * radial + Scalar(2) * p1 * x * y + p2 * (r2 + Scalar(2) * x * x);
  const Scalar dy = y * radial + p1 * (r2 + Scalar(2) * y * y) + Scalar(2) * p2 * x * y;
  if (J) {
    const Scalar dradial_dr2 = k1 + r2 * (Scalar(2) * k2 + Scalar(3) * k3 * r2);
    // ∂r2/∂x = 2x, ∂r2/∂y = 2y
    (*J)(0, 0) = radial + x * dradial_dr2 * Scalar(2) * x + Scalar(2) * p1 * y + p2 * Scalar(6) * x;
    (*J)(0, 1) = x * dradial_dr2 * Scalar(2) * y + Scalar(2) * p1 * x + p2 * Scalar(2) * y;
    (*J)(1, 0) = y * dradial_dr2 * Scalar(2) * x + p1 * Scalar(2) * x + Scalar(2) * p2 * y;
    (*J)(1, 1) = radial + y * dradial_dr2 * Scalar(2) * y + p1 * Scalar(6) * y + Scalar(2) * p2 * x;
  }
  return {dx, dy};
}

/// librealsense's "modified" Brown–Conrady (tangential terms on the radially distorted
/// point, r² of the undistorted one), d = M(x), and its Jacobian ∂d/∂x.
template <typename Scalar>
Eigen::Matrix<Scalar, 2, 1> modified_brown_conrady(const std::array<Scalar, 5>& c,
                                                   const Eigen::Matrix<Scalar, 2, 1>& p,
                                                   Eigen::Matrix<Scalar, 2, 2>* J = nullptr) noexcept {
  const Scalar x = p.x(), y = p.y();
  const Scalar k1 = c[0], k2 = c[1], p1 = c[2], p2 = c[3], k3 = c[4];
  const Scalar r2 = x * x + y * y;
  const Scalar f = Scalar(1) + r2 * (k1 + r2 * (k2 + r2 * k3));
  const Scalar a = x * f, b = y * f;
  const Scalar dx = a + Scalar(2) * p1 * a * b + p2 * (r2 + Scalar(2) * a * a);
  const Scalar dy = b + Scalar(2) * p2 * a * b + p1 * (r2 + Scalar(2) * b * b);
  if (J) {
    const Scalar fp = k1 + r2 * (Scalar(2) * k2 + Scalar(3) * k3 * r2);  // ∂f/∂r²
    const Scalar ax = f + Scalar(2) * x * x * fp, ay = Scalar(2) * x * y * fp;
    const Scalar bx = Scalar(2) * x * y * fp, by = f + Scalar(2) * y * y * fp;
    (*J)(0, 0) = ax + Scalar(2) * p1 * (ax * b + a * bx) + p2 * (Scalar(2) * x + Scalar(4) * a * ax);
    (*J)(0, 1) = ay + Scalar(2) * p1 * (ay * b + a * by) + p2 * (Scalar(2) * y + Scalar(4) * a * ay);
    (*J)(1, 0) = bx + Scalar(2) * p2 * (ax * b + a * bx) + p1 * (Scalar(2) * x + Scalar(4) * b * bx);
    (*J)(1, 1) = by + Scalar(2) * p2 * (ay * b + a * by) + p1 * (Scalar(2) * y + Scalar(4) * b * by);
  }
  return {dx, dy};
}

/// Solves map(x) = target by Newton's method, starting at the target; empty when it does
/// not converge or lands where the map has folded, so a returned point is always the
/// preimage on the unfolded sheet. "Unfolded" means both eigenvalues of the Jacobian are
/// positive (det > 0 and trace > 0): for a radial map they are f and d(r f)/dr, and a
/// determinant test alone passes where both have turned negative.
template <typename Scalar, typename Map>
std::optional<Eigen::Matrix<Scalar, 2, 1>> newton_inverse_2d(
    const Map& map, const Eigen::Matrix<Scalar, 2, 1>& target) noexcept {
  using V2 = Eigen::Matrix<Scalar, 2, 1>;
  using M2 = Eigen::Matrix<Scalar, 2, 2>;
  const Scalar tol = std::is_same<Scalar, float>::value ? Scalar(1e-6) : Scalar(1e-14);
  V2 x = target;
  for (int it = 0; it < 30; ++it) {
    M2 J;
    const V2 r = map(x, &J) - target;
    const Scalar det = J.determinant();
    if (!(det > Scalar(1e-6)) || !(J.trace() > Scalar(0))) return std::nullopt;
    const V2 step = M2((M2() << J(1, 1), -J(0, 1), -J(1, 0), J(0, 0)).finished()) * r / det;
    x -= step;
    if (!detail::all_finite(x)) return std::nullopt;
    if (step.norm() <= tol * (Scalar(1) + x.norm())) {
      M2 Jf;
      const V2 rf = map(x, &Jf) - target;
      if (rf.norm() <= Scalar(10) * tol * (Scalar(1) + target.norm()) && Jf.determinant() > Scalar(1e-6) &&
          Jf.trace() > Scalar(0))
        return x;
      return std::nullopt;
    }
  }
  return std::nullopt;
}

/// Solves brown_conrady(x) = target (OpenCV's undistortion, but convergence-checked).
template <typename Scalar>
std::optional<Eigen::Matrix<Scalar, 2, 1>> brown_conrady_inverse(
    const std::array<Scalar, 5>& c, const Eigen::Matrix<Scalar, 2, 1>& target) noexcept {
  return newton_inverse_2d<Scalar>([&c](const Eigen::Matrix<Scalar, 2, 1>& p,
                                        Eigen::Matrix<Scalar, 2, 2>* J) { return brown_conrady(c, p, J); },
                                   target);
}

/// Solves modified_brown_conrady(x) = target (librealsense's deprojection, convergence-checked).
template <typename Scalar>
std::optional<Eigen::Matrix<Scalar, 2, 1>> modified_brown_conrady_inverse(
    const std::array<Scalar, 5>& c, const Eigen::Matrix<Scalar, 2, 1>& target) noexcept {
  return newton_inverse_2d<Scalar>(
      [&c](const Eigen::Matrix<Scalar, 2, 1>& p, Eigen::Matrix<Scalar, 2, 2>* J) {
        return modified_brown_conrady(c, p, J);
      },
      target);
}

/// A closed-form forward map is only trusted where it has not folded: beyond the first
/// fold two rays land on one pixel and the inverse would return the other one.
template <typename Scalar>
std::optional<Eigen::Matrix<Scalar, 2, 1>> unfolded(const Eigen::Matrix<Scalar, 2, 1>& d,
                                                    const Eigen::Matrix<Scalar, 2, 2>& J) noexcept {
  if (!(J.determinant() > Scalar(1e-6)) || !(J.trace() > Scalar(0)) || !detail::all_finite(d))
    return std::nullopt;
  return d;
}

/// Kannala–Brandt θ_d(θ) and its derivative.
template <typename Scalar>
Scalar kannala_brandt_theta_d(const std::array<Scalar, 5>& c, Scalar th,
                              Scalar* derivative = nullptr) noexcept {
  const Scalar t2 = th * th;
  const Scalar poly = Scalar(1) + t2 * (c[0] + t2 * (c[1] + t2 * (c[2] + t2 * c[3])));
  if (derivative)
    *derivative =
        Scalar(1) +
        t2 * (Scalar(3) * c[0] + t2 * (Scalar(5) * c[1] + t2 * (Scalar(7) * c[2] + t2 * Scalar(9) * c[3])));
  return th * poly;
}

}  // namespace detail

/**
 * @brief A calibrated camera stream: intrinsics plus lens model, with projection and
 * deprojection. Thesis section 4.3 (deprojection), generalised to distorted lenses.
 *
 * Invariant: fx, fy > 0 and finite, cx, cy and all coefficients finite, width and
 * height > 0 (checked by the constructor).
 */
template <typename Scalar_ = double>
class CameraModel {
 public:
  using Scalar = Scalar_;
  using Vector2Type = Eigen::Matrix<Scalar, 2, 1>;
  using Vector3Type = Vector3<Scalar>;

  /// @throws InvalidArgument naming the field ("intrinsics.fx", ...) when the intrinsics are unusable.
  explicit CameraModel(const CameraIntrinsics<Scalar>& intrinsics = {}) : k_(intrinsics) {
    STACKPICK_CHECK(k_.width > 0, "intrinsics.width", "must be positive");
    STACKPICK_CHECK(k_.height > 0, "intrinsics.height", "must be positive");
    STACKPICK_CHECK(std::isfinite(k_.fx) && k_.fx > Scalar(0), "intrinsics.fx",
                    "must be finite and positive");
    STACKPICK_CHECK(std::isfinite(k_.fy) && k_.fy > Scalar(0), "intrinsics.fy",
                    "must be finite and positive");
    STACKPICK_CHECK(std::isfinite(k_.cx), "intrinsics.cx", "must be finite");
    STACKPICK_CHECK(std::isfinite(k_.cy), "intrinsics.cy", "must be finite");
    for (const Scalar c : k_.coeffs) STACKPICK_CHECK(std::isfinite(c), "intrinsics.coeffs", "must be finite");
  }

  /// The intrinsics this model was built from.
  const CameraIntrinsics<Scalar>& intrinsics() const noexcept { return k_; }
  int width() const noexcept { return k_.width; }
  int height() const noexcept { return k_.height; }

  /// Normalised undistorted (x', y') → normalised distorted coordinates; empty where the
  /// lens model cannot map it: beyond the first fold of the distortion polynomial (where
  /// undistort() could not return this point), non-finite input.
  std::optional<Vector2Type> distort(const Vector2Type& undistorted) const noexcept {
    switch (k_.model) {
      case DistortionModel::None: return undistorted;
      case DistortionModel::PlumbBob: {
        Eigen::Matrix<Scalar, 2, 2> J;
        const Vector2Type d = detail::brown_conrady(k_.coeffs, undistorted, &J);
        return detail::unfolded(d, J);
      }
      case DistortionModel::InverseBrownConrady: {
        Eigen::Matrix<Scalar, 2, 2> J;
        const Vector2Type d = detail::modified_brown_conrady(k_.coeffs, undistorted, &J);
        return detail::unfolded(d, J);
      }
      case DistortionModel::KannalaBrandt: {
        const Scalar r = undistorted.norm();
        if (r < Scalar(1e-12)) return undistorted;
        const Scalar th = std::atan(r);
        Scalar slope;
        const Scalar thd = detail::kannala_brandt_theta_d(k_.coeffs, th, &slope);
        if (!(slope > Scalar(1e-6))) return std::nullopt;  // past the fold of θ_d(θ)
        return Vector2Type(undistorted * (thd / r));
      }
    }
    return std::nullopt;
  }

  /// Normalised distorted → normalised undistorted coordinates (the inverse of distort()).
  std::optional<Vector2Type> undistort(const Vector2Type& distorted) const noexcept {
    switch (k_.model) {
      case DistortionModel::None: return distorted;
      case DistortionModel::PlumbBob: return detail::brown_conrady_inverse(k_.coeffs, distorted);
      case DistortionModel::InverseBrownConrady:
        return detail::modified_brown_conrady_inverse(k_.coeffs, distorted);
      case DistortionModel::KannalaBrandt: {
        const Scalar rd = distorted.norm();
        if (rd < Scalar(1e-12)) return distorted;
        const Scalar tol = std::is_same<Scalar, float>::value ? Scalar(1e-7) : Scalar(1e-15);
        Scalar th = rd;  // θ_d ≈ θ for mild fisheyes
        for (int it = 0; it < 30; ++it) {
          Scalar d;
          const Scalar f = detail::kannala_brandt_theta_d(k_.coeffs, th, &d) - rd;
          if (!(d > Scalar(1e-6))) return std::nullopt;
          const Scalar step = f / d;
          th -= step;
          if (!std::isfinite(th)) return std::nullopt;
          if (std::abs(step) <= tol * (Scalar(1) + th)) {
            if (!(th >= Scalar(0) && th < pi<Scalar> / Scalar(2))) return std::nullopt;
            return Vector2Type(distorted * (std::tan(th) / rd));
          }
        }
        return std::nullopt;
      }
    }
    return std::nullopt;
  }

  /**
   * @brief Projects a camera-frame point (metres) to a pixel.
   * @return the pixel (u, v), or empty for points at or behind the camera (z ≤ 0),
   *         non-finite input, or where the lens model cannot map the ray.
   */
  std::optional<Vector2Type> project(const Vector3Type& p_camera) const noexcept {
    if (!detail::all_finite(p_camera) || !(p_camera.z() > Scalar(0))) return std::nullopt;
    const auto d = distort(Vector2Type(p_camera.x() / p_camera.z(), p_camera.y() / p_camera.z()));
    if (!d) return std::nullopt;
    return Vector2Type(k_.fx * d->x() + k_.cx, k_.fy * d->y() + k_.cy);
  }

  /**
   * @brief The viewing ray of a pixel, scaled to z = 1: (x', y', 1) in the camera frame.
   * @return empty for non-finite input or a pixel the lens model cannot invert.
   */
  std::optional<Vector3Type> pixel_to_ray(const Vector2Type& pixel) const noexcept {
    if (!detail::all_finite(pixel)) return std::nullopt;
    const Vector2Type d((pixel.x() - k_.cx) / k_.fx, (pixel.y() - k_.cy) / k_.fy);
    const auto u = undistort(d);
    if (!u) return std::nullopt;
    return Vector3Type(u->x(), u->y(), Scalar(1));
  }

  /**
   * @brief Deprojects a pixel with its depth (the z coordinate in the camera frame,
   * metres, as RGB-D sensors report it) to a camera-frame point (thesis 4.3, step 3).
   * @return empty for depth ≤ 0 or non-finite, or a pixel the lens model cannot invert.
   */
  std::optional<Vector3Type> deproject(const Vector2Type& pixel, Scalar depth) const noexcept {
    if (!std::isfinite(depth) || !(depth > Scalar(0))) return std::nullopt;
    const auto ray = pixel_to_ray(pixel);
    if (!ray) return std::nullopt;
    return Vector3Type(*ray * depth);
  }

  /// True when the pixel lies on the image: u ∈ [−0.5, width − 0.5), v likewise.
  bool in_image(const Vector2Type& pixel) const noexcept {
    return pixel.x() >= Scalar(-0.5) && pixel.y() >= Scalar(-0.5) &&
           pixel.x() < Scalar(k_.width) - Scalar(0.5) && pixel.y() < Scalar(k_.height) - Scalar(0.5);
  }

 private:
  CameraIntrinsics<Scalar> k_;
};

STACKPICK_SCALAR_ALIASES(CameraModel);

}  // namespace stackpick
