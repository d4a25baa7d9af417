// Depth-to-colour registration (thesis 4.2) against independent truth: an analytic stepped
// scene ray-cast once for a separate depth camera (the input) and once for the colour
// camera (the expected aligned depth).
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include <stackpick/vision/registration.hpp>

#include "analytic_scene.hpp"
#include "catch.hpp"
#include "cameras.hpp"

using namespace stackpick;
using Catch::Matchers::Contains;

namespace {

/// Depth origin 59 mm along −x of the colour camera, a slight rotation as in real units.
Posed color_T_depth() {
  return make_pose(Eigen::AngleAxisd(0.004, Eigen::Vector3d(0.3, 1.0, 0.2).normalized()).toRotationMatrix(),
                   Eigen::Vector3d(-0.059, 0.0002, 0.0004));
}

/// The envelope line plus a 0.30 m block: steps of 0.105 m and 0.30 m, with occlusions.
test::Scene stepped_scene() {
  test::Scene s = test::envelope_line({-0.2, 0.1});
  s.boxes.push_back({Eigen::Vector3d(0.70, 0.18, 0.0), Eigen::Vector3d(0.86, 0.30, 0.30)});
  return s;
}

cv::Mat to_units(const cv::Mat& metres, double scale) {
  cv::Mat out(metres.size(), CV_16UC1, cv::Scalar(0));
  for (int v = 0; v < metres.rows; ++v)
    for (int u = 0; u < metres.cols; ++u) {
      const double z = metres.at<double>(v, u);
      if (std::isfinite(z)) out.at<std::uint16_t>(v, u) = static_cast<std::uint16_t>(std::lround(z / scale));
    }
  return out;
}

/// True where the exact colour depth has a step of more than 1 cm within @p r pixels.
cv::Mat near_edges(const cv::Mat& metres, int r) {
  cv::Mat edge(metres.size(), CV_8UC1, cv::Scalar(0));
  for (int v = 0; v < metres.rows; ++v)
    for (int u = 0; u < metres.cols; ++u) {
      double lo = metres.at<double>(v, u), hi = lo;
      for (int dv = -r; dv <= r; ++dv)
        for (int du = -r; du <= r; ++du) {
          const int vv = std::clamp(v + dv, 0, metres.rows - 1), uu = std::clamp(u + du, 0, metres.cols - 1);
          lo = std::min(lo, metres.at<double>(vv, uu));
          hi = std::max(hi, metres.at<double>(vv, uu));
        }
      edge.at<std::uint8_t>(v, u) = (hi - lo > 0.01) ? 1 : 0;
    }
  return edge;
}

}  // namespace

TEST_CASE("registration reproduces the colour camera's depth of a stepped scene", "[vision][registration]") {
  const Posed world_T_color = CameraFile::default_world_T_camera();
  const Posed world_T_depth = world_T_color * color_T_depth();
  const CameraModeld depth_cam(test::d455_depth()), color_cam(test::d455_color());
  const test::Scene scene = stepped_scene();
  const double scale = 0.001;
  const cv::Mat depth_in = to_units(scene.render_metres(depth_cam, world_T_depth), scale);
  const cv::Mat truth = scene.render_metres(color_cam, world_T_color);
  const cv::Mat edges = near_edges(truth, 3);
  // Colour pixels whose surface point the depth camera sees (in its image, not occluded):
  // only those can be registered.
  cv::Mat seen(720, 1280, CV_8UC1, cv::Scalar(0));
  const Posed depth_T_world = world_T_depth.inverse();
  for (int v = 0; v < 720; ++v)
    for (int u = 0; u < 1280; ++u) {
      const double z = truth.at<double>(v, u);
      const auto ray = color_cam.pixel_to_ray(Eigen::Vector2d(u, v));
      if (!std::isfinite(z) || !ray) continue;
      const Eigen::Vector3d Pd = depth_T_world * (world_T_color * Eigen::Vector3d(*ray * z));
      const auto px = depth_cam.project(Pd);
      if (!px || !depth_cam.in_image(*px)) continue;
      const double zd = scene.depth_along(world_T_depth, Pd / Pd.z());
      seen.at<std::uint8_t>(v, u) = std::abs(zd - Pd.z()) < 0.005 ? 1 : 0;
    }

  for (const HoleFill fill : {HoleFill::None, HoleFill::Nearest, HoleFill::Bilinear}) {
    RegistrationParamsd params;
    params.fill = fill;
    Registrationd reg(depth_cam, color_cam, color_T_depth(), scale, params);
    REQUIRE(reg.align(depth_in) == RegistrationStatus::Ok);
    const cv::Mat& out = reg.output();
    int interior = 0, covered = 0, bad = 0, holes = 0;
    double worst = 0.0;
    for (int v = 0; v < 720; ++v)
      for (int u = 0; u < 1280; ++u) {
        const std::uint16_t d = out.at<std::uint16_t>(v, u);
        holes += d == 0 ? 1 : 0;
        if (edges.at<std::uint8_t>(v, u) || !seen.at<std::uint8_t>(v, u)) continue;
        ++interior;
        if (d == 0) continue;
        ++covered;
        const double err = std::abs(d * scale - truth.at<double>(v, u));
        worst = std::max(worst, err);
        bad += err > 0.0015 ? 1 : 0;  // 1 mm quantisation of input and output, plus resampling
      }
    if (std::getenv("STACKPICK_REPORT"))
      std::printf("fill %d: interior %d, covered %.4f%%, >1.5 mm %d, worst %.2f mm, holes %d\n",
                  static_cast<int>(fill), interior, 100.0 * covered / interior, bad, 1e3 * worst, holes);
    INFO("fill " << static_cast<int>(fill) << " covered " << covered << "/" << interior << " bad " << bad);
    // Away from depth steps every colour pixel gets the right depth: nearest-surface
    // occlusion keeps the belt seen only by the depth camera from overwriting the boxes.
    CHECK(covered >= interior - interior / 2000);
    CHECK(bad == 0);
    CHECK(worst <= 0.0015);
  }
}

