// The depth sensor's view of thin protrusions (DepthSensorParams::protrusions) and the
// realistic-line scene options (LineVariation, the gripper occluder, motion blur),
// against closed-form geometry and the scene's own layout.
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>

#include <stackpick/sim/renderer.hpp>

#include "catch.hpp"

using namespace stackpick;
using Catch::Matchers::WithinAbs;

namespace {

DepthSensorParams exact(ThinProtrusionDepth m) {
  DepthSensorParams d;
  d.noise = false;
  d.resolve_window = 1;
  d.edge_blur_px = 0;
  d.protrusions = m;
  return d;
}

/// Height above the belt (m) of the exact ideal depth at pixel (u, v), reference camera.
double height(const RgbdFrame& f, const RgbdRenderer& r, int u, int v) {
  const float z = f.depth_ideal.at<float>(v, u);
  if (!(z > 0)) return -1;
  return (r.world_T_camera() * *r.color_camera().deproject(Eigen::Vector2d(u, v), z)).z();
}

}  // namespace

TEST_CASE("thin protrusions in depth: absent by default, resolved or smeared on request",
          "[sim][render][depth]") {
  CHECK(DepthSensorParams{}.protrusions == ThinProtrusionDepth::Absent);
  CHECK(std::string(to_string(ThinProtrusionDepth::Smeared)) == "smeared");
  const CellScene scene;
  ColorSensorParams c;
  c.noise = false;
  const RgbdRenderer absent(CameraIntrinsicsd{}, CameraFile::default_world_T_camera(), c,
                            exact(ThinProtrusionDepth::Absent));
  const RgbdRenderer resolved(CameraIntrinsicsd{}, CameraFile::default_world_T_camera(), c,
                              exact(ThinProtrusionDepth::Resolved));
  const RgbdRenderer smeared(CameraIntrinsicsd{}, CameraFile::default_world_T_camera(), c,
                             exact(ThinProtrusionDepth::Smeared));
  const RgbdFrame fa = absent.render(scene, 0.0), fr = resolved.render(scene, 0.0),
                  fs = smeared.render(scene, 0.0);
  // colour is the same scene in every mode
  CHECK(cv::norm(fa.radiance, fr.radiance, cv::NORM_INF) == 0.0);
  int wide = 0, narrow = 0;
  for (const NotchTruth& n : fr.truth.notches) {
    // a point of the side face turned toward the camera: three quarters of the protrusion
    // out of the line, at 60 % of the stack height (a ray that clears the line's top edge)
    const double w = std::abs(n.face_top_pixel.x() - n.face_bottom_pixel.x());
    const double y_face = n.world.y() + (n.world.y() > 0 ? -0.000775 / 2 : 0.000775 / 2);
    const auto px = resolved.color_camera().project(
        resolved.world_T_camera().inverse() * Eigen::Vector3d(0.6795 - 0.75 * 0.015, y_face, 0.6 * 0.105));
    REQUIRE(px);
    const int u = static_cast<int>(std::lround(px->x())), v = static_cast<int>(std::lround(px->y()));
    if (w < 4) {
      ++narrow;
      continue;
    }
    // resolved: the face stands above the belt; absent: the belt is there, exactly
    CHECK_THAT(height(fr, resolved, u, v), WithinAbs(0.6 * 0.105, 0.005));
    CHECK_THAT(height(fa, absent, u, v), WithinAbs(0.0, 1e-5));
    if (w > 20) {  // smeared: a face wider than the matching window survives, eroded
      ++wide;
      int face_r = 0, face_s = 0;
      const int ua = static_cast<int>(std::min(n.face_top_pixel.x(), n.face_bottom_pixel.x())) - 2;
      const int ub = static_cast<int>(std::max(n.face_top_pixel.x(), n.face_bottom_pixel.x())) + 2;
      for (int vv = v - 20; vv <= v + 20; ++vv)
        for (int uu = ua; uu <= ub; ++uu) {
          const double hr = height(fr, resolved, uu, vv), hs = height(fs, smeared, uu, vv);
          face_r += hr > 0.01 && hr < 0.1 ? 1 : 0;
          face_s += hs > 0.01 && hs < 0.1 ? 1 : 0;
        }
      CHECK(face_s > 0);
      CHECK(face_s < face_r);
    }
  }
  CHECK(wide >= 2);
  CHECK(narrow >= 1);
  // absent: no pixel of the depth image stands between the belt and the stack tops'
  // sides beyond the line edge (nothing of a notch), and away from the notches the modes agree
  cv::Mat d;
  cv::absdiff(fa.depth_ideal, fr.depth_ideal, d);
  const int differ = cv::countNonZero(d > 1e-4);
  CHECK(differ > 200);
  CHECK(differ < 0.02 * d.rows * d.cols);
  // smeared: invalid pixels ring what survives; no pixel near the edge-on notch differs from absent
  CHECK(cv::countNonZero(fs.depth_ideal == 0) > 0);
  CHECK(cv::countNonZero(fa.depth_ideal == 0) == 0);
  for (const NotchTruth& n : fr.truth.notches) {
    if (std::abs(n.face_top_pixel.x() - n.face_bottom_pixel.x()) > 4) continue;
    for (int dv = -8; dv <= 8; ++dv)
      for (int du = -3; du <= 3; ++du) {
        const int u = static_cast<int>(n.pixel.x()) + du, v = static_cast<int>(n.pixel.y()) + dv;
        CHECK(fs.depth_ideal.at<float>(v, u) == fa.depth_ideal.at<float>(v, u));
      }
  }
}

