// 11_tracking_on_sim: conveyor tracking measured on rendered RGB-D sequences.
//
// The simulator (include/stackpick/sim) renders the reference cell at 30 fps with its
// default D455-like depth noise; the real notch detector (HardwareNotchDetector, thesis
// section 4.2) finds the notches in every colour/depth pair; ConveyorEstimator tracks
// them and fits the belt velocity, and the thesis's consecutive-frame method (section
// 6.2.2, 1-s average) runs on the same tracks. Everything is scored against the
// simulator's ground truth: the belt speed, and each notch's true position 2 s after
// the moment it is predicted from. The rendering and scoring code is shared with the
// test (tests/tracking/sim_trial.hpp).
//
//   11_tracking_on_sim          one speed (0.019 m/s), 3 s of frames, plus a stopped belt;
//                               prints the rows and exits 0 only when the tracking targets
//                               hold: speed error <= 0.5 % after 1 s and <= 0.2 % after
//                               3 s, every prediction 2 s ahead within 1 mm, the stopped
//                               belt reading 0 within 3 sigma and "not moving".
//   11_tracking_on_sim --all    the five Table 6.2 speeds x 4 seeds, without and with
//                               D455-like lens distortion, a long line whose notches
//                               enter and leave the view, and the stopped belt, as
//                               markdown tables (several minutes).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <vector>

#include <stackpick/sim/renderer.hpp>
#include <stackpick/tracking/conveyor_estimator.hpp>

#include "../tests/tracking/sim_trial.hpp"

