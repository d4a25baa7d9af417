/**
 * @file
 * @brief The RGB-D renderer of the simulated cell: exact ray casting of the analytic
 * scene (axis-aligned boxes on the belt plane) through vision's CameraModel, adaptive
 * supersampling where pixel coverage is mixed, Lambertian shading, then the colour and
 * depth sensor models; with the frame's exact ground truth.
 *
 * Method, per frame:
 * 1. The scene at time t becomes world-frame boxes (scene_boxes()).
 * 2. Each box's image footprint (its 12 edges, subdivided and projected with
 *    CameraModel::project) is binned into 16×16-pixel tiles, so a ray tests only the
 *    boxes that can cover its tile.
 * 3. Every box edge next to a face turned toward the camera is projected and walked in
 *    ¼-pixel steps; the pixels it passes within ¼ px of are marked "mixed". Inside a
 *    marked pixel the colour is the mean of n×n samples on an "n-rooks" grid (every
 *    sample has its own x and its own y offset, so edges near an image axis are resolved
 *    to 1/n² px); elsewhere one ray
 *    through the pixel centre is exact, because the pixel sees one flat face whose shading
 *    varies smoothly. A 0.5 px notch therefore shows as partial coverage, not as a
 *    0/1 coin toss.
 * 4. Rays are the camera's own (pixel_to_ray at pixel centres, and at pixel corners
 *    bilinearly interpolated for sub-samples), so projected points and rendered edges
 *    agree with CameraModel to ray-interpolation accuracy (exact without distortion).
 * 5. Depth is the ray's camera-frame z at the pixel centre (exact), then the depth sensor
 *    model; a separate depth camera casts its own rays from its own pose. Unless the
 *    sensor resolves thin protrusions (DepthSensorParams::protrusions), the rays near a
 *    notch are cast a second time against the scene with every notch moved back into
 *    its stack, and sensor.hpp's protrusion_depth() decides what the sensor sees.
 *
 * The renderer owns per-camera ray tables (built at construction, the configuration-time
 * cost); render() allocates its images and is deterministic for a given seed.
 *
 * Over 500 lines: the ray tables, tile binning, edge marking and shading in detail:: are
 * the renderer's own pieces and are used nowhere else.
 */
#pragma once

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "stackpick/core/error.hpp"
#include "stackpick/geometry/pose.hpp"
#include "stackpick/geometry/types.hpp"
#include "stackpick/sim/ground_truth.hpp"
#include "stackpick/sim/scene.hpp"
#include "stackpick/sim/sensor.hpp"
#include "stackpick/vision/camera_file.hpp"
#include "stackpick/vision/camera_model.hpp"

namespace stackpick {

/**
 * @brief A depth stream with its own intrinsics and pose (unaligned depth, thesis 4.2
 * "registration"). Defaults: a D455-like 848×480 depth imager with the colour camera's
 * field of view, 59 mm to the side of the colour sensor.
 */
struct DepthCameraSetup {
  CameraIntrinsicsd intrinsics{848, 480, 424.0, 424.0, 424.0, 240.0, DistortionModel::None, {}};
  /// Maps depth-camera points to colour-camera points (the camera file's `color_T_depth`).
  Posed color_T_depth = Posed(Eigen::Translation3d(-0.059, 0.0, 0.0));
};

/// @brief One rendered RGB-D frame with its ground truth.
struct RgbdFrame {
  double timestamp = 0;  ///< s
  cv::Mat color;         ///< CV_8UC3 BGR, colour camera grid
  cv::Mat depth;         ///< CV_16UC1, depth_scale units, depth-stream grid (= colour grid when aligned)
  cv::Mat radiance;      ///< CV_32FC3 linear noiseless radiance (white top face = 1), colour grid
  /// CV_32FC1 camera-frame z at each pixel centre that the depth sensor's matching
  /// reports before its noise, m, depth-stream grid; 0 = nothing: the exact geometry,
  /// with thin protrusions as DepthSensorParams::protrusions says (absent by default).
  cv::Mat depth_ideal;
  FrameTruth truth;       ///< exact ground truth (colour camera)
  ExposureInfo exposure;  ///< the exposure the colour frame was taken with
  int mixed_pixels = 0;   ///< pixels that were supersampled
  cv::Mat mixed;          ///< CV_8UC1, colour grid: 1 where the pixel was supersampled
};

namespace detail {

/// Per-camera ray tables: world-frame ray directions scaled so that camera z = 1 (the
/// ray parameter is then the camera-frame depth), at pixel centres and pixel corners.
class RayTable {
 public:
  RayTable(const CameraModeld& model, const Posed& world_T_camera)
      : model_(model), world_T_camera_(world_T_camera) {
    camera_T_world_ = world_T_camera.inverse();
    const int W = model.width(), H = model.height();
    const Eigen::Matrix3d R = world_T_camera.linear();
    origin_ = world_T_camera.translation().cast<float>();
    auto fill = [&](std::vector<float>& dst, int w, int h, double off) {
      dst.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3,
                 std::numeric_limits<float>::quiet_NaN());
      for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
          const auto ray = model.pixel_to_ray(Eigen::Vector2d(i + off, j + off));
          if (!ray) continue;
          const Eigen::Vector3d d = R * *ray;
          float* p =
              &dst[(static_cast<std::size_t>(j) * static_cast<std::size_t>(w) + static_cast<std::size_t>(i)) *
                   3];
          p[0] = static_cast<float>(d.x());
          p[1] = static_cast<float>(d.y());
          p[2] = static_cast<float>(d.z());
        }
    };
    fill(center_, W, H, 0.0);
    fill(corner_, W + 1, H + 1, -0.5);
  }