TEST_CASE("line variation: stack sizes, shifts, protrusions and heights per stack, in boxes and truth",
          "[sim][scene]") {
  CellScene scene;
  scene.variation.envelopes_min = 150;
  scene.variation.envelopes_max = 250;
  scene.variation.cross_shift = 0.003;
  scene.variation.l_notch_min = 0.010;
  scene.variation.l_notch_max = 0.020;
  scene.variation.height_min = 0.100;
  scene.variation.height_max = 0.110;
  const auto lay = stack_layout(scene.line, scene.variation);
  REQUIRE(lay.size() == 9);
  int lo_n = 1 << 30, hi_n = 0, first = 0;
  double lo_h = 1, hi_h = 0;
  for (int s = 0; s < 8; ++s) {
    const StackLayout& st = lay[std::size_t(s)];
    CHECK(st.first_envelope == first);
    first += st.envelopes;
    CHECK(st.envelopes >= 150);
    CHECK(st.envelopes <= 250);
    CHECK(std::abs(st.cross_shift) <= 0.003);
    CHECK(st.l_notch >= 0.010);
    CHECK(st.l_notch <= 0.020);
    CHECK(st.height >= 0.100);
    CHECK(st.height <= 0.110);
    lo_n = std::min(lo_n, st.envelopes);
    hi_n = std::max(hi_n, st.envelopes);
    lo_h = std::min(lo_h, st.height);
    hi_h = std::max(hi_h, st.height);
  }
  CHECK(hi_n - lo_n > 30);  // the draws really vary
  CHECK(hi_h - lo_h > 0.003);
  const auto boxes = scene_boxes(scene, 1.0);
  const FrameTruth f = ground_truth(scene, CameraModeld{}, CameraFile::default_world_T_camera(), 1.0);
  REQUIRE(f.notches.size() >= 3);
  for (std::size_t i = 0; i < f.notches.size(); ++i) {
    const int s = f.notches[i].index;
    const StackLayout& st = lay[std::size_t(s)];
    const SceneBox& notch = boxes[std::size_t(2 * s + 1)];
    REQUIRE(notch.notch);
    CHECK_THAT(notch.protrusion, WithinAbs(st.l_notch, 1e-15));
    CHECK_THAT(notch.max.z(), WithinAbs(st.height, 1e-15));
    CHECK_THAT(f.notches[i].world.z(), WithinAbs(st.height, 1e-15));
    CHECK_THAT(f.notches[i].world.x(), WithinAbs(0.80 + st.cross_shift - 0.1205 - 0.5 * st.l_notch, 1e-12));
    CHECK_THAT(0.5 * (notch.min.y() + notch.max.y()), WithinAbs(f.notches[i].world.y(), 1e-12));
    CHECK(f.stacks[i].envelopes == st.envelopes);
    CHECK_THAT(f.stacks[i].thickness, WithinAbs(st.envelopes * 0.000775, 1e-12));
  }
  // the gripper over the line hides the notches under it from the truth
  CellScene covered = scene;
  covered.clutter.push_back(gripper_occluder(scene.line, -0.10, 0.10));
  const FrameTruth g = ground_truth(covered, CameraModeld{}, CameraFile::default_world_T_camera(), 1.0);
  CHECK(g.notches.size() < f.notches.size());
  for (const NotchTruth& n : g.notches) CHECK(std::abs(n.world.y()) > 0.08);
}

