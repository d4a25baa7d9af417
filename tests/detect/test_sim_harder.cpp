// Harder scenes for the hardware pipeline against the simulator's exact ground truth
// (docs/detection.md): distortion, camera height, tilt and roll, fixed exposure in the
// dark, coloured and mixed envelopes, a bright belt, glare. Scoring: sim_scoring.hpp.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <stackpick/geometry/so3.hpp>

#include "catch.hpp"
#include "harder_scenes.hpp"
#include "sanitized.hpp"
#include "sim_scoring.hpp"

using namespace stackpick;

using test::Score;

TEST_CASE("harder scenes: distortion, height, tilt, dark fixed exposure, colours, bright belt, glare",
          "[detect][sim][accuracy]") {
  struct Case : test::HarderScene {
    bool met = true;  // the bar (>= 98 % found, no false notch, mean <= 0.5 mm) is asserted
  };
  std::vector<Case> cases;
  for (const test::HarderScene& h : test::harder_scenes()) cases.push_back({h});
  // The same bars whether the depth sensor shows the notches' faces or not at all.
  const ThinProtrusionDepth mode = GENERATE(ThinProtrusionDepth::Absent, ThinProtrusionDepth::Resolved);
  DepthSensorParams depth;
  depth.protrusions = mode;
  Score all, met;
  std::printf("\ndepth sensor: thin protrusions %s\n", to_string(mode));
  std::printf("scene                       | found | false | mean / max (mm)\n");
  for (Case& c : cases) {
    // Known shortfalls with a depth sensor blind to the notches (docs/detection.md): the
    // bright belt (faces and belt alike, only the sliver shows) and glare over the notches.
    if (mode == ThinProtrusionDepth::Absent &&
        (c.name == "bright belt" || c.name == "glare next to the notches"))
      c.met = false;
    if (mode == ThinProtrusionDepth::Resolved && c.name == "glare next to the notches") c.met = false;
    const RgbdRenderer r(c.k, c.pose, c.color, depth);
    Score s;
    // Under the sanitizers one frame per scene (the same code paths, half the renders).
    const std::vector<double> times =
        test::kSanitized ? std::vector<double>{0.0} : std::vector<double>{0.0, 3.0};
    for (double t : times) s.add(test::render_and_score(c.scene, r, t, 7 + std::uint64_t(t)));
    if (c.met) {  // the bar holds on each such scene, not only on their sum
      CHECK(double(s.found) >= 0.98 * double(s.truth));
      CHECK(s.false_notches == 0);
      CHECK(s.mean() <= 0.5);
    }
    std::printf("%-27s | %2d/%2d | %5d | %.2f / %.2f%s\n", c.name.c_str(), s.found, s.truth, s.false_notches,
                s.mean(), s.max_abs, c.met ? "" : "   (known shortfall, docs/detection.md)");
    all.add(s);
    if (c.met) met.add(s);
  }
  std::printf("all: %d/%d found (%.1f %%), %d false, mean %.3f mm, max %.3f mm\n", all.found, all.truth,
              100.0 * all.found / std::max(1, all.truth), all.false_notches, all.mean(), all.max_abs);
  // Asserted on the scenes where the bar is met; the others are measured and reported.
  CHECK(double(met.found) >= 0.98 * double(met.truth));
  CHECK(met.false_notches == 0);
  CHECK(met.mean() <= 0.5);
  CHECK(met.truth >= (test::kSanitized ? 72 : 144));
  // Never a false notch, never a coarse one, on any scene.
  CHECK(all.false_notches == 0);
  CHECK(all.mean() <= 0.5);
  CHECK(double(all.found) >= 0.95 * double(all.truth));
}
