// A line that runs out of the image upstream (8 stacks, the leading end in view): every
// notch whose strip is fully in view is found and nothing false, against the
// simulator's exact ground truth, whether the depth sensor shows the notches or not.
// The bounding box of such a line ends at the image border, where there is no holder
// bracket to clip against (docs/detection.md, isolation).
#include <cstdio>
#include <vector>

#include "catch.hpp"
#include "sanitized.hpp"
#include "sim_scoring.hpp"

using namespace stackpick;

namespace {

/// The sub-pixel fit reads the belt up to 12 px beyond a notch's outer edge (a 7 px
/// window and 7 px of belt beyond it): a notch is fully in view when its strip and that
/// belt are in the image.
constexpr double kFitReachPx = 12;

bool fully_in_view(const NotchTruth& n, int width) {
  for (const Eigen::Vector2d& p : {n.face_top_pixel, n.face_bottom_pixel})
    if (!(p.x() >= kFitReachPx && p.x() <= width - 1 - kFitReachPx)) return false;
  return true;
}

}  // namespace

TEST_CASE("a line running out of the image upstream: every notch in view found, none false",
          "[detect][sim][accuracy]") {
  const ThinProtrusionDepth mode = GENERATE(ThinProtrusionDepth::Absent, ThinProtrusionDepth::Resolved);
  DepthSensorParams depth;
  depth.protrusions = mode;
  // 8 stacks of 155 mm and 78 mm of an unfinished one, past the image's upstream border
  // (about -0.9 m at the line's height): the leading end downstream of the camera (0.30 m)
  // or upstream of it (-0.30 m, where example 14 puts a new line: no face is seen edge-on,
  // every strip is seen in perspective).
  const double leading_y = GENERATE(0.30, -0.30);
  CellScene scene;
  scene.line.stacks = 8;
  scene.line.leading_y = leading_y;
  const RgbdRenderer r(CameraIntrinsicsd{}, CameraFile::default_world_T_camera(), ColorSensorParams{}, depth);
  HardwareNotchDetectord det(r.color_camera(), r.world_T_camera(), r.depth_sensor().depth_scale);
  NotchDetectiond out;
  // Times that move the most upstream notches through the border region (19 mm/s).
  const std::vector<double> times =
      test::kSanitized ? std::vector<double>{0.0, 4.0} : std::vector<double>{0.0, 1.0, 2.0, 3.0, 4.0, 5.0};
  int in_view = 0, found = 0, false_notches = 0;
  double max_abs = 0;
  for (double t : times) {
    const RgbdFrame f = r.render(scene, t, 41 + std::uint64_t(t));
    REQUIRE(det.detect(f.color, f.depth, out) == DetectionStatus::Ok);
    // The line's box reaches the upstream border: this is the case under test.
    CHECK(out.envelope_box.pixel_bbox[0] == 0);
    const test::Score s = test::score(f.truth, out);
    false_notches += s.false_notches;
    for (const NotchTruth& g : f.truth.notches) {
      if (!fully_in_view(g, f.color.cols)) continue;
      ++in_view;
      double best = 1;
      for (const Notchd& n : out.notches) best = std::min(best, std::abs(n.world.y() - g.world.y()));
      CHECK(best <= 0.002);  // found, and not a coarse match
      if (best <= 0.005) {
        ++found;
        max_abs = std::max(max_abs, 1e3 * best);
      }
    }
  }
  std::printf(
      "\nline through the upstream border, leading end at %.2f m, thin protrusions %s: %d/%d in view "
      "found, %d false, max %.2f mm\n",
      leading_y, to_string(mode), found, in_view, false_notches, max_abs);
  CHECK(found == in_view);
  CHECK(false_notches == 0);
  CHECK(in_view >= int(times.size()) * (leading_y > 0 ? 7 : 3));
}
