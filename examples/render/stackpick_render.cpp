// stackpick-render: render the simulated reference cell (docs/sim.md) to a folder, in the
// cell-model file formats (docs/cell-model.md "Files"), with the exact ground truth.
//
//   stackpick-render --out scene/                        one frame: color.png depth.png camera.yaml truth.json
//   stackpick-render --out seq/ --duration 5 --fps 30    a sequence: frames.csv color/*.png depth/*.png
//                                                        camera.yaml truth.json
//
// truth.json mirrors stackpick-detect's output ("frames" with "notches" and "stacks",
// "conveyor_velocity") plus truth-only fields (notch index, the trapezoid's edge pixels,
// the exposure used). Errors: a one-line message on stderr and exit code 2.
//
// The folder is written as a whole (examples/support/atomic_output.hpp): the frames go
// to a staging folder beside --out, which replaces --out only when every file is
// written, so a failed render leaves an existing dataset as it was and a re-used folder
// holds only the new run's files. A non-empty folder not written by a stackpick tool is
// refused without --force. At most 100 000 frames; progress on stderr.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <stackpick/sim/renderer.hpp>
#include <stackpick/vision/camera_file.hpp>

#include "../support/atomic_output.hpp"
#include "../support/cli_checks.hpp"

namespace fs = std::filesystem;
using namespace stackpick;
using nlohmann::json;

