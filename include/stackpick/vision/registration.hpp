/**
 * @file
 * @brief Depth-to-colour registration (thesis section 4.2): a depth image from a separate
 * depth camera, resampled onto the colour camera's pixel grid — the job rs2::align does.
 *
 * Algorithm (for every depth pixel (i, j) with a valid reading z):
 * 1. Footprint: the pixel's corners (i ∓ ½, j ∓ ½) are deprojected at depth z with the depth
 *    camera's (precomputed, undistorted) corner rays, P = z·(x', y', 1).
 * 2. Extrinsics: Q = colour_T_depth·P; the corners are projected with the colour camera
 *    (its lens model included), giving a rectangle of colour pixels [round(u_min),
 *    round(u_max)] × [round(v_min), round(v_max)], clipped to the image. Splatting the
 *    footprint rather than the centre leaves no gaps when the colour grid is finer.
 * 3. Occlusion: every colour pixel keeps the *nearest* colour-frame depth that lands on it
 *    (a z-buffer), so background seen by the depth camera but hidden from the colour camera
 *    never overwrites the foreground. The value stored is the colour-frame z (the mean of
 *    the corners' z), the depth a colour-aligned depth image is defined by.
 * 4. Holes: colour pixels that received nothing (occlusion shadows, sensor holes) and whose
 *    nearest valid pixel along the row or column is at most max_hole pixels away are filled:
 *    - Nearest: with that nearest pixel's depth; at equal distance the *farther* surface
 *      wins, because an occlusion shadow belongs to the background.
 *    - Bilinear: linearly between the nearest valid pixels on both sides of the row (else
 *      of the column) when the two agree within max_fill_step (no bridging of depth steps),
 *      otherwise as Nearest.
 *    rs2::align does steps 1–3 (with two corners, skipping footprints that touch the image
 *    border) and leaves holes empty (HoleFill::None here).
 *
 * A Registration is built once per depth/colour camera pair (configuration time: checks and
 * the corner-ray table); align() is then per frame: no allocation, no exception, a status.
 */
#pragma once

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "stackpick/core/scalar.hpp"
#include "stackpick/core/error.hpp"
#include "stackpick/geometry/pose.hpp"
#include "stackpick/vision/camera_file.hpp"
#include "stackpick/vision/camera_model.hpp"
#include "stackpick/vision/deprojection.hpp"

namespace stackpick {

/// How registration fills small holes in the aligned depth (see the file comment).
enum class HoleFill { None, Nearest, Bilinear };

/// Registration parameters. Defaults: close the one- or two-pixel gaps that resampling
/// and occlusion shadows of the reference cell leave, bridge no depth step.
template <typename Scalar_ = double>
struct RegistrationParams {
  using Scalar = Scalar_;
  HoleFill fill = HoleFill::Nearest;    ///< hole-filling method
  int max_hole = 2;                     ///< fill only holes whose nearest valid pixel is ≤ this far, px
  Scalar max_fill_step = Scalar(0.01);  ///< Bilinear: the two sides must agree within this, m
  Scalar min_depth = Scalar(0.1);       ///< depth readings below are ignored, m
  Scalar max_depth = Scalar(10.0);      ///< depth readings above are ignored, m
  /// Splats landing on one colour pixel within this of the nearest one are the same
  /// surface and are averaged; farther ones are occluded, m. rs2::align keeps the minimum
  /// alone (tolerance 0), which biases noisy depth toward the camera by about half a
  /// noise σ wherever two or more depth pixels land on one colour pixel; 10 mm is 5σ of
  /// a D455 at 1 m and well below the cell's smallest occluding step (the 30 mm rails).
  Scalar surface_tolerance = Scalar(0.01);
};

STACKPICK_DOUBLE_ALIAS(RegistrationParams);

/// Outcome of a per-frame align() call.
enum class RegistrationStatus {
  Ok,        ///< aligned depth written
  BadImage,  ///< input or output image of the wrong type or size (nothing written)
};

/**
 * @brief Aligns depth images of one depth camera to the grid of one colour camera.
 */
template <typename Scalar_ = double>
class Registration {
 public:
  using Scalar = Scalar_;
  using Vector2Type = Eigen::Matrix<Scalar, 2, 1>;
  using Vector3Type = Vector3<Scalar>;

