/**
 * @file
 * @brief Pixel + depth → world point (thesis section 4.3): single notch pixels with a
 * choice of depth strategy, and whole depth images to world point clouds.
 *
 * Thesis 4.3: x' = (u − cx)/fx, y' = (v − cy)/fy, X = x'z, Y = y'z, Z = z, P_W = ᵂT_C·P_C.
 * Here (x', y') is the *undistorted* ray of the pixel (CameraModel::pixel_to_ray; the
 * thesis formula is the distortion-free special case), z is the camera-frame depth as
 * RGB-D sensors report it (not the range along the ray), and ᵂT_C = world_T_camera maps
 * camera points to the world (the thesis calls it "the transformation from the world to
 * the colour camera"; as a point map it goes camera → world).
 *
 * Depth strategies for a notch pixel (thesis 4.3 step 1 says the depth at the notch pixel
 * itself is unusable in hardware, because a thin notch edge is blurred in depth):
 * - AtPixel: the depth image at the pixel.
 * - WindowMedian: the median of the valid depths in a (2h+1)² window around it.
 * - BoxCentroid: the depth at the centre of the envelope bounding box (the thesis's choice).
 * - PlaneFit (ours, the default): fit the stack top in the box robustly as a plane in the
 *   world frame (plane_fit.hpp) and intersect the notch pixel's viewing ray with it.
 *   Measured comparison: docs/vision-geometry.md and tests/vision/test_deprojection.cpp.
 *
 * A Deprojector is built once per camera (it precomputes the undistorted ray of every
 * pixel, rotated into the world frame) and then called per frame: those calls never throw
 * and never allocate; they return a DeprojectionStatus. A Deprojector keeps scratch space,
 * so one instance must not be used from two threads at once.
 */
#pragma once

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "stackpick/core/scalar.hpp"
#include "stackpick/core/error.hpp"
#include "stackpick/geometry/pose.hpp"
#include "stackpick/vision/camera_file.hpp"
#include "stackpick/vision/camera_model.hpp"
#include "stackpick/vision/depth_uncertainty.hpp"
#include "stackpick/vision/plane_fit.hpp"

