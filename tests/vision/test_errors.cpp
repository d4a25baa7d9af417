// Bad input to the vision module's smaller entry points (docs/errors.md): the camera
// model's optional results, the noise-model and plane-fit checks, fit_plane's status
// for unusable point sets, and the camera-file loader on files that are not camera files.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <stackpick/vision/camera_file.hpp>
#include <stackpick/vision/camera_model.hpp>
#include <stackpick/vision/depth_uncertainty.hpp>
#include <stackpick/vision/deprojection.hpp>
#include <stackpick/vision/plane_fit.hpp>

#include "catch.hpp"

using namespace stackpick;
using Catch::Matchers::StartsWith;

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

std::string argument_of(void (*f)()) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.argument();
  }
  return "(no exception)";
}

}  // namespace

TEST_CASE("camera model: non-finite, behind-the-camera and zero-depth input give empty results",
          "[vision][errors]") {
  const CameraModeld cam;
  CHECK_FALSE(cam.project(Eigen::Vector3d(kNan, 0, 1)));
  CHECK_FALSE(cam.project(Eigen::Vector3d(0, 0, kInf)));
  CHECK_FALSE(cam.project(Eigen::Vector3d(0, 0, 0)));
  CHECK_FALSE(cam.project(Eigen::Vector3d(0.1, 0, -1)));
  CHECK_FALSE(cam.pixel_to_ray(Eigen::Vector2d(kNan, 10)));
  CHECK_FALSE(cam.deproject(Eigen::Vector2d(10, 10), 0.0));
  CHECK_FALSE(cam.deproject(Eigen::Vector2d(10, 10), -1.0));
  CHECK_FALSE(cam.deproject(Eigen::Vector2d(10, 10), kNan));
  CHECK_FALSE(cam.deproject(Eigen::Vector2d(kInf, 10), 1.0));
  CHECK_FALSE(cam.in_image(Eigen::Vector2d(kNan, 0)));
}

TEST_CASE("noise model and plane-fit parameters are refused naming the field", "[vision][errors]") {
  CHECK(argument_of([] {
          StereoNoiseModeld m;
          m.baseline = 0;
          validate_noise_model(m);
        }) == "noise.baseline");
  CHECK(argument_of([] {
          StereoNoiseModeld m;
          m.focal_px = kNan;
          validate_noise_model(m);
        }) == "noise.focal_px");
  CHECK(argument_of([] {
          StereoNoiseModeld m;
          m.subpixel = -1;
          validate_noise_model(m);
        }) == "noise.subpixel");
  CHECK(argument_of([] {
          StereoNoiseModeld m;
          m.pixel_sigma = kInf;
          validate_noise_model(m);
        }) == "noise.pixel_sigma");
  CHECK(argument_of([] {
          PlaneFitParamsd p;
          p.inlier_threshold = 0;
          validate_plane_fit_params(p);
        }) == "plane.inlier_threshold");
  CHECK(argument_of([] {
          PlaneFitParamsd p;
          p.ransac_iterations = 0;
          validate_plane_fit_params(p);
        }) == "plane.ransac_iterations");
  CHECK(argument_of([] {
          PlaneFitParamsd p;
          p.irls_iterations = -1;
          validate_plane_fit_params(p);
        }) == "plane.irls_iterations");
  CHECK(argument_of([] {
          PlaneFitParamsd p;
          p.huber_delta = kNan;
          validate_plane_fit_params(p);
        }) == "plane.huber_delta");
  CHECK(argument_of([] {
          PlaneFitParamsd p;
          p.min_inliers = 2;
          validate_plane_fit_params(p);
        }) == "plane.min_inliers");
}

TEST_CASE("fit_plane reports unusable point sets with a status, never a NaN plane", "[vision][errors]") {
  const PlaneFitParamsd p;
  CHECK(fit_plane<double>(nullptr, 100, p).status == PlaneFitStatus::TooFewPoints);
  std::vector<Eigen::Vector3d> pts(10, Eigen::Vector3d(0, 0, 1));
  CHECK(fit_plane(pts.data(), pts.size(), p).status == PlaneFitStatus::TooFewPoints);  // < min_inliers
  pts.assign(200, Eigen::Vector3d(0.1, 0.2, 1.0));                                     // coincident
  const auto coincident = fit_plane(pts.data(), pts.size(), p);
  CHECK(coincident.status != PlaneFitStatus::Ok);
  for (int i = 0; i < 200; ++i)
    pts[std::size_t(i)] = Eigen::Vector3d(0.001 * i, 0.002 * i, 1.0);  // collinear
  const auto collinear = fit_plane(pts.data(), pts.size(), p);
  CHECK(collinear.status != PlaneFitStatus::Ok);
  pts.assign(200, Eigen::Vector3d(kNan, 0, 1));
  const auto nan = fit_plane(pts.data(), pts.size(), p);
  CHECK(nan.status != PlaneFitStatus::Ok);
  for (const auto* r : {&coincident, &collinear, &nan})
    if (r->status == PlaneFitStatus::Ok) CHECK(r->plane.normal.allFinite());
}