  /**
   * @brief Precomputes the depth camera's corner rays (configuration time).
   * @param[in] depth_camera  intrinsics of the depth stream
   * @param[in] color_camera  intrinsics of the colour stream (the output grid)
   * @param[in] color_T_depth depth-camera points → colour-camera points, rigid
   * @param[in] depth_scale   metres per depth unit (input and output)
   * @param[in] params        hole filling and valid depth range
   * @throws InvalidArgument naming "color_T_depth", "depth_scale" or "params.<field>".
   */
  Registration(const CameraModel<Scalar>& depth_camera, const CameraModel<Scalar>& color_camera,
               const Pose<Scalar>& color_T_depth, Scalar depth_scale,
               const RegistrationParams<Scalar>& params = {})
      : depth_(depth_camera), color_(color_camera), T_(color_T_depth), scale_(depth_scale), p_(params) {
    validate_pose(T_, "color_T_depth");
    STACKPICK_CHECK(std::isfinite(depth_scale) && depth_scale > Scalar(0), "depth_scale",
                    "must be finite and positive");
    STACKPICK_CHECK(p_.max_hole >= 0 && p_.max_hole <= 64, "params.max_hole", "must be in [0, 64]");
    STACKPICK_CHECK(std::isfinite(p_.max_fill_step) && p_.max_fill_step >= Scalar(0), "params.max_fill_step",
                    "must be finite and >= 0");
    STACKPICK_CHECK(std::isfinite(p_.surface_tolerance) && p_.surface_tolerance >= Scalar(0),
                    "params.surface_tolerance", "must be finite and >= 0");
    STACKPICK_CHECK(std::isfinite(p_.min_depth) && std::isfinite(p_.max_depth) && p_.min_depth > Scalar(0) &&
                        p_.max_depth > p_.min_depth,
                    "params.min_depth", "need 0 < min_depth < max_depth, finite");
    const int w = depth_.width() + 1, h = depth_.height() + 1;
    corners_.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), Corner{});
    for (int j = 0; j < h; ++j)
      for (int i = 0; i < w; ++i) {
        const auto ray = depth_.pixel_to_ray(Vector2Type(Scalar(i) - Scalar(0.5), Scalar(j) - Scalar(0.5)));
        Corner& c =
            corners_[static_cast<std::size_t>(j) * static_cast<std::size_t>(w) + static_cast<std::size_t>(i)];
        if (ray) c = Corner{ray->x(), ray->y(), true};
      }
    zbuf_.assign(static_cast<std::size_t>(color_.width()) * static_cast<std::size_t>(color_.height()), 0.0f);
    zsum_.assign(zbuf_.size(), 0.0f);
    zcount_.assign(zbuf_.size(), 0);
    splats_.assign(static_cast<std::size_t>(depth_.width()) * static_cast<std::size_t>(depth_.height()),
                   Splat{});
    output_.create(color_.height(), color_.width(), CV_16UC1);
  }

  /**
   * @brief The registration for a camera file's depth stream (configuration time).
   * @throws InvalidArgument "depth_intrinsics" when the file has no separate depth stream.
   */
  static Registration from_camera_file(const CameraFile& file,
                                       const RegistrationParams<Scalar>& params = {}) {
    STACKPICK_CHECK(file.depth_intrinsics.has_value() && file.color_T_depth.has_value(), "depth_intrinsics",
                    "the camera file has no separate depth stream (depth_* keys and color_T_depth)");
    return Registration(CameraModel<Scalar>(cast_intrinsics<Scalar>(*file.depth_intrinsics)),
                        CameraModel<Scalar>(cast_intrinsics<Scalar>(file.intrinsics)),
                        Pose<Scalar>(file.color_T_depth->template cast<Scalar>()),
                        static_cast<Scalar>(file.depth_scale), params);
  }

  const CameraModel<Scalar>& depth_camera() const noexcept { return depth_; }  ///< the depth stream
  const CameraModel<Scalar>& color_camera() const noexcept { return color_; }  ///< the output grid
  const Pose<Scalar>& color_T_depth() const noexcept { return T_; }            ///< extrinsics

  /**
   * @brief Configuration-time check of a depth image for this registration.
   * @throws InvalidArgument naming @p name for an empty, 8-bit, non-CV_16UC1 image or one
   *         whose size differs from the depth camera's.
   */
  void check_depth_image(const cv::Mat& depth, const std::string& name = "depth") const {
    validate_depth_image(depth, depth_.width(), depth_.height(), name);
  }

  /// The aligned depth written by align(const cv::Mat&): CV_16UC1 of the colour size.
  const cv::Mat& output() const noexcept { return output_; }

  /// @brief Aligns @p depth into the internal output() buffer (per frame; no allocation).
  RegistrationStatus align(const cv::Mat& depth) noexcept { return align(depth, output_); }

  /**
   * @brief Aligns @p depth onto the colour grid (per frame; no allocation).
   * @param[in]  depth CV_16UC1 of the depth camera's size, depth units
   * @param[out] out   CV_16UC1 of the colour camera's size, preallocated; colour-frame z in
   *                   the same depth units, 0 where there is no data
   * @return Ok, or BadImage for a wrongly typed or sized image (then nothing is written).
   */
  RegistrationStatus align(const cv::Mat& depth, cv::Mat& out) noexcept {
    const int dw = depth_.width(), dh = depth_.height(), cw = color_.width(), ch = color_.height();
    if (depth.type() != CV_16UC1 || depth.cols != dw || depth.rows != dh) return RegistrationStatus::BadImage;
    if (out.type() != CV_16UC1 || out.cols != cw || out.rows != ch || out.data == depth.data)
      return RegistrationStatus::BadImage;
    constexpr float empty = std::numeric_limits<float>::infinity();
    std::fill(zbuf_.begin(), zbuf_.end(), empty);
    std::size_t nsplat = 0;
    const Matrix3<Scalar> R = T_.linear();
    const Vector3Type t = T_.translation();
    const std::size_t cstride = static_cast<std::size_t>(dw) + 1;
    for (int j = 0; j < dh; ++j) {
      const std::uint16_t* row = depth.ptr<std::uint16_t>(j);
      for (int i = 0; i < dw; ++i) {
        if (row[i] == 0) continue;
        const Scalar z = scale_ * Scalar(row[i]);
        if (!(z >= p_.min_depth && z <= p_.max_depth)) continue;
        const Corner& a = corners_[static_cast<std::size_t>(j) * cstride + static_cast<std::size_t>(i)];
        const Corner& b =
            corners_[static_cast<std::size_t>(j + 1) * cstride + static_cast<std::size_t>(i + 1)];
        if (!a.ok || !b.ok) continue;
        const Vector3Type qa = R * Vector3Type(a.x * z, a.y * z, z) + t;
        const Vector3Type qb = R * Vector3Type(b.x * z, b.y * z, z) + t;
        const auto pa = color_.project(qa);
        const auto pb = color_.project(qb);
        if (!pa || !pb) continue;
        const int u0 = std::max(0, static_cast<int>(std::lround(std::min(pa->x(), pb->x()))));
        const int u1 = std::min(cw - 1, static_cast<int>(std::lround(std::max(pa->x(), pb->x()))));
        const int v0 = std::max(0, static_cast<int>(std::lround(std::min(pa->y(), pb->y()))));
        const int v1 = std::min(ch - 1, static_cast<int>(std::lround(std::max(pa->y(), pb->y()))));
        const float zc = static_cast<float>(Scalar(0.5) * (qa.z() + qb.z()));
        if (u0 > u1 || v0 > v1) continue;
        splats_[nsplat++] = Splat{u0, u1, v0, v1, zc};
        for (int v = v0; v <= v1; ++v) {
          float* zr = zbuf_.data() + static_cast<std::size_t>(v) * static_cast<std::size_t>(cw);
          for (int u = u0; u <= u1; ++u) zr[u] = std::min(zr[u], zc);
        }
      }
    }
    // Second pass: average the splats of the nearest surface at each pixel (see
    // RegistrationParams::surface_tolerance).
    if (p_.surface_tolerance > Scalar(0)) {
      const float tol = static_cast<float>(p_.surface_tolerance);
      std::fill(zsum_.begin(), zsum_.end(), 0.0f);
      std::fill(zcount_.begin(), zcount_.end(), std::uint16_t(0));
      for (std::size_t k = 0; k < nsplat; ++k) {
        const Splat& sp = splats_[k];
        for (int v = sp.v0; v <= sp.v1; ++v) {
          const std::size_t r = static_cast<std::size_t>(v) * static_cast<std::size_t>(cw);
          for (int u = sp.u0; u <= sp.u1; ++u) {
            const std::size_t idx = r + static_cast<std::size_t>(u);
            if (sp.z <= zbuf_[idx] + tol) {
              zsum_[idx] += sp.z;
              ++zcount_[idx];
            }
          }
        }
      }
      for (std::size_t idx = 0; idx < zbuf_.size(); ++idx)
        if (zcount_[idx] > 0) zbuf_[idx] = zsum_[idx] / static_cast<float>(zcount_[idx]);
    }
    const float inv_scale = static_cast<float>(Scalar(1) / scale_);
    for (int v = 0; v < ch; ++v) {
      std::uint16_t* o = out.ptr<std::uint16_t>(v);
      const float* zr = zbuf_.data() + static_cast<std::size_t>(v) * static_cast<std::size_t>(cw);
      for (int u = 0; u < cw; ++u) {
        float z = zr[u];
        if (z == empty && p_.fill != HoleFill::None && p_.max_hole > 0) z = fill_value(u, v);
        o[u] = z == empty ? std::uint16_t(0) : to_units(z * inv_scale);
      }
    }
    return RegistrationStatus::Ok;
  }

 private:
  struct Corner {
    Scalar x = 0, y = 0;
    bool ok = false;
  };
  struct Splat {  // one depth pixel's footprint on the colour grid and its z
    int u0 = 0, u1 = -1, v0 = 0, v1 = -1;
    float z = 0;
  };

  static std::uint16_t to_units(float units) noexcept {
    const float r = std::nearbyint(units);
    return r < 1.0f ? std::uint16_t(1)
                    : (r > 65535.0f ? std::uint16_t(65535) : static_cast<std::uint16_t>(r));
  }

  /// Scans from (u, v) along (du, dv) for the nearest splatted pixel within max_hole.
  void scan(int u, int v, int du, int dv, int& dist, float& z) const noexcept {
    const int cw = color_.width(), ch = color_.height();
    dist = 0;
    z = std::numeric_limits<float>::infinity();
    for (int k = 1; k <= p_.max_hole; ++k) {
      const int uu = u + k * du, vv = v + k * dv;
      if (uu < 0 || vv < 0 || uu >= cw || vv >= ch) return;
      const float zz =
          zbuf_[static_cast<std::size_t>(vv) * static_cast<std::size_t>(cw) + static_cast<std::size_t>(uu)];
      if (zz != std::numeric_limits<float>::infinity()) {
        dist = k;
        z = zz;
        return;
      }
    }
  }

  float fill_value(int u, int v) const noexcept {
    int dl, dr, du, dd;
    float zl, zr, zu, zd;
    scan(u, v, -1, 0, dl, zl);
    scan(u, v, 1, 0, dr, zr);
    scan(u, v, 0, -1, du, zu);
    scan(u, v, 0, 1, dd, zd);
    const float step = static_cast<float>(p_.max_fill_step);
    if (p_.fill == HoleFill::Bilinear) {
      if (dl && dr && std::abs(zl - zr) <= step) return zl + (zr - zl) * float(dl) / float(dl + dr);
      if (du && dd && std::abs(zu - zd) <= step) return zu + (zd - zu) * float(du) / float(du + dd);
    }
    // Nearest; at equal distance the farther surface (occlusion shadows are background).
    int best_d = std::numeric_limits<int>::max();
    float best_z = std::numeric_limits<float>::infinity();
    const int ds[4] = {dl, dr, du, dd};
    const float zs[4] = {zl, zr, zu, zd};
    for (int k = 0; k < 4; ++k) {
      if (ds[k] == 0) continue;
      if (ds[k] < best_d || (ds[k] == best_d && zs[k] > best_z)) {
        best_d = ds[k];
        best_z = zs[k];
      }
    }
    return best_z;
  }

  CameraModel<Scalar> depth_, color_;
  Pose<Scalar> T_;
  Scalar scale_;
  RegistrationParams<Scalar> p_;
  std::vector<Corner> corners_;  // undistorted rays of the depth pixels' corners, (W+1)×(H+1)
  std::vector<float> zbuf_;      // per-frame z-buffer on the colour grid, metres
  std::vector<float> zsum_;      // sum of the nearest surface's splats per colour pixel
  std::vector<std::uint16_t> zcount_;
  std::vector<Splat> splats_;  // this frame's footprints (second pass), one per depth pixel
  cv::Mat output_;
};

STACKPICK_DOUBLE_ALIAS(Registration);

}  // namespace stackpick
