// Rendered images against closed-form geometry, the camera model and the noise model.
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include <stackpick/sim/renderer.hpp>

#include "catch.hpp"

using namespace stackpick;

namespace {

ColorSensorParams noiseless(int samples = 4) {
  ColorSensorParams c;
  c.noise = false;
  c.edge_samples_per_axis = samples;
  return c;
}
DepthSensorParams exact_depth() {
  DepthSensorParams d;
  d.noise = false;
  d.resolve_window = 1;
  d.edge_blur_px = 0;
  return d;
}
/// A scene of one white box on an empty belt (no line, no rails).
CellScene one_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  CellScene s;
  s.line.stacks = 0;
  s.line.trailing_envelopes = 0;
  s.rails.enabled = false;
  ClutterBox b;
  b.min = lo;
  b.max = hi;
  b.albedo = ReflectanceBGR(0.8, 0.8, 0.8);
  s.clutter.push_back(b);
  return s;
}
/// Lambertian shade of a face with unit normal n under the scene light (docs/sim.md formula).
double lambert(const CellScene& s, const Eigen::Vector3d& n) {
  const Eigen::Vector3d L = s.lighting.direction.normalized();
  return s.lighting.ambient + (1 - s.lighting.ambient) * std::max(0.0, n.dot(L)) / L.z();
}
float green(const cv::Mat& radiance, int u, int v) { return radiance.at<cv::Vec3f>(v, u)[1]; }

struct Stats {
  double mean = 0, std = 0;
  int n = 0, holes = 0;
};
Stats depth_stats(const cv::Mat& depth, const cv::Rect& roi, double scale) {
  Stats s;
  double sum = 0, sum2 = 0;
  for (int v = roi.y; v < roi.y + roi.height; ++v)
    for (int u = roi.x; u < roi.x + roi.width; ++u) {
      const std::uint16_t d = depth.at<std::uint16_t>(v, u);
      if (d == 0) {
        ++s.holes;
        continue;
      }
      sum += d * scale;
      sum2 += d * scale * d * scale;
      ++s.n;
    }
  s.mean = sum / s.n;
  s.std = std::sqrt(sum2 / s.n - s.mean * s.mean);
  return s;
}

}  // namespace

TEST_CASE("a rendered box edge lies where CameraModel::project puts it, with and without distortion",
          "[sim][render][camera]") {
  const CellScene scene = one_box({0.70, 0.25, 0.0}, {0.84, 0.40, 0.06});
  CameraIntrinsicsd plain;
  CameraIntrinsicsd distorted;
  distorted.model = DistortionModel::PlumbBob;
  distorted.coeffs = {-0.06, 0.07, 0.0005, -0.0007, -0.02};
  for (const CameraIntrinsicsd& k : {plain, distorted}) {
    const RgbdRenderer r(k, CameraFile::default_world_T_camera(), noiseless(8), exact_depth());
    const RgbdFrame f = r.render(scene, 0.0);
    const CameraModeld& cam = r.color_camera();
    const Posed camera_T_world = r.world_T_camera().inverse();
    const double top = lambert(scene, Eigen::Vector3d::UnitZ()) * 0.8;
    const double belt = scene.belt.albedo[1];
    for (const int v : {330, 347, 361, 376}) {
      // The box's downstream top edge (y = 0.40, z = 0.06) is a silhouette against the belt.
      // Find the point on it that projects onto row v, then integrate coverage along the row.
      double xa = 0.70, xb = 0.84;
      for (int it = 0; it < 60; ++it) {
        const double xm = 0.5 * (xa + xb);
        (cam.project(camera_T_world * Eigen::Vector3d(xm, 0.40, 0.06))->y() < v ? xa : xb) = xm;
      }
      const double u_edge = cam.project(camera_T_world * Eigen::Vector3d(0.5 * (xa + xb), 0.40, 0.06))->x();
      const int a = static_cast<int>(u_edge) - 6, b = static_cast<int>(u_edge) + 6;
      double coverage = 0;
      for (int u = a; u <= b; ++u) coverage += (green(f.radiance, u, v) - belt) / (top - belt);
      const double measured = a - 0.5 + coverage;
      CHECK_THAT(measured, WithinAbs(u_edge, 0.02));  // 8×8 n-rooks: 1/64 px steps
    }
    // Depth at every pixel centre deprojects onto the surface the ray hit: the box top or the belt.
    int on_top = 0, on_belt = 0, elsewhere = 0;
    for (int v = 300; v < 420; v += 3)
      for (int u = 800; u < 1000; u += 3) {
        const float z = f.depth_ideal.at<float>(v, u);
        REQUIRE(z > 0);
        const auto pc = cam.deproject(Eigen::Vector2d(u, v), z);
        REQUIRE(pc);
        const Eigen::Vector3d w = r.world_T_camera() * *pc;
        if (std::abs(w.z() - 0.06) < 1e-5)
          ++on_top;
        else if (std::abs(w.z()) < 1e-5)
          ++on_belt;
        else
          ++elsewhere;  // the box's visible side face
      }
    CHECK(on_top > 500);
    CHECK(on_belt > 500);
    CHECK(elsewhere < on_top / 5);
  }
}