  const CameraModeld& model() const noexcept { return model_; }
  const Posed& world_T_camera() const noexcept { return world_T_camera_; }
  const Posed& camera_T_world() const noexcept { return camera_T_world_; }
  const Eigen::Vector3f& origin() const noexcept { return origin_; }
  const float* center(int u, int v) const noexcept {
    return &center_[(static_cast<std::size_t>(v) * static_cast<std::size_t>(model_.width()) +
                     static_cast<std::size_t>(u)) *
                    3];
  }
  /// Direction at sub-pixel offset (fu, fv) ∈ [0, 1]² from pixel (u, v)'s top-left corner.
  bool sub(int u, int v, float fu, float fv, Eigen::Vector3f& d) const noexcept {
    const std::size_t W1 = static_cast<std::size_t>(model_.width()) + 1;
    const float* a = &corner_[(static_cast<std::size_t>(v) * W1 + static_cast<std::size_t>(u)) * 3];
    const float* b = a + 3;
    const float* c = a + W1 * 3;
    const float* e = c + 3;
    for (int k = 0; k < 3; ++k)
      d[k] = (1 - fv) * ((1 - fu) * a[k] + fu * b[k]) + fv * ((1 - fu) * c[k] + fu * e[k]);
    return std::isfinite(d[0]) && std::isfinite(d[1]) && std::isfinite(d[2]);
  }

 private:
  CameraModeld model_;
  Posed world_T_camera_;
  Posed camera_T_world_;
  Eigen::Vector3f origin_{};
  std::vector<float> center_, corner_;
};

/// A box in float with the index of its SceneBox.
struct CastBox {
  Eigen::Vector3f lo, hi;
};

struct Hit {
  float t = std::numeric_limits<float>::infinity();
  int box = -2;  ///< −1: belt, −2: nothing
  int axis = 2, sign = 1;
};

/// The boxes each 16×16 tile has to test (compressed rows).
struct TileBins {
  static constexpr int kTile = 16;
  int tiles_x = 0, tiles_y = 0;
  std::vector<int> start;  ///< tiles_x·tiles_y + 1 offsets into items
  std::vector<std::uint16_t> items;
  const std::uint16_t* begin(int u, int v) const noexcept {
    return items.data() + start[static_cast<std::size_t>((v / kTile) * tiles_x + u / kTile)];
  }
  const std::uint16_t* end(int u, int v) const noexcept {
    return items.data() + start[static_cast<std::size_t>((v / kTile) * tiles_x + u / kTile) + 1];
  }
};

/// Corner c (bits: x, y, z from lo/hi) of a box.
inline Eigen::Vector3d box_corner(const SceneBox& b, int c) {
  return Eigen::Vector3d((c & 1) ? b.max.x() : b.min.x(), (c & 2) ? b.max.y() : b.min.y(),
                         (c & 4) ? b.max.z() : b.min.z());
}

