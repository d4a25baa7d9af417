// Stack dimensions (thesis 4.3) of the hardware pipeline against the simulator's ground
// truth: length across the belt, height above the support, notch-to-notch thickness.
// The scenes vary what lies around the line (holder-rail gap and height, a bright belt)
// and the camera (height, tilt and roll, a camera beyond the line's far face), so a
// far edge taken from colours next to the rail, or from one fixed view, would show.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <stackpick/sim/renderer.hpp>
#include <stackpick/vision/hardware_notch_detector.hpp>

#include "catch.hpp"

using namespace stackpick;
using Catch::Matchers::WithinAbs;

TEST_CASE("stack length, height and thickness match the simulator's truth", "[detect][sim][dimensions]") {
  struct Case {
    std::string name;
    CellScene scene;
    Posed pose;
  };
  const Posed base = CameraFile::default_world_T_camera();
  std::vector<Case> cases;
  auto add = [&](const std::string& name) -> Case& {
    cases.push_back({name, CellScene{}, base});
    return cases.back();
  };
  add("reference cell");
  add("far rail 2 mm away").scene.rails.far_gap = 0.002;
  add("far rail 12 mm away").scene.rails.far_gap = 0.012;
  add("taller rails (45 mm)").scene.rails.height = 0.045;
  add("no rails").scene.rails.enabled = false;
  add("bright belt").scene.belt.albedo = {0.32, 0.33, 0.35};
  add("narrower envelopes (0.20 m)").scene.line.envelope_width = 0.20;
  add("camera at 0.85 m").pose.translation().z() = 0.85;
  add("camera at 1.30 m").pose.translation().z() = 1.30;
  add("camera beyond the far face (x = 0.95 m)").pose.translation().x() = 0.95;
  {
    Case& c = add("tilt 3 deg, roll 2 deg");
    c.pose.linear() = c.pose.linear() *
                      Eigen::AngleAxisd(0.052, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                      Eigen::AngleAxisd(0.035, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  }
  std::printf(
      "\nscene                                   | length error (mm) | height error (mm) | max thickness "
      "error (mm)\n");
  for (const Case& c : cases) {
    const RgbdRenderer r(CameraIntrinsicsd{}, c.pose);
    const RgbdFrame f = r.render(c.scene, 1.0, 21);
    HardwareNotchDetectord det(r.color_camera(), r.world_T_camera(), r.depth_sensor().depth_scale);
    NotchDetectiond out;
    REQUIRE(det.detect(f.color, f.depth, out) == DetectionStatus::Ok);
    REQUIRE(!out.stacks.empty());
    REQUIRE(!f.truth.stacks.empty());
    const double length = f.truth.stacks[0].length, height = f.truth.stacks[0].height;
    double worst_thickness = 0;
    // Complete stacks only (notch to notch), matched by their notch along the belt.
    for (std::size_t i = 1; i < out.notches.size(); ++i)
      for (std::size_t j = 1; j < f.truth.notches.size(); ++j)
        if (std::abs(out.notches[i].world.y() - f.truth.notches[j].world.y()) < 0.005 &&
            std::abs(out.notches[i - 1].world.y() - f.truth.notches[j - 1].world.y()) < 0.005)
          worst_thickness = std::max(worst_thickness,
                                     std::abs(double(out.stacks[i].thickness) - f.truth.stacks[j].thickness));
    std::printf("%-39s | %17.2f | %17.2f | %.2f\n", c.name.c_str(),
                1e3 * (double(out.stacks[0].length) - length), 1e3 * (double(out.stacks[0].height) - height),
                1e3 * worst_thickness);
    CAPTURE(c.name);
    for (const auto& s : out.stacks) {
      CHECK_THAT(double(s.length), WithinAbs(length, 2e-3));
      CHECK_THAT(double(s.height), WithinAbs(height, 1e-3));
    }
    CHECK(worst_thickness < 1.5e-3);
  }
}
