// libFuzzer target: the stackpick-detect --params reader (examples/detect/detect_params.hpp)
// on arbitrary bytes. Bad input must be stackpick::InvalidArgument whose argument starts
// with the file name; parameters that load must pass validate() again.
#include <cstdint>
#include <string>

#include <opencv2/core/utils/logger.hpp>

#include "detect_params.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 8192) return -1;
  const std::string path = stackpick_fuzz::scratch().write("params", data, size);
  try {
    const ExampleDetectParams p = load_detect_params(path);
    stackpick::validate(p.hw);  // must not throw: the loader validated
    stackpick::validate(p.edges);
  } catch (const stackpick::InvalidArgument& e) {
    STACKPICK_FUZZ_REQUIRE(e.argument().rfind(path, 0) == 0);
  }
  return 0;
}
