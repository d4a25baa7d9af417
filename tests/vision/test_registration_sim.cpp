// Registration against the simulator: the cell rendered through a separate depth camera
// (848x480, 59 mm beside the colour camera, as a D455), registered onto the colour grid,
// must equal the depth the simulator renders exactly for the colour camera itself.
#include <opencv2/imgproc.hpp>

#include <stackpick/sim/renderer.hpp>
#include <stackpick/sim/scene.hpp>
#include <stackpick/vision/registration.hpp>

#include "catch.hpp"

using namespace stackpick;

namespace {

struct Comparison {
  std::size_t eligible = 0, covered = 0;
  double max_error = 0, sum_error = 0, sum_sq = 0;
};

// Compares registered depth (units) with the exact colour-frame z (m) on the colour pixels
// the depth camera can see, away from depth steps (where a footprint legitimately mixes
// two surfaces).
Comparison compare(const cv::Mat& registered, const cv::Mat& exact, double depth_scale,
                   const RgbdRenderer& rig) {
  const CameraModeld& color = rig.color_camera();
  const CameraModeld& depth = rig.depth_camera();
  const Posed depth_T_color = rig.world_T_depth().inverse(Eigen::Isometry) * rig.world_T_camera();
  cv::Mat valid = exact > 0.0f;
  cv::Mat dmax, dmin;
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(9, 9));
  cv::dilate(exact, dmax, kernel);
  cv::erode(exact, dmin, kernel);
  Comparison c;
  for (int v = 0; v < exact.rows; ++v)
    for (int u = 0; u < exact.cols; ++u) {
      const float z = exact.at<float>(v, u);
      if (!(z > 0.0f) || dmax.at<float>(v, u) - dmin.at<float>(v, u) > 0.002f ||
          !valid.at<std::uint8_t>(v, u))
        continue;
      const auto p_color = color.deproject(Eigen::Vector2d(u, v), z);
      if (!p_color) continue;
      const auto px = depth.project(depth_T_color * *p_color);
      if (!px || !depth.in_image(*px) || px->x() < 1 || px->y() < 1 || px->x() > depth.width() - 2 ||
          px->y() > depth.height() - 2)
        continue;  // outside the depth camera's view
      ++c.eligible;
      const std::uint16_t d = registered.at<std::uint16_t>(v, u);
      if (d == 0) continue;
      ++c.covered;
      const double e = d * depth_scale - z;
      c.max_error = std::max(c.max_error, std::abs(e));
      c.sum_error += e;
      c.sum_sq += e * e;
    }
  return c;
}

}  // namespace

TEST_CASE("registration of the simulator's separate depth camera equals the colour camera's exact depth",
          "[vision][registration][sim]") {
  CellScene scene;  // the reference cell: envelope line, notches, rails, clutter
  DepthSensorParams ideal;
  ideal.noise = false;  // no noise, no holes: only the 1 mm quantisation remains
  ideal.edge_blur_px = 0.0;
  ideal.resolve_window = 1;
  const DepthCameraSetup depth_camera;  // 848x480, 59 mm beside the colour camera
  const RgbdRenderer unaligned(CameraIntrinsicsd{}, CameraFile::default_world_T_camera(), ColorSensorParams{},
                               ideal, depth_camera);
  const RgbdRenderer aligned(CameraIntrinsicsd{}, CameraFile::default_world_T_camera(), ColorSensorParams{},
                             ideal);
  const double t = 1.5;
  const RgbdFrame raw = unaligned.render(scene, t, 7);
  const RgbdFrame truth = aligned.render(scene, t, 7);
  REQUIRE(raw.depth.cols == 848);
  REQUIRE(raw.depth.rows == 480);

  Registrationd reg = Registrationd::from_camera_file(unaligned.camera_file());
  reg.check_depth_image(raw.depth);
  cv::Mat out(truth.depth_ideal.size(), CV_16UC1);  // preallocated: align() never allocates
  REQUIRE(reg.align(raw.depth, out) == RegistrationStatus::Ok);

  const Comparison c = compare(out, truth.depth_ideal, ideal.depth_scale, unaligned);
  INFO("eligible " << c.eligible << " covered " << c.covered << " max error " << c.max_error);
  CHECK(c.eligible > 600000);
  CHECK(static_cast<double>(c.covered) >= 0.99 * static_cast<double>(c.eligible));
  // Quantisation (1 mm units in both images) and, on the few sloped pixels the step mask
  // keeps, the difference between the depth pixel's and the colour pixel's footprints.
  CHECK(c.max_error <= 0.0015);
  CHECK(std::abs(c.sum_error / static_cast<double>(c.covered)) < 2e-4);
}

TEST_CASE("registration with the simulator's sensor noise keeps the noise model's statistics",
          "[vision][registration][sim]") {
  CellScene scene;
  const DepthCameraSetup depth_camera;
  const DepthSensorParams noisy;  // D455-like defaults: sigma = z^2 s/(f B), holes, edge blur
  const RgbdRenderer unaligned(CameraIntrinsicsd{}, CameraFile::default_world_T_camera(), ColorSensorParams{},
                               noisy, depth_camera);
  DepthSensorParams ideal;
  ideal.noise = false;
  const RgbdRenderer aligned(CameraIntrinsicsd{}, CameraFile::default_world_T_camera(), ColorSensorParams{},
                             ideal);
  const RgbdFrame raw = unaligned.render(scene, 0.5, 11);
  const RgbdFrame truth = aligned.render(scene, 0.5, 11);
  Registrationd reg = Registrationd::from_camera_file(unaligned.camera_file());
  REQUIRE(reg.align(raw.depth) == RegistrationStatus::Ok);  // into the registration's own buffer
  const Comparison c = compare(reg.output(), truth.depth_ideal, noisy.depth_scale, unaligned);
  const double mean = c.sum_error / static_cast<double>(c.covered);
  const double rms = std::sqrt(c.sum_sq / static_cast<double>(c.covered));
  INFO("covered " << c.covered << "/" << c.eligible << " mean " << mean << " rms " << rms);
  // Holes are filled up to 2 px, so coverage stays high; the error is unbiased and its RMS
  // is the stereo model's 0.9-1.35 mm (z from 0.895 to 1.0 m; the depth camera's f = 424 px
  // gives sigma = z^2 * 0.08 / (424 * 0.095) = 1.6-2.0 mm before the sensor's median window).
  CHECK(static_cast<double>(c.covered) >= 0.97 * static_cast<double>(c.eligible));
  CHECK(std::abs(mean) < 3e-4);
  CHECK(rms < 2.5e-3);
  CHECK(rms > 3e-4);
}
