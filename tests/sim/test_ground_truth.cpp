// Ground truth of the simulator against the cell-model definitions, written out
// independently here (closed-form pinhole projection of the reference camera).
#include <cmath>

#include <stackpick/sim/ground_truth.hpp>
#include <stackpick/sim/scene.hpp>
#include <stackpick/vision/camera_file.hpp>

#include "catch.hpp"

using namespace stackpick;
using Catch::Matchers::StartsWith;

namespace {
// The reference camera: 1.0 m above the belt, u along +y_W, v along +x_W, f = 640 px.
Eigen::Vector2d reference_pixel(const Eigen::Vector3d& w) {
  const double Z = 1.0 - w.z();
  return {640.0 + 640.0 * (w.y() - 0.0) / Z, 360.0 + 640.0 * (w.x() - 0.80) / Z};
}
}  // namespace

TEST_CASE("notch positions follow the cell-model definition at any time", "[sim][truth]") {
  const CellScene scene;
  const CameraModeld cam;
  for (const double t : {0.0, 0.5, 3.25}) {
    const FrameTruth f = ground_truth(scene, cam, CameraFile::default_world_T_camera(), t);
    REQUIRE(f.notches.size() == f.stacks.size());
    REQUIRE(f.notches.size() >= 7);
    CHECK(f.timestamp == t);
    CHECK(f.speed == 0.019);
    CHECK(f.belt_velocity.isApprox(Eigen::Vector3d(0, 0.019, 0)));
    for (std::size_t i = 0; i < f.notches.size(); ++i) {
      const NotchTruth& n = f.notches[i];
      const int s = n.index;
      // notch envelope k = 200(s+1) − 1; its mid-plane is (k + 1/2) envelopes behind the leading face
      const double y = 0.62 + 0.019 * t - (200.0 * (s + 1) - 0.5) * 0.000775;
      CHECK_THAT(n.world.x(), WithinAbs(0.80 - 0.241 / 2 - 0.015 / 2, 1e-12));
      CHECK_THAT(n.world.y(), WithinAbs(y, 1e-12));
      CHECK_THAT(n.world.z(), WithinAbs(0.105, 1e-12));
      const Eigen::Vector2d px = reference_pixel(n.world);
      CHECK_THAT(n.pixel.x(), WithinAbs(px.x(), 1e-9));
      CHECK_THAT(n.pixel.y(), WithinAbs(px.y(), 1e-9));
      CHECK_THAT(n.camera.z(), WithinAbs(0.895, 1e-12));
      if (i > 0) CHECK(f.notches[i - 1].index < n.index);  // most downstream first
      const StackTruth& st = f.stacks[i];
      CHECK(st.index == s);
      CHECK(st.envelopes == 200);
      CHECK_THAT(st.thickness, WithinAbs(200 * 0.000775, 1e-15));
      CHECK_THAT(st.thickness, WithinAbs(0.155, 1e-12));
      CHECK(st.length == 0.241);
      CHECK(st.height == 0.105);
      CHECK_THAT(st.y_downstream - st.y_upstream, WithinAbs(0.155, 1e-12));
      // the notch is the stack's last (upstream) envelope: its mid-plane is half a thickness inside
      CHECK_THAT(n.world.y() - st.y_upstream, WithinAbs(0.000775 / 2, 1e-12));
    }
  }
}

TEST_CASE("the trapezoid's top edge is the radially outermost one (thesis 4.1)", "[sim][truth]") {
  const FrameTruth f = ground_truth(CellScene{}, CameraModeld{}, CameraFile::default_world_T_camera(), 0.0);
  int left = 0, right = 0;
  for (const NotchTruth& n : f.notches) {
    const double off_top = n.face_top_pixel.x() - 640.0, off_bottom = n.face_bottom_pixel.x() - 640.0;
    if (std::abs(off_top) < 1.0) continue;  // the notch at the image centre: no trapezoid
    CHECK(std::abs(off_top) > std::abs(off_bottom));
    CHECK(off_top * off_bottom > 0);
    (off_top > 0 ? right : left)++;
    // closed form of the trapezoid width: f·Y·(1/Z_top − 1/Z_belt), Y the face's lateral offset
    const double Y = n.world.y() + (off_top > 0 ? -0.000775 / 2 : 0.000775 / 2);
    CHECK_THAT(n.face_top_pixel.x() - n.face_bottom_pixel.x(),
               WithinAbs(640.0 * Y * (1 / 0.895 - 1 / 1.0), 1e-9));
    // the true notch pixel lies half the top face further out than the trapezoid's top edge
    CHECK_THAT(std::abs(n.pixel.x() - 640.0) - std::abs(off_top),
               WithinAbs(640.0 * 0.000775 / 2 / 0.895, 1e-9));
  }
  CHECK(left >= 3);
  CHECK(right >= 3);
}

