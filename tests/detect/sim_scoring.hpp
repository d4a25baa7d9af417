// Shared by the simulator accuracy tests of the hardware pipeline (test_sim_accuracy.cpp,
// test_sim_harder.cpp): render a scene, detect, and score the notches against the
// simulator's exact ground truth. The detector never sees the scene parameters: only the
// images and the camera file, as on a real cell.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <stackpick/sim/renderer.hpp>
#include <stackpick/vision/hardware_notch_detector.hpp>

namespace stackpick::test {

/// Notches found, false and the along-belt error |y_detected − y_true| (mm) of the found ones.
struct Score {
  int truth = 0, found = 0, false_notches = 0;
  double sum_abs = 0, max_abs = 0;
  double mean() const { return found ? sum_abs / found : 0.0; }
  void add(const Score& o) {
    truth += o.truth;
    found += o.found;
    false_notches += o.false_notches;
    sum_abs += o.sum_abs;
    max_abs = std::max(max_abs, o.max_abs);
  }
};

/// Matches detections to truth by along-belt distance (≤ 5 mm, each used once); an
/// unmatched detection is a false notch.
inline Score score(const FrameTruth& truth, const NotchDetectiond& det) {
  Score s;
  std::vector<bool> used(det.notches.size(), false);
  for (const NotchTruth& g : truth.notches) {
    ++s.truth;
    int best = -1;
    double bd = 0.005;
    for (std::size_t i = 0; i < det.notches.size(); ++i) {
      const double d = std::abs(det.notches[i].world.y() - g.world.y());
      if (!used[i] && d < bd) {
        bd = d;
        best = int(i);
      }
    }
    if (best < 0) continue;
    used[std::size_t(best)] = true;
    ++s.found;
    s.sum_abs += 1e3 * bd;
    s.max_abs = std::max(s.max_abs, 1e3 * bd);
  }
  for (bool u : used) s.false_notches += u ? 0 : 1;
  return s;
}

/// Renders @p scene at time @p t with @p seed, runs a fresh hardware detector built from
/// the renderer's camera file, and scores it.
inline Score render_and_score(const CellScene& scene, const RgbdRenderer& r, double t, std::uint64_t seed) {
  const RgbdFrame f = r.render(scene, t, seed);
  HardwareNotchDetectord det(r.color_camera(), r.world_T_camera(), r.depth_sensor().depth_scale);
  NotchDetectiond out;
  det.detect(f.color, f.depth, out);
  return score(f.truth, out);
}

}  // namespace stackpick::test
