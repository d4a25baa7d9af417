// Deprojection (thesis 4.3): the thesis's closed form, whole-image world clouds against
// per-pixel deprojection, depth-image checks, the sensor noise model, the robust plane
// fit, and the measured comparison of the notch depth strategies on an analytic scene.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <vector>

#include <stackpick/geometry/pose.hpp>
#include <stackpick/vision/deprojection.hpp>

#include "analytic_scene.hpp"
#include "catch.hpp"
#include "random.hpp"
#include "cameras.hpp"

using namespace stackpick;
using Catch::Matchers::Contains;

namespace {

/// The reference mounting, tilted by @p tilt_rad about the camera's x axis (along +y_W).
Posed cell_pose(double tilt_rad) {
  Posed T = CameraFile::default_world_T_camera();
  T.linear() = T.linear() * Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return T;
}

bool report() { return std::getenv("STACKPICK_REPORT") != nullptr; }

}  // namespace

TEST_CASE("the thesis's closed form for an undistorted camera", "[vision][deprojection]") {
  Deprojectord dp(CameraModeld{}, CameraFile::default_world_T_camera(), 0.001);
  DeprojectedPointd p;
  REQUIRE(dp.deproject_at_depth(Eigen::Vector2d(640, 360), 1.0, p) == DeprojectionStatus::Ok);
  CHECK(p.world.isApprox(Eigen::Vector3d(0.80, 0.0, 0.0), 1e-15));
  // x' = (u − cx)/fx, X = x' z; camera x is +y_W, camera y is +x_W, z is −z_W.
  const double u = 900.5, v = 100.25, z = 0.895;
  REQUIRE(dp.deproject_at_depth(Eigen::Vector2d(u, v), z, p) == DeprojectionStatus::Ok);
  const Eigen::Vector3d Pc((u - 640) / 640 * z, (v - 360) / 640 * z, z);
  CHECK((p.camera - Pc).norm() <= 1e-15);
  CHECK((p.world - Eigen::Vector3d(0.80 + Pc.y(), Pc.x(), 1.0 - z)).norm() <= 1e-15);
  // σ_z = z² s/(f B): 1.3 mm at 1 m for the D455 defaults, and it shows as σ of world z.
  CHECK_THAT(depth_sigma(StereoNoiseModeld{}, 1.0), Catch::Matchers::WithinRel(0.08 / (640 * 0.095), 1e-12));
  CHECK(depth_sigma(StereoNoiseModeld{}, 1.0) == Approx(0.001316).epsilon(1e-3));
  REQUIRE(dp.deproject_at_depth(Eigen::Vector2d(640, 360), 1.0, p) == DeprojectionStatus::Ok);
  CHECK(p.world_sigma.z() == Approx(0.001316).epsilon(1e-3));
  CHECK(p.world_sigma.x() == Approx(0.0).margin(1e-15));
  // Off axis, σ_X = |x'| σ_z (camera x is world y here).
  REQUIRE(dp.deproject_at_depth(Eigen::Vector2d(640 + 320, 360), 1.0, p) == DeprojectionStatus::Ok);
  CHECK(p.world_sigma.y() == Approx(0.5 * 0.001316).epsilon(1e-3));
  CHECK(dp.deproject_at_depth(Eigen::Vector2d(640, 360), 0.0, p) == DeprojectionStatus::NoDepth);
}

