// The harder scenes of the hardware pipeline (docs/detection.md), shared by the accuracy
// test (test_sim_harder.cpp) and the speed benchmark (benchmarks/detect_bench.cpp), so the
// frames timed are the frames scored: distortion, camera height, tilt and roll, fixed
// exposure in the dark, coloured and mixed envelopes, a bright belt, glare.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include <stackpick/sim/renderer.hpp>
#include <stackpick/vision/camera_file.hpp>

namespace stackpick::test {

/// One scene: what the renderer needs besides the time and the seed.
struct HarderScene {
  std::string name;  ///< as the test prints it
  std::string key;   ///< short name for benchmark labels
  CellScene scene;
  CameraIntrinsicsd k;
  Posed pose;
  ColorSensorParams color;
};

/// The eleven harder scenes, in the order test_sim_harder.cpp reports them.
inline std::vector<HarderScene> harder_scenes() {
  std::vector<HarderScene> v;
  const Posed base = CameraFile::default_world_T_camera();
  auto add = [&](const std::string& name, const std::string& key) -> HarderScene& {
    v.push_back({name, key, CellScene{}, CameraIntrinsicsd{}, base, ColorSensorParams{}});
    return v.back();
  };
  {
    HarderScene& c = add("D455-like distortion", "distortion");
    c.k.model = DistortionModel::PlumbBob;
    c.k.coeffs = {{-0.055, 0.065, 0.0005, 0.0008, -0.021}};
  }
  for (double h : {0.85, 1.3}) {
    const std::string m = std::to_string(h).substr(0, 4);
    HarderScene& c = add("camera at " + m + " m", "camera_" + m + "m");
    c.pose.translation().z() = h;
  }
  {
    HarderScene& c = add("camera 5 cm across (x 0.85)", "camera_across");  // the notch band more obliquely
    c.pose.translation().x() = 0.85;
  }
  {
    HarderScene& c = add("tilt 3 deg, roll 2 deg", "tilt_roll");
    c.pose.linear() = c.pose.linear() *
                      Eigen::AngleAxisd(0.052, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                      Eigen::AngleAxisd(0.035, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  }
  {
    HarderScene& c = add("fixed exposure at 42 lux", "fixed_42lux");
    c.scene.lighting.illuminance_lux = 42;
    c.color.exposure = ExposureMode::Fixed;
  }
  add("manila envelopes", "manila").scene.line.default_color = {0.45, 0.62, 0.75};
  add("blue envelopes", "blue").scene.line.default_color = {0.62, 0.34, 0.16};
  add("mixed colours", "mixed").scene.line.stack_colors = {
      {0.80, 0.82, 0.83}, {0.45, 0.62, 0.75}, {0.62, 0.34, 0.16}, {0.3, 0.7, 0.35}};
  add("bright belt", "bright_belt").scene.belt.albedo = {0.32, 0.33, 0.35};
  {
    HarderScene& c = add("glare next to the notches", "glare");
    c.scene.glare.enabled = true;
    c.scene.glare.center_xy = {0.64, 0.25};
  }
  return v;
}

/// The harder scene named @p key (harder_scenes()); throws std::out_of_range when none is.
inline HarderScene harder_scene(const std::string& key) {
  for (HarderScene& s : harder_scenes())
    if (s.key == key) return s;
  throw std::out_of_range("harder_scene: no scene '" + key + "'");
}

}  // namespace stackpick::test
