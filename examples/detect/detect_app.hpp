// stackpick-detect as a function: argument parsing and the run (main.cpp is a thin
// wrapper, tests/fuzz calls run_detect() and parse_sequence() directly).
//
//   stackpick-detect --camera camera.yaml --color color.png --depth depth.png [--overlay out.png]
//   stackpick-detect --camera camera.yaml --sequence frames.csv
//       [--params detect.yaml] [--pipeline depth|edges] [--json out.json]
//
// Prints one JSON document (docs/cell-model.md "The detection command") to --json or
// the output stream. Bad input: one line on the error stream naming the file and the
// field, exit code 2, nothing on the output stream.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <istream>
#include <memory>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <stackpick/io/config_reader.hpp>
#include <stackpick/vision/camera_file.hpp>
#include <stackpick/tracking/conveyor_estimator.hpp>
#include <stackpick/vision/hardware_notch_detector.hpp>
#include <stackpick/vision/edges_notch_detector.hpp>

#include "../support/atomic_output.hpp"
#include "detect_params.hpp"

namespace detect_app {

/// Bad input: "<file>: <field>: <reason>" on one line, exit code 2.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// One row of a frames.csv: the timestamp (s) and the two image paths.
struct FrameFiles {
  double timestamp = 0;
  std::string color, depth;
};

/// How run_detect() may touch the file system. write_files = false (the fuzzer): the
/// overlay is drawn and encoded in memory and the --json document is built but not
/// written, so arbitrary arguments cannot create files.
struct RunOptions {
  bool write_files = true;
  /// Silence libpng's own warnings on the error stream while images are decoded (our
  /// error stream is one line). The fuzzer turns it off to keep sanitizer reports.
  bool quiet_decoders = true;
  /// Show progress on the error stream for sequences (main: when it is a terminal;
  /// --progress forces it).
  bool progress = false;
};

/// Most rows of a frames.csv (the same cap as stackpick-render's --frames).
inline constexpr std::size_t kMaxSequenceFrames = 100000;

namespace detail {

inline std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

inline std::string dir_of(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

inline nlohmann::json vec(const Eigen::Vector2d& v) { return nlohmann::json::array({v.x(), v.y()}); }
inline nlohmann::json vec(const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

inline nlohmann::json frame_json(double t, const stackpick::NotchDetectiond& d) {
  nlohmann::json f;
  f["timestamp"] = t;
  f["status"] = to_string(d.status);
  const auto& b = d.envelope_box.pixel_bbox;
  f["envelope_box"] = {{"pixel_bbox", {b[0], b[1], b[2], b[3]}}};
  nlohmann::json notches = nlohmann::json::array(), stacks = nlohmann::json::array();
  for (const auto& n : d.notches)
    notches.push_back({{"pixel", vec(n.pixel)}, {"camera", vec(n.camera)}, {"world", vec(n.world)}});
  for (const auto& s : d.stacks) {
    nlohmann::json j = {{"thickness", s.thickness}, {"length", s.length}, {"height", s.height}};
    if (s.truncated) j["truncated"] = true;
    stacks.push_back(j);
  }
  f["notches"] = notches;
  f["stacks"] = stacks;
  return f;
}

/// Thesis Figs. 4.8, 4.13 and 4.14: stack boxes (green), scan rows (red), notches (yellow circles).
inline void draw_overlay(const cv::Mat& color, const stackpick::NotchDetectiond& d, const std::string& path,
                         const RunOptions& opt) {
  cv::Mat img = color.clone();
  const auto& b = d.envelope_box.pixel_bbox;
  if (b[2] > 0) cv::rectangle(img, cv::Rect(b[0], b[1], b[2], b[3]), cv::Scalar(255, 128, 0), 1);
  for (const auto& s : d.scan_segments) cv::line(img, {s[0], s[1]}, {s[2], s[3]}, cv::Scalar(0, 0, 255), 1);
  for (const auto& r : d.stack_pixel_boxes)
    cv::rectangle(img, cv::Rect(r[0], r[1], r[2], r[3]), cv::Scalar(0, 255, 0), 2);
  for (const auto& n : d.notches)
    cv::circle(img, cv::Point(int(std::lround(n.pixel.x())), int(std::lround(n.pixel.y()))), 8,
               cv::Scalar(0, 255, 255), 2);
  // Encoded in memory (the encoder chosen by extension, as imwrite does), then written
  // completely or not at all.
  const auto dot = path.find_last_of('.');
  const auto slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash))
    throw InputError(path + ": overlay: needs an image extension (.png, .jpg)");
  std::vector<uchar> buf;
  bool encoded = false;
  try {
    encoded = cv::imencode(path.substr(dot), img, buf);
  } catch (const cv::Exception&) {
    encoded = false;
  }
  if (!encoded) throw InputError(path + ": overlay: no image encoder for '" + path.substr(dot) + "'");
  if (opt.write_files) {
    try {
      stackpick_tools::write_file_atomically(path, std::string(buf.begin(), buf.end()));
    } catch (const stackpick_tools::OutputError& e) {
      throw InputError(std::string(e.what()));
    }
  }
}

/// Every result reported as found must be physical: finite positions, positive finite
/// stack dimensions. A camera file whose numbers pass their ranges but disagree with the
/// scene (a wrong principal point, a wrong pose) can still produce nonsense; it is
/// reported as such instead of printed as a detection.
inline void check_physical(const stackpick::NotchDetectiond& d, const std::string& color,
                           const std::string& cam_path) {
  auto bad = [&](const std::string& what) {
    throw InputError(color + ": result: " + what + " is not physical (check " + cam_path +
                     ": camera_matrix, world_T_camera, depth_scale)");
  };
  for (const auto& n : d.notches)
    if (!n.world.allFinite() || !n.camera.allFinite() || !n.pixel.allFinite()) bad("a notch position");
  for (const auto& s : d.stacks) {
    if (!(std::isfinite(s.thickness) && s.thickness > 0 && s.thickness < 1.0))
      bad("a stack thickness of " + stackpick::detail::number_text(double(s.thickness)) + " m");
    if (!(std::isfinite(s.length) && s.length >= 0 && s.length < 10.0)) bad("a stack length");
    if (!(std::isfinite(s.height) && s.height >= 0 && s.height < 10.0)) bad("a stack height");
  }
}

inline std::string numbered(const std::string& path, std::size_t i) {
  const auto dot = path.find_last_of('.');
  char buf[32];
  std::snprintf(buf, sizeof buf, "_%04u", unsigned(i % 100000));
  if (dot == std::string::npos || dot < path.find_last_of('/') + 1) return path + buf;
  return path.substr(0, dot) + buf + path.substr(dot);
}

/// Points the error stream's file descriptor at /dev/null while it lives (libpng prints
/// warnings such as "libpng warning: iCCP: ..." itself).
class QuietStderr {
 public:
  explicit QuietStderr(bool on) {
    if (!on) return;
    std::fflush(stderr);
    saved_ = ::dup(2);
    const int null = ::open("/dev/null", O_WRONLY);
    if (null >= 0) {
      ::dup2(null, 2);
      ::close(null);
    }
  }
  ~QuietStderr() {
    if (saved_ < 0) return;
    std::fflush(stderr);
    ::dup2(saved_, 2);
    ::close(saved_);
  }
  QuietStderr(const QuietStderr&) = delete;
  QuietStderr& operator=(const QuietStderr&) = delete;