TEST_CASE("belt and stack-top depth follow the noise model sigma = z^2 s / (f B)", "[sim][render][depth]") {
  const RgbdRenderer r;
  const CellScene scene;
  const RgbdFrame f = r.render(scene, 0.0, 42);
  const double scale = 0.001;
  // belt below the line (image rows along +x_W), stack top in the middle of the line
  const Stats belt = depth_stats(f.depth, cv::Rect(100, 500, 1000, 150), scale);
  const Stats top = depth_stats(f.depth, cv::Rect(250, 300, 700, 120), scale);
  const double quant = 0.001 * 0.001 / 12;  // uniform quantisation error variance
  const double s_belt = std::sqrt(std::pow(depth_noise_sigma(1.0, 640, r.depth_sensor()), 2) + quant);
  const double s_top = std::sqrt(std::pow(depth_noise_sigma(0.895, 640, r.depth_sensor()), 2) + quant);
  CHECK_THAT(depth_noise_sigma(1.0, 640, r.depth_sensor()), WithinAbs(0.0013158, 1e-6));  // ≈ 1.3 mm at 1 m
  CHECK_THAT(belt.mean, WithinAbs(1.0, 0.0002));
  CHECK_THAT(top.mean, WithinAbs(0.895, 0.0002));
  CHECK_THAT(belt.std, WithinRel(s_belt, 0.05));
  CHECK_THAT(top.std, WithinRel(s_top, 0.05));
  const double hole_rate = double(belt.holes) / (belt.holes + belt.n);
  CHECK(hole_rate > 0.001);
  CHECK(hole_rate < 0.004);
  // holes concentrate at depth discontinuities (the line's long edges)
  double most = 0;
  for (int v = 440; v < 452; ++v) {
    const Stats row = depth_stats(f.depth, cv::Rect(300, v, 600, 1), scale);
    most = std::max(most, double(row.holes) / (row.holes + row.n));
  }
  CHECK(most > 0.2);
}

TEST_CASE("a notch at the image centre is half a pixel of partial coverage and absent from depth",
          "[sim][render][notch]") {
  CellScene scene;
  scene.line.envelope_variation = 0;
  DepthSensorParams depth;
  depth.noise = false;  // blur and the resolution limit only
  const RgbdRenderer r(CameraIntrinsicsd{}, CameraFile::default_world_T_camera(), noiseless(4), depth);
  const RgbdFrame f = r.render(scene, 0.0);
  const NotchTruth* centre = nullptr;
  for (const NotchTruth& n : f.truth.notches)
    if (std::abs(n.pixel.x() - 640) < 2) centre = &n;
  REQUIRE(centre);
  const int v = static_cast<int>(std::lround(centre->pixel.y()));  // mid protrusion, stack-top height
  const double white = 0.80 * 1.0 /*top face*/, belt = scene.belt.albedo[1];
  double coverage = 0, peak = 0;
  for (int u = 630; u <= 650; ++u) {
    const double c = (green(f.radiance, u, v) - belt) / (scene.line.default_color[1] * 1.0 - belt);
    coverage += c;
    peak = std::max(peak, c);
  }
  (void)white;
  // the top face is 640 · 0.000775 / 0.895 = 0.554 px wide; the side faces add ~nothing here
  CHECK_THAT(coverage, WithinAbs(640 * 0.000775 / 0.895, 0.035));  // 4×4 n-rooks: 1/16 px steps
  CHECK(peak > 0.2);
  CHECK(peak < 0.9);  // partial coverage, not a full white pixel
  // depth: the ideal per-pixel depth may catch the strip, the sensor does not resolve it
  for (int u = 636; u <= 644; ++u) {
    const double z = f.depth.at<std::uint16_t>(v, u) * 0.001;
    CHECK_THAT(z, WithinAbs(1.0, 0.004));
  }
}

