/**
 * @file
 * @brief The camera file (docs/cell-model.md "camera file"): intrinsics, lens model,
 * depth scale and mounting pose of an RGB-D camera, read with stackpick's own bounded
 * parser (io/document.hpp: OpenCV's %YAML:1.0 with !!opencv-matrix, ROS camera_info
 * YAML with or without a %YAML directive, JSON) and written with cv::FileStorage.
 *
 * Keys (OpenCV calibration / ROS camera_info names; all required unless marked):
 * - `image_width`, `image_height`: integers, pixels.
 * - `camera_matrix`: 3×3, [fx 0 cx; 0 fy cy; 0 0 1] (no skew).
 * - `distortion_model`: "none", "plumb_bob", "inverse_brown_conrady", "kannala_brandt"
 *   (aliases: "brown_conrady", "equidistant", "fisheye"; see distortion_model_from_string()).
 * - `distortion_coefficients`: 1×N or N×1 with N = 4 or 5 (OpenCV order k1 k2 p1 p2 [k3];
 *   Kannala–Brandt k1..k4). Optional (all zero) when the model is "none".
 * - `depth_scale`: metres per depth unit (positive, finite).
 * - `world_T_camera`: 4×4 row-major rigid transform mapping camera points to world W.
 * - Optional separate depth stream (depth not aligned to colour, thesis section 4.2):
 *   `depth_image_width`, `depth_image_height`, `depth_camera_matrix`,
 *   `depth_distortion_model`, `depth_distortion_coefficients` (as above, for the depth
 *   sensor) and `color_T_depth` (4×4, maps depth-camera points to the colour camera).
 *   Either all of them (coefficients optional for "none") or none.
 *
 * A matrix may be written as an `!!opencv-matrix` (OpenCV), as a map with `rows`, `cols`
 * and `data` (ROS camera_info YAML), or as a flat sequence of the right length.
 *
 * Keys of ROS camera_info and OpenCV's calibration sample that the camera model does not
 * use (camera_name, projection_matrix, avg_reprojection_error, ...; detail::kForeignCameraKeys)
 * are skipped; any other key is an error. Every value has a physical range
 * (load_camera_file(), docs/errors.md).
 *
 * The loader is a configuration-time boundary: every problem throws
 * stackpick::InvalidArgument whose argument is "<path>: <field>".
 *
 * One header above the usual size: reading and writing a camera file go together with
 * the key table and the physical ranges they both check.
 */
#pragma once

#include <opencv2/core.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "stackpick/core/check.hpp"
#include "stackpick/core/error.hpp"
#include "stackpick/io/config_reader.hpp"
#include "stackpick/io/document.hpp"
#include "stackpick/geometry/pose.hpp"
#include "stackpick/geometry/types.hpp"
#include "stackpick/vision/camera_model.hpp"

namespace stackpick {

/**
 * @brief Contents of a camera file (docs/cell-model.md "camera file").
 *
 * Defaults: the reference cell's camera (1280×720, f = 640 px, no distortion, 1 mm depth
 * units, 1.0 m above the belt centre line looking straight down, image columns along +y_W).
 */
struct CameraFile {
  /// Colour stream intrinsics (image_width, image_height, camera_matrix, distortion_*).
  CameraIntrinsicsd intrinsics{};
  /// Metres per depth unit of the 16-bit depth images (`depth_scale`).
  double depth_scale = 0.001;
  /// Maps camera-frame points (OpenCV convention) to the world frame W (`world_T_camera`).
  Posed world_T_camera = default_world_T_camera();
  /// Intrinsics of a separate depth stream (`depth_*` keys); empty when depth images are
  /// already aligned to the colour grid.
  std::optional<CameraIntrinsicsd> depth_intrinsics{};
  /// Maps depth-camera points to colour-camera points (`color_T_depth`); present exactly
  /// when depth_intrinsics is.
  std::optional<Posed> color_T_depth{};

