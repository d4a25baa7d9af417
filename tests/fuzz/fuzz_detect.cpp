// libFuzzer target: one notch detection pipeline on arbitrary bytes taken as a colour
// and a depth image of an arbitrary size. Built twice: fuzz_detect_hw
// (HardwareNotchDetector, thesis 4.2) and fuzz_detect_edges (EdgeNotchDetector, thesis
// 4.1; STACKPICK_FUZZ_EDGES).
//
// Input layout (docs/reliability.md): byte 0 width, byte 1 height, byte 2 flags, byte 3
// focal length, bytes 4..7 ROI, then the BGR pixels row by row, then the 16-bit
// little-endian depth; a short input is read cyclically. Properties: the constructor
// and detect() throw only stackpick::InvalidArgument (configuration or image kind); a
// result is finite, ordered downstream first, one stack per notch, empty unless Ok.
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <tuple>

#include <opencv2/core/utils/logger.hpp>

#if defined(STACKPICK_FUZZ_EDGES)
#include <stackpick/vision/edges_notch_detector.hpp>
using Detector = stackpick::EdgeNotchDetectord;
using Params = stackpick::EdgeNotchParams;
#else
#include <stackpick/vision/hardware_notch_detector.hpp>
using Detector = stackpick::HardwareNotchDetectord;
using Params = stackpick::HardwareNotchParams;
#endif
#include <stackpick/vision/camera_file.hpp>

#include "fuzz_support.hpp"

namespace {

using Key = std::tuple<int, int, int, int, std::array<int, 4>>;

/// Detectors are cached per configuration: the constructor's buffers are per camera.
Detector* detector_for(const Key& key) {
  static std::map<Key, std::unique_ptr<Detector>> cache;
  static std::map<Key, bool> refused;
  if (auto it = cache.find(key); it != cache.end()) return it->second.get();
  if (refused.count(key)) return nullptr;
  if (cache.size() > 256) cache.clear();  // bounded memory
  const auto& [w, h, focal, scale, roi] = key;
  stackpick::CameraIntrinsicsd k;
  k.width = w;
  k.height = h;
  k.fx = k.fy = w * (0.5 + 0.25 * focal);
  k.cx = 0.5 * w;
  k.cy = 0.5 * h;
  if (scale & 4) {
    k.model = stackpick::DistortionModel::PlumbBob;
    k.coeffs = {-0.05, 0.06, 0.0005, -0.0005, -0.02};
  }
  static const double scales[4] = {0.001, 0.0001, 0.01, 1.0};
  Params p;
  p.roi = cv::Rect(roi[0], roi[1], roi[2], roi[3]);
  try {
    const stackpick::CameraModeld model(k);
    auto d = std::make_unique<Detector>(model, stackpick::CameraFile::default_world_T_camera(),
                                        scales[scale & 3], p);
    return cache.emplace(key, std::move(d)).first->second.get();
  } catch (const stackpick::InvalidArgument&) {
    if (refused.size() > 4096) refused.clear();
    refused[key] = true;
    return nullptr;
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  cv::setNumThreads(1);  // one core per fuzzer: the machine is shared
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 8) return -1;
  stackpick_fuzz::Bytes in(data, size);
  // Sizes 16..96 x 16..80 (the ROI must be >= 32x32): every branch of both pipelines is
  // reached at these sizes (the seeds are 96x64 and 80x64), and the per-input cost (the
  // plane fit and the ray table grow with the area) stays low enough for 10^7 runs.
  const int w = 16 + in.u8() % 81;
  const int h = 16 + in.u8() % 65;
  const int flags = in.u8();
  // Camera settings on a coarse grid (even focal codes, ROI corners on 4 px): each new
  // configuration builds a detector (per-pixel rays through the lens inverse), which
  // took a third of the time when nearly every input was a new one.
  const int focal = (in.u8() % 32) & ~1;
  std::array<int, 4> roi{0, 0, 0, 0};
  {
    const int rx = in.u8(), ry = in.u8(), rw = in.u8(), rh = in.u8();
    if (flags & 8) roi = {(rx % w) & ~3, (ry % h) & ~3, (rw % (w + 1)) & ~3, (rh % (h + 1)) & ~3};
  }
  Detector* det = detector_for(Key{w, h, focal, (flags & 7), roi});
  if (!det) return 0;

  // Depth of another size now and then: detect() must refuse it with InvalidArgument.
  const int dw = (flags & 16) ? w + 1 : w;
  cv::Mat color(h, w, CV_8UC3), depth(h, dw, CV_16UC1);
  // Depth bytes are taken in memory order: 16-bit little-endian on the usual hosts (any
  // bytes are a valid depth image, so a big-endian host fuzzes just as well).
  for (int r = 0; r < h; ++r) in.fill(color.ptr<std::uint8_t>(r), std::size_t(3 * w));
  for (int r = 0; r < h; ++r) in.fill(depth.ptr<std::uint16_t>(r), std::size_t(2 * dw));

  static stackpick::NotchDetectiond out;
  stackpick::DetectionStatus st;
  try {
    st = det->detect(color, depth, out);
  } catch (const stackpick::InvalidArgument&) {
    return 0;  // images of the wrong kind: empty ROI depth, size mismatch
  }
  STACKPICK_FUZZ_REQUIRE(st == out.status);
  if (st != stackpick::DetectionStatus::Ok) {
    STACKPICK_FUZZ_REQUIRE(out.notches.empty() && out.stacks.empty());
    return 0;
  }
  STACKPICK_FUZZ_REQUIRE(out.stacks.size() == out.notches.size());
  STACKPICK_FUZZ_REQUIRE(out.notches.size() <= 32);
  for (std::size_t i = 0; i < out.notches.size(); ++i) {
    const auto& n = out.notches[i];
    STACKPICK_FUZZ_REQUIRE(n.pixel.allFinite() && n.camera.allFinite() && n.world.allFinite());
    if (i > 0) STACKPICK_FUZZ_REQUIRE(n.world.y() <= out.notches[i - 1].world.y());
    const auto& s = out.stacks[i];
    STACKPICK_FUZZ_REQUIRE(std::isfinite(s.thickness) && std::isfinite(s.length) && std::isfinite(s.height));
  }
  const auto& b = out.envelope_box;
  STACKPICK_FUZZ_REQUIRE(std::isfinite(b.top_height) && std::isfinite(b.support_height) &&
                         b.top_normal.allFinite());
  return 0;
}
