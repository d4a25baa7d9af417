// Stack 0's thickness (the line's leading end to notch 0) against the simulator's exact
// ground truth, at several line positions (docs/detection.md, "Stack dimensions"). The
// leading end is found from the depth step of the stack top; when the end is not in view
// stack 0 must be flagged `truncated` instead.
#include <cmath>
#include <cstdio>

#include <stackpick/sim/renderer.hpp>
#include <stackpick/vision/hardware_notch_detector.hpp>

#include "catch.hpp"

using namespace stackpick;

TEST_CASE("stack 0 thickness from the leading end: within 1.5 mm in view, truncated otherwise",
          "[detect][sim][dimensions]") {
  const RgbdRenderer r(CameraIntrinsicsd{}, CameraFile::default_world_T_camera(), ColorSensorParams{});
  HardwareNotchDetectord det(r.color_camera(), r.world_T_camera(), r.depth_sensor().depth_scale);
  NotchDetectiond out;
  const Posed camera_T_world = r.world_T_camera().inverse();
  const double width = double(r.color_camera().intrinsics().width);
  int in_view = 0, out_of_view = 0;
  // The cell simulation's line (examples/cell_sim): 3 stacks of 200 and 100 trailing.
  for (double lead : {0.10, 0.25, 0.40, 0.55, 0.62, 0.70, 0.95, 1.30}) {
    CellScene scene;
    scene.line.stacks = 3;
    scene.line.leading_y = lead;
    const auto& L = scene.line;
    const RgbdFrame f = r.render(scene, 0.0, 21);
    REQUIRE(det.detect(f.color, f.depth, out) == DetectionStatus::Ok);
    if (out.stacks.empty()) {
      // A piece of line under two notch strips long at the image border, with the notches
      // absent from depth: its one notch's strip fills the belt colour's window (a known
      // shortfall, docs/detection.md). Allowed only where the leading end is out of view.
      const auto top =
          r.color_camera().project(camera_T_world * Eigen::Vector3d(L.center_x, lead, L.envelope_height));
      std::printf("leading face at y %.2f m: no notch found\n", lead);
      CHECK((!top || top->x() >= width));
      continue;
    }
    // Is the whole end face (top edge and foot, mid-line) in the image with a margin?
    const double xc = L.center_x;
    const auto top = r.color_camera().project(camera_T_world * Eigen::Vector3d(xc, lead, L.envelope_height));
    const auto foot = r.color_camera().project(camera_T_world * Eigen::Vector3d(xc, lead, 0.0));
    const bool visible =
        top && foot && std::min(top->x(), foot->x()) > 60 && std::max(top->x(), foot->x()) < width - 60;
    const bool gone = !top || top->x() < 0 || top->x() >= width;
    const double truth =
        L.envelopes_per_stack * L.envelope_thickness;  // leading face to notch 0's upstream face
    std::printf("leading face at y %.2f m: thickness %.2f mm (truth %.2f), truncated %d%s\n", lead,
                1e3 * out.stacks[0].thickness, 1e3 * truth, int(out.stacks[0].truncated),
                visible ? "" : (gone ? "  (end out of view)" : "  (end at the border: not asserted)"));
    if (visible) {
      ++in_view;
      CHECK(!out.stacks[0].truncated);
      CHECK(std::abs(out.stacks[0].thickness - truth) <= 0.0015);
    } else if (gone) {
      ++out_of_view;
      CHECK(out.stacks[0].truncated);
    }
  }
  CHECK(in_view >= 4);
  CHECK(out_of_view >= 1);
}
