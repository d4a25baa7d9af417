/**
 * @file
 * @brief The camera file (docs/cell-model.md "camera file"): intrinsics, lens model,
 * depth scale and mounting pose of an RGB-D camera, read and written with
 * cv::FileStorage as YAML or JSON.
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
 * The loader is a configuration-time boundary: every problem throws
 * stackpick::InvalidArgument whose argument is "<path>: <field>".
 */
#pragma once

#include <opencv2/core.hpp>

#include <cctype>
#include <cmath>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "stackpick/core/error.hpp"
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
  throw InvalidArgument(path + ": " + field, reason);
}

/// Camera files hold 3×3, 1×5 or 4×4 matrices; anything far larger is a damaged file.
inline constexpr int kMaxMatrixEntries = 64;

/// Reads a numeric matrix node (opencv-matrix, ROS rows/cols/data map, or flat sequence)
/// into row-major values; reports rows/cols (a flat sequence is 1×N).
inline std::vector<double> read_matrix_node(const cv::FileNode& node, const std::string& path,
                                            const std::string& field, int& rows, int& cols) {
  std::vector<double> values;
  if (node.isNone()) camera_file_error(path, field, "missing key");
  try {
    if (node.isMap() && !node["dt"].isNone()) {  // !!opencv-matrix
      // OpenCV allocates rows × cols before it checks anything (a damaged header asked
      // for 48 GB under the fuzzer): only small, integral sizes reach `node >> m`.
      const cv::FileNode rn = node["rows"], cn = node["cols"];
      if (!rn.isInt() || !cn.isInt()) camera_file_error(path, field, "matrix rows/cols are not integers");
      const long long nr = static_cast<int>(rn), nc = static_cast<int>(cn);
      if (nr < 1 || nc < 1 || nr * nc > kMaxMatrixEntries)
        camera_file_error(path, field,
                          "matrix size " + std::to_string(nr) + "x" + std::to_string(nc) + " out of range");
      cv::Mat m;
      node >> m;
      if (m.empty() || m.channels() != 1) camera_file_error(path, field, "not a single-channel matrix");
      cv::Mat md;
      m.convertTo(md, CV_64F);
      rows = md.rows;
      cols = md.cols;
      for (int r = 0; r < md.rows; ++r)
        for (int c = 0; c < md.cols; ++c) values.push_back(md.at<double>(r, c));
      return values;
    }
    cv::FileNode data = node;
    rows = -1;
    cols = -1;
    if (node.isMap()) {  // ROS camera_info: {rows, cols, data}
      if (node["data"].isNone()) camera_file_error(path, field, "matrix map without 'data'");
      data = node["data"];
      // A non-number reads as INT_MAX through FileNode's int conversion: integers only,
      // and small ones, so rows * cols below cannot overflow.
      for (const char* key : {"rows", "cols"}) {
        const cv::FileNode d = node[key];
        if (d.isNone()) continue;
        if (!d.isInt()) camera_file_error(path, field, std::string("matrix '") + key + "' is not an integer");
        const int v = static_cast<int>(d);
        if (v < 0 || v > kMaxMatrixEntries)
          camera_file_error(path, field,
                            std::string("matrix '") + key + "' out of range: " + std::to_string(v));
        (key[0] == 'r' ? rows : cols) = v;
      }
    }
    if (!data.isSeq()) camera_file_error(path, field, "not a matrix or a sequence of numbers");
    if (data.size() > static_cast<std::size_t>(kMaxMatrixEntries))
      camera_file_error(path, field, "more than " + std::to_string(kMaxMatrixEntries) + " matrix entries");
    for (const auto& item : data) {
      if (!item.isReal() && !item.isInt()) camera_file_error(path, field, "matrix entry is not a number");
      values.push_back(static_cast<double>(item));
    }
  } catch (const cv::Exception& e) {
    camera_file_error(path, field, std::string("unreadable matrix (") + e.what() + ")");
  } catch (const std::length_error& e) {
    camera_file_error(path, field, std::string("unreadable matrix (") + e.what() + ")");
  }
  const int n = static_cast<int>(values.size());
  if (rows < 0 && cols < 0) {
    rows = 1;
    cols = n;
  } else if (rows < 0) {
    rows = cols > 0 ? n / cols : 0;
  } else if (cols < 0) {
    cols = rows > 0 ? n / rows : 0;
  }
  if (rows * cols != n)
    camera_file_error(path, field,
                      "declares " + std::to_string(rows) + "x" + std::to_string(cols) + " but holds " +
                          std::to_string(n) + " values");
  return values;
}

