// The precondition checks: each throws InvalidArgument naming the argument, with the one
// wording the library uses, for a literal name and a name built at run time.
#include <limits>
#include <string>

#include <stackpick/core/check.hpp>

#include "catch.hpp"

using namespace stackpick;

namespace {
template <typename F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "no throw";
}
}  // namespace

TEST_CASE("check_positive rejects zero, negatives, NaN and infinity and names the argument") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  CHECK_NOTHROW(check_positive(1e-300, "params.x"));
  for (double bad : {0.0, -1.0, nan, inf, -inf})
    CHECK(message_of([&] { check_positive(bad, "params.x"); }) == "params.x: must be finite and > 0");
  const std::string built = std::string("camera.yaml") + ": fx";
  CHECK(message_of([&] { check_positive(0.0f, built); }) == "camera.yaml: fx: must be finite and > 0");
}

TEST_CASE("check_finite and check_non_negative") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK_NOTHROW(check_finite(-5.0, "t"));
  CHECK(message_of([&] { check_finite(nan, "t"); }) == "t: must be finite");
  CHECK_NOTHROW(check_non_negative(0.0, "margin"));
  CHECK(message_of([&] { check_non_negative(-1e-9, "margin"); }) == "margin: must be finite and >= 0");
  CHECK(message_of([&] { check_non_negative(nan, "margin"); }) == "margin: must be finite and >= 0");
}

TEST_CASE("check_in_range for integers and floating point, closed and open at the low end") {
  CHECK_NOTHROW(check_in_range(5, 1, 5, "stacks_per_box"));
  CHECK(message_of([&] { check_in_range(6, 1, 5, "stacks_per_box"); }) ==
        "stacks_per_box: must be in [1, 5]");
  CHECK(message_of([&] { check_in_range(0.25, 0.5, 2.0, "scale"); }) == "scale: must be in [0.5, 2]");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK(message_of([&] { check_in_range(nan, 0.0, 1.0, "k"); }) == "k: must be in [0, 1]");
  CHECK_NOTHROW(check_in_range_open_low(1.0, 0.0, 1.0, "s"));
  CHECK(message_of([&] { check_in_range_open_low(0.0, 0.0, 1.0, "s"); }) == "s: must be in (0, 1]");
}