TEMPLATE_TEST_CASE("a whole depth image becomes the same world cloud as per-pixel deprojection",
                   "[vision][deprojection]", double, float) {
  using S = TestType;
  const Pose<S> T = cell_pose(0.03).template cast<S>();
  Deprojector<S> dp(CameraModel<S>(cast_intrinsics<S>(test::d455_color())), T, S(0.001));
  const CameraModel<S> cam(cast_intrinsics<S>(test::d455_color()));
  cv::Mat depth(720, 1280, CV_16UC1);
  test::Random rng(6101);
  for (int v = 0; v < 720; ++v)
    for (int u = 0; u < 1280; ++u)
      depth.at<std::uint16_t>(v, u) =
          static_cast<std::uint16_t>(rng.integer(0, 10) == 0 ? 0 : rng.integer(400, 3000));
  depth.at<std::uint16_t>(5, 5) = 50;  // below min_depth
  cv::Mat pts, valid;
  dp.make_cloud_buffers(pts, valid);
  int count = -1;
  REQUIRE(dp.world_cloud(depth, pts, valid, &count) == DeprojectionStatus::Ok);
  int expected = 0, mask_mismatch = 0;
  double worst = 0.0;
  for (int v = 0; v < 720; v += 3)
    for (int u = 0; u < 1280; u += 3) {
      const std::uint16_t d = depth.at<std::uint16_t>(v, u);
      const bool good = d >= 100;
      mask_mismatch += ((valid.at<std::uint8_t>(v, u) != 0) == good) ? 0 : 1;
      if (!good) continue;
      const auto P = cam.deproject(Eigen::Matrix<S, 2, 1>(S(u), S(v)), S(0.001) * S(d));
      if (!P) {
        ++mask_mismatch;
        continue;
      }
      const Vector3<S> W = T * *P;
      const cv::Vec3f c = pts.at<cv::Vec3f>(v, u);
      worst = std::max(worst, static_cast<double>((W - Vector3<S>(S(c[0]), S(c[1]), S(c[2]))).norm()));
    }
  CHECK(mask_mismatch == 0);
  CHECK(worst <= 2e-6);  // float table and output: a few µm at 3 m
  for (int v = 0; v < 720; ++v)
    for (int u = 0; u < 1280; ++u) expected += depth.at<std::uint16_t>(v, u) >= 100 ? 1 : 0;
  CHECK(count == expected);

  cv::Mat small(480, 640, CV_16UC1, cv::Scalar(1000));
  CHECK(dp.world_cloud(small, pts, valid) == DeprojectionStatus::BadImage);
  cv::Mat eight(720, 1280, CV_8UC1, cv::Scalar(10));
  CHECK(dp.world_cloud(eight, pts, valid) == DeprojectionStatus::BadImage);
  cv::Mat wrong_out;
  CHECK(dp.world_cloud(depth, wrong_out, valid) == DeprojectionStatus::BadImage);
}

TEST_CASE("depth images are checked at the boundary, naming the field", "[vision][deprojection][errors]") {
  CHECK_THROWS_WITH(validate_depth_image(cv::Mat(), 1280, 720, "f.csv: depth"),
                    Contains("f.csv: depth: depth image is empty"));
  CHECK_THROWS_WITH(validate_depth_image(cv::Mat(720, 1280, CV_8UC1), 1280, 720, "depth"), Contains("8-bit"));
  CHECK_THROWS_WITH(validate_depth_image(cv::Mat(720, 1280, CV_8UC3), 1280, 720, "depth"), Contains("8-bit"));
  CHECK_THROWS_WITH(validate_depth_image(cv::Mat(720, 1280, CV_32FC1), 1280, 720, "depth"),
                    Contains("CV_16UC1"));
  CHECK_THROWS_WITH(validate_depth_image(cv::Mat(480, 640, CV_16UC1), 1280, 720, "depth"),
                    Contains("640x480, expected 1280x720"));
  CHECK_NOTHROW(validate_depth_image(cv::Mat(720, 1280, CV_16UC1), 1280, 720, "depth"));
  Posed sheared = Posed::Identity();
  sheared.linear()(0, 1) = 0.1;
  CHECK_THROWS_WITH(Deprojectord(CameraModeld{}, sheared, 0.001), Contains("world_T_camera"));
  CHECK_THROWS_WITH(Deprojectord(CameraModeld{}, Posed::Identity(), 0.0), Contains("depth_scale"));
  DeprojectionParamsd bad;
  bad.plane.inlier_threshold = -1;
  CHECK_THROWS_WITH(Deprojectord(CameraModeld{}, Posed::Identity(), 0.001, bad),
                    Contains("plane.inlier_threshold"));
}

TEST_CASE("the robust plane fit recovers a known plane under sensor noise, outliers and holes",
          "[vision][plane_fit]") {
  test::Random rng(6102);
  const Eigen::Vector3d n_true = Eigen::Vector3d(0.03, -0.02, 1.0).normalized();
  const double d_true = 0.105;
  const Eigen::Vector3d e1 = n_true.unitOrthogonal(), e2 = n_true.cross(e1);
  std::vector<Eigen::Vector3d> pts;
  const double sigma = depth_sigma(StereoNoiseModeld{}, 0.895);
  std::mt19937 gen(6103);
  std::normal_distribution<double> n01;
  for (int i = 0; i < 3000; ++i) {
    if (rng.integer(0, 9) == 0) continue;  // holes
    Eigen::Vector3d p = d_true * n_true + rng.uniform(-0.12, 0.12) * e1 + rng.uniform(-0.3, 0.3) * e2;
    if (rng.integer(0, 4) == 0)
      p += n_true * rng.uniform(-0.12, 0.05);  // 20% gross outliers (belt seen through edges, flying pixels)
    else
      p += n_true * sigma * n01(gen);
    pts.push_back(p);
  }
  const PlaneFitResult<double> fit = fit_plane(pts.data(), pts.size(), PlaneFitParamsd{});
  REQUIRE(fit.status == PlaneFitStatus::Ok);
  CHECK(std::acos(std::min(1.0, fit.plane.normal.dot(n_true))) < 2e-3);
  CHECK(std::abs(fit.plane.offset - d_true) < 2e-4);
  CHECK(fit.rms == Approx(sigma).epsilon(0.15));
  CHECK(fit.offset_sigma < 1e-4);
  CHECK(fit.inliers > 1900);

  std::vector<Eigen::Vector3f> ptsf;
  for (const auto& p : pts) ptsf.push_back(p.cast<float>());
  const PlaneFitResult<float> fitf = fit_plane(ptsf.data(), ptsf.size(), PlaneFitParams<float>{});
  REQUIRE(fitf.status == PlaneFitStatus::Ok);
  CHECK(std::abs(fitf.plane.offset - float(d_true)) < 3e-4f);

  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i < 100; ++i) line.emplace_back(0.01 * i, 0.02 * i, 0.0);
  CHECK(fit_plane(line.data(), line.size(), PlaneFitParamsd{}).status == PlaneFitStatus::Degenerate);
  CHECK(fit_plane(line.data(), 5, PlaneFitParamsd{}).status == PlaneFitStatus::TooFewPoints);
}