  /// The reference cell's mounting pose (docs/cell-model.md): camera x = +y_W,
  /// camera y = +x_W, camera z = −z_W, optical centre at (0.80, 0, 1.0) m.
  static Posed default_world_T_camera() {
    Posed T = Posed::Identity();
    T.linear() << 0, 1, 0, 1, 0, 0, 0, 0, -1;
    T.translation() << 0.80, 0.0, 1.0;
    return T;
  }
};

namespace detail {

[[noreturn]] inline void camera_file_error(const std::string& path, const std::string& field,
                                           const std::string& reason) {
  stackpick::detail::throw_invalid_argument(path + ": " + field, reason);
}

/// Camera files hold 3×3, 1×5 or 4×4 matrices; anything far larger is a damaged file.
inline constexpr int kMaxMatrixEntries = 64;

/// Physical ranges of a camera file (docs/cell-model.md "camera file", docs/errors.md).
struct CameraFileRanges {
  static constexpr int min_side = 16;                 ///< px, smallest image side
  static constexpr int max_side = 16384;              ///< px, largest image side
  static constexpr long long max_pixels = 1LL << 25;  ///< 33.5 Mpx (8K UHD is 33.2 Mpx)
  static constexpr double min_focal = 0.05;   ///< × the larger image side (a 180°+ fisheye is ≈ 0.3)
  static constexpr double max_focal = 100.0;  ///< × the larger image side (a 0.6° telephoto)
  static constexpr double max_aspect = 4.0;   ///< fx/fy and fy/fx
  static constexpr double principal_margin =
      0.25;  ///< cx, cy at most this fraction of the side outside the image
  static constexpr double max_coefficient = 100.0;        ///< |distortion coefficient|
  static constexpr double min_depth_scale = 1e-6;         ///< m per depth unit (65 mm range)
  static constexpr double max_depth_scale = 1.0;          ///< m per depth unit
  static constexpr double max_world_translation = 100.0;  ///< m, |world_T_camera translation|
  static constexpr double max_stereo_translation = 1.0;   ///< m, |color_T_depth translation|
};

/// Keys of other tools' camera files (ROS camera_info, OpenCV's calibration sample) that
/// a camera file may carry and the loader skips; any other unknown key is an error.
inline const char* const kForeignCameraKeys[] = {"camera_name",
                                                 "rectification_matrix",
                                                 "projection_matrix",
                                                 "binning_x",
                                                 "binning_y",
                                                 "roi",
                                                 "calibration_time",
                                                 "nr_of_frames",
                                                 "nframes",
                                                 "board_width",
                                                 "board_height",
                                                 "square_size",
                                                 "fix_aspect_ratio",
                                                 "flags",
                                                 "fisheye_model",
                                                 "avg_reprojection_error",
                                                 "per_view_reprojection_errors",
                                                 "extrinsic_parameters",
                                                 "image_points",
                                                 "grid_points",
                                                 nullptr};

/// Reads a numeric matrix node (an opencv-matrix map, a ROS rows/cols/data map, or a flat
/// sequence) into row-major values; reports rows/cols (a flat sequence is 1×N). Sizes are
/// checked before any value is stored.
inline std::vector<double> read_matrix_node(const io::Node* node, const std::string& path,
                                            const std::string& field, int& rows, int& cols) {
  if (!node || node->kind == io::Node::Kind::Null) camera_file_error(path, field, "missing key");
  const io::Node* data = node;
  rows = -1;
  cols = -1;
  if (node->kind == io::Node::Kind::Map) {
    const io::Node* type_id = node->find("type_id");  // JSON spelling of the tag
    const bool opencv = node->tag == "opencv-matrix" || (type_id && type_id->kind == io::Node::Kind::Scalar &&
                                                         type_id->text == "opencv-matrix");
    for (std::size_t i = 0; i < node->keys.size(); ++i) {
      const std::string& k = node->keys[i];
      if (k != "rows" && k != "cols" && k != "data" && !(opencv && (k == "dt" || k == "type_id")))
        io::fail(path, std::string(field).append(".").append(k), &node->items[i],
                 "unknown matrix key (rows, cols, dt, data)");
    }
    for (const char* key : {"rows", "cols"}) {
      const io::Node* d = node->find(key);
      if (!d) {
        if (opencv) camera_file_error(path, field, std::string("opencv-matrix without '") + key + "'");
        continue;
      }
      const long long v = io::to_integer(*d, path, field + "." + key);
      io::check_range(static_cast<double>(v), 1, kMaxMatrixEntries, "", *d, path, field + "." + key);
      (key[0] == 'r' ? rows : cols) = static_cast<int>(v);
    }
    if (opencv) {
      // OpenCV itself would round or clamp the values to an integer type ('u' turns 640
      // into 255): a camera matrix holds reals.
      const io::Node* dt = node->find("dt");
      if (!dt) camera_file_error(path, field, "opencv-matrix without 'dt'");
      const std::string t = io::to_string_value(*dt, path, field + ".dt");
      if (t != "d" && t != "f")
        io::fail(path, field + ".dt", dt, "must be d or f (real numbers), got '" + t + "'");
    }
    data = node->find("data");
    if (!data) camera_file_error(path, field, "matrix map without 'data'");
  }
  if (data->kind != io::Node::Kind::Sequence)
    io::fail(path, field, data, "not a matrix or a sequence of numbers");
  if (data->items.size() > static_cast<std::size_t>(kMaxMatrixEntries))
    io::fail(path, field, data, "more than " + std::to_string(kMaxMatrixEntries) + " matrix entries");
  std::vector<double> values;
  for (const io::Node& item : data->items) {
    double v = 0;
    if (item.kind != io::Node::Kind::Scalar || item.quoted ||
        io::parse_real(item.text, v) != io::NumberStatus::Ok)
      io::fail(path, field, &item, "matrix entry is not a number: '" + io::shown(item) + "'");
    if (!std::isfinite(v)) io::fail(path, field, &item, "has non-finite entries");
    values.push_back(v);
  }
  const int n = static_cast<int>(values.size());
  if (rows < 0 && cols < 0) {
    rows = 1;
    cols = n;
  } else if (rows < 0) {
    rows = n / cols;
  } else if (cols < 0) {
    cols = n / rows;
  }
  if (rows * cols != n)
    camera_file_error(path, field,
                      "declares " + std::to_string(rows) + "x" + std::to_string(cols) + " but holds " +
                          std::to_string(n) + " values");
  return values;
}

inline int read_side(const io::Node& root, const std::string& key, const std::string& path) {
  const io::Node* n = root.find(key);
  if (!n || n->kind == io::Node::Kind::Null) camera_file_error(path, key, "missing key");
  const long long v = io::to_integer(*n, path, key);
  if (v <= 0) io::fail(path, key, n, "must be positive, got " + std::to_string(v));
  io::check_range(static_cast<double>(v), CameraFileRanges::min_side, CameraFileRanges::max_side, "px", *n,
                  path, key);
  return static_cast<int>(v);
}

/// The checks of one stream's intrinsics shared by loading and saving; @p prefix is ""
/// (colour) or "depth_".
inline void check_intrinsics_ranges(const CameraIntrinsicsd& k, const std::string& prefix,
                                    const std::string& path) {
  using R = CameraFileRanges;
  const std::string w = prefix + "image_width", kname = prefix + "camera_matrix";
  if (static_cast<long long>(k.width) * k.height > R::max_pixels)
    camera_file_error(path, w,
                      std::to_string(k.width) + "x" + std::to_string(k.height) + " is more than " +
                          std::to_string(R::max_pixels) + " pixels");
  const double side = std::max(k.width, k.height);
  const double flo = R::min_focal * side, fhi = R::max_focal * side;
  const auto range = [](double lo, double hi) { return stackpick::detail::range_text(lo, hi, false, false); };
  if (!(k.fx > 0.0))
    camera_file_error(path, kname,
                      "focal length fx must be positive, got " + stackpick::detail::number_text(k.fx));
  if (!(k.fy > 0.0))
    camera_file_error(path, kname,
                      "focal length fy must be positive, got " + stackpick::detail::number_text(k.fy));
  if (!(k.fx >= flo && k.fx <= fhi))
    camera_file_error(path, kname,
                      "focal length fx must be in " + range(flo, fhi) +
                          " px (0.05 to 100 image sides), got " + stackpick::detail::number_text(k.fx));
  if (!(k.fy >= flo && k.fy <= fhi))
    camera_file_error(path, kname,
                      "focal length fy must be in " + range(flo, fhi) +
                          " px (0.05 to 100 image sides), got " + stackpick::detail::number_text(k.fy));
  if (!(k.fx <= R::max_aspect * k.fy && k.fy <= R::max_aspect * k.fx))
    camera_file_error(path, kname, "fx/fy must be within 1/4 and 4 (square-ish pixels)");
  const double mx = R::principal_margin * k.width, my = R::principal_margin * k.height;
  if (!(k.cx >= -mx && k.cx <= k.width + mx))
    camera_file_error(path, kname,
                      "principal point cx must be in " + range(-mx, k.width + mx) +
                          " px (inside the image or a quarter width beside it), got " +
                          stackpick::detail::number_text(k.cx));
  if (!(k.cy >= -my && k.cy <= k.height + my))
    camera_file_error(path, kname,
                      "principal point cy must be in " + range(-my, k.height + my) +
                          " px (inside the image or a quarter height beside it), got " +
                          stackpick::detail::number_text(k.cy));
  const std::string dname = prefix + "distortion_coefficients";
  for (const double c : k.coeffs)
    if (!(std::abs(c) <= R::max_coefficient))
      camera_file_error(path, dname,
                        std::isfinite(c) ? "has a coefficient beyond ±100" : "has non-finite entries");
  if (k.model == DistortionModel::None)
    for (const double c : k.coeffs)
      if (c != 0.0) camera_file_error(path, dname, "must be zero for distortion_model none");
  if (k.model == DistortionModel::KannalaBrandt && k.coeffs[4] != 0.0)
    camera_file_error(path, dname, "kannala_brandt has 4 coefficients (k1..k4); the fifth must be zero");
}

/// Reads one stream's intrinsics; @p prefix is "" (colour) or "depth_".
inline CameraIntrinsicsd read_intrinsics(const io::Node& root, const std::string& prefix,
                                         const std::string& path) {
  CameraIntrinsicsd k;
  k.width = read_side(root, prefix + "image_width", path);
  k.height = read_side(root, prefix + "image_height", path);

  const std::string kname = prefix + "camera_matrix";
  int rows = 0, cols = 0;
  const std::vector<double> K = read_matrix_node(root.find(kname), path, kname, rows, cols);
  if (!((rows == 3 && cols == 3) || (rows == 1 && cols == 9)))
    camera_file_error(path, kname,
                      "must be 3x3 (got " + std::to_string(rows) + "x" + std::to_string(cols) + ")");
  k.fx = K[0];
  k.fy = K[4];
  k.cx = K[2];
  k.cy = K[5];
  if (K[1] != 0.0) camera_file_error(path, kname, "skew (entry 0,1) must be zero");
  if (K[3] != 0.0 || K[6] != 0.0 || K[7] != 0.0 || K[8] != 1.0)
    camera_file_error(path, kname, "must have the form [fx 0 cx; 0 fy cy; 0 0 1]");

  const std::string mname = prefix + "distortion_model";
  const io::Node* mnode = root.find(mname);
  if (!mnode || mnode->kind == io::Node::Kind::Null) camera_file_error(path, mname, "missing key");
  const std::string model_name = io::to_string_value(*mnode, path, mname);
  const auto model = distortion_model_from_string(model_name);
  if (!model)
    camera_file_error(path, mname,
                      "unknown distortion model '" + model_name +
                          "' (expected none, plumb_bob, inverse_brown_conrady or kannala_brandt)");
  k.model = *model;

  const std::string dname = prefix + "distortion_coefficients";
  const io::Node* dnode = root.find(dname);
  if (!dnode) {
    if (k.model != DistortionModel::None) camera_file_error(path, dname, "missing key");
  } else {
    const std::vector<double> D = read_matrix_node(dnode, path, dname, rows, cols);
    if (!(rows == 1 || cols == 1) ||
        !(D.size() == 4 || D.size() == 5 || (D.empty() && k.model == DistortionModel::None)))
      camera_file_error(
          path, dname,
          "must be 1x4, 1x5, 4x1 or 5x1 (got " + std::to_string(rows) + "x" + std::to_string(cols) + ")");
    for (std::size_t i = 0; i < D.size(); ++i) k.coeffs[i] = D[i];
  }
  check_intrinsics_ranges(k, prefix, path);
  return k;
}

inline Posed read_pose(const io::Node& root, const std::string& key, const std::string& path,
                       double max_translation) {
  int rows = 0, cols = 0;
  const std::vector<double> v = read_matrix_node(root.find(key), path, key, rows, cols);
  if (!((rows == 4 && cols == 4) || (rows == 1 && cols == 16)))
    camera_file_error(path, key,
                      "must be 4x4 (got " + std::to_string(rows) + "x" + std::to_string(cols) + ")");
  Matrix4<double> M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M(r, c) = v[static_cast<std::size_t>(4 * r + c)];
  const std::string name = path + ": " + key;
  Posed T = pose_from_matrix(M, name.c_str());
  if (!(T.translation().norm() <= max_translation))
    camera_file_error(path, key,
                      "translation is " + stackpick::detail::number_text(T.translation().norm()) +
                          " m from the origin (at most " + stackpick::detail::number_text(max_translation) +
                          " m)");
  return T;
}

inline bool has_extension(const std::string& path, const std::string& ext) {
  if (path.size() < ext.size()) return false;
  std::string tail = path.substr(path.size() - ext.size());
  for (char& ch : tail) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return tail == ext;
}

inline void write_intrinsics(cv::FileStorage& fs, const std::string& prefix, const CameraIntrinsicsd& k) {
  fs << prefix + "image_width" << k.width;
  fs << prefix + "image_height" << k.height;
  const cv::Mat K = (cv::Mat_<double>(3, 3) << k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0);
  fs << prefix + "camera_matrix" << K;
  fs << prefix + "distortion_model" << std::string(to_string(k.model));
  const int n = k.model == DistortionModel::KannalaBrandt ? 4 : 5;
  cv::Mat D(1, n, CV_64F);
  for (int i = 0; i < n; ++i) D.at<double>(0, i) = k.coeffs[static_cast<std::size_t>(i)];
  fs << prefix + "distortion_coefficients" << D;
}

inline void write_pose(cv::FileStorage& fs, const std::string& key, const Posed& T) {
  cv::Mat M(4, 4, CV_64F);
  const Matrix4<double>& m = T.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M.at<double>(r, c) = m(r, c);
  fs << key << M;
}

}  // namespace detail

/**
 * @brief Reads a camera file already parsed (io::parse_document()); load_camera_file()
 * is this on the file's tree.
 * @param[in] root the document's root
 * @param[in] path the file name used in messages
 * @return the checked contents (see load_camera_file())
 * @throws InvalidArgument with argument "<path>: <field>" and the reason
 */
inline CameraFile camera_file_from_document(const io::Node& root, const std::string& path) {
  if (root.kind != io::Node::Kind::Map)
    throw InvalidArgument(path,
                          std::string("the top level is not a map of keys (it is ") + root.kind_name() + ")");
  CameraFile out;
  out.intrinsics = detail::read_intrinsics(root, "", path);

  const io::Node* s = root.find("depth_scale");
  if (!s || s->kind == io::Node::Kind::Null) detail::camera_file_error(path, "depth_scale", "missing key");
  out.depth_scale = io::to_real(*s, path, "depth_scale");
  if (!(out.depth_scale > 0.0)) io::fail(path, "depth_scale", s, "must be positive (metres per depth unit)");
  io::check_range(out.depth_scale, detail::CameraFileRanges::min_depth_scale,
                  detail::CameraFileRanges::max_depth_scale, "m per depth unit", *s, path, "depth_scale");

  out.world_T_camera =
      detail::read_pose(root, "world_T_camera", path, detail::CameraFileRanges::max_world_translation);

  const char* depth_keys[] = {"depth_image_width",
                              "depth_image_height",
                              "depth_camera_matrix",
                              "depth_distortion_model",
                              "depth_distortion_coefficients",
                              "color_T_depth"};
  bool any_depth = false;
  for (const char* key : depth_keys) any_depth = any_depth || root.find(key) != nullptr;
  if (any_depth) {
    out.depth_intrinsics = detail::read_intrinsics(root, "depth_", path);
    out.color_T_depth =
        detail::read_pose(root, "color_T_depth", path, detail::CameraFileRanges::max_stereo_translation);
  }
  // Unknown keys last: a misspelt required key reads as "missing key" first.
  static const char* const known[] = {"image_width",
                                      "image_height",
                                      "camera_matrix",
                                      "distortion_model",
                                      "distortion_coefficients",
                                      "depth_scale",
                                      "world_T_camera",
                                      "depth_image_width",
                                      "depth_image_height",
                                      "depth_camera_matrix",
                                      "depth_distortion_model",
                                      "depth_distortion_coefficients",
                                      "color_T_depth"};
  for (std::size_t i = 0; i < root.keys.size(); ++i) {
    const std::string& k = root.keys[i];
    bool ok = false;
    for (const char* n : known) ok = ok || k == n;
    for (const char* const* n = detail::kForeignCameraKeys; *n; ++n) ok = ok || k == *n;
    if (!ok)
      io::fail(path, k, &root.items[i], "unknown key (docs/cell-model.md lists the camera file's keys)");
  }

  return out;
}

/**
 * @brief Loads a camera file (YAML or JSON, told apart by the first character; parsed by
 * io::read_document(), which refuses files over 1 MiB, nested deeper than 32 levels or
 * damaged, by line, and never hangs).
 * @param[in] path file to read
 * @return the checked contents: image sides in [16, 16384] px and at most 2^25 pixels,
 *         focal lengths 0.05–100 image sides (fx/fy within 1/4–4), the principal point
 *         inside the image or a quarter of it beside it, a known distortion model with
 *         coefficients within ±100, matrices of the right sizes, rigid world_T_camera
 *         (re-orthonormalised by pose_from_matrix, within 100 m of the origin),
 *         depth_scale in [1e-6, 1] m per unit, and a complete depth stream or none.
 * @throws InvalidArgument with argument "<path>: <field>" (or "<path>" alone for an
 *         unreadable or unparsable file) and the reason
 */
inline CameraFile load_camera_file(const std::string& path) {
  return camera_file_from_document(io::read_document(path), path);
}

/**
 * @brief The text of a camera file in exactly the docs/cell-model.md format (what
 * save_camera_file() writes), for writers that place the file themselves.
 * @param[in] camera the contents (checked as save_camera_file() does)
 * @param[in] json JSON instead of YAML
 * @param[in] path the name used in messages
 * @throws InvalidArgument "<path>: <field>" for contents load_camera_file() would refuse
 */
inline std::string format_camera_file(const CameraFile& camera, bool json, const std::string& path) {
  // Validate what we write with the same rules as the loader, so a saved file always loads.
  const auto check_intrinsics = [&](const CameraIntrinsicsd& k, const std::string& prefix) {
    try {
      (void)CameraModeld(k);
    } catch (const InvalidArgument& e) {
      const std::string what = e.what();
      detail::camera_file_error(path, prefix + e.argument(), what.substr(e.argument().size() + 2));
    }
    if (k.width < detail::CameraFileRanges::min_side || k.width > detail::CameraFileRanges::max_side ||
        k.height < detail::CameraFileRanges::min_side || k.height > detail::CameraFileRanges::max_side)
      detail::camera_file_error(path, prefix + "image_width", "image sides must be in [16, 16384] px");
    detail::check_intrinsics_ranges(k, prefix, path);
  };
  check_intrinsics(camera.intrinsics, "");
  if (!(std::isfinite(camera.depth_scale) &&
        camera.depth_scale >= detail::CameraFileRanges::min_depth_scale &&
        camera.depth_scale <= detail::CameraFileRanges::max_depth_scale))
    detail::camera_file_error(path, "depth_scale",
                              "must be finite and positive, in [1e-06, 1] m per depth unit");
  const std::string wname = path + ": world_T_camera";
  (void)pose_from_matrix(camera.world_T_camera.matrix(), wname.c_str());
  if (!(camera.world_T_camera.translation().norm() <= detail::CameraFileRanges::max_world_translation))
    detail::camera_file_error(path, "world_T_camera", "translation more than 100 m from the origin");
  if (camera.depth_intrinsics.has_value() != camera.color_T_depth.has_value())
    detail::camera_file_error(path, camera.depth_intrinsics ? "color_T_depth" : "depth_intrinsics",
                              "a separate depth stream needs both depth_intrinsics and color_T_depth");
  if (camera.depth_intrinsics) {
    check_intrinsics(*camera.depth_intrinsics, "depth_");
    const std::string cname = path + ": color_T_depth";
    (void)pose_from_matrix(camera.color_T_depth->matrix(), cname.c_str());
    if (!(camera.color_T_depth->translation().norm() <= detail::CameraFileRanges::max_stereo_translation))
      detail::camera_file_error(path, "color_T_depth", "translation more than 1 m");
  }
  try {
    const int flags = cv::FileStorage::WRITE | cv::FileStorage::MEMORY |
                      (json ? cv::FileStorage::FORMAT_JSON : cv::FileStorage::FORMAT_YAML);
    cv::FileStorage fs(json ? ".json" : ".yaml", flags);
    detail::write_intrinsics(fs, "", camera.intrinsics);
    fs << "depth_scale" << camera.depth_scale;
    detail::write_pose(fs, "world_T_camera", camera.world_T_camera);
    if (camera.depth_intrinsics) {
      detail::write_intrinsics(fs, "depth_", *camera.depth_intrinsics);
      detail::write_pose(fs, "color_T_depth", *camera.color_T_depth);
    }
    return fs.releaseAndGetString();
  } catch (const cv::Exception& e) {
    throw InvalidArgument(path, std::string("cannot format the file (") + e.what() + ")");
  }
}

/**
 * @brief Writes a camera file in exactly the docs/cell-model.md format: YAML for a
 * `.yaml`/`.yml` path, JSON for `.json`. The depth-stream keys are written only when
 * @p camera has a separate depth stream. The text goes to "<path>.partial", which is
 * renamed over @p path once completely written: a failed save leaves an existing file
 * as it was.
 * @param[in] path the file to write
 * @param[in] camera the contents
 * @throws InvalidArgument naming the path for an unknown extension or a file that cannot
 *         be written (a full disk included), and "<path>: <field>" for contents that
 *         load_camera_file() would reject (bad intrinsics, non-rigid pose, non-positive
 *         depth_scale, a depth stream with only one of intrinsics and extrinsics).
 */
inline void save_camera_file(const std::string& path, const CameraFile& camera) {
  const bool json = detail::has_extension(path, ".json");
  if (!json && !detail::has_extension(path, ".yaml") && !detail::has_extension(path, ".yml"))
    throw InvalidArgument(path, "camera files end in .yaml, .yml or .json");
  const std::string text = format_camera_file(camera, json, path);
  const std::string partial = path + ".partial";
  std::FILE* f = std::fopen(partial.c_str(), "wb");
  if (!f) throw InvalidArgument(path, "cannot open the file for writing");
  const bool written = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const bool closed = std::fclose(f) == 0;
  if (!written || !closed || std::rename(partial.c_str(), path.c_str()) != 0) {
    std::remove(partial.c_str());
    throw InvalidArgument(path, "cannot write the file (disk full or not writable)");
  }
}

}  // namespace stackpick