TEST_CASE("the trapezoid width off-centre matches f Y (1/Z_top - 1/Z_belt)", "[sim][render][notch]") {
  // Camera above the middle of the protrusion (x = 0.672), so one image row sees the whole
  // side face from its top edge to its bottom edge.
  CellScene scene;
  scene.line.envelope_variation = 0;
  scene.rails.enabled = false;
  Posed pose = CameraFile::default_world_T_camera();
  pose.translation().x() = 0.672;
  const RgbdRenderer r(CameraIntrinsicsd{}, pose, noiseless(8), exact_depth());
  const RgbdFrame f = r.render(scene, 0.0);
  const double albedo = scene.line.default_color[1], belt = scene.belt.albedo[1];
  int checked = 0;
  for (const NotchTruth& n : f.truth.notches) {
    const bool right = n.world.y() > 0;
    const double Y = n.world.y() + (right ? -0.000775 / 2 : 0.000775 / 2);  // the face toward the camera
    if (std::abs(Y) < 0.1) continue;
    const double width = 640 * std::abs(Y) * (1 / 0.895 - 1 / 1.0);
    const double face = albedo * lambert(scene, Eigen::Vector3d(0, right ? -1 : 1, 0));
    const double top_w = 640 * 0.000775 / 0.895;
    const int a = static_cast<int>(std::min(n.face_top_pixel.x(), n.face_bottom_pixel.x())) - 4;
    const int b = static_cast<int>(std::max(n.face_top_pixel.x(), n.face_bottom_pixel.x())) + 4;
    double sum = 0;
    for (int u = a; u <= b; ++u) sum += green(f.radiance, u, 360) - belt;
    const double measured = (sum - top_w * (albedo - belt)) / (face - belt);
    CHECK_THAT(measured, WithinAbs(width, 0.06));  // 1/64 px sample grid on three edges
    CHECK_THAT(std::abs(n.face_top_pixel.x() - n.face_bottom_pixel.x()), WithinAbs(width, 1e-9));
    ++checked;
  }
  CHECK(checked >= 4);
}

TEST_CASE("top faces are brighter than vertical faces; the notches show toward the top of the image",
          "[sim][render]") {
  CellScene scene;
  const RgbdRenderer r(CameraIntrinsicsd{}, CameraFile::default_world_T_camera(), noiseless());
  const RgbdFrame f = r.render(scene, 0.0);
  for (const auto& n : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d(0, 1, 0),
                        Eigen::Vector3d(0, -1, 0)})
    CHECK(lambert(scene, n) < 0.6 * lambert(scene, Eigen::Vector3d::UnitZ()));
  // notch rows lie above the line's near edge (v grows along +x_W)
  const double v_edge = 360 + 640 * (0.80 - 0.1205 - 0.80) / 0.895;
  for (const NotchTruth& n : f.truth.notches) CHECK(n.pixel.y() < v_edge);
  // an off-centre trapezoid is grey: brighter than the belt, darker than the stack top
  const NotchTruth& n = f.truth.notches.back();
  const double mid_u = 0.5 * (n.face_top_pixel.x() + n.face_bottom_pixel.x());
  const float face = green(f.radiance, static_cast<int>(mid_u) + 3, static_cast<int>(std::floor(v_edge)) - 1);
  CHECK(face > 3 * scene.belt.albedo[1]);
  CHECK(face < 0.6 * 0.8);
}

TEST_CASE("rendering is deterministic for a seed and moves with the belt", "[sim][render]") {
  const RgbdRenderer r;
  CellScene scene;
  scene.glare.enabled = true;
  scene.clutter.push_back(ClutterBox{});
  const RgbdFrame a = r.render(scene, 0.4, 7), b = r.render(scene, 0.4, 7), c = r.render(scene, 0.4, 8);
  CHECK(cv::norm(a.color, b.color, cv::NORM_INF) == 0);
  CHECK(cv::norm(a.depth, b.depth, cv::NORM_INF) == 0);
  CHECK(cv::norm(a.color, c.color, cv::NORM_INF) > 0);
  CHECK(cv::norm(a.depth, c.depth, cv::NORM_INF) > 0);
  CHECK(cv::norm(a.radiance, c.radiance, cv::NORM_INF) == 0);  // noise is the only difference
  // one second later the notches have moved by v = 0.019 m: 640 · 0.019 / 0.895 px
  const RgbdFrame later = r.render(scene, 1.4, 7);
  REQUIRE(later.truth.notches.size() == a.truth.notches.size());
  for (std::size_t i = 0; i < a.truth.notches.size(); ++i)
    CHECK_THAT(later.truth.notches[i].pixel.x() - a.truth.notches[i].pixel.x(),
               WithinAbs(640 * 0.019 / 0.895, 1e-9));
  CHECK(a.color.type() == CV_8UC3);
  CHECK(a.depth.type() == CV_16UC1);
  CHECK(a.mixed_pixels > 5000);
  CHECK(a.mixed_pixels < 1280 * 720 / 10);
}