TEST_CASE("load_camera_file on an empty file, a folder and plain text names the path",
          "[vision][camera_file][errors]") {
  const std::string dir = std::string(STACKPICK_TEST_DATA_DIR) + "/cameras";
  const std::string empty = "stackpick_test_errors_empty.yaml", text = "stackpick_test_errors_text.yaml";
  std::ofstream(empty).close();
  std::ofstream(text) << "this is not a camera file\n";
  for (const std::string& path : {empty, dir, text}) {
    try {
      (void)load_camera_file(path);
      FAIL("accepted " << path);
    } catch (const InvalidArgument& e) {
      CHECK_THAT(e.argument(), StartsWith(path));
    }
  }
  std::remove(empty.c_str());
  std::remove(text.c_str());
}

TEST_CASE("Deprojector: per-frame problems are statuses, nothing is thrown",
          "[vision][deprojection][errors]") {
  CameraIntrinsicsd k;
  k.width = 64;
  k.height = 48;
  k.fx = k.fy = 60;
  k.cx = 32;
  k.cy = 24;
  const CameraModeld cam(k);
  Deprojectord d(cam, Posed::Identity(), 0.001);
  cv::Mat depth(48, 64, CV_16UC1, cv::Scalar(1000));
  depth.at<std::uint16_t>(10, 10) = 0;  // a hole
  DeprojectedPointd out;
  const cv::Rect box(8, 8, 40, 30);
  CHECK(d.deproject(Eigen::Vector2d(20, 20), depth, box, DepthStrategy::AtPixel, out) ==
        DeprojectionStatus::Ok);
  CHECK(d.deproject(Eigen::Vector2d(kNan, 20), depth, box, out) == DeprojectionStatus::OutsideImage);
  CHECK(d.deproject(Eigen::Vector2d(-5, 20), depth, box, out) == DeprojectionStatus::OutsideImage);
  CHECK(d.deproject(Eigen::Vector2d(20, 200), depth, box, out) == DeprojectionStatus::OutsideImage);
  CHECK(d.deproject(Eigen::Vector2d(10, 10), depth, box, DepthStrategy::AtPixel, out) ==
        DeprojectionStatus::NoDepth);
  CHECK(d.deproject(Eigen::Vector2d(20, 20), depth, cv::Rect(), DepthStrategy::PlaneFit, out) ==
        DeprojectionStatus::NoRegion);
  CHECK(d.deproject(Eigen::Vector2d(20, 20), depth, cv::Rect(), DepthStrategy::BoxCentroid, out) ==
        DeprojectionStatus::NoRegion);
  const cv::Mat d8(48, 64, CV_8UC1, cv::Scalar(100)), small(24, 32, CV_16UC1, cv::Scalar(1000));
  CHECK(d.deproject(Eigen::Vector2d(20, 20), d8, box, out) == DeprojectionStatus::BadImage);
  CHECK(d.deproject(Eigen::Vector2d(20, 20), small, box, out) == DeprojectionStatus::BadImage);
  CHECK(d.deproject_at_depth(Eigen::Vector2d(20, 20), 0.01, out) ==
        DeprojectionStatus::NoDepth);  // < min_depth
  CHECK(d.deproject_at_depth(Eigen::Vector2d(20, 20), kNan, out) == DeprojectionStatus::NoDepth);
  const cv::Mat zeros = cv::Mat::zeros(48, 64, CV_16UC1);
  CHECK(d.deproject(Eigen::Vector2d(20, 20), zeros, box, DepthStrategy::WindowMedian, out) ==
        DeprojectionStatus::NoDepth);
  CHECK(d.deproject(Eigen::Vector2d(20, 20), zeros, box, DepthStrategy::PlaneFit, out) ==
        DeprojectionStatus::NoDepth);
  cv::Mat points, valid;
  CHECK(d.world_cloud(depth, points, valid) == DeprojectionStatus::BadImage);  // buffers not made
  d.make_cloud_buffers(points, valid);
  CHECK(d.world_cloud(depth, points, valid) == DeprojectionStatus::Ok);
  CHECK(d.world_cloud(small, points, valid) == DeprojectionStatus::BadImage);
  CHECK_THROWS_WITH(validate_depth_image(d8, 64, 48, "frames.csv: depth"),
                    StartsWith("frames.csv: depth: depth image is 8-bit"));
  CHECK_THROWS_WITH(validate_depth_image(small, 64, 48, "depth"), StartsWith("depth: depth image is 32x24"));
  CHECK_THROWS_WITH(validate_depth_image(cv::Mat(), 64, 48, "depth"),
                    StartsWith("depth: depth image is empty"));
}

TEST_CASE("load_camera_file refuses the fuzzer's damaged matrix headers by name, without a huge allocation",
          "[vision][camera_file][errors]") {
  // tests/fuzz/regressions/camera_file: an !!opencv-matrix with a non-integer cols (OpenCV
  // allocated 48 GB before any check), ROS rows/cols that overflowed rows * cols, an empty
  // nested key (once std::length_error from cv::FileStorage::open; now a line error).
  const std::string dir = std::string(STACKPICK_TEST_DATA_DIR) + "/../fuzz/regressions/camera_file/";
  for (const char* name :
       {"opencv_matrix_bad_cols.yaml", "rows_cols_int_overflow.yaml", "empty_key_length_error.yaml"}) {
    const std::string path = dir + name;
    REQUIRE(std::ifstream(path).good());
    try {
      (void)load_camera_file(path);
      FAIL("accepted " << path);
    } catch (const InvalidArgument& e) {
      CHECK_THAT(e.argument(), StartsWith(path));
    }
  }
}
