// libFuzzer target: the stackpick-cell-sim --config reader (examples/cell_sim/cell_config.hpp)
// on arbitrary bytes. Bad input must be stackpick::InvalidArgument whose argument starts
// with the file name; a configuration that loads must pass validate() again and keep
// every run bounded (at most 1200 frames per perception window, a 2 kHz servo).
#include <cstdint>
#include <string>

#include "cell_config.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 8192) return -1;
  const std::string path = stackpick_fuzz::scratch().write("config.yaml", data, size);
  try {
    cellsim::Config c;
    cellsim::load_config(path, c);
    cellsim::validate(c, path);  // must not throw: the loader validated
    STACKPICK_FUZZ_REQUIRE(c.fps * c.perception_window <= 1200);
    STACKPICK_FUZZ_REQUIRE(c.servo_rate >= 50 && c.servo_rate <= 2000);
    STACKPICK_FUZZ_REQUIRE(c.stacks_per_box >= 1 && c.stacks_per_box <= 5);
    STACKPICK_FUZZ_REQUIRE(!c.speeds.empty() && c.speeds.size() <= 10);
  } catch (const stackpick::InvalidArgument& e) {
    STACKPICK_FUZZ_REQUIRE(e.argument().rfind(path, 0) == 0);
  }
  return 0;
}