TEST_CASE("notch depth strategies on an analytic envelope line: the plane fit is best",
          "[vision][deprojection][strategies]") {
  const std::vector<double> notch_y{-0.31, -0.155, 0.0, 0.155, 0.31};
  const test::Scene scene = test::envelope_line(notch_y);
  const DepthStrategy strategies[] = {DepthStrategy::AtPixel, DepthStrategy::WindowMedian,
                                      DepthStrategy::BoxCentroid, DepthStrategy::PlaneFit};
  for (const double tilt : {0.0, 0.035}) {  // level, and 2° off level about the belt axis
    const Posed T = cell_pose(tilt);
    const CameraModeld cam(test::d455_color());
    Deprojectord dp(cam, T, 0.001);
    const cv::Mat metres = scene.render_metres(cam, T);
    // The envelope-top bounding box: the projection of the stack top's near and far edges.
    int v_lo = 720, v_hi = 0;
    for (const double x : {0.80 - 0.1205, 0.80 + 0.1205})
      for (const double y : {-0.45, 0.0, 0.45}) {
        const auto px = cam.project(T.inverse() * Eigen::Vector3d(x, y, 0.105));
        REQUIRE(px);
        v_lo = std::min(v_lo, static_cast<int>(std::floor(px->y())));
        v_hi = std::max(v_hi, static_cast<int>(std::ceil(px->y())));
      }
    const cv::Rect box(0, v_lo, 1280, v_hi - v_lo);
    double sq[4] = {0, 0, 0, 0};
    int n[4] = {0, 0, 0, 0};
    std::vector<double> errs[4];
    for (std::uint32_t seed = 1; seed <= 6; ++seed) {
      const cv::Mat depth = test::sensor_depth(metres, 0.001, 6200 + seed);
      for (const double y : notch_y) {
        // The notch position: its top edge, mid-thickness, middle of the part that sticks out.
        const Eigen::Vector3d truth(0.80 - 0.1205 - 0.0075, y - 0.000775 / 2, 0.105);
        const auto px = cam.project(T.inverse() * truth);
        REQUIRE(px);
        for (int s = 0; s < 4; ++s) {
          DeprojectedPointd p;
          if (dp.deproject(*px, depth, box, strategies[s], p) != DeprojectionStatus::Ok) continue;
          sq[s] += (p.world - truth).squaredNorm();
          errs[s].push_back((p.world - truth).norm());
          ++n[s];
        }
      }
    }
    double rms[4];
    for (int s = 0; s < 4; ++s)
      rms[s] = n[s] ? std::sqrt(sq[s] / n[s]) : std::numeric_limits<double>::infinity();
    if (report()) {
      std::printf("tilt %.3f rad:", tilt);
      for (int s = 0; s < 4; ++s) {
        std::sort(errs[s].begin(), errs[s].end());
        std::printf("  %s rms %.3f / median %.3f / max %.3f mm (%d)", to_string(strategies[s]), 1e3 * rms[s],
                    errs[s].empty() ? 0.0 : 1e3 * errs[s][errs[s].size() / 2],
                    errs[s].empty() ? 0.0 : 1e3 * errs[s].back(), n[s]);
      }
      std::printf("\n");
    }
    INFO("tilt " << tilt << " rms " << rms[0] << " " << rms[1] << " " << rms[2] << " " << rms[3]);
    CHECK(n[3] == 30);       // the plane fit never fails here
    CHECK(rms[3] < 3e-4);    // sub-millimetre
    CHECK(rms[3] < rms[2]);  // better than the thesis's bounding-box centroid
    CHECK(rms[0] > 5e-3);    // the notch pixel itself sees the belt through the thin notch
  }
}