/// The 12 edges of a box as corner pairs, with the two faces (axis, sign) each one borders.
struct BoxEdge {
  int c0, c1;
  int axis_a, sign_a, axis_b, sign_b;
};
inline const std::array<BoxEdge, 12>& box_edges() {
  static const std::array<BoxEdge, 12> edges = [] {
    std::array<BoxEdge, 12> e{};
    int n = 0;
    for (int axis = 0; axis < 3; ++axis) {
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      for (int sa = 0; sa < 2; ++sa)
        for (int sb = 0; sb < 2; ++sb) {
          const int base = (sa << a) | (sb << b);
          e[static_cast<std::size_t>(n++)] =
              BoxEdge{base, base | (1 << axis), a, sa ? 1 : -1, b, sb ? 1 : -1};
        }
    }
    return e;
  }();
  return edges;
}

/// True when the face (axis, sign) of box @p b is turned toward the point @p c.
inline bool face_toward(const SceneBox& b, int axis, int sign, const Eigen::Vector3d& c) {
  const double plane = sign > 0 ? b.max[axis] : b.min[axis];
  return sign * (c[axis] - plane) > 0;
}

/// Projects the segment p0→p1 (world) as a polyline of points no more than ~8 px apart;
/// empty when part of it cannot be projected (behind the camera).
inline std::vector<Eigen::Vector2d> project_polyline(const RayTable& view, const Eigen::Vector3d& p0,
                                                     const Eigen::Vector3d& p1) {
  std::vector<Eigen::Vector2d> pts;
  const auto& T = view.camera_T_world();
  const bool distorted = view.model().intrinsics().model != DistortionModel::None;
  const int coarse = 8;
  double len = 0;
  std::optional<Eigen::Vector2d> prev;
  for (int i = 0; i <= coarse; ++i) {
    const auto q = view.model().project(T * (p0 + (p1 - p0) * (double(i) / coarse)));
    if (!q) return {};
    if (prev) len += (*q - *prev).norm();
    prev = q;
  }
  // Without distortion a straight edge projects to a straight segment (pinhole); with it,
  // subdivide so the chord error stays far below the ¼ px marking margin.
  const int n = distorted ? std::clamp(static_cast<int>(std::ceil(len / 8.0)), coarse, 4096) : 1;
  for (int i = 0; i <= n; ++i) {
    const auto q = view.model().project(T * (p0 + (p1 - p0) * (double(i) / n)));
    if (!q) return {};
    pts.push_back(*q);
  }
  return pts;
}

/// Liang–Barsky clip of a 2-D segment to [x0, x1] × [y0, y1]; false when outside.
inline bool clip_segment(Eigen::Vector2d& a, Eigen::Vector2d& b, double x0, double y0, double x1, double y1) {
  double t0 = 0, t1 = 1;
  const Eigen::Vector2d d = b - a;
  const double p[4] = {-d.x(), d.x(), -d.y(), d.y()};
  const double q[4] = {a.x() - x0, x1 - a.x(), a.y() - y0, y1 - a.y()};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0) {
      if (q[i] < 0) return false;
      continue;
    }
    const double r = q[i] / p[i];
    if (p[i] < 0) {
      if (r > t1) return false;
      t0 = std::max(t0, r);
    } else {
      if (r < t0) return false;
      t1 = std::min(t1, r);
    }
  }
  const Eigen::Vector2d a0 = a;
  a = a0 + t0 * d;
  b = a0 + t1 * d;
  return true;
}

/// Marks the pixels within ¼ px of segment a→b in @p mask (CV_8U).
inline void mark_segment(cv::Mat& mask, Eigen::Vector2d a, Eigen::Vector2d b) {
  if (!clip_segment(a, b, -1.0, -1.0, mask.cols, mask.rows)) return;
  const double len = (b - a).norm();
  const int steps = static_cast<int>(std::ceil(len / 0.25)) + 1;
  for (int s = 0; s <= steps; ++s) {
    const Eigen::Vector2d p = a + (b - a) * (double(s) / steps);
    for (int k = 0; k < 4; ++k) {
      const int u = static_cast<int>(std::floor(p.x() + ((k & 1) ? 0.75 : 0.25)));
      const int v = static_cast<int>(std::floor(p.y() + ((k & 2) ? 0.75 : 0.25)));
      if (u >= 0 && v >= 0 && u < mask.cols && v < mask.rows) mask.at<std::uint8_t>(v, u) = 1;
    }
  }
}