 private:
  int saved_ = -1;
};

/// The size a PNG's IHDR declares, read before decoding (a header claiming 100000² would
/// otherwise be decoded, or refused by OpenCV without the file's name). False for a file
/// that is not a PNG.
inline bool png_declared_size(const std::string& path, long long& w, long long& h) {
  std::ifstream in(path, std::ios::binary);
  unsigned char b[24];
  if (!in.read(reinterpret_cast<char*>(b), 24)) return false;
  static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (std::memcmp(b, sig, 8) != 0 || std::memcmp(b + 12, "IHDR", 4) != 0) return false;
  auto be32 = [&](int at) {
    return (static_cast<long long>(b[at]) << 24) | (static_cast<long long>(b[at + 1]) << 16) |
           (static_cast<long long>(b[at + 2]) << 8) | static_cast<long long>(b[at + 3]);
  };
  w = be32(16);
  h = be32(20);
  return true;
}

inline void load_images(const FrameFiles& f, const stackpick::CameraFile& cam, const std::string& cam_path,
                        cv::Mat& color, cv::Mat& depth, const RunOptions& opt) {
  if (!std::ifstream(f.color)) throw InputError(f.color + ": image: cannot be opened");
  if (!std::ifstream(f.depth)) throw InputError(f.depth + ": image: cannot be opened");
  const int W = cam.intrinsics.width, H = cam.intrinsics.height;
  for (const std::string* file : {&f.color, &f.depth}) {
    long long w = 0, h = 0;
    if (png_declared_size(*file, w, h) && (w != W || h != H))
      throw InputError(*file + ": size: " + std::to_string(w) + "x" + std::to_string(h) + " differs from " +
                       cam_path + " image_width x image_height (" + std::to_string(W) + "x" +
                       std::to_string(H) + ")");
  }
  const auto read = [&](const std::string& file) {
    QuietStderr quiet(opt.quiet_decoders);
    try {
      return cv::imread(file, cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception& e) {
      throw InputError(file + ": image: cannot be decoded (" + e.err + ")");
    }
  };
  color = read(f.color);
  if (color.empty()) throw InputError(f.color + ": image: cannot be read");
  if (color.type() != CV_8UC3) throw InputError(f.color + ": image: must be 8-bit 3-channel BGR");
  depth = read(f.depth);
  if (depth.empty()) throw InputError(f.depth + ": image: cannot be read");
  if (depth.type() != CV_16UC1) throw InputError(f.depth + ": image: must be 16-bit single-channel");
  if (depth.size() != color.size())
    throw InputError(f.depth + ": size: " + std::to_string(depth.cols) + "x" + std::to_string(depth.rows) +
                     " differs from the colour image's " + std::to_string(color.cols) + "x" +
                     std::to_string(color.rows));
  if (color.cols != cam.intrinsics.width || color.rows != cam.intrinsics.height)
    throw InputError(f.color + ": size: differs from " + cam_path + " image_width/image_height");
  if (cv::countNonZero(depth) == 0) throw InputError(f.depth + ": image: has no valid (non-zero) depth");
}

}  // namespace detail

/**
 * Parses a frames.csv (header `timestamp,color,depth`, then one row per frame with a
 * strictly increasing finite timestamp, at most kMaxSequenceFrames rows; blank lines
 * and CRLF endings are accepted).
 * Relative image paths are taken relative to @p base (the CSV's folder, with its '/').
 * @param name the file name used in messages
 * @throws InputError "<name>: header: ...", "<name>: line N: ...", "<name>: rows: no frames"
 */
inline std::vector<FrameFiles> parse_sequence(std::istream& in, const std::string& name,
                                              const std::string& base) {
  std::string line;
  if (!std::getline(in, line)) throw InputError(name + ": header: the file is empty");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line != "timestamp,color,depth") throw InputError(name + ": header: must be 'timestamp,color,depth'");
  std::vector<FrameFiles> frames;
  int n = 1;
  double last = -INFINITY;
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::string t, c, d, extra;
    if (!std::getline(ss, t, ',') || !std::getline(ss, c, ',') || !std::getline(ss, d, ',') ||
        std::getline(ss, extra, ','))
      throw InputError(name + ": line " + std::to_string(n) + ": needs exactly 3 fields");
    if (frames.size() == kMaxSequenceFrames)
      throw InputError(name + ": line " + std::to_string(n) + ": more than " +
                       std::to_string(kMaxSequenceFrames) + " frames (split the sequence)");
    FrameFiles f;
    // Underflow is a number (1e-320 s is 0 s to any clock); overflow reads as infinity.
    if (stackpick::io::parse_real(t, f.timestamp) != stackpick::io::NumberStatus::Ok)
      throw InputError(name + ": line " + std::to_string(n) + ": timestamp: not a number");
    if (!std::isfinite(f.timestamp))
      throw InputError(name + ": line " + std::to_string(n) + ": timestamp: not finite");
    if (!(f.timestamp > last))
      throw InputError(name + ": line " + std::to_string(n) + ": timestamp: must increase");
    last = f.timestamp;
    f.color = (!c.empty() && c[0] == '/') ? c : base + c;
    f.depth = (!d.empty() && d[0] == '/') ? d : base + d;
    frames.push_back(f);
  }
  if (frames.empty()) throw InputError(name + ": rows: no frames");
  return frames;
}