namespace {

namespace st = stackpick::sim_trial;

// 3 s of frames, scored after 1 s and after 3 s.
st::Trial run(const st::Scenario& s, const std::vector<double>& checkpoints) {
  const std::vector<st::Frame> frames = st::render_sequence(s, int(checkpoints.back() * st::kFps) + 1);
  return st::run_sim_trial(frames, checkpoints);
}

struct Agg {
  double mean = 0, worst = 0;
  int n = 0;
  void add(double x) {
    mean = (mean * n + x) / (n + 1);
    worst = std::max(worst, x);
    ++n;
  }
};

void print_stopped(std::uint64_t seed, const st::Checkpoint& c) {
  std::printf(
      "  seed %llu, %.0f s: speed %.2e +- %.2e m/s, moving %-3s | along belt %+.2e +- %.2e (%+.1f sigma) | "
      "vertical %+.2e +- %.2e (%+.1f sigma) | thesis |v| %.2e\n",
      static_cast<unsigned long long>(seed), c.time, c.speed, c.speed_std, c.moving ? "yes" : "no", c.vy,
      c.vy_std, c.vy / c.vy_std, c.vz, c.vz_std, c.vz / c.vz_std, c.thesis_rel);
}

// One table row: mean / worst over the seeds.
bool row(const char* label, st::Scenario s, const std::uint64_t* seeds, int n_seeds) {
  Agg o1, o3, t1, t3, pred, pz, bias, sd;
  bool ok = true;
  for (int i = 0; i < n_seeds; ++i) {
    s.seed = seeds[i];
    const st::Trial r = run(s, {1.0, 3.0});
    if (r.checkpoints.size() != 2 || !r.checkpoints[0].has_ours || !r.checkpoints[1].has_ours) {
      ok = false;
      continue;
    }
    const st::Checkpoint &c1 = r.checkpoints[0], &c3 = r.checkpoints[1];
    o1.add(100 * c1.ours_rel);
    o3.add(100 * c3.ours_rel);
    t1.add(100 * c1.thesis_rel);
    t3.add(100 * c3.thesis_rel);
    pred.add(1e3 * std::max(c1.pred_err, c3.pred_err));
    pz.add(std::max(c1.pred_z, c3.pred_z));
    bias.add(1e3 * std::abs(r.det_bias));
    sd.add(1e3 * r.det_std);
  }
  std::printf(
      "| %s | %.3f | %.3f / %.3f | %.3f / %.3f | %.3f / %.3f | %.3f / %.3f | %.2f (%.1f) | %.3f / %.3f |\n",
      label, s.speed, o1.mean, o1.worst, o3.mean, o3.worst, t1.mean, t1.worst, t3.mean, t3.worst, pred.worst,
      pz.worst, bias.mean, sd.mean);
  std::fflush(stdout);
  return ok;
}

int run_all() {
  const double speeds[] = {0.014, 0.017, 0.019, 0.022, 0.024};
  const std::uint64_t seeds[] = {1, 2, 3, 4};
  std::printf(
      "Speed error |v - v_true| / v_true in %%, mean / worst over 4 seeds (a seed-dependent notch phase);\n"
      "prediction: worst horizontal error of any confirmed notch predicted 2 s ahead from 1 s and from 3 s\n"
      "of frames (worst error / predicted sigma in brackets), against the notch's true position then;\n"
      "detector: its along-belt error per detection, |bias| / std.\n\n");
  std::printf(
      "| lens | belt (m/s) | ours 1 s | ours 3 s | thesis 1 s | thesis 3 s (1-s avg) | "
      "prediction 2 s ahead, worst (mm) | detector along-belt error: bias / std (mm) |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  bool ok = true;
  for (bool distortion : {false, true})
    for (double v : speeds) {
      st::Scenario s;
      s.speed = v;
      s.distortion = distortion;
      ok = row(distortion ? "D455-like plumb_bob" : "none", s, seeds, 4) && ok;
    }
  // A line longer than the view, shifted downstream: notches enter at one image border and
  // leave at the other during the 3 s.
  for (bool distortion : {false, true}) {
    st::Scenario s;
    s.speed = 0.024;
    s.distortion = distortion;
    s.stacks = 20;
    s.leading_shift = 1.0;
    ok = row(distortion ? "long line, D455-like plumb_bob" : "long line, none", s, seeds, 4) && ok;
  }
  std::printf("\nstopped belt (0 m/s):\n");
  for (std::uint64_t seed : seeds) {
    st::Scenario s;
    s.speed = 0.0;
    s.seed = seed;
    const st::Trial r = run(s, {1.0, 2.0, 3.0});
    for (const st::Checkpoint& c : r.checkpoints) {
      if (!c.has_ours) {
        ok = false;
        continue;
      }
      print_stopped(seed, c);
    }
  }
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 && std::strcmp(argv[1], "--all") == 0) return run_all();
  if (argc > 1) {
    std::fprintf(stderr, "usage: %s [--all]\n", argv[0]);
    return 2;
  }
  st::Scenario s;
  s.speed = 0.019;
  const st::Trial r = run(s, {1.0, 3.0});
  bool ok = r.checkpoints.size() == 2;
  std::printf("belt %.3f m/s, 30 fps, D455-like depth noise, HardwareNotchDetector on every frame\n",
              s.speed);
  std::printf("detections %d (missed %d, false %d); detector along-belt error %+.3f mm bias, %.3f mm std\n",
              r.detections, r.missed, r.false_detections, 1e3 * r.det_bias, 1e3 * r.det_std);
  std::printf(
      "  after   ours: speed (m/s)      error   target | thesis 1-s avg error | prediction 2 s ahead\n");
  for (const st::Checkpoint& c : r.checkpoints) {
    const double target = c.time < 2 ? 0.005 : 0.002;
    const bool row_ok = c.has_ours && c.ours_rel <= target && c.pred_err <= 1e-3 && c.predictions > 0;
    ok = ok && row_ok;
    std::printf(
        "  %.0f s    %.6f +- %.6f   %.3f %%  %.1f %%  |  %.3f %%             | worst %.3f mm of %d  %s\n",
        c.time, c.speed, c.speed_std, 100 * c.ours_rel, 100 * target, 100 * c.thesis_rel, 1e3 * c.pred_err,
        c.predictions, row_ok ? "ok" : "MISSED");
  }
  st::Scenario stopped;
  stopped.speed = 0.0;
  const st::Trial stop = run(stopped, {1.0});
  if (stop.checkpoints.empty() || !stop.checkpoints[0].has_ours) {
    std::printf("stopped belt: no estimate  MISSED\n");
    ok = false;
  } else {
    // Checked: "not moving" and the speed 0 within 3 sigma. The velocity is constrained
    // to the belt plane, so the apparent vertical velocity from the detector's
    // frame-common height error (printed as "vertical") does not count
    // (docs/tracking.md, "Measured on simulator sequences").
    const st::Checkpoint& c = stop.checkpoints[0];
    const bool stop_ok = !c.moving && std::abs(c.speed) <= 3 * c.speed_std;
    ok = ok && stop_ok;
    std::printf("stopped belt:\n");
    print_stopped(stopped.seed, c);
    std::printf("  not moving and speed within 3 sigma of 0: %s\n", stop_ok ? "ok" : "MISSED");
  }
  std::printf("%s\n", ok ? "tracking targets met on this sequence" : "CHECK FAILED");
  return ok ? 0 : 1;
}
