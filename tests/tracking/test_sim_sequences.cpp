// Conveyor tracking on rendered RGB-D sequences through the real detector, at
// the five Table 6.2 speeds: the simulator renders the reference cell (30 fps, D455-like
// depth noise and lens distortion; the notches absent from depth, as the thesis's D455
// showed them, and one sequence with a sensor that resolves them), HardwareNotchDetector finds the notches in the images
// alone, ConveyorEstimator and the thesis's consecutive-frame method (section 6.2.2) run on
// the same tracks; truth is the simulator's (sim_trial.hpp, shared with
// examples/11_tracking_on_sim.cpp, whose --all run gives the table in docs/tracking.md).
//
// Cost: rendering is ~97 % of it, so each speed gets one sequence of 1 s (speed within
// 0.5 %, predictions 2 s ahead within 1 mm) and one speed, 0.017 m/s, 3 s (within 0.1 %).
// That sequence (seed 2) is also the one where a notch's detections jump 1-5 mm while it
// crosses the image centre, which made its prediction 3.3 mm off before predict() stopped
// using an excluded track's last sample. Under AddressSanitizer (CI, -O1, rendering 5-10x
// slower) only that sequence runs, for 1 s.
#include <cstdint>
#include <cstdio>
#include <vector>

#include "catch.hpp"
#include "sanitized.hpp"
#include "sim_trial.hpp"

using namespace stackpick;
namespace st = stackpick::sim_trial;

namespace {

void check_checkpoint(double speed, const st::Checkpoint& c) {
  std::printf(
      "%.3f m/s after %.0f s: ours %.3f %% (sigma %.3f %%), thesis (1-s avg) %.3f %%, worst prediction 2 s "
      "ahead %.3f mm (%d notches, error/sigma <= %.1f)\n",
      speed, c.time, 100 * c.ours_rel, 100 * c.speed_std / speed, 100 * c.thesis_rel, 1e3 * c.pred_err,
      c.predictions, c.pred_z);
  INFO(speed << " m/s after " << c.time << " s: ours " << 100 * c.ours_rel << " %, thesis "
             << 100 * c.thesis_rel << " %, prediction " << 1e3 * c.pred_err << " mm over " << c.predictions
             << " notches, z " << c.pred_z);
  REQUIRE(c.has_ours);
  REQUIRE(c.has_thesis);
  CHECK(c.ours_rel <= (c.time < 2 ? 0.005 : 0.001));  // target: 0.5 % after 1 s, 0.1 % after 3 s
  CHECK(c.moving);
  CHECK(c.predictions >= 6);  // the reference view holds all 8 notches of the line
  CHECK(c.pred_err <= 1e-3);  // target: 2 s ahead within 1 mm
  CHECK(c.pred_z <= 4);       // and the predicted sigma is honest about it
  // The fit's uncertainty is below the thesis method's at every checkpoint (structural:
  // all samples against two end frames); errors are single draws, compared in aggregate.
  CHECK(c.speed_std < c.thesis_std);
}

// One speed's sequence: 1 s, or 3 s for the long run; returns the 1-s checkpoint.
st::Checkpoint run_speed(double speed, std::uint64_t seed, double last,
                         ThinProtrusionDepth depth = ThinProtrusionDepth::Absent) {
  st::Scenario s;
  s.protrusions = depth;
  s.speed = speed;
  s.distortion = true;
  s.seed = seed;
  const std::vector<st::Frame> frames = st::render_sequence(s, int(last * st::kFps) + 1);
  const st::Trial r =
      st::run_sim_trial(frames, last > 1 ? std::vector<double>{1.0, last} : std::vector<double>{1.0});
  CHECK(r.false_detections == 0);
  REQUIRE(r.checkpoints.size() == (last > 1 ? 2u : 1u));
  for (const st::Checkpoint& c : r.checkpoints) check_checkpoint(s.speed, c);
  return r.checkpoints[0];
}

}  // namespace

// Two cases, so that ctest can run them in parallel.
TEST_CASE(
    "rendered sequence at 0.017 m/s with the D455-like lens: speed within 0.5 % after 1 s and 0.1 % after "
    "3 s, predictions 2 s ahead within 1 mm of the ground truth, better than the thesis's method",
    "[tracking][sim]") {
  const st::Checkpoint c = run_speed(0.017, 2, test::kSanitized ? 1.0 : 3.0);
  CHECK(c.ours_rel < c.thesis_rel);
}

TEST_CASE("rendered sequence at 0.019 m/s with a depth sensor that resolves the notches: the same bars",
          "[tracking][sim]") {
  if (test::kSanitized) {
    SUCCEED("skipped under the sanitizers (rendering cost); the 0.017 m/s case runs");
    return;
  }
  run_speed(0.019, 5, 3.0, ThinProtrusionDepth::Resolved);
}

TEST_CASE(
    "rendered sequences at 0.014, 0.019, 0.022, 0.024 m/s with the D455-like lens: speed within 0.5 % and "
    "predictions 2 s ahead within 1 mm after 1 s, better than the thesis's method on average",
    "[tracking][sim]") {
  if (test::kSanitized) {
    SUCCEED("skipped under the sanitizers (rendering cost); the 0.017 m/s case runs");
    return;
  }
  // Seeds 1-4 in turn over the five speeds (0.017 m/s took seed 2).
  const struct {
    double speed;
    std::uint64_t seed;
  } runs[] = {{0.014, 1}, {0.019, 3}, {0.022, 4}, {0.024, 1}};
  double ours = 0, thesis = 0;
  for (const auto& run : runs) {
    const st::Checkpoint c = run_speed(run.speed, run.seed, 1.0);
    ours += c.ours_rel;
    thesis += c.thesis_rel;
  }
  std::printf("mean after 1 s over the 4 speeds: ours %.3f %%, thesis %.3f %%\n", 25 * ours, 25 * thesis);
  CHECK(ours < thesis);
}
