// 07_detect_notches: find the notches of a simulated reference cell (docs/cell-model.md)
// with the hardware pipeline of thesis section 4.2, and compare each with the exact
// ground truth, as the thesis's Table 6.1 did with the robot's gripper.
//
// It renders one RGB-D frame at 42 lux (the thesis's darkest level), runs
// HardwareNotchDetector on the colour and depth images alone, prints every notch
// (pixel, world position, along-belt error) and the stack dimensions (thesis 4.3), and
// exits 0 only when every notch in view was found within 1 mm along the belt and no
// false notch was reported.
#include <cmath>
#include <cstdio>

#include <stackpick/sim/renderer.hpp>
#include <stackpick/vision/hardware_notch_detector.hpp>

int main() {
  using namespace stackpick;
  CellScene scene;  // 8 stacks of 200 white envelopes on a dark belt
  scene.lighting.illuminance_lux = 42.0;
  const RgbdRenderer renderer;  // the reference camera 1.0 m above the belt
  const RgbdFrame frame = renderer.render(scene, /*t=*/1.0, /*seed=*/3);

  // What an integrator has: the images and the camera file's contents.
  HardwareNotchDetectord detector(renderer.color_camera(), renderer.world_T_camera(),
                                  renderer.depth_sensor().depth_scale);
  NotchDetectiond result;  // keep it between frames: its buffers are reused
  const DetectionStatus status = detector.detect(frame.color, frame.depth, result);
  std::printf("status: %s; stack tops %.4f m above the belt plane (support %.4f m)\n", to_string(status),
              result.envelope_box.top_height, result.envelope_box.support_height);
  if (status != DetectionStatus::Ok) return 1;

  std::printf(
      "  notch  pixel (u, v)        world (x, y, z) [m]           truth y [m]   error [mm]   stack [m] "
      "thick/len/height\n");
  bool ok = result.notches.size() == frame.truth.notches.size();
  for (std::size_t i = 0; i < result.notches.size(); ++i) {
    const Notchd& n = result.notches[i];
    double best = 1e9, truth_y = 0;
    for (const NotchTruth& g : frame.truth.notches)
      if (std::abs(g.world.y() - n.world.y()) < std::abs(best)) {
        best = n.world.y() - g.world.y();
        truth_y = g.world.y();
      }
    const StackDimensionsd& s = result.stacks[i];
    std::printf("  %5zu  (%7.2f, %6.2f)   (%.4f, %+.5f, %.4f)   %+.5f     %+6.3f       %.4f/%.4f/%.4f%s\n", i,
                n.pixel.x(), n.pixel.y(), n.world.x(), n.world.y(), n.world.z(), truth_y, 1e3 * best,
                s.thickness, s.length, s.height, s.truncated ? " (part in view)" : "");
    if (!(std::abs(best) <= 1e-3)) ok = false;
  }
  std::printf("%zu of %zu notches found; %s\n", result.notches.size(), frame.truth.notches.size(),
              ok ? "all within 1 mm along the belt" : "CHECK FAILED");
  return ok ? 0 : 1;
}