TEST_CASE("notches outside the image or hidden are not listed", "[sim][truth]") {
  CellScene scene;
  scene.line.leading_y = 3.0;  // the whole line downstream of the view
  CHECK(ground_truth(scene, CameraModeld{}, CameraFile::default_world_T_camera(), 0.0).notches.empty());
  // a tall box over notch 3 hides it
  CellScene hidden;
  ClutterBox lid;
  lid.min = Eigen::Vector3d(0.60, -0.05, 0.3);
  lid.max = Eigen::Vector3d(0.70, 0.05, 0.31);
  lid.on_belt = false;
  hidden.clutter.push_back(lid);
  const FrameTruth f = ground_truth(hidden, CameraModeld{}, CameraFile::default_world_T_camera(), 0.0);
  for (const NotchTruth& n : f.notches) CHECK(n.index != 3);
  CHECK(f.notches.size() == 7);
}

TEST_CASE("scene boxes: stacks, notches, rails and clutter where the parameters put them", "[sim][scene]") {
  CellScene scene;
  scene.clutter.push_back(ClutterBox{});
  const auto boxes = scene_boxes(scene, 2.0);
  REQUIRE(boxes.size() == 8 * 2 + 1 + 2 + 1);
  const double y0 = 0.62 + 0.038;
  for (int s = 0; s < 8; ++s) {
    const SceneBox& body = boxes[static_cast<std::size_t>(2 * s)];
    const SceneBox& notch = boxes[static_cast<std::size_t>(2 * s + 1)];
    CHECK_FALSE(body.notch);
    CHECK(notch.notch);
    CHECK_THAT(body.max.y(), WithinAbs(y0 - s * 0.155, 1e-12));
    CHECK_THAT(body.max.y() - body.min.y(), WithinAbs(199 * 0.000775, 1e-12));
    CHECK_THAT(notch.max.y() - notch.min.y(), WithinAbs(0.000775, 1e-12));
    CHECK_THAT(notch.max.y(), WithinAbs(body.min.y(), 1e-12));
    CHECK_THAT(body.min.x() - notch.min.x(), WithinAbs(0.015, 1e-12));
    CHECK_THAT(notch.max.z(), WithinAbs(0.105, 1e-15));
  }
  CHECK(boxes[17].kind == SurfaceKind::Rail);
  CHECK_THAT(boxes[17].max.z(), WithinAbs(0.03, 1e-15));
  CHECK(boxes[17].max.x() < boxes[1].min.x());  // the near rail clears the notches
  CHECK(boxes[19].kind == SurfaceKind::Clutter);
  CHECK_THAT(boxes[19].min.y(), WithinAbs(-0.30 + 0.038, 1e-12));
}

TEST_CASE("unusable scenes are refused naming the field", "[sim][scene][errors]") {
  CellScene s;
  s.rails.near_gap = 0.01;
  CHECK_THROWS_WITH(validate_scene(s), StartsWith("rails.near_gap"));
  s = CellScene{};
  s.line.envelope_thickness = 0;
  CHECK_THROWS_WITH(validate_scene(s), StartsWith("line.envelope_thickness"));
  s = CellScene{};
  s.lighting.direction = Eigen::Vector3d(0, 0, -1);
  CHECK_THROWS_WITH(validate_scene(s), StartsWith("lighting.direction"));
  s = CellScene{};
  s.lighting.illuminance_lux = std::nan("");
  CHECK_THROWS_WITH(validate_scene(s), StartsWith("lighting.illuminance_lux"));
  CHECK_NOTHROW(validate_scene(CellScene{}));
}

TEST_CASE("truth JSON carries the detect-output fields", "[sim][truth]") {
  const FrameTruth f = ground_truth(CellScene{}, CameraModeld{}, CameraFile::default_world_T_camera(), 0.25);
  const std::string j = truth_to_json(f);
  CHECK_THAT(j, StartsWith("{\"timestamp\": 0.25, \"notches\": [{\"index\": 0, \"pixel\": ["));
  CHECK_THAT(
      j, Catch::Matchers::Contains("\"stacks\": [{\"index\": 0, \"envelopes\": 200, \"thickness\": 0.155"));
  CHECK_THAT(j,
             Catch::Matchers::Contains("\"belt_velocity\": {\"world\": [0, 0.019, 0], \"speed\": 0.019}}"));
}
