// libFuzzer target: stackpick-detect's argument handling and run
// (detect_app::run_detect) on arbitrary argument lists. The input is split at '\n'
// into at most 24 arguments; the run happens in a private scratch folder holding small
// fixture files (a 96x64 camera, images, a sequence, good and bad parameter and camera
// files, all named like examples/detect's fixtures), arguments with '/' or ".." are
// refused so only those files are read, and nothing is written (RunOptions::write_files
// = false). Property: the documented contract of the command — exit 0 with one JSON
// document (or the help text, or nothing with --json), or exit 2 with exactly one line
// on the error stream and nothing on the output stream; no other exception escapes.
#include <cstdint>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>

#include <unistd.h>

#include "detect_app.hpp"
#include "detect_fixture.hpp"
#include "fuzz_support.hpp"

namespace {

void write_fixtures(const stackpick_fuzz::Scratch& s) {
  namespace sf = stackpick_fuzz;
  stackpick::save_camera_file(s.path("camera.yaml"), sf::fixture_camera());
  stackpick::save_camera_file(s.path("camera.json"), sf::fixture_camera());
  stackpick::CameraFile with_depth = sf::fixture_camera();
  with_depth.depth_intrinsics = with_depth.intrinsics;
  with_depth.color_T_depth = stackpick::Posed::Identity();
  stackpick::save_camera_file(s.path("camera_depth.yaml"), with_depth);
  stackpick::save_camera_file(s.path("camera_big.yaml"), stackpick::CameraFile{});
  cv::Mat c, z, grey, d8;
  sf::fixture_frame(0, c, z);
  bool ok = cv::imwrite(s.path("color.png"), c) && cv::imwrite(s.path("depth.png"), z);
  cv::cvtColor(c, grey, cv::COLOR_BGR2GRAY);
  z.convertTo(d8, CV_8UC1, 0.25);
  ok = ok && cv::imwrite(s.path("grey.png"), grey) && cv::imwrite(s.path("depth8.png"), d8) &&
       cv::imwrite(s.path("depth_small.png"), z(cv::Rect(0, 0, 32, 24)).clone()) &&
       cv::imwrite(s.path("depth_zero.png"), cv::Mat::zeros(z.size(), CV_16UC1));
  std::string csv = "timestamp,color,depth\n";
  for (int i = 0; i < 3; ++i) {
    sf::fixture_frame(i, c, z);
    const std::string cn = "seq_color_" + std::to_string(i) + ".png",
                      dn = "seq_depth_" + std::to_string(i) + ".png";
    ok = ok && cv::imwrite(s.path(cn), c) && cv::imwrite(s.path(dn), z);
    csv += std::to_string(0.1 * i) + "," + cn + "," + dn + "\n";
  }
  if (!ok) sf::fail("cannot write the fixture images");
  s.write("frames.csv", csv);
  s.write("bad_header.csv", "time,colour,depth\n0,color.png,depth.png\n");
  s.write("bad_row.csv", "timestamp,color,depth\nzero,color.png,depth.png\n");
  s.write("missing_image.csv", "timestamp,color,depth\n0,nothere.png,depth.png\n");
  s.write("camera_no_matrix.yaml", "%YAML:1.0\n---\nimage_width: 96\nimage_height: 64\ndepth_scale: 0.001\n");
  s.write("params.yaml",
          "%YAML:1.0\n---\nhardware:\n  side_clip_px: 4\n  gamma: 2.2\nedges:\n  max_pair_distance_px: 20\n");
  s.write("params_roi.yaml", "%YAML:1.0\n---\nroi: [0, 0, 40, 40]\n");
  s.write("params_unknown.yaml", "%YAML:1.0\n---\nhardware:\n  bilateral_size: 9\n");
  s.write("params_bad.yaml", "%YAML:1.0\n---\nhardware:\n  gaussian_ksize: 4\n");
}

bool one_line(const std::string& s) { return !s.empty() && s.back() == '\n' && s.find('\n') == s.size() - 1; }

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  cv::setNumThreads(1);
  auto& s = stackpick_fuzz::scratch();
  write_fixtures(s);
  if (chdir(s.dir().c_str()) != 0) stackpick_fuzz::fail("cannot enter the scratch folder");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 1024) return -1;
  std::vector<std::string> args{"stackpick-detect"};
  std::string cur;
  for (std::size_t i = 0; i <= size; ++i) {
    if (i == size || data[i] == '\n') {
      args.push_back(cur);
      cur.clear();
      if (args.size() > 25) return -1;
    } else {
      const char ch = static_cast<char>(data[i]);
      if (ch == '\0' || ch == '/') return -1;
      cur += ch;
    }
  }
  if (size == 0) args.pop_back();
  for (const auto& a : args)
    if (a.find("..") != std::string::npos) return -1;
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  std::ostringstream out, err;
  detect_app::RunOptions opt;
  opt.write_files = false;
  opt.quiet_decoders = false;  // keep the sanitizers' reports on stderr
  const int rc = detect_app::run_detect(int(argv.size()), argv.data(), out, err, opt);
  if (rc == 2) {
    STACKPICK_FUZZ_REQUIRE(out.str().empty());
    STACKPICK_FUZZ_REQUIRE(one_line(err.str()));
    STACKPICK_FUZZ_REQUIRE(err.str().rfind("stackpick-detect: ", 0) == 0);
    return 0;
  }
  STACKPICK_FUZZ_REQUIRE(rc == 0);
  STACKPICK_FUZZ_REQUIRE(err.str().empty() ||
                         err.str().rfind("\rstackpick-detect: frame", 0) == 0);  // --progress
  const std::string text = out.str();
  if (text.empty() || text.rfind("stackpick-detect: find", 0) == 0) return 0;  // --json, --help
  const auto doc = nlohmann::json::parse(text, nullptr, false);
  STACKPICK_FUZZ_REQUIRE(!doc.is_discarded());
  STACKPICK_FUZZ_REQUIRE(doc.contains("frames") && doc["frames"].is_array() && !doc["frames"].empty());
  return 0;
}
