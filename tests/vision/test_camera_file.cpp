// Camera files (docs/cell-model.md): loading the documented format, round trips through
// YAML and JSON, and every bad input naming the file and the field.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include <unistd.h>

#include <stackpick/vision/camera_file.hpp>

#include "catch.hpp"

using namespace stackpick;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

namespace {

const std::string kData = std::string(STACKPICK_TEST_DATA_DIR) + "/cameras/";

/// A scratch file unique to this test process and case.
std::string scratch(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "stackpick_vision_tests";
  std::filesystem::create_directories(dir);
  return (dir / (std::to_string(static_cast<long long>(::getpid())) + "_" + name)).string();
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

/// The cell-model example file with the first occurrence of @p from replaced.
std::string variant(const std::string& name, const std::string& from, const std::string& to) {
  std::string text = read_text(kData + "cell_camera.yaml");
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  text.replace(at, from.size(), to);
  const std::string path = scratch(name + ".yaml");
  write_text(path, text);
  return path;
}

void check_bad(const std::string& path, const std::string& field, const std::string& reason_part) {
  try {
    (void)load_camera_file(path);
    FAIL("no exception for " << field);
  } catch (const InvalidArgument& e) {
    CHECK(e.argument() == path + ": " + field);
    CHECK_THAT(e.what(), StartsWith(path + ": " + field + ": "));
    CHECK_THAT(e.what(), Contains(reason_part));
  }
  std::remove(path.c_str());
}

}  // namespace

TEST_CASE("the cell-model camera file loads to the reference camera", "[vision][camera_file]") {
  const CameraFile f = load_camera_file(kData + "cell_camera.yaml");
  CHECK(f.intrinsics.width == 1280);
  CHECK(f.intrinsics.height == 720);
  CHECK(f.intrinsics.fx == 640.0);
  CHECK(f.intrinsics.fy == 640.0);
  CHECK(f.intrinsics.cx == 640.0);
  CHECK(f.intrinsics.cy == 360.0);
  CHECK(f.intrinsics.model == DistortionModel::PlumbBob);
  CHECK(f.depth_scale == 0.001);
  CHECK(f.world_T_camera.isApprox(CameraFile::default_world_T_camera(), 1e-15));
  CHECK_FALSE(f.depth_intrinsics);
  CHECK_FALSE(f.color_T_depth);
  // The camera looks straight down: its optical axis is −z_W and the centre pixel at
  // 1.0 m depth is the belt centre line at x = 0.80 m.
  const Eigen::Vector3d on_belt = f.world_T_camera * Eigen::Vector3d(0, 0, 1.0);
  CHECK(on_belt.isApprox(Eigen::Vector3d(0.80, 0.0, 0.0), 1e-15));
}

TEST_CASE("ROS camera_info matrices, flat sequences, JSON and a depth stream load", "[vision][camera_file]") {
  const CameraFile ros = load_camera_file(kData + "ros_camera_info.yaml");
  CHECK(ros.intrinsics.width == 640);
  CHECK(ros.intrinsics.fx == 525.0);
  CHECK(ros.intrinsics.cy == 239.5);
  CHECK(ros.intrinsics.coeffs[4] == 0.05);
  CHECK(ros.depth_scale == 0.0001);
  CHECK(ros.world_T_camera.translation().z() == 0.5);

  const CameraFile fe = load_camera_file(kData + "fisheye.json");
  CHECK(fe.intrinsics.model == DistortionModel::KannalaBrandt);
  CHECK(fe.intrinsics.coeffs[3] == 0.0081);
  CHECK(fe.intrinsics.coeffs[4] == 0.0);

  const CameraFile d = load_camera_file(kData + "d455_color.yaml");
  CHECK(d.intrinsics.model == DistortionModel::InverseBrownConrady);
  CHECK(d.intrinsics.fx == 641.38);
  CHECK(d.intrinsics.coeffs[2] == -1.5e-5);
  REQUIRE(d.depth_intrinsics);
  REQUIRE(d.color_T_depth);
  CHECK(d.depth_intrinsics->fx == 643.0);
  CHECK(d.depth_intrinsics->model == DistortionModel::None);
  CHECK(d.color_T_depth->translation().x() == -0.059);
}

TEST_CASE("camera files round-trip through YAML and JSON exactly", "[vision][camera_file]") {
  CameraFile f;
  f.intrinsics.width = 1280;
  f.intrinsics.height = 720;
  f.intrinsics.fx = 641.38;
  f.intrinsics.fy = 640.52;
  f.intrinsics.cx = 635.13;
  f.intrinsics.cy = 356.31;
  f.intrinsics.model = DistortionModel::InverseBrownConrady;
  f.intrinsics.coeffs = {-0.0539, 0.0600, -1.5e-5, 6.3e-4, -0.0189};
  f.depth_scale = 0.00025;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  f.world_T_camera = make_pose(R, Eigen::Vector3d(0.81, -0.02, 1.003));
  CameraIntrinsicsd dk;
  dk.width = 848;
  dk.height = 480;
  dk.fx = 421.1;
  dk.fy = 421.3;
  dk.cx = 423.9;
  dk.cy = 240.2;
  dk.model = DistortionModel::KannalaBrandt;
  dk.coeffs = {0.01, -0.02, 0.003, -0.0004, 0.0};
  f.depth_intrinsics = dk;
  f.color_T_depth = make_pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.059, 0, 0));

  for (const std::string ext : {".yaml", ".json", ".yml"}) {
    const std::string path = scratch("roundtrip" + ext);
    save_camera_file(path, f);
    const CameraFile g = load_camera_file(path);
    INFO(path);
    CHECK(g.intrinsics.width == f.intrinsics.width);
    CHECK(g.intrinsics.height == f.intrinsics.height);
    CHECK(g.intrinsics.fx == f.intrinsics.fx);
    CHECK(g.intrinsics.fy == f.intrinsics.fy);
    CHECK(g.intrinsics.cx == f.intrinsics.cx);
    CHECK(g.intrinsics.cy == f.intrinsics.cy);
    CHECK(g.intrinsics.model == f.intrinsics.model);
    CHECK(g.intrinsics.coeffs == f.intrinsics.coeffs);
    CHECK(g.depth_scale == f.depth_scale);
    CHECK(g.world_T_camera.isApprox(f.world_T_camera, 1e-15));
    REQUIRE(g.depth_intrinsics);
    CHECK(g.depth_intrinsics->model == DistortionModel::KannalaBrandt);
    CHECK(g.depth_intrinsics->coeffs == dk.coeffs);
    CHECK(g.depth_intrinsics->width == 848);
    REQUIRE(g.color_T_depth);
    CHECK(g.color_T_depth->isApprox(*f.color_T_depth, 1e-15));
    std::remove(path.c_str());
  }

  // The default camera written as YAML carries exactly the cell-model keys.
  const std::string path = scratch("default.yaml");
  save_camera_file(path, CameraFile{});
  const std::string text = read_text(path);
  CHECK_THAT(text, StartsWith("%YAML:1.0"));
  for (const char* key : {"image_width:", "image_height:", "camera_matrix: !!opencv-matrix",
                          "distortion_model:", "distortion_coefficients: !!opencv-matrix",
                          "depth_scale:", "world_T_camera: !!opencv-matrix"})
    CHECK_THAT(text, Contains(key));
  CHECK_THAT(text, !Contains("depth_camera_matrix"));
  const CameraFile g = load_camera_file(path);
  CHECK(g.world_T_camera.isApprox(CameraFile::default_world_T_camera(), 1e-15));
  CHECK(g.intrinsics.model == DistortionModel::None);
}

