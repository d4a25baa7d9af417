// Camera model: project ∘ deproject = identity over the whole image for every lens model,
// agreement with OpenCV (plumb_bob, cv::fisheye) and with librealsense's equations
// (inverse Brown–Conrady as its current rs2_project_point_to_pixel / rs2_deproject_pixel_to_point
// compute it), and the boundary checks.
#include <cmath>
#include <limits>
#include <vector>

#include <opencv2/calib3d.hpp>

#include <stackpick/vision/camera_model.hpp>

#include "catch.hpp"
#include "random.hpp"
#include "cameras.hpp"

using namespace stackpick;
using Catch::Matchers::Contains;

namespace {

cv::Mat camera_matrix(const CameraIntrinsicsd& k) {
  return (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
}

/// Round trip over the image: pixel → (deproject at depth z) → project. Returns the worst
/// pixel error and counts the pixels that deprojected.
double worst_round_trip(const CameraModeld& cam, int stride, int& deprojected, int& total) {
  double worst = 0.0;
  deprojected = 0;
  total = 0;
  for (int v = 0; v < cam.height(); ++v) {
    if (v % stride != 0 && v != cam.height() - 1) continue;
    for (int u = 0; u < cam.width(); ++u) {
      if (u % stride != 0 && u != cam.width() - 1) continue;
      ++total;
      const Eigen::Vector2d px(u, v);
      const auto P = cam.deproject(px, 1.23);
      if (!P) continue;
      ++deprojected;
      const auto back = cam.project(*P);
      worst = back ? std::max(worst, (*back - px).norm()) : std::numeric_limits<double>::infinity();
    }
  }
  return worst;
}

}  // namespace

TEST_CASE("project after deproject is the identity to 1e-9 px over the whole image",
          "[vision][camera_model]") {
  int ok = 0, total = 0;
  SECTION("no distortion (the reference cell camera)") {
    const CameraModeld cam;
    CHECK(worst_round_trip(cam, 1, ok, total) <= 1e-9);
    CHECK(ok == total);
    CHECK(total == 1280 * 720);
  }
  SECTION("plumb_bob") {
    const CameraModeld cam(test::webcam_plumb_bob());
    CHECK(worst_round_trip(cam, 2, ok, total) <= 1e-9);
    CHECK(ok == total);
  }
  SECTION("inverse Brown-Conrady, a real D455 colour calibration, every pixel") {
    const CameraModeld cam(test::d455_color());
    CHECK(worst_round_trip(cam, 1, ok, total) <= 1e-9);
    CHECK(ok == total);
    CHECK(total == 1280 * 720);
  }
  SECTION("Kannala-Brandt fisheye: every pixel inside the 90-degree cone") {
    const CameraModeld cam(test::t265_fisheye());
    CHECK(worst_round_trip(cam, 2, ok, total) <= 1e-9);
    // Every pixel up to θ_d = 1.3 rad (≈ 80° off axis) deprojects; beyond 90° none can.
    CHECK(ok > total / 2);
    int inside = 0, inside_ok = 0;
    for (int v = 0; v < 800; v += 5)
      for (int u = 0; u < 848; u += 5)
        if (std::hypot((u - 424.0) / 286.0, (v - 400.0) / 286.5) < 1.3) {
          ++inside;
          inside_ok += cam.deproject(Eigen::Vector2d(u, v), 1.0).has_value() ? 1 : 0;
        }
    CHECK(inside_ok == inside);
  }
}

TEST_CASE("deproject after project returns the point for rays in the field of view",
          "[vision][camera_model]") {
  test::Random rng(6001);
  for (const auto& k :
       {test::d455_color(), test::webcam_plumb_bob(), test::t265_fisheye(), CameraIntrinsicsd{}}) {
    const CameraModeld cam(k);
    for (int i = 0; i < 2000; ++i) {
      const double z = rng.uniform(0.3, 3.0);
      const Eigen::Vector3d P(rng.uniform(-0.5, 0.5) * z, rng.uniform(-0.3, 0.3) * z, z);
      const auto px = cam.project(P);
      REQUIRE(px);
      const auto back = cam.deproject(*px, z);
      REQUIRE(back);
      CHECK((*back - P).norm() <= 1e-12 * z);
    }
  }
}

TEST_CASE("plumb_bob agrees with cv::projectPoints and cv::undistortPoints",
          "[vision][camera_model][opencv]") {
  const CameraIntrinsicsd k = test::webcam_plumb_bob();
  const CameraModeld cam(k);
  const cv::Mat K = camera_matrix(k);
  const cv::Mat D =
      (cv::Mat_<double>(1, 5) << k.coeffs[0], k.coeffs[1], k.coeffs[2], k.coeffs[3], k.coeffs[4]);
  test::Random rng(6002);
  std::vector<cv::Point3d> pts;
  for (int i = 0; i < 500; ++i) {
    const double z = rng.uniform(0.5, 2.0);
    pts.emplace_back(rng.uniform(-0.65, 0.65) * z, rng.uniform(-0.36, 0.36) * z, z);
  }
  std::vector<cv::Point2d> cv_px;
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, cv_px);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto px = cam.project(Eigen::Vector3d(pts[i].x, pts[i].y, pts[i].z));
    REQUIRE(px);
    CHECK(std::abs(px->x() - cv_px[i].x) <= 1e-9);
    CHECK(std::abs(px->y() - cv_px[i].y) <= 1e-9);
  }
  // OpenCV's undistortion is a fixed-point iteration: give it enough iterations to converge.
  std::vector<cv::Point2d> image, normalised;
  for (int v = 0; v < 720; v += 9)
    for (int u = 0; u < 1280; u += 9) image.emplace_back(u, v);
  cv::undistortPoints(image, normalised, K, D, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-16));
  double worst = 0.0;
  for (std::size_t i = 0; i < image.size(); ++i) {
    const auto ray = cam.pixel_to_ray(Eigen::Vector2d(image[i].x, image[i].y));
    REQUIRE(ray);
    worst = std::max(worst, std::hypot(ray->x() - normalised[i].x, ray->y() - normalised[i].y));
  }
  CHECK(worst * k.fx <= 1e-6);  // pixels
}