/// OpenCV's YAML reader keeps a trailing "  # comment" as part of an unquoted string
/// (docs/cell-model.md's example has one after distortion_model); YAML says a '#'
/// after whitespace starts a comment, so strip it and the surrounding blanks.
inline std::string strip_yaml_comment(std::string s) {
  for (std::size_t i = 1; i < s.size(); ++i)
    if (s[i] == '#' && (s[i - 1] == ' ' || s[i - 1] == '\t')) {
      s.resize(i);
      break;
    }
  const auto first = s.find_first_not_of(" \t");
  const auto last = s.find_last_not_of(" \t");
  return first == std::string::npos ? std::string() : s.substr(first, last - first + 1);
}

inline int read_positive_int(const cv::FileNode& root, const std::string& key, const std::string& path) {
  const cv::FileNode n = root[key];
  if (n.isNone()) camera_file_error(path, key, "missing key");
  if (!n.isInt()) camera_file_error(path, key, "must be an integer");
  const int v = static_cast<int>(n);
  if (v <= 0) camera_file_error(path, key, "must be positive (got " + std::to_string(v) + ")");
  return v;
}

/// Reads one stream's intrinsics; @p prefix is "" (colour) or "depth_".
inline CameraIntrinsicsd read_intrinsics(const cv::FileNode& root, const std::string& prefix,
                                         const std::string& path) {
  CameraIntrinsicsd k;
  k.width = read_positive_int(root, prefix + "image_width", path);
  k.height = read_positive_int(root, prefix + "image_height", path);

  const std::string kname = prefix + "camera_matrix";
  int rows = 0, cols = 0;
  const std::vector<double> K = read_matrix_node(root[kname], path, kname, rows, cols);
  if (!((rows == 3 && cols == 3) || (rows == 1 && cols == 9)))
    camera_file_error(path, kname,
                      "must be 3x3 (got " + std::to_string(rows) + "x" + std::to_string(cols) + ")");
  for (const double v : K)
    if (!std::isfinite(v)) camera_file_error(path, kname, "has non-finite entries");
  k.fx = K[0];
  k.fy = K[4];
  k.cx = K[2];
  k.cy = K[5];
  if (!(k.fx > 0.0)) camera_file_error(path, kname, "focal length fx must be positive");
  if (!(k.fy > 0.0)) camera_file_error(path, kname, "focal length fy must be positive");
  if (K[1] != 0.0) camera_file_error(path, kname, "skew (entry 0,1) must be zero");
  if (K[3] != 0.0 || K[6] != 0.0 || K[7] != 0.0 || K[8] != 1.0)
    camera_file_error(path, kname, "must have the form [fx 0 cx; 0 fy cy; 0 0 1]");

  const std::string mname = prefix + "distortion_model";
  const cv::FileNode mnode = root[mname];
  if (mnode.isNone()) camera_file_error(path, mname, "missing key");
  if (!mnode.isString()) camera_file_error(path, mname, "must be a string");
  const std::string model_name = strip_yaml_comment(static_cast<std::string>(mnode));
  const auto model = distortion_model_from_string(model_name);
  if (!model)
    camera_file_error(path, mname,
                      "unknown distortion model '" + model_name +
                          "' (expected none, plumb_bob, inverse_brown_conrady or kannala_brandt)");
  k.model = *model;

  const std::string dname = prefix + "distortion_coefficients";
  const cv::FileNode dnode = root[dname];
  if (dnode.isNone()) {
    if (k.model != DistortionModel::None) camera_file_error(path, dname, "missing key");
    return k;
  }
  const std::vector<double> D = read_matrix_node(dnode, path, dname, rows, cols);
  if (!(rows == 1 || cols == 1) ||
      !(D.size() == 4 || D.size() == 5 || (D.empty() && k.model == DistortionModel::None)))
    camera_file_error(
        path, dname,
        "must be 1x4, 1x5, 4x1 or 5x1 (got " + std::to_string(rows) + "x" + std::to_string(cols) + ")");
  for (std::size_t i = 0; i < D.size(); ++i) {
    if (!std::isfinite(D[i])) camera_file_error(path, dname, "has non-finite entries");
    k.coeffs[i] = D[i];
  }
  if (k.model == DistortionModel::None)
    for (const double c : k.coeffs)
      if (c != 0.0) camera_file_error(path, dname, "must be zero for distortion_model none");
  if (k.model == DistortionModel::KannalaBrandt && k.coeffs[4] != 0.0)
    camera_file_error(path, dname, "kannala_brandt has 4 coefficients (k1..k4); the fifth must be zero");
  return k;
}