namespace stackpick {

/// How the depth of a notch pixel is obtained (see the file comment).
enum class DepthStrategy { AtPixel, WindowMedian, BoxCentroid, PlaneFit };

/// "at_pixel", "window_median", "box_centroid", "plane_fit".
inline const char* to_string(DepthStrategy s) noexcept {
  switch (s) {
    case DepthStrategy::AtPixel: return "at_pixel";
    case DepthStrategy::WindowMedian: return "window_median";
    case DepthStrategy::BoxCentroid: return "box_centroid";
    case DepthStrategy::PlaneFit: return "plane_fit";
  }
  return "plane_fit";
}

/// Outcome of a per-frame deprojection call.
enum class DeprojectionStatus {
  Ok,              ///< result written
  NoDepth,         ///< no valid depth where the strategy looked (holes, out of range)
  OutsideImage,    ///< the pixel (or the whole box) is off the image
  OutsideLens,     ///< the pixel lies where the lens model cannot be inverted
  NoRegion,        ///< BoxCentroid / PlaneFit without a non-empty box
  BadImage,        ///< depth or output buffers of the wrong type or size (see validate_depth_image())
  PlaneFitFailed,  ///< too few inliers or degenerate stack-top points
  RayParallel,     ///< the viewing ray does not meet the fitted plane in front of the camera
};

/// Parameters of a Deprojector. Defaults: the reference cell (thesis 4.3).
template <typename Scalar_ = double>
struct DeprojectionParams {
  using Scalar = Scalar_;
  DepthStrategy strategy = DepthStrategy::PlaneFit;  ///< measured best (docs/vision-geometry.md)
  int median_half_window = 3;                        ///< WindowMedian: h, window (2h+1)² = 7×7 px
  int plane_max_points = 4096;       ///< PlaneFit: box pixels used at most (evenly subsampled)
  int plane_box_margin = 3;          ///< PlaneFit: px dropped at each box side (blurred edges)
  Scalar min_depth = Scalar(0.1);    ///< shorter readings are invalid, m (D455 minimum ≈ 0.4)
  Scalar max_depth = Scalar(10.0);   ///< longer readings are invalid, m
  PlaneFitParams<Scalar> plane{};    ///< PlaneFit thresholds
  StereoNoiseModel<Scalar> noise{};  ///< depth noise for the reported σ
};

STACKPICK_DOUBLE_ALIAS(DeprojectionParams);

/// A deprojected pixel with its uncertainty.
template <typename Scalar_ = double>
struct DeprojectedPoint {
  using Scalar = Scalar_;
  Vector3<Scalar> camera = Vector3<Scalar>::Zero();  ///< point in the camera frame, m
  Vector3<Scalar> world = Vector3<Scalar>::Zero();   ///< point in the world frame W, m
  Scalar depth = 0;                                  ///< camera-frame z used, m
  Scalar depth_sigma = 0;  ///< σ of that depth, m (sensor model, or the fitted plane's)
  Matrix3<Scalar> world_covariance = Matrix3<Scalar>::Zero();  ///< first-order covariance in W, m²
  Vector3<Scalar> world_sigma = Vector3<Scalar>::Zero();       ///< √diag(world_covariance), m
  int support = 0;                                             ///< depth pixels that determined the depth
};

STACKPICK_DOUBLE_ALIAS(DeprojectedPoint);

/**
 * @brief Checks a depth image at a configuration-time boundary (the first frame, a file).
 * @param[in] depth  the image: must be non-empty, single-channel 16-bit (CV_16UC1)
 * @param[in] width, height the expected size (the camera's, or the colour image's)
 * @param[in] name   argument name for the message, e.g. "frames.csv: depth"
 * @throws InvalidArgument naming @p name for an empty, 8-bit, multi-channel or wrongly sized image.
 */
inline void validate_depth_image(const cv::Mat& depth, int width, int height, const std::string& name) {
  if (depth.empty()) throw InvalidArgument(name, "depth image is empty");
  if (depth.depth() == CV_8U || depth.depth() == CV_8S)
    throw InvalidArgument(name,
                          "depth image is 8-bit; expected 16-bit single-channel (CV_16UC1) depth units");
  if (depth.type() != CV_16UC1)
    throw InvalidArgument(name, "depth image must be 16-bit single-channel (CV_16UC1), got type " +
                                    std::to_string(depth.type()));
  if (depth.cols != width || depth.rows != height)
    throw InvalidArgument(name, "depth image is " + std::to_string(depth.cols) + "x" +
                                    std::to_string(depth.rows) + ", expected " + std::to_string(width) + "x" +
                                    std::to_string(height));
}

/**
 * @brief Deprojects pixels of one camera to the world frame (thesis 4.3), with a
 * precomputed table of undistorted, world-rotated pixel rays.
 */
template <typename Scalar_ = double>
class Deprojector {
 public:
  using Scalar = Scalar_;
  using Vector2Type = Eigen::Matrix<Scalar, 2, 1>;
  using Vector3Type = Vector3<Scalar>;