TEST_CASE("exposure: auto exposure holds the level, fixed exposure at 42 lux is dark and low-contrast",
          "[sim][render][exposure]") {
  const CellScene base;
  auto render = [&](double lux, ExposureMode mode) {
    CellScene s = base;
    s.lighting.illuminance_lux = lux;
    ColorSensorParams c;
    c.exposure = mode;
    return RgbdRenderer(CameraIntrinsicsd{}, CameraFile::default_world_T_camera(), c).render(s, 0.0, 3);
  };
  const cv::Rect stack_top(250, 320, 700, 100), belt(100, 520, 1000, 150);
  auto level = [](const RgbdFrame& f, const cv::Rect& roi) { return cv::mean(f.color(roi))[1]; };
  auto noise = [](const RgbdFrame& f, const cv::Rect& roi) {
    cv::Scalar m, s;
    cv::meanStdDev(f.color(roi), m, s);
    return s[1];
  };
  const RgbdFrame bright_fixed = render(418, ExposureMode::Fixed),
                  dim_fixed = render(42, ExposureMode::Fixed);
  const RgbdFrame bright_auto = render(418, ExposureMode::Auto), dim_auto = render(42, ExposureMode::Auto);
  CHECK(level(bright_fixed, stack_top) > 200);
  CHECK(level(dim_fixed, stack_top) < 100);
  const double contrast_bright = level(bright_fixed, stack_top) - level(bright_fixed, belt);
  const double contrast_dim = level(dim_fixed, stack_top) - level(dim_fixed, belt);
  CHECK(contrast_dim < 0.5 * contrast_bright);
  // auto exposure brings both to the same level; at 42 lux it runs out of exposure time and adds gain
  CHECK_THAT(level(dim_auto, stack_top), WithinAbs(level(bright_auto, stack_top), 6.0));
  CHECK(dim_auto.exposure.exposure_time_s == ColorSensorParams{}.max_exposure_time_s);
  CHECK(dim_auto.exposure.gain > 1.5);
  CHECK(bright_auto.exposure.gain == 1.0);
  CHECK(noise(dim_auto, belt) > noise(bright_auto, belt));  // gain amplifies shot and read noise
}

TEST_CASE("a separate depth camera renders from its own viewpoint, consistent with the colour camera",
          "[sim][render][depth]") {
  DepthCameraSetup setup;
  setup.color_T_depth.linear() =
      Eigen::AngleAxisd(0.02, Eigen::Vector3d(0.3, -1, 0.2).normalized()).toRotationMatrix();
  const RgbdRenderer r(CameraIntrinsicsd{}, CameraFile::default_world_T_camera(), noiseless(), exact_depth(),
                       setup);
  const CellScene scene;
  const RgbdFrame f = r.render(scene, 0.0);
  REQUIRE(f.depth.cols == 848);
  REQUIRE(f.depth.rows == 480);
  const CameraFile file = r.camera_file();
  REQUIRE(file.depth_intrinsics);
  REQUIRE(file.color_T_depth);
  CHECK(file.color_T_depth->isApprox(setup.color_T_depth));
  CHECK(r.world_T_depth().isApprox(r.world_T_camera() * setup.color_T_depth));
  // every depth pixel deprojects (depth camera model and pose) onto a scene plane
  int on_plane = 0, total = 0;
  for (int v = 0; v < 480; v += 4)
    for (int u = 0; u < 848; u += 4) {
      const float z = f.depth_ideal.at<float>(v, u);
      REQUIRE(z > 0);
      const Eigen::Vector3d w = r.world_T_depth() * *r.depth_camera().deproject(Eigen::Vector2d(u, v), z);
      ++total;
      for (const double h : {0.0, 0.03, 0.105})
        if (std::abs(w.z() - h) < 1e-5) ++on_plane;
      // the sensed depth (no noise) equals the ideal one within quantisation on flat areas
      const double sensed = f.depth.at<std::uint16_t>(v, u) * 0.001;
      if (std::abs(w.z()) < 1e-5 && std::abs(w.x() - 0.8) > 0.2)
        CHECK_THAT(sensed, WithinAbs(z, 0.0005 + 1e-6));
    }
  CHECK(on_plane > 0.98 * total);
  // the same world point seen by both cameras: the stack top at the colour image centre row
  const Eigen::Vector3d wc =
      r.world_T_camera() *
      *r.color_camera().deproject(Eigen::Vector2d(500, 400), f.radiance.empty() ? 0.895 : 0.895);
  const Eigen::Vector3d pd = r.world_T_depth().inverse() * wc;
  const Eigen::Vector2d uv = *r.depth_camera().project(pd);
  const int du = static_cast<int>(std::lround(uv.x())), dv = static_cast<int>(std::lround(uv.y()));
  const Eigen::Vector3d wd = r.world_T_depth() * *r.depth_camera().deproject(Eigen::Vector2d(du, dv),
                                                                             f.depth_ideal.at<float>(dv, du));
  CHECK_THAT(wd.z(), WithinAbs(0.105, 1e-5));
  CHECK_THAT((wd - wc).head<2>().norm(), WithinAbs(0.0, 0.002));  // within a pixel footprint
}