inline Posed read_pose(const cv::FileNode& root, const std::string& key, const std::string& path) {
  int rows = 0, cols = 0;
  const std::vector<double> v = read_matrix_node(root[key], path, key, rows, cols);
  if (!((rows == 4 && cols == 4) || (rows == 1 && cols == 16)))
    camera_file_error(path, key,
                      "must be 4x4 (got " + std::to_string(rows) + "x" + std::to_string(cols) + ")");
  Matrix4<double> M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M(r, c) = v[static_cast<std::size_t>(4 * r + c)];
  const std::string name = path + ": " + key;
  return pose_from_matrix(M, name.c_str());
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
 * @brief Loads a camera file (YAML or JSON, detected by cv::FileStorage from the content).
 * @param[in] path file to read
 * @return the checked contents: focal lengths finite and positive, a known distortion
 *         model, matrices of the right sizes, rigid world_T_camera (re-orthonormalised by
 *         pose_from_matrix), positive depth_scale, and a complete depth stream or none.
 * @throws InvalidArgument with argument "<path>: <field>" (or "<path>" alone for an
 *         unreadable file) and the reason.
 */
inline CameraFile load_camera_file(const std::string& path) {
  if (!std::ifstream(path).good()) throw InvalidArgument(path, "cannot open the file for reading");
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ)) throw InvalidArgument(path, "cannot open or parse the file");
  } catch (const cv::Exception& e) {
    throw InvalidArgument(path, std::string("cannot parse the file (") + e.what() + ")");
  } catch (const std::length_error& e) {  // OpenCV 4.6 on an empty key in a nested map
    throw InvalidArgument(path, std::string("cannot parse the file (") + e.what() + ")");
  }
  const cv::FileNode root = fs.root();
  if (!root.isMap()) throw InvalidArgument(path, "the top level is not a map of keys");

  CameraFile out;
  out.intrinsics = detail::read_intrinsics(root, "", path);

  const cv::FileNode s = root["depth_scale"];
  if (s.isNone()) detail::camera_file_error(path, "depth_scale", "missing key");
  if (!s.isReal() && !s.isInt()) detail::camera_file_error(path, "depth_scale", "must be a number");
  out.depth_scale = static_cast<double>(s);
  if (!(std::isfinite(out.depth_scale) && out.depth_scale > 0.0))
    detail::camera_file_error(path, "depth_scale", "must be finite and positive (metres per depth unit)");

  out.world_T_camera = detail::read_pose(root, "world_T_camera", path);

  const char* depth_keys[] = {"depth_image_width",
                              "depth_image_height",
                              "depth_camera_matrix",
                              "depth_distortion_model",
                              "depth_distortion_coefficients",
                              "color_T_depth"};
  bool any_depth = false;
  for (const char* key : depth_keys) any_depth = any_depth || !root[key].isNone();
  if (any_depth) {
    out.depth_intrinsics = detail::read_intrinsics(root, "depth_", path);
    out.color_T_depth = detail::read_pose(root, "color_T_depth", path);
  }
  return out;
}