namespace {

struct Failure {
  std::string message;
};

/// "white", "blue", ... or "B:G:R" with linear reflectances in [0, 1].
ReflectanceBGR parse_color(const std::string& name) {
  static const std::map<std::string, ReflectanceBGR> named = {
      {"white", {0.80, 0.82, 0.83}}, {"manila", {0.42, 0.62, 0.72}}, {"brown", {0.18, 0.32, 0.45}},
      {"blue", {0.62, 0.38, 0.18}},  {"yellow", {0.15, 0.70, 0.78}}, {"pink", {0.62, 0.48, 0.80}},
      {"green", {0.30, 0.55, 0.25}}, {"red", {0.12, 0.12, 0.65}},    {"grey", {0.45, 0.45, 0.45}}};
  const auto it = named.find(name);
  if (it != named.end()) return it->second;
  ReflectanceBGR c;
  char sep1 = 0, sep2 = 0;
  std::istringstream in(name);
  if (in >> c[0] >> sep1 >> c[1] >> sep2 >> c[2] && sep1 == ':' && sep2 == ':' && in.peek() == EOF &&
      (c.array() >= 0).all() && (c.array() <= 1).all())
    return c;
  throw Failure{"--colors: '" + name +
                "' is neither a colour name (white, manila, brown, blue, yellow, pink, green, "
                "red, grey) nor B:G:R reflectances in [0, 1]"};
}

/// The camera h metres above the belt centre line, tilted by `tilt` about y_W (toward +x_W),
/// its optical axis still meeting the belt at the line centre (0.80, 0, 0).
Posed camera_pose(double height, double tilt) {
  Posed T = CameraFile::default_world_T_camera();
  const Eigen::Matrix3d Ry = Eigen::AngleAxisd(-tilt, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T.linear() = Ry * T.linear();
  T.translation() = Eigen::Vector3d(0.80 - height * std::tan(tilt), 0.0, height);
  return T;
}

/// Most frames one render writes (--frames, or --duration × --fps).
constexpr long long kMaxFrames = 100000;

void write_png(const stackpick_tools::OutputDir& out, const std::string& rel, const cv::Mat& image) {
  std::vector<uchar> buf;
  bool ok = false;
  try {
    ok = cv::imencode(".png", image, buf);
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok) throw Failure{out.shown(rel) + ": cannot encode the image"};
  out.write(rel, buf.data(), buf.size());
}

json frame_json(const RgbdFrame& f, const std::string& color, const std::string& depth) {
  json j = json::parse(truth_to_json(f.truth));
  j.erase("belt_velocity");
  j["color"] = color;
  j["depth"] = depth;
  j["exposure"] = {{"exposure_time_s", f.exposure.exposure_time_s},
                   {"gain", f.exposure.gain},
                   {"mean_signal", f.exposure.mean_signal}};
  return j;
}

/// Reads back what was written (the smoke test's check): CSV header and rows, image types
/// and sizes, and the camera file.
void check_output(const fs::path& out, bool sequence, const RgbdRenderer& r, int frames) {
  const CameraFile cam = load_camera_file((out / "camera.yaml").string());
  if (cam.intrinsics.width != r.color_camera().width())
    throw Failure{"camera.yaml: image_width does not match"};
  std::vector<std::pair<std::string, std::string>> files;
  if (sequence) {
    std::ifstream csv(out / "frames.csv");
    std::string line;
    if (!std::getline(csv, line) || line != "timestamp,color,depth") throw Failure{"frames.csv: bad header"};
    while (std::getline(csv, line)) {
      const auto a = line.find(','), b = line.rfind(',');
      if (a == std::string::npos || a == b) throw Failure{"frames.csv: bad row '" + line + "'"};
      files.emplace_back(line.substr(a + 1, b - a - 1), line.substr(b + 1));
    }
    if (static_cast<int>(files.size()) != frames) throw Failure{"frames.csv: wrong number of rows"};
  } else {
    files.emplace_back("color.png", "depth.png");
  }
  for (const auto& [c, d] : files) {
    const cv::Mat color = cv::imread((out / c).string(), cv::IMREAD_UNCHANGED);
    const cv::Mat depth = cv::imread((out / d).string(), cv::IMREAD_UNCHANGED);
    if (color.type() != CV_8UC3 || color.cols != r.color_camera().width())
      throw Failure{c + ": not the BGR8 colour image"};
    if (depth.type() != CV_16UC1 || depth.cols != r.depth_camera().width())
      throw Failure{d + ": not the 16-bit depth image"};
  }
  std::ifstream tj(out / "truth.json");
  const json truth = json::parse(tj);
  if (static_cast<int>(truth.at("frames").size()) != frames)
    throw Failure{"truth.json: wrong number of frames"};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "stackpick-render: simulated RGB-D frames of the envelope-picking cell with exact ground truth"};
  std::string out_dir;
  int frames = 0;
  double duration = 0, fps = 30, start = 0;
  double speed = BeltParams{}.speed, lux = LightingParams{}.illuminance_lux;
  std::string exposure = "auto";
  double exposure_time = ColorSensorParams{}.exposure_time_s, gain = ColorSensorParams{}.gain;
  double height = 1.0, tilt = 0.0;
  std::vector<std::string> colors;
  std::vector<double> distortion;
  int stacks = EnvelopeLineParams{}.stacks, samples = ColorSensorParams{}.edge_samples_per_axis;
  double blur = ColorSensorParams{}.optical_blur_px;
  double variation = EnvelopeLineParams{}.envelope_variation;
  std::uint64_t seed = 1;
  bool glare = false, clutter = false, separate_depth = false, no_noise = false, no_rails = false,
       check = false;
  std::string format = "yaml";

  using stackpick_tools::finite_range;
  bool force = false;
  app.add_option("--out,-o", out_dir, "output folder (created; replaced as a whole when the render succeeds)")
      ->required();
  app.add_flag("--force", force,
               "replace --out even when it is a non-empty folder not written by a stackpick tool");
  app.add_option("--frames,-n", frames, "number of frames (default: 1, or duration × fps; at most 100000)")
      ->check(CLI::Range(1, 100000));
  app.add_option("--duration", duration, "sequence length, s (duration × fps at most 100000 frames)")
      ->check(finite_range(0.0, 3600.0));
  app.add_option("--fps", fps, "frame rate, Hz")->check(finite_range(0.1, 1000.0))->capture_default_str();
  app.add_option("--start", start, "time of the first frame, s")
      ->check(finite_range(-1e6, 1e6))
      ->capture_default_str();
  app.add_option("--speed", speed, "belt speed along +y_W, m/s")
      ->check(finite_range(-1.0, 1.0))
      ->capture_default_str();
  app.add_option("--seed", seed, "noise seed, 0 to 4294967295")
      ->check(CLI::Range(std::uint64_t(0), std::uint64_t(4294967295ULL)))
      ->capture_default_str();
  app.add_option("--illuminance", lux, "illuminance on the belt, lux (thesis: 42-418)")
      ->check(finite_range(1.0, 100000.0))
      ->capture_default_str();
  app.add_option("--exposure", exposure, "exposure mode")
      ->check(CLI::IsMember({"auto", "fixed"}))
      ->capture_default_str();
  app.add_option("--exposure-time", exposure_time, "fixed exposure time, s")
      ->check(finite_range(1e-5, 1.0))
      ->capture_default_str();
  app.add_option("--gain", gain, "fixed analog gain")->check(finite_range(1.0, 64.0))->capture_default_str();
  app.add_option("--camera-height", height, "camera height above the belt, m")
      ->check(finite_range(0.3, 5.0))
      ->capture_default_str();
  app.add_option("--camera-tilt", tilt,
                 "tilt about y_W, rad (camera moved toward -x_W, still aimed at the line)")
      ->check(finite_range(-1.2, 1.2))
      ->capture_default_str();
  app.add_option("--colors", colors, "stack colours, cycled: names or B:G:R (e.g. white,manila,blue)")
      ->delimiter(',');
  app.add_option("--distortion", distortion, "plumb_bob k1,k2,p1,p2,k3 of the colour lens")
      ->delimiter(',')
      ->expected(5)
      ->check(finite_range(-100.0, 100.0));
  app.add_option("--stacks", stacks, "complete stacks in the line")
      ->check(CLI::Range(0, 100))
      ->capture_default_str();
  app.add_option("--variation", variation, "per-envelope brightness variation (relative std)")
      ->check(finite_range(0.0, 0.4))
      ->capture_default_str();
  app.add_option("--samples", samples, "supersampling grid per axis at edges")
      ->check(CLI::Range(1, 16))
      ->capture_default_str();
  app.add_option("--blur", blur, "lens blur (Gaussian sigma), px; real lenses ~0.5")
      ->check(finite_range(0.0, 10.0))
      ->capture_default_str();
  app.add_flag("--glare", glare, "add a specular glare patch on the belt");
  app.add_flag("--clutter", clutter, "add a cardboard box riding on the belt");
  app.add_flag("--no-rails", no_rails, "no holder rails");
  app.add_flag("--separate-depth", separate_depth, "unaligned depth from a separate 848x480 depth camera");
  app.add_flag("--no-noise", no_noise, "noiseless colour and depth (exact images)");
  app.add_option("--camera-format", format, "camera file format")
      ->check(CLI::IsMember({"yaml", "json"}))
      ->capture_default_str();
  app.add_flag("--check", check, "read the written files back and check them (exit 1 on mismatch)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "stackpick-render: %s\n", e.what());
    return 2;
  }

  try {
    if (frames == 0) {
      const double n = duration > 0 ? std::round(duration * fps) : 1.0;
      if (!(n <= double(kMaxFrames)))
        throw Failure{"--duration, --fps: " + std::to_string(duration) + " s at " + std::to_string(fps) +
                      " Hz is more than " + std::to_string(kMaxFrames) + " frames"};
      frames = std::max(1, static_cast<int>(n));
    }
    const bool sequence = frames > 1 || duration > 0;
    if (!std::isfinite(start + (frames - 1) / fps))
      throw Failure{"--start, --fps: the last frame's time is not finite"};

    CellScene scene;
    scene.belt.speed = speed;
    scene.lighting.illuminance_lux = lux;
    scene.line.stacks = stacks;
    scene.line.envelope_variation = variation;
    scene.rails.enabled = !no_rails;
    scene.glare.enabled = glare;
    if (clutter) scene.clutter.push_back(ClutterBox{});
    for (const auto& c : colors) scene.line.stack_colors.push_back(parse_color(c));

    CameraIntrinsicsd k;
    if (!distortion.empty()) {
      k.model = DistortionModel::PlumbBob;
      for (std::size_t i = 0; i < 5; ++i) k.coeffs[i] = distortion[i];
    }
    ColorSensorParams color;
    color.exposure = exposure == "fixed" ? ExposureMode::Fixed : ExposureMode::Auto;
    color.exposure_time_s = exposure_time;
    color.gain = gain;
    color.noise = !no_noise;
    color.edge_samples_per_axis = samples;
    color.optical_blur_px = blur;
    DepthSensorParams depth;
    depth.noise = !no_noise;
    std::optional<DepthCameraSetup> depth_cam;
    if (separate_depth) depth_cam = DepthCameraSetup{};
    // Everything that can be refused is checked before the output folder is touched.
    const RgbdRenderer renderer(k, camera_pose(height, tilt), color, depth, depth_cam);
    const std::string camera_text =
        format_camera_file(renderer.camera_file(), format == "json", "camera." + format);
    const std::string camera_yaml =
        format == "yaml" ? camera_text : format_camera_file(renderer.camera_file(), false, "camera.yaml");

    stackpick_tools::OutputDir out(out_dir, "stackpick-render", force);
    if (sequence) {
      out.make_dir("color");
      out.make_dir("depth");
    }
    out.write("camera." + format, camera_text);
    if (format != "yaml") out.write("camera.yaml", camera_yaml);

    json truth;
    truth["frames"] = json::array();
    std::string csv = sequence ? "timestamp,color,depth\n" : "";
    RgbdFrame f;
    const int every = std::max(1, std::min(frames / 20, 10));
    for (int i = 0; i < frames; ++i) {
      const double t = start + i / fps;
      renderer.render(scene, t, seed + static_cast<std::uint64_t>(i), f);
      char name[32];
      std::snprintf(name, sizeof name, "%06d.png", i);
      const std::string c = sequence ? std::string("color/") + name : "color.png";
      const std::string d = sequence ? std::string("depth/") + name : "depth.png";
      write_png(out, c, f.color);
      write_png(out, d, f.depth);
      if (sequence) {
        char row[96];
        std::snprintf(row, sizeof row, "%.6f,", t);
        csv += row + c + ',' + d + '\n';
      }
      truth["frames"].push_back(frame_json(f, c, d));
      if (frames > 1 && (i + 1 == frames || (i + 1) % every == 0))
        std::fprintf(stderr, "\rstackpick-render: frame %d/%d (t = %.3f s, %zu notches)", i + 1, frames, t,
                     f.truth.notches.size());
    }
    if (frames > 1) std::fprintf(stderr, "\n");
    if (sequence) out.write("frames.csv", csv);
    truth["conveyor_velocity"] = {{"world", {0.0, speed, 0.0}}, {"speed", std::abs(speed)}, {"std", 0.0}};
    truth["scene"] = {
        {"stacks", stacks},
        {"envelopes_per_stack", scene.line.envelopes_per_stack},
        {"envelope_size",
         {scene.line.envelope_width, scene.line.envelope_thickness, scene.line.envelope_height}},
        {"l_notch", scene.line.l_notch},
        {"illuminance_lux", lux},
        {"exposure", exposure},
        {"seed", seed},
        {"glare", glare},
        {"clutter", clutter}};
    out.write("truth.json", truth.dump(1) + "\n");
    out.commit();
    std::printf("stackpick-render: wrote %d frame%s to %s (%s, camera.%s, truth.json)\n", frames,
                frames > 1 ? "s" : "", out_dir.c_str(), sequence ? "frames.csv" : "color.png, depth.png",
                format.c_str());
    if (check) {
      try {
        check_output(fs::path(out_dir), sequence, renderer, frames);
      } catch (const Failure& e) {
        std::fprintf(stderr, "stackpick-render: check failed: %s\n", e.message.c_str());
        return 1;
      }
      std::printf("stackpick-render: read back and checked\n");
    }
  } catch (const stackpick_tools::OutputError& e) {
    std::fprintf(stderr, "stackpick-render: %s\n", e.what());
    return 2;
  } catch (const Failure& e) {
    std::fprintf(stderr, "stackpick-render: %s\n", e.message.c_str());
    return 2;
  } catch (const InvalidArgument& e) {
    std::fprintf(stderr, "stackpick-render: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stackpick-render: %s\n", e.what());
    return 2;
  }
  return 0;
}
