// libFuzzer target: load_camera_file() on arbitrary bytes (the YAML subset or JSON of
// stackpick::io; no input may take longer than scripts/fuzz's 2 s timeout). Bad input must be stackpick::InvalidArgument naming the
// file; a file that loads must satisfy the loader's documented guarantees and survive a
// save/load round trip unchanged.
#include <cmath>
#include <climits>
#include <cstdint>
#include <cstdlib>
#include <string>

#include <opencv2/core/utils/logger.hpp>

#include <stackpick/vision/camera_file.hpp>

#include "fuzz_support.hpp"

namespace {

void check_intrinsics(const stackpick::CameraIntrinsicsd& k) {
  // The documented physical ranges (vision/camera_file.hpp).
  STACKPICK_FUZZ_REQUIRE(k.width >= 16 && k.width <= 16384 && k.height >= 16 && k.height <= 16384);
  STACKPICK_FUZZ_REQUIRE(static_cast<long long>(k.width) * k.height <= (1LL << 25));
  STACKPICK_FUZZ_REQUIRE(k.cx >= -0.25 * k.width && k.cx <= 1.25 * k.width);
  STACKPICK_FUZZ_REQUIRE(k.cy >= -0.25 * k.height && k.cy <= 1.25 * k.height);
  STACKPICK_FUZZ_REQUIRE(std::isfinite(k.fx) && k.fx > 0 && std::isfinite(k.fy) && k.fy > 0);
  STACKPICK_FUZZ_REQUIRE(std::isfinite(k.cx) && std::isfinite(k.cy));
  for (double c : k.coeffs) STACKPICK_FUZZ_REQUIRE(std::isfinite(c));
}

bool same(const stackpick::CameraIntrinsicsd& a, const stackpick::CameraIntrinsicsd& b) {
  return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy && a.cx == b.cx &&
         a.cy == b.cy && a.model == b.model && a.coeffs == b.coeffs;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 8192) return -1;
  auto& s = stackpick_fuzz::scratch();
  const std::string path = s.write("camera", data, size);
  stackpick::CameraFile cam;
  try {
    cam = stackpick::load_camera_file(path);
  } catch (const stackpick::InvalidArgument& e) {
    STACKPICK_FUZZ_REQUIRE(e.argument().rfind(path, 0) == 0);  // the message names the file
    return 0;
  }
  check_intrinsics(cam.intrinsics);
  STACKPICK_FUZZ_REQUIRE(cam.depth_scale >= 1e-6 && cam.depth_scale <= 1.0);
  STACKPICK_FUZZ_REQUIRE(cam.world_T_camera.matrix().allFinite());
  STACKPICK_FUZZ_REQUIRE(cam.depth_intrinsics.has_value() == cam.color_T_depth.has_value());
  if (cam.depth_intrinsics) check_intrinsics(*cam.depth_intrinsics);

  // Round trip: what loaded saves, and the saved file loads to the same values (the
  // pose re-orthonormalised once may move by rounding only).
  const std::string out = s.path(size % 2 ? "round.json" : "round.yaml");
  stackpick::save_camera_file(out, cam);
  const stackpick::CameraFile back = stackpick::load_camera_file(out);
  STACKPICK_FUZZ_REQUIRE(same(cam.intrinsics, back.intrinsics));
  STACKPICK_FUZZ_REQUIRE(cam.depth_scale == back.depth_scale);
  STACKPICK_FUZZ_REQUIRE((cam.world_T_camera.matrix() - back.world_T_camera.matrix()).cwiseAbs().maxCoeff() <
                         1e-9);
  STACKPICK_FUZZ_REQUIRE(back.depth_intrinsics.has_value() == cam.depth_intrinsics.has_value());
  if (cam.depth_intrinsics) STACKPICK_FUZZ_REQUIRE(same(*cam.depth_intrinsics, *back.depth_intrinsics));
  return 0;
}
