// The measurement behind ConveyorEstimator's design choice: the robust windowed joint
// fit against a constant-velocity Kalman filter (kalman_reference.hpp) on the same
// synthetic frames: a steady belt, a belt that starts, and a confirmed static clutter
// track. Prints the table quoted in docs/tracking.md.
#include <cstdio>
#include <vector>

#include <stackpick/tracking/conveyor_estimator.hpp>

#include "catch.hpp"
#include "kalman_reference.hpp"
#include "synthetic_belt.hpp"
#include "trial.hpp"

using namespace stackpick;
using stackpick::test::BeltGenerator;
using stackpick::test::BeltScenario;
using stackpick::test::KalmanReference;

namespace {

constexpr double kQs[] = {0.0, 1e-8, 1e-6};  // KF velocity random walk, (m/s)²/s

struct Errors {
  double ls = 0;
  double kf[3] = {0, 0, 0};
};

// Mean relative speed error at time t_eval over seeds (absolute when truth is 0).
Errors run(BeltScenario s, double t_eval, int seeds, std::uint64_t seed0) {
  Errors e;
  for (int seed = 0; seed < seeds; ++seed) {
    BeltGenerator gen(s, seed0 + static_cast<std::uint64_t>(seed));
    const auto frames = gen.sequence(t_eval);
    ConveyorEstimatord ls;
    std::vector<KalmanReference> kf;
    for (double q : kQs) kf.emplace_back(q);
    for (const auto& f : frames) {
      REQUIRE(ls.update(test::view(f)) == TrackingStatus::Ok);
      for (auto& k : kf) REQUIRE(k.update(test::view(f)) == TrackingStatus::Ok);
    }
    const double truth = gen.velocity(frames.back().true_time).norm();
    const double denom = truth > 0 ? truth : 1.0;
    e.ls += std::abs(ls.estimate()->velocity.speed - truth) / denom / seeds;
    for (int i = 0; i < 3; ++i)
      e.kf[i] += std::abs(kf[static_cast<std::size_t>(i)].speed() - truth) / denom / seeds;
  }
  return e;
}

void print(const char* label, const Errors& e) {
  std::printf("%-40s | %8.3f | %8.3f | %8.3f | %8.3f\n", label, 100 * e.ls, 100 * e.kf[0], 100 * e.kf[1],
              100 * e.kf[2]);
}

}  // namespace

TEST_CASE("windowed robust fit vs constant-velocity Kalman filter, measured", "[tracking][comparison]") {
  std::printf("\nmean |speed error| / speed (%%), 20 seeds | windowed LS | KF q=0 | KF q=1e-8 | KF q=1e-6\n");
  // Steady belts: both are (near) optimal; the KF with q = 0 is the growing-window fit.
  double ls_steady = 0, kf0_steady = 0;
  for (double speed : {0.014, 0.019, 0.024}) {
    BeltScenario s;
    s.speed = speed;
    char label[64];
    for (double t : {1.0, 3.0}) {
      const Errors e = run(s, t, 20, 7000);
      std::snprintf(label, sizeof label, "steady %.3f m/s after %.0f s", speed, t);
      print(label, e);
      if (t == 3.0) {
        ls_steady += e.ls;
        kf0_steady += e.kf[0];
      }
    }
  }
  CHECK(ls_steady < 1.25 * kf0_steady);
  // A belt that starts at t = 2 s: the fit cuts its window; a KF either cannot follow
  // (q = 0) or pays for it on the steady belt (large q).
  BeltScenario start;
  start.speed = 0.019;
  start.start_time = 2.0;
  const Errors e3 = run(start, 3.0, 20, 8000);
  const Errors e45 = run(start, 4.5, 20, 8000);
  print("belt starts at 2 s, error at 3 s", e3);
  print("belt starts at 2 s, error at 4.5 s", e45);
  CHECK(e45.ls < 0.005);
  CHECK(e45.ls < 0.2 * e45.kf[0]);
  CHECK(e45.ls < e45.kf[1]);
  // A static glint confirmed as a track: the fit excludes it (track consistency test),
  // the KF's innovation gate rejects its samples; both cope.
  BeltScenario clutter;
  clutter.speed = 0.017;
  clutter.static_clutter.push_back(Eigen::Vector3d(clutter.notch_x + 0.05, 0.1, 0.03));
  const Errors ec = run(clutter, 3.0, 20, 9000);
  print("static clutter track, error at 3 s", ec);
  CHECK(ec.ls < 0.003);
}
