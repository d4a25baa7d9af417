// libFuzzer target: the stackpick-detect frames.csv reader (detect_app::parse_sequence)
// on arbitrary bytes. Bad input must be detect_app::InputError naming the file; a
// sequence that parses has strictly increasing finite timestamps and paths under the base.
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>

#include "detect_app.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 16384) return -1;
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  const std::string name = "frames.csv", base = "seq/";
  try {
    const auto frames = detect_app::parse_sequence(in, name, base);
    STACKPICK_FUZZ_REQUIRE(!frames.empty());
    for (std::size_t i = 0; i < frames.size(); ++i) {
      STACKPICK_FUZZ_REQUIRE(std::isfinite(frames[i].timestamp));
      if (i > 0) STACKPICK_FUZZ_REQUIRE(frames[i].timestamp > frames[i - 1].timestamp);
      for (const std::string* p : {&frames[i].color, &frames[i].depth})
        STACKPICK_FUZZ_REQUIRE(p->rfind(base, 0) == 0 || (!p->empty() && (*p)[0] == '/'));
    }
  } catch (const detect_app::InputError& e) {
    STACKPICK_FUZZ_REQUIRE(std::string(e.what()).rfind(name + ": ", 0) == 0);
    STACKPICK_FUZZ_REQUIRE(std::string(e.what()).find('\n') == std::string::npos);
  }
  return 0;
}