/// Bins the boxes into tiles by their projected footprint (conservative, 2 px margin).
inline TileBins bin_boxes(const RayTable& view, const std::vector<SceneBox>& boxes) {
  TileBins bins;
  const int W = view.model().width(), H = view.model().height(), K = TileBins::kTile;
  bins.tiles_x = (W + K - 1) / K;
  bins.tiles_y = (H + K - 1) / K;
  std::vector<std::vector<std::uint16_t>> lists(static_cast<std::size_t>(bins.tiles_x * bins.tiles_y));
  for (std::size_t bi = 0; bi < boxes.size(); ++bi) {
    double u0 = 1e300, v0 = 1e300, u1 = -1e300, v1 = -1e300;
    bool whole = false;
    for (const BoxEdge& e : box_edges()) {
      const Eigen::Vector3d p0 = box_corner(boxes[bi], e.c0), p1 = box_corner(boxes[bi], e.c1);
      for (int i = 0; i <= 8 && !whole; ++i) {
        const auto q = view.model().project(view.camera_T_world() * (p0 + (p1 - p0) * (i / 8.0)));
        if (!q) {
          whole = true;
          break;
        }
        u0 = std::min(u0, q->x());
        u1 = std::max(u1, q->x());
        v0 = std::min(v0, q->y());
        v1 = std::max(v1, q->y());
      }
    }
    int tu0 = 0, tv0 = 0, tu1 = bins.tiles_x - 1, tv1 = bins.tiles_y - 1;
    if (!whole) {
      if (u1 < -3 || v1 < -3 || u0 > W + 2 || v0 > H + 2) continue;
      tu0 = std::max(0, static_cast<int>(std::floor((u0 - 2.5) / K)));
      tv0 = std::max(0, static_cast<int>(std::floor((v0 - 2.5) / K)));
      tu1 = std::min(bins.tiles_x - 1, static_cast<int>(std::floor((u1 + 2.5) / K)));
      tv1 = std::min(bins.tiles_y - 1, static_cast<int>(std::floor((v1 + 2.5) / K)));
    }
    for (int ty = tv0; ty <= tv1; ++ty)
      for (int tx = tu0; tx <= tu1; ++tx)
        lists[static_cast<std::size_t>(ty * bins.tiles_x + tx)].push_back(static_cast<std::uint16_t>(bi));
  }
  bins.start.assign(lists.size() + 1, 0);
  for (std::size_t i = 0; i < lists.size(); ++i) {
    bins.start[i + 1] = bins.start[i] + static_cast<int>(lists[i].size());
    bins.items.insert(bins.items.end(), lists[i].begin(), lists[i].end());
  }
  return bins;
}

/// Nearest surface along o + t·d: the belt plane z = 0 or one of the tile's boxes.
inline Hit cast(const Eigen::Vector3f& o, const Eigen::Vector3f& d, const CastBox* boxes,
                const std::uint16_t* first, const std::uint16_t* last) noexcept {
  Hit h;
  if (d.z() < 0) {
    h.t = -o.z() / d.z();
    h.box = -1;
  }
  if (first == last) return h;
  const Eigen::Vector3f inv = safe_inverse<float>(d);
  for (const std::uint16_t* it = first; it != last; ++it) {
    int axis, sign;
    if (ray_box<float>(o, inv, boxes[*it].lo, boxes[*it].hi, 0.0f, h.t, axis, sign)) {
      h.box = *it;
      h.axis = axis;
      h.sign = sign;
    }
  }
  return h;
}

/// Everything shade() needs about the frame.
struct ShadeContext {
  const std::vector<SceneBox>* boxes = nullptr;
  const std::vector<double>* brightness_prefix = nullptr;
  const CellScene* scene = nullptr;
  Eigen::Vector3d light{0, 0, 1};
  double ambient = 0.3;
  double inv_thickness = 1;
  double footprint_per_depth = 0;  ///< world size of one sample footprint per metre of depth
};

/// Lambertian shade of a face with normal ±e_axis: 1 for a top face.
inline double shade_factor(const ShadeContext& c, int axis, int sign) noexcept {
  const double ndotl = sign * c.light[axis];
  return c.ambient + (1.0 - c.ambient) * std::max(0.0, ndotl) / c.light.z();
}