TEST_CASE("Kannala-Brandt agrees with cv::fisheye", "[vision][camera_model][opencv]") {
  const CameraIntrinsicsd k = test::t265_fisheye();
  const CameraModeld cam(k);
  const cv::Mat K = camera_matrix(k);
  const cv::Mat D = (cv::Mat_<double>(1, 4) << k.coeffs[0], k.coeffs[1], k.coeffs[2], k.coeffs[3]);
  test::Random rng(6003);
  std::vector<cv::Point3d> pts;
  for (int i = 0; i < 500; ++i) {
    const double z = rng.uniform(0.5, 2.0);
    pts.emplace_back(rng.uniform(-1.5, 1.5) * z, rng.uniform(-1.5, 1.5) * z, z);
  }
  std::vector<cv::Point2d> cv_px;
  cv::fisheye::projectPoints(pts, cv_px, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto px = cam.project(Eigen::Vector3d(pts[i].x, pts[i].y, pts[i].z));
    REQUIRE(px);
    CHECK(std::abs(px->x() - cv_px[i].x) <= 1e-9);
    CHECK(std::abs(px->y() - cv_px[i].y) <= 1e-9);
  }
  std::vector<cv::Point2d> image, normalised;
  for (int v = 100; v < 700; v += 11)
    for (int u = 124; u < 724; u += 11)
      if (std::hypot((u - k.cx) / k.fx, (v - k.cy) / k.fy) < 1.3) image.emplace_back(u, v);
  cv::fisheye::undistortPoints(image, normalised, K, D, cv::noArray(), cv::noArray(),
                               cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-14));
  for (std::size_t i = 0; i < image.size(); ++i) {
    const auto ray = cam.pixel_to_ray(Eigen::Vector2d(image[i].x, image[i].y));
    REQUIRE(ray);
    CHECK(std::abs(ray->x() - normalised[i].x) <= 1e-8);
    CHECK(std::abs(ray->y() - normalised[i].y) <= 1e-8);
  }
}