TEST_CASE("bad camera files name the file and the field", "[vision][camera_file][errors]") {
  check_bad(variant("no_width", "image_width: 1280\n", ""), "image_width", "missing key");
  check_bad(variant("zero_height", "image_height: 720", "image_height: 0"), "image_height", "positive");
  check_bad(variant("no_k", "camera_matrix:", "kamera_matrix:"), "camera_matrix", "missing key");
  check_bad(variant("neg_fx", "data: [ 640., 0., 640.", "data: [ -640., 0., 640."), "camera_matrix",
            "fx must be positive");
  check_bad(variant("zero_fy", "0., 640., 360.", "0., 0., 360."), "camera_matrix", "fy must be positive");
  check_bad(variant("nan_fx", "data: [ 640., 0., 640.", "data: [ .nan, 0., 640."), "camera_matrix",
            "non-finite");
  check_bad(variant("inf_fx", "data: [ 640., 0., 640.", "data: [ .inf, 0., 640."), "camera_matrix",
            "non-finite");
  check_bad(variant("k_2x3",
                    "rows: 3\n   cols: 3\n   dt: d\n   data: [ 640., 0., 640., 0., 640., 360., 0., 0., 1. ]",
                    "rows: 2\n   cols: 3\n   dt: d\n   data: [ 640., 0., 640., 0., 640., 360. ]"),
            "camera_matrix", "must be 3x3");
  check_bad(variant("model", "distortion_model: plumb_bob", "distortion_model: rational_polynomial"),
            "distortion_model", "unknown distortion model 'rational_polynomial'");
  check_bad(variant("no_model",
                    "distortion_model: plumb_bob          # plumb_bob (OpenCV k1 k2 p1 p2 k3) or none\n", ""),
            "distortion_model", "missing key");
  check_bad(variant("d_size", "cols: 5\n   dt: d\n   data: [ 0., 0., 0., 0., 0. ]",
                    "cols: 8\n   dt: d\n   data: [ 0., 0., 0., 0., 0., 0., 0., 0. ]"),
            "distortion_coefficients", "must be 1x4, 1x5");
  check_bad(variant("d_nan", "data: [ 0., 0., 0., 0., 0. ]", "data: [ 0., .nan, 0., 0., 0. ]"),
            "distortion_coefficients", "non-finite");
  check_bad(variant("no_d", "distortion_coefficients:", "distortion_coeffs:"), "distortion_coefficients",
            "missing key");
  check_bad(variant("scale", "depth_scale: 0.001", "depth_scale: -0.001"), "depth_scale", "positive");
  check_bad(variant("no_scale", "depth_scale: 0.001\n", ""), "depth_scale", "missing key");
  check_bad(variant("no_pose", "world_T_camera:", "camera_T_world:"), "world_T_camera", "missing key");
  check_bad(variant("sheared", "data: [ 0., 1., 0., 0.80,", "data: [ 0.1, 1., 0., 0.80,"), "world_T_camera",
            "not orthonormal");
  check_bad(variant("mirror", "0., 0., -1., 1.0,", "0., 0., 1., 1.0,"), "world_T_camera", "reflection");
  check_bad(variant("scaled", "0., 0., 0., 1. ]   #", "0., 0., 0., 2. ]   #"), "world_T_camera", "last row");
  check_bad(variant("pose_3x4", "rows: 4\n   cols: 4", "rows: 3\n   cols: 4"), "world_T_camera", "");
  check_bad(variant("half_depth", "depth_scale: 0.001", "depth_scale: 0.001\ndepth_image_width: 640"),
            "depth_image_height", "missing key");

  // Unreadable or unparsable files name the file alone.
  const std::string missing = scratch("does_not_exist.yaml");
  CHECK_THROWS_AS(load_camera_file(missing), InvalidArgument);
  try {
    (void)load_camera_file(missing);
  } catch (const InvalidArgument& e) {
    CHECK(e.argument() == missing);
  }
  const std::string garbage = scratch("garbage.yaml");
  write_text(garbage, "%YAML:1.0\n---\nimage_width: [1, 2\n  : : :\n");
  try {
    (void)load_camera_file(garbage);
    FAIL("garbage parsed");
  } catch (const InvalidArgument& e) {
    CHECK_THAT(e.argument(), StartsWith(garbage));
  }
}