/// Linear radiance (BGR) of the surface hit at world point p.
inline Eigen::Vector3f shade(const ShadeContext& c, const Hit& h, const Eigen::Vector3f& o,
                             const Eigen::Vector3f& d) {
  if (h.box == -2) return Eigen::Vector3f::Zero();
  const Eigen::Vector3d p = (o + h.t * d).cast<double>();
  if (h.box == -1) {
    Eigen::Vector3d r = c.scene->belt.albedo;
    const auto& g = c.scene->glare;
    if (g.enabled) {
      const double r2 = (p.head<2>() - g.center_xy).squaredNorm();
      // beyond 5σ the spot adds < 4e-6 of a white face: below one 12-bit step
      if (r2 < 25.0 * g.sigma * g.sigma) r.array() += g.peak * std::exp(-0.5 * r2 / (g.sigma * g.sigma));
    }
    return r.cast<float>();
  }
  const SceneBox& b = (*c.boxes)[static_cast<std::size_t>(h.box)];
  double k = shade_factor(c, h.axis, h.sign);
  if (b.kind == SurfaceKind::Envelopes && c.brightness_prefix && c.scene->line.envelope_variation > 0) {
    double q = (b.y_leading - p.y()) * c.inv_thickness;
    if (h.axis == 1) {
      q += h.sign > 0 ? 0.5 : -0.5;  // a face of one envelope: take that envelope
      k *= mean_envelope_brightness(*c.brightness_prefix, q, q);
    } else {
      const double half = 0.5 * c.footprint_per_depth * h.t * c.inv_thickness;
      // the box's own envelopes only (its neighbours may be a different stack)
      const double qa = std::max(q - half, static_cast<double>(b.first_envelope));
      const double qb = std::min(q + half, (b.y_leading - b.min.y()) * c.inv_thickness);
      k *= mean_envelope_brightness(*c.brightness_prefix, qa, std::max(qa, qb));
    }
  }
  return (b.albedo * k).cast<float>();
}

}  // namespace detail

/**
 * @brief Renders colour, depth and ground truth of the simulated cell (see the file
 * comment for the method).
 *
 * Invariant: the colour camera model, its pose and the sensor parameters were checked
 * by the constructor; render() then only needs a valid scene.
 */
class RgbdRenderer {
 public:
  /**
   * @param[in] color          colour stream intrinsics (default: the reference camera)
   * @param[in] world_T_camera colour camera mounting pose (default: docs/cell-model.md)
   * @param[in] color_sensor   colour sensor model
   * @param[in] depth_sensor   depth sensor model
   * @param[in] depth_camera   a separate depth stream; empty = depth aligned to colour
   * @throws InvalidArgument naming the field for unusable intrinsics, a non-rigid pose or
   *         bad sensor parameters.
   */
  explicit RgbdRenderer(const CameraIntrinsicsd& color = {},
                        const Posed& world_T_camera = CameraFile::default_world_T_camera(),
                        const ColorSensorParams& color_sensor = {},
                        const DepthSensorParams& depth_sensor = {},
                        const std::optional<DepthCameraSetup>& depth_camera = std::nullopt)
      : color_sensor_(checked(color_sensor)),
        depth_sensor_(checked(depth_sensor)),
        color_view_(CameraModeld(color), checked_pose(world_T_camera, "world_T_camera")),
        depth_camera_(depth_camera) {
    if (depth_camera_) {
      validate_pose(depth_camera_->color_T_depth, "color_T_depth");
      depth_view_.emplace(CameraModeld(depth_camera_->intrinsics),
                          world_T_camera * depth_camera_->color_T_depth);
    }
  }

  /// The colour camera model.
  const CameraModeld& color_camera() const noexcept { return color_view_.model(); }
  /// The depth stream's model (the colour one when depth is aligned).
  const CameraModeld& depth_camera() const noexcept {
    return depth_view_ ? depth_view_->model() : color_view_.model();
  }
  /// Colour camera mounting pose.
  const Posed& world_T_camera() const noexcept { return color_view_.world_T_camera(); }
  /// Depth camera pose in W (the colour pose when aligned).
  const Posed& world_T_depth() const noexcept {
    return depth_view_ ? depth_view_->world_T_camera() : color_view_.world_T_camera();
  }
  const ColorSensorParams& color_sensor() const noexcept { return color_sensor_; }
  const DepthSensorParams& depth_sensor() const noexcept { return depth_sensor_; }

