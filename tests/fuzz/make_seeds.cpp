// make_seeds DIR: writes the generated part of the seed corpus (the raw detection
// inputs of fuzz_detect.cpp's layout) into DIR/detect_hw and DIR/detect_edges and
// prints each seed's detection status, so a seed that no longer reaches the notch
// scan is noticed. The text seeds (camera, params, CSV, arguments) are plain files.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <stackpick/vision/hardware_notch_detector.hpp>
#include <stackpick/vision/edges_notch_detector.hpp>

#include "detect_fixture.hpp"

namespace {

std::vector<std::uint8_t> encode(const cv::Mat& color, const cv::Mat& depth, int focal_code) {
  std::vector<std::uint8_t> b = {
      std::uint8_t(color.cols - 16), std::uint8_t(color.rows - 16), 0, std::uint8_t(focal_code), 0, 0, 0, 0};
  for (int r = 0; r < color.rows; ++r)
    for (int i = 0; i < 3 * color.cols; ++i) b.push_back(color.ptr<std::uint8_t>(r)[i]);
  for (int r = 0; r < depth.rows; ++r)
    for (int i = 0; i < depth.cols; ++i) {
      const std::uint16_t z = depth.ptr<std::uint16_t>(r)[i];
      b.push_back(std::uint8_t(z & 0xff));
      b.push_back(std::uint8_t(z >> 8));
    }
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_seeds DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  int fails = 0;
  for (const char* sub : {"detect_hw", "detect_edges"}) std::filesystem::create_directories(dir + "/" + sub);
  struct Size {
    int w, h;
  };
  for (const Size s : {Size{96, 64}, Size{80, 64}}) {
    const auto cam = stackpick_fuzz::fixture_camera(s.w, s.h);
    const stackpick::CameraModeld model(cam.intrinsics);
    stackpick::HardwareNotchDetectord hw(model, cam.world_T_camera, cam.depth_scale);
    stackpick::EdgeNotchDetectord edges(model, cam.world_T_camera, cam.depth_scale);
    for (int shift : {0, 3}) {
      cv::Mat c, z;
      stackpick_fuzz::fixture_frame(shift, c, z, s.w, s.h);
      const auto bytes = encode(c, z, 22);  // focal 0.5 + 0.25 * 22 = 6 widths
      stackpick::NotchDetectiond d;
      hw.detect(c, z, d);
      std::printf("%dx%d shift %d: hardware %s (%zu notches)", s.w, s.h, shift, to_string(d.status),
                  d.notches.size());
      edges.detect(c, z, d);
      std::printf(", edges %s (%zu notches)\n", to_string(d.status), d.notches.size());
      const std::string name =
          "frame_" + std::to_string(s.w) + "x" + std::to_string(s.h) + "_" + std::to_string(shift);
      for (const char* sub : {"detect_hw", "detect_edges"}) {
        std::ofstream out(dir + "/" + sub + "/" + name, std::ios::binary);
        out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
        fails += !out;
      }
    }
  }
  return fails ? 1 : 0;
}