TEST_CASE("with a tilted, distorted camera the truth pixels land on the rendered notches",
          "[sim][render][camera]") {
  CameraIntrinsicsd k;
  k.model = DistortionModel::PlumbBob;
  k.coeffs = {-0.06, 0.07, 0.0005, -0.0007, -0.02};
  // 1.1 m high, tilted by 0.2 rad about y_W and moved toward −x_W, aimed at the line centre
  Posed T = CameraFile::default_world_T_camera();
  T.linear() = Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitY()).toRotationMatrix() * T.linear();
  T.translation() = Eigen::Vector3d(0.80 - 1.1 * std::tan(0.2), 0.0, 1.1);
  CellScene scene;
  scene.line.envelope_variation = 0;
  const RgbdRenderer r(k, T, noiseless(), exact_depth());
  const RgbdFrame f = r.render(scene, 0.3);
  REQUIRE(f.truth.notches.size() >= 6);
  for (const NotchTruth& n : f.truth.notches) {
    // the pixel holding the notch point sees at least half the 0.5 px top face
    const int u = static_cast<int>(std::lround(n.pixel.x())), v = static_cast<int>(std::lround(n.pixel.y()));
    CHECK(green(f.radiance, u, v) > 0.15f);
    const auto back = r.color_camera().project(r.world_T_camera().inverse() * n.world);
    CHECK((*back - n.pixel).norm() < 1e-9);
    // the camera frame point is the world point seen from the camera
    CHECK((r.world_T_camera() * n.camera - n.world).norm() < 1e-12);
  }
}

TEST_CASE("lens blur spreads an edge but keeps the image level", "[sim][render]") {
  ColorSensorParams sharp = noiseless(), soft = noiseless();
  soft.optical_blur_px = 0.7;
  const CellScene scene;
  const RgbdFrame a =
      RgbdRenderer(CameraIntrinsicsd{}, CameraFile::default_world_T_camera(), sharp).render(scene, 0.0);
  const RgbdFrame b =
      RgbdRenderer(CameraIntrinsicsd{}, CameraFile::default_world_T_camera(), soft).render(scene, 0.0);
  CHECK_THAT(cv::mean(b.color)[1], WithinAbs(cv::mean(a.color)[1], 0.5));
  // across the line's far edge (row ~446) the blurred step is shallower
  auto step = [](const RgbdFrame& f) {
    int best = 0;
    for (int v = 430; v < 460; ++v)
      best =
          std::max(best, std::abs(f.color.at<cv::Vec3b>(v, 400)[1] - f.color.at<cv::Vec3b>(v + 1, 400)[1]));
    return best;
  };
  CHECK(step(b) < step(a) - 20);
}

TEST_CASE("unusable renderer configurations are refused naming the field", "[sim][render][errors]") {
  using Catch::Matchers::StartsWith;
  ColorSensorParams c;
  c.edge_samples_per_axis = 0;
  CHECK_THROWS_WITH(RgbdRenderer(CameraIntrinsicsd{}, CameraFile::default_world_T_camera(), c),
                    StartsWith("color.edge_samples_per_axis"));
  DepthSensorParams d;
  d.resolve_window = 4;
  CHECK_THROWS_WITH(
      RgbdRenderer(CameraIntrinsicsd{}, CameraFile::default_world_T_camera(), ColorSensorParams{}, d),
      StartsWith("depth.resolve_window"));
  Posed bad = Posed::Identity();
  bad.linear()(0, 1) = 0.1;
  CHECK_THROWS_WITH(RgbdRenderer(CameraIntrinsicsd{}, bad), StartsWith("world_T_camera"));
  CameraIntrinsicsd k;
  k.fx = -1;
  CHECK_THROWS_WITH(RgbdRenderer(k), StartsWith("intrinsics.fx"));
}
