// Accuracy of the hardware pipeline against the simulator's exact ground truth
// (docs/detection.md): the thesis's Table 6.1 lighting levels (6 illuminances × 4 line
// positions). Harder scenes: test_sim_harder.cpp; scoring: sim_scoring.hpp.
#include <cstdint>
#include <cstdio>
#include <vector>

#include "catch.hpp"
#include "sanitized.hpp"
#include "sim_scoring.hpp"

using namespace stackpick;

using test::Score;

TEST_CASE("Table 6.1 lighting: 6 illuminance levels x 4 line positions, sub-0.3 mm",
          "[detect][sim][accuracy]") {
  // The same bars whether the depth sensor shows the notches' faces or not at all.
  const ThinProtrusionDepth mode = GENERATE(ThinProtrusionDepth::Absent, ThinProtrusionDepth::Resolved);
  DepthSensorParams depth;
  depth.protrusions = mode;
  const RgbdRenderer renderer(CameraIntrinsicsd{}, CameraFile::default_world_T_camera(), ColorSensorParams{},
                              depth);
  Score all;
  std::printf("\ndepth sensor: thin protrusions %s\n", to_string(mode));
  std::printf("illum (lux) | along-belt error |e| mean / max (mm) at positions t = 0, 2, 4, 6 s | found\n");
  // Under the sanitizers two positions per level (the same code paths, half the renders).
  const std::vector<double> times =
      test::kSanitized ? std::vector<double>{0.0, 4.0} : std::vector<double>{0.0, 2.0, 4.0, 6.0};
  for (double lux : {418.0, 374.0, 275.0, 164.0, 101.0, 42.0}) {
    std::printf("%11.0f |", lux);
    Score row;
    for (double t : times) {
      CellScene scene;
      scene.lighting.illuminance_lux = lux;
      const Score s = test::render_and_score(scene, renderer, t, 100 + std::uint64_t(lux) + std::uint64_t(t));
      std::printf(" %.2f/%.2f", s.mean(), s.max_abs);
      row.add(s);
    }
    std::printf(" | %d/%d\n", row.found, row.truth);
    all.add(row);
  }
  std::printf("all: %d/%d found, %d false, mean %.3f mm, max %.3f mm\n", all.found, all.truth,
              all.false_notches, all.mean(), all.max_abs);
  CHECK(all.found == all.truth);
  CHECK(all.false_notches == 0);
  CHECK(all.mean() <= 0.3);
  CHECK(all.max_abs <= 1.0);
}