namespace {
// librealsense's current equations (src/rs.cpp, v2.43+) for RS2_DISTORTION_INVERSE_BROWN_CONRADY,
// re-derived here as the peer to agree with: projection applies the polynomial (tangential
// terms on the radially scaled point) and deprojection runs ten fixed-point iterations, in float.
Eigen::Vector2d rs_project(const CameraIntrinsicsd& k, const Eigen::Vector3d& P) {
  double x = P.x() / P.z(), y = P.y() / P.z();
  const double r2 = x * x + y * y;
  const double f = 1 + k.coeffs[0] * r2 + k.coeffs[1] * r2 * r2 + k.coeffs[4] * r2 * r2 * r2;
  x *= f;
  y *= f;
  const double dx = x + 2 * k.coeffs[2] * x * y + k.coeffs[3] * (r2 + 2 * x * x);
  const double dy = y + 2 * k.coeffs[3] * x * y + k.coeffs[2] * (r2 + 2 * y * y);
  return {dx * k.fx + k.cx, dy * k.fy + k.cy};
}

Eigen::Vector3f rs_deproject(const CameraIntrinsicsf& k, const Eigen::Vector2f& px, float depth) {
  float x = (px.x() - k.cx) / k.fx, y = (px.y() - k.cy) / k.fy;
  const float xo = x, yo = y;
  for (int i = 0; i < 10; ++i) {
    const float r2 = x * x + y * y;
    const float icdist = 1.0f / (1.0f + ((k.coeffs[4] * r2 + k.coeffs[1]) * r2 + k.coeffs[0]) * r2);
    const float xq = x / icdist, yq = y / icdist;
    const float delta_x = 2 * k.coeffs[2] * xq * yq + k.coeffs[3] * (r2 + 2 * xq * xq);
    const float delta_y = 2 * k.coeffs[3] * xq * yq + k.coeffs[2] * (r2 + 2 * yq * yq);
    x = (xo - delta_x) * icdist;
    y = (yo - delta_y) * icdist;
  }
  return {depth * x, depth * y, depth};
}
}  // namespace

TEST_CASE("inverse Brown-Conrady agrees with librealsense's current project and deproject",
          "[vision][camera_model][librealsense]") {
  const CameraIntrinsicsd k = test::d455_color();
  const CameraModeld cam(k);
  const CameraIntrinsicsf kf = cast_intrinsics<float>(k);
  double worst_project = 0.0, worst_deproject_px = 0.0, max_shift = 0.0;
  for (int v = 0; v < 720; v += 8) {
    for (int u = 0; u < 1280; u += 8) {
      const Eigen::Vector2d px(u, v);
      const auto P = cam.deproject(px, 1.0);
      REQUIRE(P);
      worst_project = std::max(worst_project, (rs_project(k, *P) - px).norm());
      const Eigen::Vector3f Q = rs_deproject(kf, px.cast<float>(), 1.0f);
      worst_deproject_px =
          std::max(worst_deproject_px, (Q.cast<double>().head<2>() - P->head<2>()).norm() * k.fx);
      // How far the lens moves this pixel from where a pinhole would put it.
      max_shift =
          std::max(max_shift, (Eigen::Vector2d(P->x() * k.fx + k.cx, P->y() * k.fy + k.cy) - px).norm());
    }
  }
  CHECK(worst_project <= 1e-9);       // same equations, double precision
  CHECK(worst_deproject_px <= 2e-3);  // librealsense iterates in float, 10 times
  // The documented figure: a D455 colour lens moves edge pixels by several pixels.
  CHECK(max_shift > 5.0);
  CHECK(max_shift < 15.0);
}

