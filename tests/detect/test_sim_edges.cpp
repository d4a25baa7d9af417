// Accuracy of the thesis's simulation pipeline (section 4.1, EdgeNotchDetector, the
// `--pipeline edges` of stackpick-detect) against the simulator's exact ground truth:
// positions along the belt and the choice of the outer (top) edge of each trapezoid, under
// a depth sensor blind to the notches and one that resolves them (the pipeline reads
// depth only for the line's isolation). Pixel-resolution Canny/Hough: measured 51/72 found,
// mean 0.93 mm, max 2.4 mm, every outer edge right (docs/detection.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <stackpick/sim/renderer.hpp>
#include <stackpick/vision/edges_notch_detector.hpp>

#include "catch.hpp"

using namespace stackpick;

TEST_CASE("edges pipeline (thesis 4.1): notch positions and the outer-edge choice against the truth",
          "[detect][sim][accuracy][edges]") {
  const ThinProtrusionDepth mode = GENERATE(ThinProtrusionDepth::Absent, ThinProtrusionDepth::Resolved);
  DepthSensorParams depth;
  depth.protrusions = mode;
  const RgbdRenderer r(CameraIntrinsicsd{}, CameraFile::default_world_T_camera(), ColorSensorParams{}, depth);
  EdgeNotchDetectord det(r.color_camera(), r.world_T_camera(), r.depth_sensor().depth_scale);
  NotchDetectiond out;
  int truth = 0, found = 0, false_notches = 0, side_ok = 0, side_n = 0;
  double sum = 0, worst = 0;
  for (double lux : {418.0, 164.0, 42.0})
    for (double t : {0.5, 2.5, 4.5}) {
      CellScene scene;
      scene.lighting.illuminance_lux = lux;
      const RgbdFrame f = r.render(scene, t, 300 + std::uint64_t(lux) + std::uint64_t(t));
      REQUIRE(det.detect(f.color, f.depth, out) == DetectionStatus::Ok);
      std::vector<bool> used(out.notches.size(), false);
      for (const NotchTruth& g : f.truth.notches) {
        ++truth;
        int best = -1;
        double bd = 0.005;
        for (std::size_t i = 0; i < out.notches.size(); ++i) {
          const double e = std::abs(out.notches[i].world.y() - g.world.y());
          if (!used[i] && e < bd) {
            bd = e;
            best = int(i);
          }
        }
        if (best < 0) continue;
        used[std::size_t(best)] = true;
        ++found;
        sum += 1e3 * bd;
        worst = std::max(worst, 1e3 * bd);
        // The true notch is the trapezoid's outer (top) edge, on the side its top edge lies
        // beyond its foot (thesis 4.1); undecidable for a face seen edge-on.
        const double w = g.face_top_pixel.x() - g.face_bottom_pixel.x();
        if (std::abs(w) >= 2) {
          ++side_n;
          side_ok += out.notches[std::size_t(best)].outer_side == (w > 0 ? 1 : -1) ? 1 : 0;
        }
      }
      for (bool u : used) false_notches += u ? 0 : 1;
    }
  const double mean = sum / std::max(found, 1);
  std::printf(
      "\nedges pipeline, depth %s: %d/%d found, %d false, mean %.3f mm, max %.3f mm, outer edge %d/%d\n",
      to_string(mode), found, truth, false_notches, mean, worst, side_ok, side_n);
  CHECK(double(found) >= 0.65 * double(truth));
  CHECK(false_notches == 0);
  CHECK(mean <= 1.2);
  CHECK(worst <= 3.0);
  CHECK(side_n >= 40);
  CHECK(side_ok == side_n);
}
