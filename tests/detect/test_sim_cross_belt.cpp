// Cross-belt position of the notches under lens distortion, against the simulator's exact
// ground truth (docs/detection.md, "Cross-belt position"). A straight world edge is curved
// in a distorted image; the notch-side edge is fitted in W from undistorted rays, so the
// cross-belt error must not grow toward the image's ends.
#include <cmath>
#include <cstdio>
#include <vector>

#include <stackpick/sim/renderer.hpp>
#include <stackpick/vision/hardware_notch_detector.hpp>

#include "catch.hpp"

using namespace stackpick;

TEST_CASE("cross-belt position under D455-like distortion: every notch within 0.5 mm",
          "[detect][sim][accuracy]") {
  CameraIntrinsicsd k;
  k.model = DistortionModel::PlumbBob;
  k.coeffs = {{-0.055, 0.065, 0.0005, 0.0008, -0.021}};  // as tests/detect/test_sim_harder.cpp
  const RgbdRenderer r(k, CameraFile::default_world_T_camera(), ColorSensorParams{});
  const CellScene scene;
  HardwareNotchDetectord det(r.color_camera(), r.world_T_camera(), r.depth_sensor().depth_scale);
  NotchDetectiond out;
  int matched = 0, truth = 0;
  double max_x = 0, max_y = 0;
  for (double t : {0.0, 1.5, 3.0}) {
    const RgbdFrame f = r.render(scene, t, 11 + std::uint64_t(2 * t));
    REQUIRE(det.detect(f.color, f.depth, out) == DetectionStatus::Ok);
    for (const NotchTruth& g : f.truth.notches) {
      ++truth;
      const Notchd* best = nullptr;
      double bd = 0.005;
      for (const Notchd& n : out.notches) {
        const double d = std::abs(n.world.y() - g.world.y());
        if (d < bd) {
          bd = d;
          best = &n;
        }
      }
      if (!best) continue;
      ++matched;
      const double ex = 1e3 * (best->world.x() - g.world.x());
      std::printf("t %.1f  y %.3f m  x error %+.2f mm  y error %+.2f mm\n", t, g.world.y(), ex, 1e3 * bd);
      CHECK(std::abs(ex) <= 0.5);
      max_x = std::max(max_x, std::abs(ex));
      max_y = std::max(max_y, bd * 1e3);
    }
  }
  std::printf("matched %d/%d, max |x error| %.2f mm, max |y error| %.2f mm\n", matched, truth, max_x, max_y);
  CHECK(truth >= 8);
  CHECK(matched == truth);
}