/// Reads a frames.csv file (see parse_sequence()). @throws InputError
inline std::vector<FrameFiles> read_sequence(const std::string& csv) {
  std::ifstream in(csv);
  if (!in) throw InputError(csv + ": cannot open the file");
  return parse_sequence(in, csv, detail::dir_of(csv));
}

/**
 * The whole command: parses @p argv (argv[0] is the program name), runs the detection
 * and prints the JSON document to @p out (or --json).
 * @return 0 on success, 2 for bad input (one line on @p err, nothing on @p out), and
 *         CLI11's code for --help (the help text on @p out).
 */
inline int run_detect(int argc, const char* const* argv, std::ostream& out, std::ostream& err,
                      const RunOptions& opt = {}) {
  using namespace stackpick;
  using detail::one_line;
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);  // our stderr is one line
  CLI::App app{
      "stackpick-detect: find the envelope notches and stack dimensions in aligned RGB-D frames\n"
      "(thesis chapter 4) and print them as JSON (docs/cell-model.md). Exit code 2 for bad input."};
  std::string camera_path, color_path, depth_path, sequence_path, overlay_path, params_path, json_path;
  std::string pipeline = "depth";
  app.add_option("--camera", camera_path, "camera file (YAML/JSON: intrinsics, depth_scale, world_T_camera)")
      ->required();
  auto* color_opt = app.add_option("--color", color_path, "8-bit BGR colour image (single frame)");
  auto* depth_opt = app.add_option("--depth", depth_path, "16-bit depth image aligned to the colour image");
  auto* seq_opt = app.add_option("--sequence", sequence_path, "frames.csv with header timestamp,color,depth");
  app.add_option("--overlay", overlay_path,
                 "write the colour image with notches (circles), stack boxes and scan rows; sequences: one "
                 "file per frame");
  app.add_option("--params", params_path,
                 "detector parameters (YAML/JSON, every key with a range; see docs/detection.md)");
  app.add_option("--pipeline", pipeline,
                 "depth: hardware pipeline, thesis 4.2 (default); edges: Canny/Hough, thesis 4.1")
      ->check(CLI::IsMember({"depth", "edges"}));
  app.add_option("--json", json_path,
                 "write the JSON here instead of stdout (written completely or not at all)");
  bool progress_flag = false;
  app.add_flag("--progress", progress_flag,
               "show progress over a sequence on stderr (default: when stderr is a terminal)");
  color_opt->needs(depth_opt);
  depth_opt->needs(color_opt);
  seq_opt->excludes(color_opt)->excludes(depth_opt);
  try {
    app.parse(argc, argv);
    if (sequence_path.empty() && color_path.empty())
      throw CLI::ValidationError("input", "give --color and --depth, or --sequence");
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e, out, err);
  } catch (const CLI::ParseError& e) {
    err << "stackpick-detect: " << one_line(e.what()) << "\n";
    return 2;
  }

  try {
    CameraFile cam;
    try {
      cam = load_camera_file(camera_path);
    } catch (const InvalidArgument& e) {
      // load_camera_file names "<file>: <field>" already.
      throw InputError(e.what());
    }
    if (cam.depth_intrinsics)
      throw InputError(camera_path +
                       ": depth_camera_matrix: a separate depth stream; register depth to colour first");
    ExampleDetectParams params;
    if (!params_path.empty()) params = load_detect_params(params_path);

    std::vector<FrameFiles> frames;
    if (!sequence_path.empty()) {
      frames = read_sequence(sequence_path);
    } else {
      frames.push_back({0.0, color_path, depth_path});
    }
    const bool show_progress = (opt.progress || progress_flag) && frames.size() > 1;

    // The first frame is read (and its size checked against the camera file) before the
    // detector is built: the detector's tables are as large as the camera's image.
    cv::Mat color, depth;
    detail::load_images(frames[0], cam, camera_path, color, depth, opt);

    const CameraModeld model(cam.intrinsics);
    std::unique_ptr<HardwareNotchDetectord> hw;
    std::unique_ptr<EdgeNotchDetectord> edges;
    try {
      if (pipeline == "edges")
        edges = std::make_unique<EdgeNotchDetectord>(model, cam.world_T_camera, cam.depth_scale, params.edges,
                                                     params.cell);
      else
        hw = std::make_unique<HardwareNotchDetectord>(model, cam.world_T_camera, cam.depth_scale, params.hw,
                                                      params.cell);
    } catch (const InvalidArgument& e) {
      const std::string& a = e.argument();
      const bool from_params = a.rfind("params.", 0) == 0 || a.rfind("cell.", 0) == 0 || a == "roi";
      if (from_params && !params_path.empty()) throw InputError(params_path + ": " + e.what());
      if (a == "roi")  // the default ROI (the whole image) against a camera image too small for it
        throw InputError(camera_path + ": image_width/image_height: the detector's " + std::string(e.what()));
      throw InputError(camera_path + ": " + e.what());
    }

    ConveyorEstimatord estimator;
    std::vector<NotchMeasurementd> meas;
    nlohmann::json doc;
    doc["frames"] = nlohmann::json::array();
    NotchDetectiond det;
    for (std::size_t i = 0; i < frames.size(); ++i) {
      if (i > 0) detail::load_images(frames[i], cam, camera_path, color, depth, opt);
      try {
        if (hw)
          hw->detect(color, depth, det);
        else
          edges->detect(color, depth, det);
      } catch (const cv::Exception& e) {
        throw InputError(frames[i].color + ": " + pipeline + " pipeline: OpenCV refused the frame (" +
                         (params_path.empty() ? std::string("default parameters") : params_path) +
                         "): " + e.err);
      }
      detail::check_physical(det, frames[i].color, camera_path);
      doc["frames"].push_back(detail::frame_json(frames[i].timestamp, det));
      if (!overlay_path.empty())
        detail::draw_overlay(color, det, frames.size() > 1 ? detail::numbered(overlay_path, i) : overlay_path,
                             opt);
      meas.clear();
      for (const auto& n : det.notches) {
        NotchMeasurementd m;
        m.world = n.world;
        meas.push_back(m);
      }
      NotchFramed nf;
      nf.timestamp = frames[i].timestamp;
      nf.measurements = meas.empty() ? nullptr : meas.data();
      nf.count = meas.size();
      estimator.update(nf);
      if (show_progress && ((i + 1) % 50 == 0 || i + 1 == frames.size()))
        err << "\rstackpick-detect: frame " << (i + 1) << "/" << frames.size()
            << (i + 1 == frames.size() ? "\n" : "") << std::flush;
    }
    if (frames.size() > 1 && estimator.estimate()) {
      const auto& v = estimator.estimate()->velocity;
      nlohmann::json cv_json;
      cv_json["world"] = detail::vec(Eigen::Vector3d(v.velocity));
      cv_json["speed"] = double(v.speed);
      cv_json["std"] = double(v.speed_std);
      doc["conveyor_velocity"] = cv_json;
    }
    const std::string text = doc.dump(2) + "\n";
    if (json_path.empty()) {
      out << text;
    } else if (opt.write_files) {
      try {
        stackpick_tools::write_file_atomically(json_path, text);
      } catch (const stackpick_tools::OutputError& e) {
        throw InputError(std::string(e.what()));
      }
    }
    return 0;
  } catch (const InputError& e) {
    err << "stackpick-detect: " << one_line(e.what()) << "\n";
    return 2;
  } catch (const InvalidArgument& e) {
    err << "stackpick-detect: " << one_line(e.what()) << "\n";
    return 2;
  } catch (const cv::Exception& e) {
    err << "stackpick-detect: OpenCV: " << one_line(e.what()) << "\n";
    return 2;
  } catch (const std::bad_alloc&) {
    err << "stackpick-detect: out of memory\n";
    return 2;
  }
}

}  // namespace detect_app
