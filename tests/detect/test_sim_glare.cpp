// A specular highlight on the belt clipping around the notches (docs/detection.md, the
// colour scan's too-wide runs): the hardware pipeline against the simulator's exact
// ground truth, under a depth sensor blind to the notches and one that resolves them.
#include <algorithm>
#include <cstdio>
#include <vector>

#include "catch.hpp"
#include "sim_scoring.hpp"

using namespace stackpick;

TEST_CASE("glare clipping the belt around notches: found from their edges in colour",
          "[detect][sim][accuracy]") {
  const ThinProtrusionDepth mode = GENERATE(ThinProtrusionDepth::Absent, ThinProtrusionDepth::Resolved);
  DepthSensorParams depth;
  depth.protrusions = mode;
  const RgbdRenderer r(CameraIntrinsicsd{}, CameraFile::default_world_T_camera(), ColorSensorParams{}, depth);
  CellScene scene;
  scene.glare.enabled = true;
  // Spot centres along the notch band, off the camera's own y (there the faces are seen
  // edge-on and the spot covers them whole: a measured limit, docs/detection.md).
  struct Frame {
    double glare_y, t;
    std::uint64_t seed;
  };
  const std::vector<Frame> frames{{0.30, 1.5, 13}, {0.30, 1.0, 20}, {0.40, 1.0, 20}, {-0.30, 1.0, 20}};
  test::Score all;
  for (const Frame& f : frames) {
    scene.glare.center_xy = {0.62, f.glare_y};
    const RgbdFrame fr = r.render(scene, f.t, f.seed);
    // The scene is the hard case: clipped pixels within 30 px of notches.
    int clipped = 0;
    for (const NotchTruth& g : fr.truth.notches) {
      const int u = int(g.pixel.x()), v = int(g.pixel.y());
      for (int du = -30; du <= 30; ++du) {
        if (u + du < 0 || u + du >= fr.color.cols || v < 0 || v >= fr.color.rows) continue;
        const cv::Vec3b p = fr.color.at<cv::Vec3b>(v, u + du);
        clipped += std::max({p[0], p[1], p[2]}) == 255 ? 1 : 0;
      }
    }
    CHECK(clipped > 0);
    HardwareNotchDetectord det(r.color_camera(), r.world_T_camera(), r.depth_sensor().depth_scale);
    NotchDetectiond out;
    det.detect(fr.color, fr.depth, out);
    const test::Score s = test::score(fr.truth, out);
    std::printf("glare at y %.2f, t %.1f, %s: %d/%d found, %d false, mean %.3f / max %.3f mm\n", f.glare_y,
                f.t, to_string(mode), s.found, s.truth, s.false_notches, s.mean(), s.max_abs);
    all.add(s);
  }
  CHECK(double(all.found) >= 0.98 * double(all.truth));
  CHECK(all.false_notches == 0);
  CHECK(all.mean() <= 0.5);
}