TEST_CASE("hole filling closes small gaps only, and never bridges a depth step", "[vision][registration]") {
  const Posed world_T_color = CameraFile::default_world_T_camera();
  const CameraModeld depth_cam(test::d455_depth()), color_cam(test::d455_color());
  const test::Scene scene = stepped_scene();
  const cv::Mat depth_in = to_units(scene.render_metres(depth_cam, world_T_color * color_T_depth()), 0.001);
  int holes[3] = {0, 0, 0};
  int k = 0;
  for (const HoleFill fill : {HoleFill::None, HoleFill::Nearest, HoleFill::Bilinear}) {
    RegistrationParamsd params;
    params.fill = fill;
    Registrationd reg(depth_cam, color_cam, color_T_depth(), 0.001, params);
    cv::Mat out(720, 1280, CV_16UC1);
    REQUIRE(reg.align(depth_in, out) == RegistrationStatus::Ok);
    holes[k++] = cv::countNonZero(out == 0);
  }
  // The occlusion shadows next to the 0.30 m block are several pixels wide: filling
  // narrows them but does not invent the hidden surface.
  CHECK(holes[0] > 1000);
  CHECK(holes[1] < holes[0]);
  CHECK(holes[2] < holes[0]);
  CHECK(holes[1] > 0);

  // A single missing input pixel on a flat area is closed by either fill.
  cv::Mat flat(480, 848, CV_16UC1, cv::Scalar(1000));
  Registrationd reg(depth_cam, color_cam, Posed::Identity(), 0.001);
  cv::Mat out(720, 1280, CV_16UC1);
  REQUIRE(reg.align(flat, out) == RegistrationStatus::Ok);
  const int full = cv::countNonZero(out);
  flat.at<std::uint16_t>(240, 424) = 0;
  REQUIRE(reg.align(flat, out) == RegistrationStatus::Ok);
  CHECK(cv::countNonZero(out) == full);
}

TEST_CASE("registration rejects bad images: at configuration with names, per frame with a status",
          "[vision][registration][errors]") {
  Registrationd reg(CameraModeld(test::d455_depth()), CameraModeld(test::d455_color()), color_T_depth(),
                    0.001);
  CHECK_THROWS_WITH(reg.check_depth_image(cv::Mat(480, 848, CV_8UC1), "cam.yaml: depth"),
                    Contains("cam.yaml: depth: depth image is 8-bit"));
  CHECK_THROWS_WITH(reg.check_depth_image(cv::Mat(), "depth"), Contains("empty"));
  CHECK_THROWS_WITH(reg.check_depth_image(cv::Mat(720, 1280, CV_16UC1), "depth"),
                    Contains("expected 848x480"));
  CHECK(reg.align(cv::Mat(480, 848, CV_8UC1, cv::Scalar(3))) == RegistrationStatus::BadImage);
  CHECK(reg.align(cv::Mat()) == RegistrationStatus::BadImage);
  cv::Mat wrong(480, 848, CV_16UC1);
  CHECK(reg.align(cv::Mat(480, 848, CV_16UC1, cv::Scalar(900)), wrong) == RegistrationStatus::BadImage);
  Posed scaled = Posed::Identity();
  scaled.linear() *= 1.01;
  CHECK_THROWS_WITH(Registrationd(CameraModeld(), CameraModeld(), scaled, 0.001), Contains("color_T_depth"));
  CameraFile f;
  CHECK_THROWS_WITH(Registrationd::from_camera_file(f), Contains("depth_intrinsics"));
  f.depth_intrinsics = test::d455_depth();
  f.color_T_depth = color_T_depth();
  const Registrationd from_file = Registrationd::from_camera_file(f);
  CHECK(from_file.depth_camera().width() == 848);
  CHECK(from_file.output().cols == 1280);
}
