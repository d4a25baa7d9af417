// 06_render_scene: render the reference cell (docs/cell-model.md) with the RGB-D
// simulator and write what a real camera would give, plus the exact answer:
//
//   color.png   8-bit BGR colour image, 1280×720
//   depth.png   16-bit depth aligned to colour, 1 mm units (0 = no data)
//   camera.yaml the camera file (intrinsics, depth_scale, world_T_camera)
//   truth.json  ground truth: every visible notch's pixel, camera and world position
//               (its top edge at stack-top height) and the stacks' dimensions
//
// into the current directory, then print the notches. Exit code 0 when the truth agrees
// with the rendered images (each notch's pixel shows envelope brightness, the depth at
// the stack top reads the stack-top distance).
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <vector>

#include <stackpick/sim/renderer.hpp>
#include <stackpick/vision/camera_file.hpp>

int main() {
  using namespace stackpick;
  const CellScene scene;        // the reference cell: 8 stacks of 200 white envelopes
  const RgbdRenderer renderer;  // the reference camera 1.0 m above the belt
  const RgbdFrame frame = renderer.render(scene, /*t=*/0.0, /*seed=*/1);

  cv::imwrite("color.png", frame.color);
  cv::imwrite("depth.png", frame.depth);
  save_camera_file("camera.yaml", renderer.camera_file());
  std::ofstream("truth.json") << truth_to_json(frame.truth) << "\n";

  std::printf(
      "rendered %dx%d colour + depth at t = %.3f s (exposure %.2f ms, gain %.2f, %d supersampled pixels)\n",
      frame.color.cols, frame.color.rows, frame.timestamp, 1e3 * frame.exposure.exposure_time_s,
      frame.exposure.gain, frame.mixed_pixels);
  std::printf("belt velocity %.4f m/s along +y_W; %zu notches in view:\n", frame.truth.speed,
              frame.truth.notches.size());
  std::printf(
      "  notch  pixel (u, v)        world (x, y, z) [m]          trapezoid top/bottom edge u   stack "
      "thickness\n");
  bool ok = !frame.truth.notches.empty();
  const double z_top = renderer.world_T_camera().translation().z() - scene.line.envelope_height;
  for (std::size_t i = 0; i < frame.truth.notches.size(); ++i) {
    const NotchTruth& n = frame.truth.notches[i];
    std::printf("  %5d  (%7.2f, %6.2f)   (%.4f, %+.5f, %.4f)   %7.2f / %7.2f            %.6f m\n", n.index,
                n.pixel.x(), n.pixel.y(), n.world.x(), n.world.y(), n.world.z(), n.face_top_pixel.x(),
                n.face_bottom_pixel.x(), frame.truth.stacks[i].thickness);
    // The notch's top face is ~0.5 px wide: the pixel's radiance is at least a partial
    // envelope, well above the dark belt.
    const int u = static_cast<int>(std::lround(n.pixel.x())), v = static_cast<int>(std::lround(n.pixel.y()));
    const float r = frame.radiance.at<cv::Vec3f>(v, u)[1];
    if (!(r > 0.15f)) {
      std::printf("  !! notch %d: radiance %.3f at its pixel looks like belt\n", n.index, r);
      ok = false;
    }
  }
  // Depth a few pixels into the stack top, below the notches' row: the stack-top distance.
  const NotchTruth& n0 = frame.truth.notches.front();
  const int v_top = static_cast<int>(std::lround(n0.pixel.y())) + 40;
  std::vector<double> samples;  // a 9×9 patch, holes (0) left out
  for (int dv = -4; dv <= 4; ++dv)
    for (int du = -4; du <= 4; ++du) {
      const std::uint16_t d =
          frame.depth.at<std::uint16_t>(v_top + dv, static_cast<int>(std::lround(n0.pixel.x())) + 10 + du);
      if (d) samples.push_back(d * renderer.depth_sensor().depth_scale);
    }
  std::nth_element(samples.begin(), samples.begin() + static_cast<long>(samples.size() / 2), samples.end());
  const double z = samples.empty() ? 0.0 : samples[samples.size() / 2];
  std::printf("median depth on the stack top: %.4f m (geometry: %.4f m)\n", z, z_top);
  if (!(std::abs(z - z_top) < 0.01)) ok = false;
  std::printf("wrote color.png, depth.png, camera.yaml, truth.json: %s\n", ok ? "OK" : "CHECK FAILED");
  return ok ? 0 : 1;
}
