// stackpick-accuracy: held-out accuracy of the hardware notch pipeline (thesis 4.2) on
// simulated frames that no test renders: other seeds, other times, other variants of the
// conditions. Prints, per depth-sensor model (thin protrusions absent / smeared /
// resolved), the Table 6.1 grid (6 illuminances x 4 line positions), harder scenes and
// realistic lines: notches found, false, along-belt error mean / max (mm).
//
//   stackpick-accuracy [--sensor absent|smeared|resolved|all] [--set grid|harder|realistic|all] [--quick] [--verbose] [--vary LIST]
//
// Default: --sensor absent and resolved, --set all. --quick renders one frame of one
// scene per set (the ctest smoke run). Exit 0 unless an argument is bad.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <stackpick/sim/renderer.hpp>
#include <stackpick/vision/hardware_notch_detector.hpp>

using namespace stackpick;

namespace {

struct Score {
  int truth = 0, found = 0, false_notches = 0, frames = 0;
  double sum_abs = 0, max_abs = 0;
  double mean() const { return found ? sum_abs / found : 0.0; }
  void add(const Score& o) {
    truth += o.truth;
    found += o.found;
    false_notches += o.false_notches;
    frames += o.frames;
    sum_abs += o.sum_abs;
    max_abs = std::max(max_abs, o.max_abs);
  }
};

/// Detections matched to the truth by along-belt distance (<= 5 mm, each used once).
Score score(const FrameTruth& truth, const NotchDetectiond& det) {
  Score s;
  s.frames = 1;
  std::vector<bool> used(det.notches.size(), false);
  for (const NotchTruth& g : truth.notches) {
    ++s.truth;
    int best = -1;
    double bd = 0.005;
    for (std::size_t i = 0; i < det.notches.size(); ++i) {
      const double d = std::abs(det.notches[i].world.y() - g.world.y());
      if (!used[i] && d < bd) {
        bd = d;
        best = int(i);
      }
    }
    if (best < 0) continue;
    used[std::size_t(best)] = true;
    ++s.found;
    s.sum_abs += 1e3 * bd;
    s.max_abs = std::max(s.max_abs, 1e3 * bd);
  }
  for (bool u : used) s.false_notches += u ? 0 : 1;
  return s;
}

struct Case {
  std::string name;
  CellScene scene;
  CameraIntrinsicsd k;
  Posed pose = CameraFile::default_world_T_camera();
  ColorSensorParams color;
};

bool g_verbose = false;
double g_shift = 0.003;  // the realistic lines' cross-belt shift of each stack, m
std::string g_vary = "count,shift,notch,height,blur";  // which variations the realistic lines use
bool varies(const char* what) { return g_vary.find(what) != std::string::npos; }

Score run(const Case& c, const DepthSensorParams& depth, const std::vector<double>& times,
          std::uint64_t seed) {
  const RgbdRenderer r(c.k, c.pose, c.color, depth);
  HardwareNotchDetectord det(r.color_camera(), r.world_T_camera(), r.depth_sensor().depth_scale);
  NotchDetectiond out;
  Score s;
  for (double t : times) {
    const RgbdFrame f = r.render(c.scene, t, seed++);
    det.detect(f.color, f.depth, out);
    const Score one = score(f.truth, out);
    s.add(one);
    if (g_verbose) {
      std::printf("    %s t=%.1f: status %s, %d/%d found, %d false; truth y (pixel u):", c.name.c_str(), t,
                  to_string(out.status), one.found, one.truth, one.false_notches);
      for (const NotchTruth& g : f.truth.notches)
        std::printf(" %.4f (%.0f, z %.4f)", g.world.y(), g.pixel.x(), g.world.z());
      std::printf("\n      detected y (pixel u):");
      for (const Notchd& n : out.notches)
        std::printf(" %.4f (%.0f, z %.4f)", n.world.y(), n.pixel.x(), n.world.z());
      std::printf("\n");
    }
  }
  return s;
}

void print_row(const char* name, const Score& s) {
  std::printf("  %-40s | %3d/%3d | %3d | %.3f / %.2f\n", name, s.found, s.truth, s.false_notches, s.mean(),
              s.max_abs);
}

std::vector<Case> harder_cases() {
  std::vector<Case> v;
  auto add = [&](const std::string& n) -> Case& {
    v.push_back(
        Case{n, CellScene{}, CameraIntrinsicsd{}, CameraFile::default_world_T_camera(), ColorSensorParams{}});
    return v.back();
  };
  add("reference cell");
  {
    Case& c = add("D455 distortion, tilt 2, roll -1.5 deg");
    c.k.model = DistortionModel::PlumbBob;
    c.k.coeffs = {{-0.05, 0.06, -0.0004, 0.0009, -0.018}};
    c.pose.linear() = c.pose.linear() *
                      Eigen::AngleAxisd(0.035, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                      Eigen::AngleAxisd(-0.026, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  }
  for (double h : {0.95, 1.2}) {
    Case& c = add("camera at " + std::to_string(h).substr(0, 4) + " m");
    c.pose.translation().z() = h;
  }
  {
    Case& c = add("tilt -2.3, roll -1.7 deg");
    c.pose.linear() = c.pose.linear() *
                      Eigen::AngleAxisd(-0.040, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                      Eigen::AngleAxisd(-0.030, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  }
  {
    Case& c = add("fixed exposure at 101 lux");
    c.scene.lighting.illuminance_lux = 101;
    c.color.exposure = ExposureMode::Fixed;
  }
  {
    Case& c = add("mixed colours (another order), 42 lux fixed");
    c.scene.line.stack_colors = {
        {0.62, 0.34, 0.16}, {0.80, 0.82, 0.83}, {0.3, 0.7, 0.35}, {0.45, 0.62, 0.75}};
    c.scene.lighting.illuminance_lux = 42;
    c.color.exposure = ExposureMode::Fixed;
  }
  {
    Case& c = add("bright belt 0.45");
    c.scene.belt.albedo = {0.44, 0.45, 0.47};
  }
  {
    Case& c = add("glare at (0.62, 0.45)");
    c.scene.glare.enabled = true;
    c.scene.glare.center_xy = {0.62, 0.45};
  }
  {
    Case& c = add("camera 5 cm toward the notch side");
    c.pose.translation().x() = 0.75;
  }
  return v;
}

std::vector<Case> realistic_cases() {
  std::vector<Case> v;
  auto add = [&](const std::string& n, std::uint64_t seed) -> Case& {
    v.push_back(
        Case{n, CellScene{}, CameraIntrinsicsd{}, CameraFile::default_world_T_camera(), ColorSensorParams{}});
    LineVariation& var = v.back().scene.variation;
    if (varies("count")) {
      var.envelopes_min = 150;
      var.envelopes_max = 250;
    }
    if (varies("shift")) var.cross_shift = g_shift;
    if (varies("notch")) {
      var.l_notch_min = 0.010;
      var.l_notch_max = 0.020;
    }
    if (varies("height")) {
      var.height_min = 0.100;
      var.height_max = 0.110;
    }
    var.seed = seed;
    v.back().scene.line.stacks = 10;
    v.back().color.motion_blur = varies("blur");
    return v.back();
  };
  add("varied line A", 101);
  add("varied line B, 42 lux", 103).scene.lighting.illuminance_lux = 42;
  {
    Case& c = add("varied line C, gripper over the line", 107);
    c.scene.clutter.push_back(gripper_occluder(c.scene.line, 0.05, 0.22));
  }
  {
    Case& c = add("varied line D, mixed colours, 0.024 m/s", 109);
    c.scene.line.stack_colors = {{0.80, 0.82, 0.83}, {0.45, 0.62, 0.75}, {0.62, 0.34, 0.16}};
    c.scene.belt.speed = 0.024;
  }
  {
    Case& c = add("varied line E, gripper low at the image edge", 113);
    c.scene.clutter.push_back(gripper_occluder(c.scene.line, -0.40, -0.27, 0.2));
  }
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<ThinProtrusionDepth> sensors{ThinProtrusionDepth::Absent, ThinProtrusionDepth::Resolved};
  std::string set = "all";
  bool quick = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::printf(
          "usage: stackpick-accuracy [--sensor absent|smeared|resolved|all] [--set "
          "grid|harder|realistic|all] "
          "[--quick] [--verbose]\n"
          "Held-out accuracy of the hardware notch pipeline on simulated frames no test renders.\n"
          "  --sensor  depth sensor's view of thin protrusions (default: absent and resolved)\n"
          "  --set     grid: Table 6.1 (6 illuminances x 4 positions); harder: camera, light, colour\n"
          "            variants; realistic: varied lines (150-250 envelopes, +-3 mm, 10-20 mm notches,\n"
          "            100-110 mm tops, gripper, motion blur); all (default)\n"
          "  --quick   one frame of one scene per set (smoke run)\n"
          "  --verbose every frame's status, true and detected notch positions\n"
          "  --vary    the realistic lines' variations, comma-separated (default\n"
          "            count,shift,notch,height,blur; 'none' for the nominal line)\n"
          "  --shift-mm the realistic lines' cross-belt shift of each stack, +-mm (default 3)\n");
      return 0;
    }
    if (a == "--quick") {
      quick = true;
    } else if (a == "--verbose") {
      g_verbose = true;
    } else if (a == "--shift-mm" && i + 1 < argc) {
      g_shift = 1e-3 * std::atof(argv[++i]);
    } else if (a == "--vary" && i + 1 < argc) {
      g_vary = argv[++i];
    } else if (a == "--sensor" && i + 1 < argc) {
      const std::string m = argv[++i];
      if (m == "absent")
        sensors = {ThinProtrusionDepth::Absent};
      else if (m == "smeared")
        sensors = {ThinProtrusionDepth::Smeared};
      else if (m == "resolved")
        sensors = {ThinProtrusionDepth::Resolved};
      else if (m == "all")
        sensors = {ThinProtrusionDepth::Absent, ThinProtrusionDepth::Smeared, ThinProtrusionDepth::Resolved};
      else {
        std::fprintf(stderr, "stackpick-accuracy: --sensor: unknown model '%s'\n", m.c_str());
        return 2;
      }
    } else if (a == "--set" && i + 1 < argc) {
      set = argv[++i];
      if (set != "grid" && set != "harder" && set != "realistic" && set != "all") {
        std::fprintf(stderr, "stackpick-accuracy: --set: unknown set '%s'\n", set.c_str());
        return 2;
      }
    } else {
      std::fprintf(stderr, "stackpick-accuracy: unknown argument '%s' (see --help)\n", a.c_str());
      return 2;
    }
  }
  for (ThinProtrusionDepth m : sensors) {
    DepthSensorParams depth;
    depth.protrusions = m;
    std::printf("=== depth sensor: thin protrusions %s ===\n", to_string(m));
    if (set == "grid" || set == "all") {
      // Table 6.1's shape on held-out positions and seeds: t = 1, 3, 5, 7 s.
      std::printf(
          "Table 6.1 grid (held out: t = 1, 3, 5, 7 s, seeds 500+)\n  %-40s | found   | false | mean / max "
          "(mm)\n",
          "illuminance");
      Score all;
      const std::vector<double> lux =
          quick ? std::vector<double>{164} : std::vector<double>{418, 374, 275, 164, 101, 42};
      for (double l : lux) {
        Case c{std::to_string(int(l)) + " lux", CellScene{}, CameraIntrinsicsd{},
               CameraFile::default_world_T_camera(), ColorSensorParams{}};
        c.scene.lighting.illuminance_lux = l;
        const Score s =
            run(c, depth, quick ? std::vector<double>{1.0} : std::vector<double>{1.0, 3.0, 5.0, 7.0},
                500 + std::uint64_t(l));
        print_row(c.name.c_str(), s);
        all.add(s);
      }
      print_row("all", all);
    }
    for (const char* which : {"harder", "realistic"}) {
      if (set != which && set != "all") continue;
      const bool harder = std::strcmp(which, "harder") == 0;
      std::printf("%s (held out: t = 0.9, 4.1 s)\n  %-40s | found   | false | mean / max (mm)\n",
                  harder ? "harder scenes" : "realistic lines", "scene");
      Score all;
      std::vector<Case> cases = harder ? harder_cases() : realistic_cases();
      if (quick) cases.resize(1);
      for (const Case& c : cases) {
        const Score s = run(c, depth, quick ? std::vector<double>{0.9} : std::vector<double>{0.9, 4.1}, 900);
        print_row(c.name.c_str(), s);
        all.add(s);
      }
      std::printf("  all: %d/%d found (%.1f %%), %d false in %d frames, mean %.3f mm, max %.2f mm\n",
                  all.found, all.truth, 100.0 * all.found / std::max(1, all.truth), all.false_notches,
                  all.frames, all.mean(), all.max_abs);
    }
  }
  return 0;
}