TEST_CASE("float cameras round-trip to float precision", "[vision][camera_model]") {
  for (const auto& k :
       {test::d455_color(), test::webcam_plumb_bob(), test::t265_fisheye(), CameraIntrinsicsd{}}) {
    const CameraModelf cam(cast_intrinsics<float>(k));
    const CameraModeld camd(k);
    for (int v = 40; v < std::min(k.height, 700); v += 37) {
      for (int u = 40; u < std::min(k.width, 800); u += 41) {
        const Eigen::Vector2f px(static_cast<float>(u), static_cast<float>(v));
        const auto Pd0 = camd.deproject(px.cast<double>(), 1.5);
        // Outside a fisheye's field, or within a degree of 90° where tan θ amplifies float rounding.
        if (!Pd0 || Pd0->head<2>().norm() > 1.5 * 50.0) continue;
        const auto P = cam.deproject(px, 1.5f);
        REQUIRE(P);
        const auto back = cam.project(*P);
        REQUIRE(back);
        CHECK((*back - px).norm() <= 2e-3f);
        const auto Pd = camd.deproject(px.cast<double>(), 1.5);
        REQUIRE(Pd);
        CHECK((P->cast<double>() - *Pd).norm() <= 1e-5 * Pd->norm());
      }
    }
  }
}

TEST_CASE("projection refuses points behind the camera and past the lens fold", "[vision][camera_model]") {
  const CameraModeld cam(test::webcam_plumb_bob());
  CHECK_FALSE(cam.project(Eigen::Vector3d(0.1, 0.1, 0.0)));
  CHECK_FALSE(cam.project(Eigen::Vector3d(0.1, 0.1, -1.0)));
  CHECK_FALSE(cam.project(Eigen::Vector3d(std::numeric_limits<double>::quiet_NaN(), 0, 1)));
  // r = 3 is far past where this radial polynomial turns back: no pixel, not a wrong one.
  CHECK_FALSE(cam.project(Eigen::Vector3d(3.0, 0.0, 1.0)));
  CHECK_FALSE(cam.deproject(Eigen::Vector2d(640, 360), 0.0));
  CHECK_FALSE(cam.deproject(Eigen::Vector2d(640, 360), -1.0));
  CHECK_FALSE(cam.deproject(Eigen::Vector2d(std::numeric_limits<double>::infinity(), 360), 1.0));
  const CameraModeld fe(test::t265_fisheye());
  CHECK_FALSE(fe.pixel_to_ray(Eigen::Vector2d(0, 0)));  // beyond 90° from the axis
}

TEST_CASE("bad intrinsics are refused with the field's name", "[vision][camera_model][errors]") {
  CameraIntrinsicsd k;
  k.fx = 0;
  CHECK_THROWS_WITH(CameraModeld(k), Contains("intrinsics.fx"));
  k = CameraIntrinsicsd{};
  k.fy = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(CameraModeld(k), Contains("intrinsics.fy"));
  k = CameraIntrinsicsd{};
  k.width = 0;
  CHECK_THROWS_WITH(CameraModeld(k), Contains("intrinsics.width"));
  k = CameraIntrinsicsd{};
  k.coeffs[1] = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(CameraModeld(k), Contains("intrinsics.coeffs"));
  CHECK(distortion_model_from_string("fisheye") == DistortionModel::KannalaBrandt);
  CHECK_FALSE(distortion_model_from_string("rational_polynomial"));
  for (const auto m : {DistortionModel::None, DistortionModel::PlumbBob, DistortionModel::InverseBrownConrady,
                       DistortionModel::KannalaBrandt})
    CHECK(distortion_model_from_string(to_string(m)) == m);
}