  /// The camera file describing this rig (write it with save_camera_file()).
  CameraFile camera_file() const {
    CameraFile f;
    f.intrinsics = color_view_.model().intrinsics();
    f.depth_scale = depth_sensor_.depth_scale;
    f.world_T_camera = color_view_.world_T_camera();
    if (depth_camera_) {
      f.depth_intrinsics = depth_camera_->intrinsics;
      f.color_T_depth = depth_camera_->color_T_depth;
    }
    return f;
  }

  /**
   * @brief Renders the scene at time @p t.
   * @param[in] scene the cell (checked with validate_scene())
   * @param[in] t     time, s: the line has moved by v·t
   * @param[in] seed  noise seed; equal inputs and seed give identical images
   * @throws InvalidArgument for an unusable scene, or one with more than 65535 boxes.
   */
  RgbdFrame render(const CellScene& scene, double t, std::uint64_t seed = 1) const {
    RgbdFrame out;
    render(scene, t, seed, out);
    return out;
  }

  /**
   * @brief As render(), into @p out, reusing its images' memory when the sizes match
   * (what a simulation loop at camera rate wants).
   */
  void render(const CellScene& scene, double t, std::uint64_t seed, RgbdFrame& out) const {
    validate_scene(scene);
    STACKPICK_CHECK(std::isfinite(t), "t", "must be finite");
    const std::vector<SceneBox> boxes = scene_boxes(scene, t);
    STACKPICK_CHECK(boxes.size() < 65535, "scene", "too many boxes (at most 65534)");
    std::vector<detail::CastBox> cboxes(boxes.size());
    for (std::size_t i = 0; i < boxes.size(); ++i)
      cboxes[i] = {boxes[i].min.cast<float>(), boxes[i].max.cast<float>()};
    // The scene as a sensor blind to thin protrusions sees it: every notch back in its stack.
    const bool protrusion_blind = depth_sensor_.protrusions != ThinProtrusionDepth::Resolved;
    std::vector<detail::CastBox> dboxes;
    if (protrusion_blind) {
      dboxes = cboxes;
      for (std::size_t i = 0; i < boxes.size(); ++i)
        if (boxes[i].notch) {
          dboxes[i].lo.x() += static_cast<float>(boxes[i].protrusion);
          dboxes[i].hi.x() += static_cast<float>(boxes[i].protrusion);
        }
    }
    const std::vector<double> prefix = detail::envelope_brightness_prefix(scene.line, total_envelopes(scene));

    detail::ShadeContext ctx;
    ctx.boxes = &boxes;
    ctx.brightness_prefix = &prefix;
    ctx.scene = &scene;
    ctx.light = scene.lighting.direction.normalized();
    ctx.ambient = scene.lighting.ambient;
    ctx.inv_thickness = 1.0 / scene.line.envelope_thickness;

    out.timestamp = t;
    out.mixed_pixels = 0;
    const detail::RayTable& cv_ = color_view_;
    const int W = cv_.model().width(), H = cv_.model().height();
    const double f = 0.5 * (cv_.model().intrinsics().fx + cv_.model().intrinsics().fy);
    const detail::TileBins bins = detail::bin_boxes(cv_, boxes);
    std::vector<SceneBox> moved;  // the depth boxes as SceneBoxes, for binning
    if (protrusion_blind) {
      moved = boxes;
      for (std::size_t i = 0; i < moved.size(); ++i) {
        moved[i].min = dboxes[i].lo.cast<double>();
        moved[i].max = dboxes[i].hi.cast<double>();
      }
    }
    detail::TileBins dbins;
    std::vector<std::uint8_t> notch_tile;  // tiles where the two scenes can differ
    if (protrusion_blind) {
      dbins = detail::bin_boxes(cv_, moved);
      notch_tile.assign(static_cast<std::size_t>(bins.tiles_x * bins.tiles_y), 0);
      for (std::size_t ti = 0; ti < notch_tile.size(); ++ti) {
        for (int k = bins.start[ti]; k < bins.start[ti + 1]; ++k)
          if (boxes[bins.items[static_cast<std::size_t>(k)]].notch) notch_tile[ti] = 1;
        for (int k = dbins.start[ti]; k < dbins.start[ti + 1]; ++k)
          if (boxes[dbins.items[static_cast<std::size_t>(k)]].notch) notch_tile[ti] = 1;
      }
    }

    // Pixels with mixed coverage: near any projected edge of a camera-facing face.
    out.mixed.create(H, W, CV_8U);
    out.mixed.setTo(cv::Scalar(color_sensor_.supersample_all ? 1 : 0));
    cv::Mat& mixed = out.mixed;
    const int n = color_sensor_.edge_samples_per_axis;
    if (!color_sensor_.supersample_all && n > 1) {
      const Eigen::Vector3d c = cv_.world_T_camera().translation();
      for (const SceneBox& b : boxes)
        for (const detail::BoxEdge& e : detail::box_edges()) {
          if (!detail::face_toward(b, e.axis_a, e.sign_a, c) &&
              !detail::face_toward(b, e.axis_b, e.sign_b, c))
            continue;
          const auto poly =
              detail::project_polyline(cv_, detail::box_corner(b, e.c0), detail::box_corner(b, e.c1));
          for (std::size_t i = 1; i < poly.size(); ++i) detail::mark_segment(mixed, poly[i - 1], poly[i]);
        }
    }

    out.radiance.create(H, W, CV_32FC3);
    cv::Mat color_depth(H, W, CV_32F), blind_depth;  // exact; and blind to thin protrusions
    if (protrusion_blind && !depth_view_) blind_depth.create(H, W, CV_32F);
    const Eigen::Vector3f o = cv_.origin();
    const float inv_n = 1.0f / static_cast<float>(n);
    const Eigen::Vector3f belt = scene.belt.albedo.cast<float>();
    const bool glare_on = scene.glare.enabled;
    const float glare_x = static_cast<float>(scene.glare.center_xy.x()),
                glare_y = static_cast<float>(scene.glare.center_xy.y());
    const float glare_r2_max =
        static_cast<float>(25.0 * scene.glare.sigma * scene.glare.sigma);  // as in shade()
    const float glare_k = static_cast<float>(-0.5 / (scene.glare.sigma * scene.glare.sigma));
    const float glare_peak = static_cast<float>(scene.glare.peak);
    for (int v = 0; v < H; ++v) {
      float* rad = out.radiance.ptr<float>(v);
      float* dep = color_depth.ptr<float>(v);
      float* bdep = blind_depth.empty() ? nullptr : blind_depth.ptr<float>(v);
      const std::uint8_t* mix = mixed.ptr<std::uint8_t>(v);
      for (int u = 0; u < W; ++u) {
        const std::uint16_t* b0 = bins.begin(u, v);
        const std::uint16_t* b1 = bins.end(u, v);
        const float* dc = cv_.center(u, v);
        Eigen::Vector3f acc = Eigen::Vector3f::Zero();
        float z = 0.0f;
        if (std::isfinite(dc[0])) {
          const Eigen::Vector3f d(dc[0], dc[1], dc[2]);
          const detail::Hit h = detail::cast(o, d, cboxes.data(), b0, b1);
          if (h.box != -2) z = h.t;
          if (bdep) {
            bdep[u] = z;
            if (notch_tile[static_cast<std::size_t>((v / detail::TileBins::kTile) * bins.tiles_x +
                                                    u / detail::TileBins::kTile)]) {
              const detail::Hit hb = detail::cast(o, d, dboxes.data(), dbins.begin(u, v), dbins.end(u, v));
              bdep[u] = hb.box != -2 ? hb.t : 0.0f;
            }
          }
          if (mix[u] && n > 1) {
            ctx.footprint_per_depth = 1.0 / (f * n);
            int count = 0;
            for (int sv = 0; sv < n; ++sv)
              for (int su = 0; su < n; ++su) {
                Eigen::Vector3f ds;
                // n-rooks grid: all n² samples have distinct x and distinct y offsets, so an
                // edge near either image axis is resolved to 1/n² of a pixel, not 1/n
                const float fu = (static_cast<float>(su) + (static_cast<float>(sv) + 0.5f) * inv_n) * inv_n;
                const float fv = (static_cast<float>(sv) + (static_cast<float>(su) + 0.5f) * inv_n) * inv_n;
                if (!cv_.sub(u, v, fu, fv, ds)) continue;
                acc += detail::shade(ctx, detail::cast(o, ds, cboxes.data(), b0, b1), o, ds);
                ++count;
              }
            if (count > 0) acc /= static_cast<float>(count);
            ++out.mixed_pixels;
          } else if (h.box == -1) {  // the common case: plain belt, maybe under the glare spot
            acc = belt;
            if (glare_on) {
              const float gx = o.x() + h.t * d.x() - glare_x, gy = o.y() + h.t * d.y() - glare_y;
              const float r2 = gx * gx + gy * gy;
              if (r2 < glare_r2_max) acc.array() += glare_peak * std::exp(r2 * glare_k);
            }
          } else {
            ctx.footprint_per_depth = 1.0 / f;
            acc = detail::shade(ctx, h, o, d);
          }
        }
        rad[3 * u] = acc[0];
        rad[3 * u + 1] = acc[1];
        rad[3 * u + 2] = acc[2];
        dep[u] = z;
        if (bdep && !std::isfinite(dc[0])) bdep[u] = 0.0f;
      }
    }
    // The line's image velocity at the image centre on its top (for the motion blur).
    double vel_u = 0, vel_v = 0;
    if (color_sensor_.motion_blur) {
      const auto c = cv_.model().pixel_to_ray(Eigen::Vector2d(0.5 * W, 0.5 * H));
      const Eigen::Vector3d d = cv_.world_T_camera().linear() * (c ? *c : Eigen::Vector3d::UnitZ());
      const Eigen::Vector3d o3 = cv_.world_T_camera().translation();
      if (std::abs(d.z()) > 1e-9) {
        const Eigen::Vector3d p = o3 + d * ((scene.line.envelope_height - o3.z()) / d.z());
        const auto a = cv_.model().project(cv_.camera_T_world() * p);
        const auto b =
            cv_.model().project(cv_.camera_T_world() * (p + Eigen::Vector3d(0, scene.belt.speed * 1e-3, 0)));
        if (a && b) {
          vel_u = (b->x() - a->x()) * 1e3;
          vel_v = (b->y() - a->y()) * 1e3;
        }
      }
    }
    detail::expose_color(out.radiance, color_sensor_, scene.lighting.illuminance_lux, seed, out.color,
                         &out.exposure, vel_u, vel_v);

    if (depth_view_) {
      const detail::RayTable& dv = *depth_view_;
      const detail::TileBins dbins_exact = detail::bin_boxes(dv, boxes);
      detail::TileBins dbins_blind;
      if (protrusion_blind) dbins_blind = detail::bin_boxes(dv, moved);
      const int DW = dv.model().width(), DH = dv.model().height();
      color_depth.create(DH, DW, CV_32F);
      if (protrusion_blind) blind_depth.create(DH, DW, CV_32F);
      const Eigen::Vector3f od = dv.origin();
      for (int v = 0; v < DH; ++v) {
        float* dep = color_depth.ptr<float>(v);
        float* bdep = protrusion_blind ? blind_depth.ptr<float>(v) : nullptr;
        for (int u = 0; u < DW; ++u) {
          const float* dc = dv.center(u, v);
          dep[u] = 0.0f;
          if (bdep) bdep[u] = 0.0f;
          if (!std::isfinite(dc[0])) continue;
          const Eigen::Vector3f d(dc[0], dc[1], dc[2]);
          const detail::Hit h =
              detail::cast(od, d, cboxes.data(), dbins_exact.begin(u, v), dbins_exact.end(u, v));
          if (h.box != -2) dep[u] = h.t;
          if (bdep) {
            const detail::Hit hb =
                detail::cast(od, d, dboxes.data(), dbins_blind.begin(u, v), dbins_blind.end(u, v));
            if (hb.box != -2) bdep[u] = hb.t;
          }
        }
      }
    }
    if (protrusion_blind)
      detail::protrusion_depth(color_depth, blind_depth, depth_sensor_, out.depth_ideal);
    else
      color_depth.copyTo(out.depth_ideal);
    detail::sense_depth(out.depth_ideal, depth_sensor_, depth_camera().intrinsics().fx, seed, out.depth);
    out.truth = ground_truth(scene, cv_.model(), cv_.world_T_camera(), t);
  }

 private:
  static const ColorSensorParams& checked(const ColorSensorParams& p) {
    validate_color_sensor(p);
    return p;
  }
  static const DepthSensorParams& checked(const DepthSensorParams& p) {
    validate_depth_sensor(p);
    return p;
  }
  static const Posed& checked_pose(const Posed& T, const char* name) {
    validate_pose(T, name);
    return T;
  }

  ColorSensorParams color_sensor_;
  DepthSensorParams depth_sensor_;
  detail::RayTable color_view_;
  std::optional<DepthCameraSetup> depth_camera_;
  std::optional<detail::RayTable> depth_view_;
};

}  // namespace stackpick
