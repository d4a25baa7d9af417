// Profiles at the ends of the double range: a subnormal duration is refused instead of
// sampling infinities, and limits near 1e300 give a finite, tiny duration.
#include <cmath>
#include <string>

#include <stackpick/motion/constant_velocity_profile.hpp>
#include <stackpick/motion/double_s_profile.hpp>

#include "catch.hpp"

using namespace stackpick;

TEST_CASE("a constant-velocity profile too short for a finite speed is refused by name", "[motion][errors]") {
  try {
    (void)ConstantVelocityProfiled(1e-310);
    FAIL("accepted T = 1e-310");
  } catch (const InvalidArgument& e) {
    CHECK(e.argument() == "T");
  }
  const ConstantVelocityProfiled p(1e-300);  // the shortest durations that stay finite
  for (const double t : {0.0, 0.5e-300, 1e-300, 1.0})
    CHECK((std::isfinite(p.evaluate(t).s) && std::isfinite(p.evaluate(t).s_dot)));
}

TEST_CASE("a double-S profile with limits near 1e300 has a finite duration and finite samples", "[motion]") {
  const DoubleSProfiled p(1e300, 1e300, 1e300);
  CHECK(std::isfinite(p.duration()));
  CHECK(p.duration() > 0);
  for (int k = 0; k <= 10; ++k) {
    const auto s = p.evaluate(p.duration() * k / 10);
    CHECK((std::isfinite(s.s) && s.s >= 0 && s.s <= 1));
  }
  CHECK(p.evaluate(p.duration()).s == 1.0);
  // Ordinary limits keep the textbook duration: v = 1, a = 2, j = 8 (normalised), eq. 3.26.
  const DoubleSProfiled q(1.0, 2.0, 8.0);
  const DoubleSProfiled r(1.0 * (1 + 1e-12), 2.0, 8.0);
  CHECK(std::abs(q.duration() - r.duration()) < 1e-9);
}