/**
 * @brief Writes a camera file in exactly the docs/cell-model.md format: YAML for a
 * `.yaml`/`.yml` path, JSON for `.json`. The depth-stream keys are written only when
 * @p camera has a separate depth stream.
 * @throws InvalidArgument naming the path for an unknown extension or a file that cannot
 *         be written, and "<path>: <field>" for contents that load_camera_file() would
 *         reject (bad intrinsics, non-rigid pose, non-positive depth_scale, a depth
 *         stream with only one of intrinsics and extrinsics).
 */
inline void save_camera_file(const std::string& path, const CameraFile& camera) {
  const bool json = detail::has_extension(path, ".json");
  if (!json && !detail::has_extension(path, ".yaml") && !detail::has_extension(path, ".yml"))
    throw InvalidArgument(path, "camera files end in .yaml, .yml or .json");
  // Validate what we write with the same rules as the loader, so a saved file always loads.
  const auto check_intrinsics = [&](const CameraIntrinsicsd& k, const std::string& prefix) {
    try {
      (void)CameraModeld(k);
    } catch (const InvalidArgument& e) {
      const std::string what = e.what();
      detail::camera_file_error(path, prefix + e.argument(), what.substr(e.argument().size() + 2));
    }
    if (k.model == DistortionModel::KannalaBrandt && k.coeffs[4] != 0.0)
      detail::camera_file_error(path, prefix + "distortion_coefficients",
                                "kannala_brandt has 4 coefficients");
    if (k.model == DistortionModel::None)
      for (const double c : k.coeffs)
        if (c != 0.0)
          detail::camera_file_error(path, prefix + "distortion_coefficients", "must be zero for none");
  };
  check_intrinsics(camera.intrinsics, "");
  if (!(std::isfinite(camera.depth_scale) && camera.depth_scale > 0.0))
    detail::camera_file_error(path, "depth_scale", "must be finite and positive");
  const std::string wname = path + ": world_T_camera";
  (void)pose_from_matrix(camera.world_T_camera.matrix(), wname.c_str());
  if (camera.depth_intrinsics.has_value() != camera.color_T_depth.has_value())
    detail::camera_file_error(path, camera.depth_intrinsics ? "color_T_depth" : "depth_intrinsics",
                              "a separate depth stream needs both depth_intrinsics and color_T_depth");
  if (camera.depth_intrinsics) {
    check_intrinsics(*camera.depth_intrinsics, "depth_");
    const std::string cname = path + ": color_T_depth";
    (void)pose_from_matrix(camera.color_T_depth->matrix(), cname.c_str());
  }

  cv::FileStorage fs;
  try {
    const int flags =
        cv::FileStorage::WRITE | (json ? cv::FileStorage::FORMAT_JSON : cv::FileStorage::FORMAT_YAML);
    if (!fs.open(path, flags)) throw InvalidArgument(path, "cannot open the file for writing");
    detail::write_intrinsics(fs, "", camera.intrinsics);
    fs << "depth_scale" << camera.depth_scale;
    detail::write_pose(fs, "world_T_camera", camera.world_T_camera);
    if (camera.depth_intrinsics) {
      detail::write_intrinsics(fs, "depth_", *camera.depth_intrinsics);
      detail::write_pose(fs, "color_T_depth", *camera.color_T_depth);
    }
    fs.release();
  } catch (const cv::Exception& e) {
    throw InvalidArgument(path, std::string("cannot write the file (") + e.what() + ")");
  }
}

}  // namespace stackpick