TEST_CASE("saving refuses what loading would refuse", "[vision][camera_file][errors]") {
  CameraFile f;
  CHECK_THROWS_WITH(save_camera_file(scratch("x.txt"), f), Contains("camera files end in"));
  f.intrinsics.fx = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(save_camera_file(scratch("fx.yaml"), f), Contains("intrinsics.fx: must be finite"));
  f = CameraFile{};
  f.depth_scale = 0.0;
  CHECK_THROWS_WITH(save_camera_file(scratch("s.yaml"), f), Contains("depth_scale"));
  f = CameraFile{};
  f.world_T_camera.linear()(0, 1) = 0.5;
  CHECK_THROWS_WITH(save_camera_file(scratch("w.yaml"), f),
                    Contains("world_T_camera: rotation is not orthonormal"));
  f = CameraFile{};
  f.depth_intrinsics = CameraIntrinsicsd{};
  CHECK_THROWS_WITH(save_camera_file(scratch("d.yaml"), f), Contains("color_T_depth"));
}

TEST_CASE("camera files out of their physical ranges are refused by field, before anything is allocated",
          "[vision][camera_file][errors]") {
  // image_width 2^31 - 1 (bad_alloc in the detector's tables), 4294968576 (read as 1280
  // through a 32-bit wrap), a principal point 1e12 px away (a stack 8.2e7 m thick), a
  // focal length of 1e-300 (blamed on world_T_camera), an 8-bit matrix type that clamps
  // 640 to 255, depth units of a kilometre.
  check_bad(variant("huge_width", "image_width: 1280", "image_width: 2147483647"), "image_width",
            "[16, 16384] px");
  check_bad(variant("wrapped_width", "image_width: 1280", "image_width: 4294968576"), "image_width",
            "got 4294968576");
  check_bad(
      variant("area", "image_width: 1280\nimage_height: 720", "image_width: 16384\nimage_height: 16384"),
      "image_width", "pixels");
  check_bad(
      variant("far_pp", "data: [ 640., 0., 640., 0., 640., 360.", "data: [ 640., 0., 1e12, 0., 640., 1e12"),
      "camera_matrix", "principal point cx");
  check_bad(variant("tiny_fx", "data: [ 640., 0., 640.", "data: [ 1e-300, 0., 640."), "camera_matrix",
            "focal length fx must be in");
  check_bad(variant("dt_u", "dt: d\n   data: [ 640.", "dt: u\n   data: [ 640."), "camera_matrix.dt",
            "must be d or f");
  check_bad(variant("km_units", "depth_scale: 0.001", "depth_scale: 1000"), "depth_scale", "[1e-06, 1]");
  check_bad(variant("far_pose", "0., 0., -1., 1.0,", "0., 0., -1., 1e6,"), "world_T_camera",
            "from the origin");
  check_bad(variant("unknown", "depth_scale: 0.001", "depth_scale: 0.001\ndepth_scael: 0.001"), "depth_scael",
            "unknown key");
  // ROS camera_info's and OpenCV calibration's own keys are skipped, not refused.
  const std::string ros =
      variant("ros_keys", "depth_scale: 0.001",
              "depth_scale: 0.001\ncamera_name: d455\nprojection_matrix:\n  rows: 3\n  cols: 4\n"
              "  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0]\navg_reprojection_error: 0.2");
  CHECK_NOTHROW(load_camera_file(ros));
  std::remove(ros.c_str());
}
