// 05_deprojection: from notch pixels to world points (thesis section 4.3).
//
// Builds the reference cell's ceiling camera (docs/cell-model.md) — or loads one from a
// camera file given as the first argument — writes and re-reads it as a camera file,
// synthesises the depth image of the envelope line's flat top (0.105 m above the belt)
// with the D455 noise model, and deprojects a few notch pixels at stack-top depth with two
// strategies: the thesis's bounding-box centroid and our robust plane fit. It prints the
// world points with their standard deviations and checks them against the known geometry.
//
//   05_deprojection [camera.yaml]
//
// Exit code 0 when every plane-fit point is within 1 mm of the truth.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <stackpick/vision/camera_file.hpp>
#include <stackpick/vision/deprojection.hpp>

using namespace stackpick;

int main(int argc, char** argv) {
  CameraFile camera;  // the reference cell: 1280×720, f = 640 px, 1.0 m above the belt
  if (argc > 1) {
    camera = load_camera_file(argv[1]);
  } else {
    const std::string path = (std::filesystem::temp_directory_path() / "stackpick_05_camera.yaml").string();
    save_camera_file(path, camera);
    camera = load_camera_file(path);
    std::printf("camera file written and re-read: %s\n", path.c_str());
  }
  const CameraModeld cam(camera.intrinsics);
  const Posed& world_T_camera = camera.world_T_camera;
  const Posed camera_T_world = world_T_camera.inverse();

  // The envelope line: top at z = 0.105 m, x in [0.6795, 0.9205] m (0.241 m wide, centred
  // on the belt at x = 0.80), along the whole belt; the belt is z = 0.
  const double top = 0.105, x_near = 0.80 - 0.1205, x_far = 0.80 + 0.1205;
  cv::Mat depth(cam.height(), cam.width(), CV_16UC1, cv::Scalar(0));
  std::mt19937 gen(5);
  std::normal_distribution<double> n01;
  const StereoNoiseModeld noise;
  for (int v = 0; v < cam.height(); ++v)
    for (int u = 0; u < cam.width(); ++u) {
      const auto ray = cam.pixel_to_ray(Eigen::Vector2d(u, v));
      if (!ray) continue;
      const Eigen::Vector3d d = world_T_camera.linear() * *ray, o = world_T_camera.translation();
      double z = (top - o.z()) / d.z();  // camera depth where the ray meets the stack-top plane
      const double x = o.x() + z * d.x();
      if (x < x_near || x > x_far) z = -o.z() / d.z();  // the belt
      z += depth_sigma(noise, z) * n01(gen);
      depth.at<std::uint16_t>(v, u) = static_cast<std::uint16_t>(std::lround(z / camera.depth_scale));
    }
  validate_depth_image(depth, cam.width(), cam.height(), "synthetic depth");

  Deprojectord deprojector = Deprojectord::from_camera_file(camera);
  // The envelope-top bounding box, as the detector would report it (pixels).
  int v0 = cam.height(), v1 = 0;
  for (const double x : {x_near, x_far})
    for (const double y : {-0.4, 0.0, 0.4}) {
      const auto px = cam.project(camera_T_world * Eigen::Vector3d(x, y, top));
      if (!px) continue;
      v0 = std::min(v0, static_cast<int>(std::floor(px->y())));
      v1 = std::max(v1, static_cast<int>(std::ceil(px->y())));
    }
  const cv::Rect box(0, v0, cam.width(), v1 - v0);
  std::printf("envelope box: x %d y %d w %d h %d px\n\n", box.x, box.y, box.width, box.height);

  bool ok = true;
  std::printf("%-9s %-13s %-29s %-26s %s\n", "notch y", "strategy", "world point [m]", "sigma x,y,z [mm]",
              "error [mm]");
  for (const double y : {-0.30, -0.155, 0.0, 0.155, 0.30}) {
    const Eigen::Vector3d truth(x_near - 0.0075, y, top);  // notch top edge, middle of the 15 mm overhang
    const auto px = cam.project(camera_T_world * truth);
    if (!px || !cam.in_image(*px)) continue;
    for (const DepthStrategy s : {DepthStrategy::BoxCentroid, DepthStrategy::PlaneFit}) {
      DeprojectedPointd p;
      const DeprojectionStatus st = deprojector.deproject(*px, depth, box, s, p);
      if (st != DeprojectionStatus::Ok) {
        std::printf("%+8.3f  %-13s failed (status %d)\n", y, to_string(s), static_cast<int>(st));
        ok = false;
        continue;
      }
      const double err = (p.world - truth).norm();
      std::printf("%+8.3f  %-13s (%.4f, %+.4f, %.4f)  (%.2f, %.2f, %.3f)  %7.3f\n", y, to_string(s),
                  p.world.x(), p.world.y(), p.world.z(), 1e3 * p.world_sigma.x(), 1e3 * p.world_sigma.y(),
                  1e3 * p.world_sigma.z(), 1e3 * err);
      if (s == DepthStrategy::PlaneFit && err > 1e-3) ok = false;
    }
  }
  std::printf("\nsingle-pixel depth sigma at the stack top (z = %.3f m): %.2f mm\n", 1.0 - top,
              1e3 * depth_sigma(noise, 1.0 - top));
  std::printf("%s\n", ok ? "OK: every plane-fit notch point is within 1 mm of the truth"
                         : "FAILED: a plane-fit notch point is off by more than 1 mm");
  return ok ? 0 : 1;
}