TEST_CASE("motion blur spreads the notch over v t_exp along the belt and keeps its energy", "[sim][render]") {
  CellScene scene;
  scene.line.envelope_variation = 0;
  scene.belt.speed = 0.024;
  scene.lighting.illuminance_lux = 42;  // auto exposure runs to its 33 ms limit
  ColorSensorParams sharp, moving;
  sharp.noise = moving.noise = false;
  moving.motion_blur = true;
  const RgbdFrame a =
      RgbdRenderer(CameraIntrinsicsd{}, CameraFile::default_world_T_camera(), sharp).render(scene, 0.0);
  const RgbdFrame b =
      RgbdRenderer(CameraIntrinsicsd{}, CameraFile::default_world_T_camera(), moving).render(scene, 0.0);
  REQUIRE(b.exposure.exposure_time_s > 0.02);
  // the edge-on notch near the centre: its profile is wider by |v| t_exp f / Z, same sum
  const NotchTruth* c = nullptr;
  for (const NotchTruth& n : a.truth.notches)
    if (!c || std::abs(n.pixel.x() - 640) < std::abs(c->pixel.x() - 640)) c = &n;
  REQUIRE(c);
  const int v = static_cast<int>(std::lround(c->pixel.y()));
  const int u0 = static_cast<int>(c->pixel.x()) - 8;
  double sa = 0, sb = 0, ma = 0, mb = 0, m2a = 0, m2b = 0;
  for (int u = u0; u <= u0 + 16; ++u) {
    const double ga = a.color.at<cv::Vec3b>(v, u)[1], gb = b.color.at<cv::Vec3b>(v, u)[1];
    const double la = std::pow(ga / 255.0, 2.2), lb = std::pow(gb / 255.0, 2.2);
    const double bg = std::pow(a.color.at<cv::Vec3b>(v, u0 - 6)[1] / 255.0, 2.2);
    sa += la - bg;
    sb += lb - bg;
    ma += (la - bg) * u;
    mb += (lb - bg) * u;
    m2a += (la - bg) * u * u;
    m2b += (lb - bg) * u * u;
  }
  CHECK_THAT(sb, WithinAbs(sa, 0.05 * std::abs(sa)));
  const double var_a = m2a / sa - (ma / sa) * (ma / sa), var_b = m2b / sb - (mb / sb) * (mb / sb);
  const double len = 0.024 * b.exposure.exposure_time_s * 640 / 0.895;  // px
  CHECK(len > 0.5);
  CHECK(var_b - var_a > 0.5 * len * len / 12);   // a box of length len adds len²/12
  CHECK_THAT(mb / sb, WithinAbs(ma / sa, 0.1));  // centred on the frame's time
}