  /**
   * @brief Builds the ray table (configuration time; allocates W·H·13 bytes).
   * @param[in] camera         the colour camera (depth aligned to it, docs/cell-model.md)
   * @param[in] world_T_camera camera → world, rigid
   * @param[in] depth_scale    metres per depth unit
   * @param[in] params         strategy and thresholds
   * @throws InvalidArgument naming "world_T_camera", "depth_scale", "params.<field>".
   */
  Deprojector(const CameraModel<Scalar>& camera, const Pose<Scalar>& world_T_camera, Scalar depth_scale,
              const DeprojectionParams<Scalar>& params = {})
      : cam_(camera), T_(world_T_camera), scale_(depth_scale), p_(params) {
    validate_pose(T_, "world_T_camera");
    STACKPICK_CHECK(std::isfinite(depth_scale) && depth_scale > Scalar(0), "depth_scale",
                    "must be finite and positive");
    STACKPICK_CHECK(p_.median_half_window >= 0 && p_.median_half_window <= 15, "params.median_half_window",
                    "must be in [0, 15]");
    STACKPICK_CHECK(p_.plane_max_points >= 3, "params.plane_max_points", "must be at least 3");
    STACKPICK_CHECK(p_.plane_box_margin >= 0, "params.plane_box_margin", "must be >= 0");
    STACKPICK_CHECK(std::isfinite(p_.min_depth) && std::isfinite(p_.max_depth) && p_.min_depth > Scalar(0) &&
                        p_.max_depth > p_.min_depth,
                    "params.min_depth", "need 0 < min_depth < max_depth, finite");
    validate_plane_fit_params(p_.plane);
    validate_noise_model(p_.noise);
    const int w = cam_.width(), h = cam_.height();
    const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    rays_.assign(3 * n, 0.0f);
    lens_ok_.assign(n, 0);
    const Matrix3<Scalar> R = T_.linear();
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) {
        const auto ray = cam_.pixel_to_ray(Vector2Type(Scalar(u), Scalar(v)));
        if (!ray) continue;
        const std::size_t i =
            static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u);
        const Vector3Type d = R * *ray;
        rays_[3 * i + 0] = static_cast<float>(d.x());
        rays_[3 * i + 1] = static_cast<float>(d.y());
        rays_[3 * i + 2] = static_cast<float>(d.z());
        lens_ok_[i] = 1;
      }
    }
    const int win = 2 * p_.median_half_window + 1;
    window_.resize(static_cast<std::size_t>(win * win));
    plane_pts_.resize(static_cast<std::size_t>(p_.plane_max_points));
  }

  /// @brief A deprojector for the colour stream of a camera file (depth aligned to colour).
  static Deprojector from_camera_file(const CameraFile& file, const DeprojectionParams<Scalar>& params = {}) {
    return Deprojector(CameraModel<Scalar>(cast_intrinsics<Scalar>(file.intrinsics)),
                       Pose<Scalar>(file.world_T_camera.template cast<Scalar>()),
                       static_cast<Scalar>(file.depth_scale), params);
  }

  const CameraModel<Scalar>& camera() const noexcept { return cam_; }       ///< the camera
  const Pose<Scalar>& world_T_camera() const noexcept { return T_; }        ///< camera → world
  Scalar depth_scale() const noexcept { return scale_; }                    ///< metres per unit
  const DeprojectionParams<Scalar>& params() const noexcept { return p_; }  ///< parameters

  /// @brief Allocates cloud buffers of the camera's size (configuration time):
  /// @p points CV_32FC3 (world x, y, z in metres), @p valid CV_8UC1.
  void make_cloud_buffers(cv::Mat& points, cv::Mat& valid) const {
    points.create(cam_.height(), cam_.width(), CV_32FC3);
    valid.create(cam_.height(), cam_.width(), CV_8UC1);
  }

  /**
   * @brief Whole depth image → organised world point cloud (per frame; no allocation).
   * @param[in]  depth  CV_16UC1 of the camera's size, aligned to this camera
   * @param[out] points CV_32FC3 of the same size (make_cloud_buffers()): world points, m.
   *                    Pixels without a point hold the camera centre; @p valid is the authority.
   * @param[out] valid  CV_8UC1: 1 where the pixel has a depth in [min_depth, max_depth] and
   *                    the lens model is invertible, else 0
   * @param[out] count  number of valid points (optional)
   * @return Ok, or BadImage for wrongly typed or sized buffers (nothing written then).
   */
  DeprojectionStatus world_cloud(const cv::Mat& depth, cv::Mat& points, cv::Mat& valid,
                                 int* count = nullptr) const noexcept {
    const int w = cam_.width(), h = cam_.height();
    if (depth.type() != CV_16UC1 || depth.cols != w || depth.rows != h) return DeprojectionStatus::BadImage;
    if (points.type() != CV_32FC3 || points.cols != w || points.rows != h)
      return DeprojectionStatus::BadImage;
    if (valid.type() != CV_8UC1 || valid.cols != w || valid.rows != h) return DeprojectionStatus::BadImage;
    const float s = static_cast<float>(scale_);
    const float tx = static_cast<float>(T_.translation().x()), ty = static_cast<float>(T_.translation().y()),
                tz = static_cast<float>(T_.translation().z());
    const float zmin = static_cast<float>(p_.min_depth), zmax = static_cast<float>(p_.max_depth);
    int n = 0;
    for (int v = 0; v < h; ++v) {
      const std::uint16_t* d = depth.ptr<std::uint16_t>(v);
      float* out = points.ptr<float>(v);
      std::uint8_t* ok = valid.ptr<std::uint8_t>(v);
      const std::size_t row = static_cast<std::size_t>(v) * static_cast<std::size_t>(w);
      const float* ray = rays_.data() + 3 * row;
      const std::uint8_t* lens = lens_ok_.data() + row;
      for (int u = 0; u < w; ++u) {
        const float z = s * static_cast<float>(d[u]);
        const bool good = (z >= zmin) & (z <= zmax) & (lens[u] != 0);
        const float ze = good ? z : 0.0f;
        out[3 * u + 0] = tx + ze * ray[3 * u + 0];
        out[3 * u + 1] = ty + ze * ray[3 * u + 1];
        out[3 * u + 2] = tz + ze * ray[3 * u + 2];
        ok[u] = static_cast<std::uint8_t>(good);
        n += good ? 1 : 0;
      }
    }
    if (count) *count = n;
    return DeprojectionStatus::Ok;
  }

  /**
   * @brief Deprojects a pixel at a known depth (camera-frame z, m), with the sensor model's σ.
   * @return Ok, OutsideLens, or NoDepth for a depth outside [min_depth, max_depth].
   */
  DeprojectionStatus deproject_at_depth(const Vector2Type& pixel, Scalar depth,
                                        DeprojectedPoint<Scalar>& out) const noexcept {
    if (!(depth >= p_.min_depth && depth <= p_.max_depth)) return DeprojectionStatus::NoDepth;
    return finish(pixel, depth, depth_sigma(p_.noise, depth), 1, out);
  }

  /**
   * @brief Deprojects a notch pixel with the configured depth strategy (per frame).
   * @param[in]  pixel sub-pixel position (u, v) in the camera's image
   * @param[in]  depth CV_16UC1 depth aligned to this camera
   * @param[in]  box   the envelope bounding box (pixels); needed by BoxCentroid and PlaneFit
   * @param[out] out   the point, its depth and σ (written only on Ok)
   */
  DeprojectionStatus deproject(const Vector2Type& pixel, const cv::Mat& depth, const cv::Rect& box,
                               DeprojectedPoint<Scalar>& out) noexcept {
    return deproject(pixel, depth, box, p_.strategy, out);
  }

  /// @brief As deproject(pixel, depth, box, out), with an explicit strategy.
  DeprojectionStatus deproject(const Vector2Type& pixel, const cv::Mat& depth, const cv::Rect& box,
                               DepthStrategy strategy, DeprojectedPoint<Scalar>& out) noexcept {
    const int w = cam_.width(), h = cam_.height();
    if (depth.type() != CV_16UC1 || depth.cols != w || depth.rows != h) return DeprojectionStatus::BadImage;
    if (!detail::all_finite(pixel) || !cam_.in_image(pixel)) return DeprojectionStatus::OutsideImage;
    const int pu = static_cast<int>(std::lround(pixel.x())), pv = static_cast<int>(std::lround(pixel.y()));
    switch (strategy) {
      case DepthStrategy::AtPixel: {
        const Scalar z = read(depth, pu, pv);
        if (!valid_depth(z)) return DeprojectionStatus::NoDepth;
        return finish(pixel, z, depth_sigma(p_.noise, z), 1, out);
      }
      case DepthStrategy::WindowMedian: {
        const int hw = p_.median_half_window;
        std::size_t k = 0;
        for (int v = std::max(0, pv - hw); v <= std::min(h - 1, pv + hw); ++v)
          for (int u = std::max(0, pu - hw); u <= std::min(w - 1, pu + hw); ++u) {
            const Scalar z = read(depth, u, v);
            if (valid_depth(z)) window_[k++] = z;
          }
        if (k == 0) return DeprojectionStatus::NoDepth;
        std::nth_element(window_.begin(), window_.begin() + static_cast<std::ptrdiff_t>(k / 2),
                         window_.begin() + static_cast<std::ptrdiff_t>(k));
        const Scalar z = window_[k / 2];
        // The median of k Gaussian samples has σ ≈ 1.2533 σ/√k.
        const Scalar sz = depth_sigma(p_.noise, z) * Scalar(1.2533) / std::sqrt(Scalar(k));
        return finish(pixel, z, sz, static_cast<int>(k), out);
      }
      case DepthStrategy::BoxCentroid: {
        if (box.width <= 0 || box.height <= 0) return DeprojectionStatus::NoRegion;
        const int cu = box.x + box.width / 2, cv_ = box.y + box.height / 2;
        if (cu < 0 || cv_ < 0 || cu >= w || cv_ >= h) return DeprojectionStatus::OutsideImage;
        const Scalar z = read(depth, cu, cv_);
        if (!valid_depth(z)) return DeprojectionStatus::NoDepth;
        return finish(pixel, z, depth_sigma(p_.noise, z), 1, out);
      }
      case DepthStrategy::PlaneFit: return plane_fit(pixel, depth, box, out);
    }
    return DeprojectionStatus::NoDepth;
  }

  /**
   * @brief Fits the stack-top plane (world frame) to the depth pixels of @p box, shrunk by
   * plane_box_margin and evenly subsampled to at most plane_max_points (per frame).
   * @param[in]  depth  CV_16UC1 depth aligned to this camera
   * @param[in]  box    the region (pixels), e.g. the envelope bounding box
   * @param[out] result the fit (status Ok on success)
   * @return Ok, NoRegion, OutsideImage, BadImage, NoDepth (no valid pixel) or PlaneFitFailed.
   */
  DeprojectionStatus fit_region_plane(const cv::Mat& depth, const cv::Rect& box,
                                      PlaneFitResult<Scalar>& result) noexcept {
    const int w = cam_.width(), h = cam_.height();
    if (depth.type() != CV_16UC1 || depth.cols != w || depth.rows != h) return DeprojectionStatus::BadImage;
    if (box.width <= 0 || box.height <= 0) return DeprojectionStatus::NoRegion;
    const int m = p_.plane_box_margin;
    const int u0 = std::max(0, box.x + m), v0 = std::max(0, box.y + m);
    const int u1 = std::min(w, box.x + box.width - m), v1 = std::min(h, box.y + box.height - m);
    if (u1 <= u0 || v1 <= v0) return DeprojectionStatus::OutsideImage;
    const double area = double(u1 - u0) * double(v1 - v0);
    const int stride =
        std::max(1, static_cast<int>(std::ceil(std::sqrt(area / double(p_.plane_max_points)))));
    std::size_t n = 0;
    const Vector3Type t = T_.translation();
    for (int v = v0; v < v1 && n < plane_pts_.size(); v += stride) {
      for (int u = u0; u < u1 && n < plane_pts_.size(); u += stride) {
        const Scalar z = read(depth, u, v);
        const std::size_t i =
            static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u);
        if (!valid_depth(z) || !lens_ok_[i]) continue;
        plane_pts_[n++] =
            t + z * Vector3Type(Scalar(rays_[3 * i]), Scalar(rays_[3 * i + 1]), Scalar(rays_[3 * i + 2]));
      }
    }
    if (n == 0) return DeprojectionStatus::NoDepth;
    // Orient the normal toward the camera: the stack top faces it.
    const Vector3Type up = -(T_.linear() * Vector3Type::UnitZ());
    result = fit_plane(plane_pts_.data(), n, p_.plane, up);
    return result.status == PlaneFitStatus::Ok ? DeprojectionStatus::Ok : DeprojectionStatus::PlaneFitFailed;
  }

 private:
  Scalar read(const cv::Mat& depth, int u, int v) const noexcept {
    return scale_ * Scalar(depth.ptr<std::uint16_t>(v)[u]);
  }
  bool valid_depth(Scalar z) const noexcept { return z >= p_.min_depth && z <= p_.max_depth; }

  DeprojectionStatus plane_fit(const Vector2Type& pixel, const cv::Mat& depth, const cv::Rect& box,
                               DeprojectedPoint<Scalar>& out) noexcept {
    PlaneFitResult<Scalar> fit;
    const DeprojectionStatus st = fit_region_plane(depth, box, fit);
    if (st != DeprojectionStatus::Ok) return st;
    const auto ray = cam_.pixel_to_ray(pixel);
    if (!ray) return DeprojectionStatus::OutsideLens;
    // Ray P(z) = t + z·R·ray (z = camera-frame depth) meets n·P = offset at
    // z = (offset − n·t)/(n·R·ray).
    const Vector3Type d = T_.linear() * *ray;
    const Scalar nd = fit.plane.normal.dot(d);
    if (!(std::abs(nd) > Scalar(1e-6))) return DeprojectionStatus::RayParallel;
    const Scalar z = (fit.plane.offset - fit.plane.normal.dot(T_.translation())) / nd;
    if (!valid_depth(z)) return DeprojectionStatus::RayParallel;
    // The plane's offset error moves the intersection by σ_offset/|n·d| in z.
    const Scalar sz = fit.offset_sigma / std::abs(nd);
    return finish(pixel, z, sz, fit.inliers, out);
  }

  DeprojectionStatus finish(const Vector2Type& pixel, Scalar z, Scalar sigma_z, int support,
                            DeprojectedPoint<Scalar>& out) const noexcept {
    const auto ray = cam_.pixel_to_ray(pixel);
    if (!ray) return DeprojectionStatus::OutsideLens;
    out.camera = z * *ray;
    out.world = T_ * out.camera;
    out.depth = z;
    out.depth_sigma = sigma_z;
    const Matrix3<Scalar> C = point_covariance<Scalar>(*ray, z, sigma_z, p_.noise.pixel_sigma,
                                                       cam_.intrinsics().fx, cam_.intrinsics().fy);
    out.world_covariance = T_.linear() * C * T_.linear().transpose();
    out.world_sigma = axis_sigmas(out.world_covariance);
    out.support = support;
    return DeprojectionStatus::Ok;
  }

  CameraModel<Scalar> cam_;
  Pose<Scalar> T_;
  Scalar scale_;
  DeprojectionParams<Scalar> p_;
  std::vector<float> rays_;             // world-rotated undistorted rays R·(x', y', 1), 3 per pixel
  std::vector<std::uint8_t> lens_ok_;   // 1 where the lens model inverts the pixel
  std::vector<Scalar> window_;          // WindowMedian scratch
  std::vector<Vector3Type> plane_pts_;  // PlaneFit scratch
};

STACKPICK_DOUBLE_ALIAS(Deprojector);

}  // namespace stackpick
