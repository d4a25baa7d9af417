// ConveyorEstimator against the synthetic belt's truth: speed accuracy at the thesis's
// five belt speeds (Table 6.2) after 1 s and 3 s of frames, beside the thesis's
// consecutive-frame method on the same frames; prediction 2 s ahead; a stopped belt;
// uncertainty calibration; a belt that starts; clutter; float.
#include <cmath>
#include <cstdio>
#include <random>
#include <set>
#include <type_traits>

#include <stackpick/tracking/conveyor_estimator.hpp>
#include <stackpick/tracking/consecutive_frame_velocity.hpp>
#include <stackpick/pick/from_tracking.hpp>

#include "catch.hpp"
#include "random.hpp"
#include "synthetic_belt.hpp"
#include "trial.hpp"

using namespace stackpick;
using stackpick::test::BeltGenerator;
using stackpick::test::BeltScenario;
using stackpick::test::Stats;

namespace {
constexpr double kSpeeds[] = {0.014, 0.017, 0.019, 0.022, 0.024};
constexpr int kSeeds = 40;
}  // namespace

TEST_CASE("speed error at the Table 6.2 speeds: ours vs the thesis's consecutive-frame method",
          "[tracking][estimator]") {
  std::printf(
      "\nspeed error over %d seeded runs per speed (|error|/speed, %%), 30 fps, noise per docs/tracking.md\n",
      kSeeds);
  std::printf(
      "speed  | ours 1 s mean/worst | ours 3 s mean/worst | thesis 1 s mean/worst | thesis 3 s (1-s win) | "
      "thesis 3 s (all) | pred 2 s worst (mm) | converged after (s) mean/worst\n");
  std::vector<double> all_z;
  for (double speed : kSpeeds) {
    std::vector<double> o1, o3, t1, t3, ta3, pred, conv;
    for (int seed = 0; seed < kSeeds; ++seed) {
      BeltScenario s;
      s.speed = speed;
      BeltGenerator gen(s, 1000u + static_cast<std::uint64_t>(seed));
      const auto r = test::run_trial(gen, {1.0, 3.0});
      REQUIRE(r.checkpoints.size() == 2);
      for (const auto& c : r.checkpoints) REQUIRE((c.has_ours && c.has_thesis));
      o1.push_back(100 * r.checkpoints[0].ours_rel);
      o3.push_back(100 * r.checkpoints[1].ours_rel);
      t1.push_back(100 * r.checkpoints[0].thesis_rel);
      t3.push_back(100 * r.checkpoints[1].thesis_rel);
      ta3.push_back(100 * r.checkpoints[1].thesis_all_rel);
      pred.push_back(1000 * std::max(r.checkpoints[0].pred_err, r.checkpoints[1].pred_err));
      REQUIRE(r.convergence_time > 0);
      conv.push_back(r.convergence_time);
      all_z.push_back(std::abs(r.checkpoints[0].ours_z));
      all_z.push_back(std::abs(r.checkpoints[1].ours_z));
    }
    const Stats so1 = Stats::of(o1), so3 = Stats::of(o3), st1 = Stats::of(t1), st3 = Stats::of(t3),
                sta3 = Stats::of(ta3), sp = Stats::of(pred), sc = Stats::of(conv);
    std::printf(
        "%.3f  |   %.3f / %.3f     |   %.3f / %.3f     |   %.3f / %.3f       |   %.3f / %.3f      |"
        "  %.3f / %.3f   |  %.3f               |  %.2f / %.2f\n",
        speed, so1.mean, so1.worst, so3.mean, so3.worst, st1.mean, st1.worst, st3.mean, st3.worst, sta3.mean,
        sta3.worst, sp.worst, sc.mean, sc.worst);
    CHECK(so1.mean <= 0.5);
    CHECK(so3.mean <= 0.2);
    CHECK(sp.worst <= 1.0);
    CHECK(so1.mean < st1.mean);
    CHECK(so3.mean < sta3.mean);
  }
  // The reported std is honest: |error| ≤ 3σ in at least 98 % of the estimates.
  std::size_t within = 0;
  for (double z : all_z) within += z <= 3.0 ? 1u : 0u;
  CHECK(static_cast<double>(within) >= 0.98 * static_cast<double>(all_z.size()));
}

TEST_CASE("a stopped belt reads 0 within its uncertainty, not noise", "[tracking][estimator]") {
  int moving = 0;
  for (int seed = 0; seed < kSeeds; ++seed) {
    BeltScenario s;
    s.speed = 0.0;
    BeltGenerator gen(s, 2000u + static_cast<std::uint64_t>(seed));
    ConveyorEstimatord est;
    for (const auto& f : gen.sequence(3.0)) REQUIRE(est.update(test::view(f)) == TrackingStatus::Ok);
    REQUIRE(est.estimate());
    const auto& v = est.estimate()->velocity;
    CHECK(std::abs(v.speed) <= 4 * v.speed_std);
    CHECK(v.speed_std < 3e-5);  // 0.03 mm/s after 3 s
    CHECK(v.direction == Eigen::Vector3d::UnitY());
    CHECK(est.estimate()->converged);
    moving += v.moving ? 1 : 0;
  }
  CHECK(moving == 0);
}

TEST_CASE("a belt that starts is detected as a speed change and followed", "[tracking][estimator]") {
  for (int seed = 0; seed < 10; ++seed) {
    BeltScenario s;
    s.speed = 0.019;
    s.start_time = 2.0;
    BeltGenerator gen(s, 3000u + static_cast<std::uint64_t>(seed));
    ConveyorEstimatord est;
    double change_at = -1, moving_at = -1;
    std::set<std::uint32_t> ids_before;
    for (const auto& f : gen.sequence(5.0)) {
      REQUIRE(est.update(test::view(f)) == TrackingStatus::Ok);
      const auto& e = est.estimate();
      if (!e) continue;
      if (f.true_time < 2.0) {
        CHECK(!e->velocity.moving);
        CHECK(!e->speed_change);
      }
      if (e->speed_change && change_at < 0) change_at = f.true_time;
      if (e->velocity.moving && moving_at < 0) moving_at = f.true_time;
      if (std::abs(f.true_time - 1.9) < 1e-6)
        for (const auto& tr : est.tracker().slots())
          if (tr.id != 0 && tr.state == TrackState::Confirmed) ids_before.insert(tr.id);
    }
    CHECK(change_at > 2.0);
    CHECK(change_at < 2.5);
    CHECK(moving_at < 2.5);
    const auto& e = *est.estimate();
    CHECK(std::abs(e.velocity.speed - 0.019) / 0.019 < 0.005);  // ~2.7 s of motion after the cut
    CHECK(e.converged);
    // The tracks that were in view while stopped are still the same tracks.
    std::size_t kept = 0;
    for (std::uint32_t id : ids_before) kept += est.tracker().find(id) ? 1u : 0u;
    CHECK(kept + 1 >= ids_before.size());  // at most one left the view
  }
}

TEST_CASE("a static false detection that gets confirmed is excluded from the fit", "[tracking][estimator]") {
  for (int seed = 0; seed < 10; ++seed) {
    BeltScenario s;
    s.speed = 0.017;
    s.static_clutter.push_back(Eigen::Vector3d(s.notch_x + 0.05, 0.1, 0.03));  // a glint on the rail
    BeltGenerator gen(s, 4000u + static_cast<std::uint64_t>(seed));
    ConveyorEstimatord est;
    for (const auto& f : gen.sequence(3.0)) REQUIRE(est.update(test::view(f)) == TrackingStatus::Ok);
    const auto& e = *est.estimate();
    CHECK(e.rejected_tracks >= 1);
    CHECK(std::abs(e.velocity.speed - 0.017) / 0.017 < 0.003);
  }
}

TEST_CASE("measurements without sigmas: the residuals set the scale", "[tracking][estimator]") {
  // Default sigmas (0.3, 0.3, 1.3 mm) while the true along-belt noise is 3x larger: the
  // reported std follows the residuals, not the assumed sigma.
  std::vector<double> z;
  for (int seed = 0; seed < 20; ++seed) {
    BeltScenario s;
    s.report_sigma = false;
    s.sigma_along = 0.0009;
    BeltGenerator gen(s, 5000u + static_cast<std::uint64_t>(seed));
    ConveyorEstimatord est;
    for (const auto& f : gen.sequence(3.0)) REQUIRE(est.update(test::view(f)) == TrackingStatus::Ok);
    const auto& v = est.estimate()->velocity;
    z.push_back((v.speed - 0.019) / v.speed_std);
  }
  double rms = 0;
  for (double x : z) rms += x * x;
  rms = std::sqrt(rms / static_cast<double>(z.size()));
  CHECK(rms < 1.6);
  CHECK(rms > 0.5);
}

TEMPLATE_TEST_CASE("float and double reach the same accuracy, also with large timestamps",
                   "[tracking][estimator]", float, double) {
  using S = TestType;
  for (int seed = 0; seed < 10; ++seed) {
    BeltScenario s;
    s.speed = 0.022;
    BeltGenerator gen(s, 6000u + static_cast<std::uint64_t>(seed));
    ConveyorEstimator<S> est;
    ConveyorEstimatord ref;
    const double t0 = 86400.0 * 3;  // three days of uptime
    std::vector<NotchMeasurement<S>> m;
    for (const auto& f : gen.sequence(3.0)) {
      m.clear();
      for (const auto& n : f.notches) {
        NotchMeasurement<S> x;
        x.world = n.world.cast<S>();
        x.sigma = n.sigma.cast<S>();
        m.push_back(x);
      }
      REQUIRE(est.update(NotchFrame<S>{t0 + f.timestamp, m.data(), m.size()}) == TrackingStatus::Ok);
      REQUIRE(ref.update(NotchFramed{t0 + f.timestamp, f.notches.data(), f.notches.size()}) ==
              TrackingStatus::Ok);
    }
    const double speed = static_cast<double>(est.estimate()->velocity.speed);
    CHECK(std::abs(speed - 0.022) / 0.022 < 0.003);
    CHECK(std::abs(speed - ref.estimate()->velocity.speed) < 2e-6);
    const auto& tr = est.tracker().slots();
    for (const auto& t : tr) {
      if (t.id == 0 || t.state != TrackState::Confirmed) continue;
      const auto p = est.predict(t.id, t0 + 5.0);
      const auto q = ref.predict(t.id, t0 + 5.0);
      REQUIRE(p);
      REQUIRE(q);
      CHECK((p->position.template cast<double>() - q->position).norm() < 2e-5);
    }
  }
}

TEST_CASE("prediction: unknown IDs and no estimate give nullopt; a deleted track is still predicted",
          "[tracking][estimator]") {
  ConveyorEstimatord est;
  CHECK(!est.predict(1, 1.0));
  BeltScenario s;
  s.p_miss = 0;
  s.p_drop = 0;
  s.p_false = 0;
  BeltGenerator gen(s, 77);
  const auto frames = gen.sequence(2.0);
  for (const auto& f : frames) est.update(test::view(f));
  CHECK(!est.predict(9999, 3.0));
  // Take one confirmed notch and stop reporting it: after max_coast it is deleted, but
  // its samples stay in the window and it is still predicted from its fitted line.
  const auto& a = est.tracker().associations()[0];
  const std::uint32_t id = a.track_id;
  const int k = test::truth_of(frames.back(), a.measurement);
  double t = frames.back().timestamp;
  for (int i = 0; i < 40; ++i) {
    t += 1.0 / 30;
    std::vector<NotchMeasurementd> rest;
    est.update(NotchFramed{t, rest.data(), 0});
  }
  CHECK(est.tracker().find(id) == nullptr);
  const auto p = est.predict(id, t + 2.0);
  REQUIRE(p);
  CHECK(p->from_fit);
  CHECK((p->position - gen.truth(k, t + 2.0)).norm() < 0.003);  // includes 1.3 mm height noise
  CHECK(std::abs(p->position.y() - gen.truth(k, t + 2.0).y()) < 4 * p->sigma.y());
}

// The failure found on rendered sequences (docs/tracking.md): while one notch crossed part
// of the image, every other detection of it came out 1-5 mm downstream. Its slope then
// disagrees with the belt's, the track is excluded, and it used to be predicted from its
// last measurement, which carried the glitch 2 s ahead (3.3 mm). Here: six notches with
// 0.2 mm noise; from 0.5 s on, notch 2's detections alternate +0.7 mm and a ramp to +4 mm.
TEST_CASE(
    "prediction: a track excluded for a run of biased detections is predicted from its samples, "
    "not from its last one",
    "[tracking][estimator]") {
  const double v = 0.017, spacing = 0.155;
  std::mt19937_64 rng(2024);
  std::normal_distribution<double> noise(0.0, 0.0002);
  ConveyorEstimatord est;
  const auto truth = [&](int k, double t) { return Eigen::Vector3d(0.67, 0.3 - k * spacing + v * t, 0.105); };
  std::vector<NotchMeasurementd> m(6);
  double t = 0;
  for (int i = 0; i <= 31; ++i) {  // 1 s; the last frame is a glitched one
    t = i / 30.0;
    for (int k = 0; k < 6; ++k) {
      m[static_cast<std::size_t>(k)].world =
          truth(k, t) + Eigen::Vector3d(noise(rng), noise(rng), 5 * noise(rng));
      if (k == 2 && t > 0.5) m[2].world.y() += i % 2 == 0 ? 0.0007 : 0.001 + 0.006 * (t - 0.5);
    }
    REQUIRE(est.update(NotchFramed{t, m.data(), m.size()}) == TrackingStatus::Ok);
  }
  REQUIRE(est.estimate());
  CHECK(est.estimate()->rejected_tracks == 1);
  CHECK_THAT(est.estimate()->velocity.speed, Catch::Matchers::WithinRel(v, 0.005));
  const TrackedNotch<double>& a = est.tracker().associations()[2];
  REQUIRE(a.confirmed);
  CHECK(a.measurement.world.y() - truth(2, t).y() > 0.003);  // the last detection is 4 mm off
  const auto p = est.predict(a.track_id, t + 2.0);
  REQUIRE(p);
  CHECK(!p->from_fit);
  const Eigen::Vector3d err = p->position - truth(2, t + 2.0);
  INFO("prediction error " << 1e3 * err.transpose() << " mm, sigma " << 1e3 * p->sigma.transpose() << " mm");
  CHECK(std::hypot(err.x(), err.y()) < 0.001);
  CHECK(std::abs(err.y()) < 3 * p->sigma.y());
  // A prediction is never more certain than the detector's slowly varying bias.
  const ConveyorEstimatorParamsd defaults;
  for (const TrackedNotch<double>* b = est.tracker().associations(); b != est.tracker().associations() + 6;
       ++b) {
    const auto q = est.predict(b->track_id, t + 2.0);
    REQUIRE(q);
    CHECK((q->sigma.array() >= defaults.position_bias.array()).all());
  }
}

TEST_CASE("adapters to the pick planner's plain inputs", "[tracking][estimator]") {
  BeltScenario s;
  BeltGenerator gen(s, 99);
  ConveyorEstimatord est;
  for (const auto& f : gen.sequence(2.0)) est.update(test::view(f));
  const auto& v = est.estimate()->velocity;
  const ConveyorEstimate<double> c = to_conveyor_estimate(v);
  CHECK(c.velocity == v.velocity);
  CHECK(c.velocity_std == Approx(std::sqrt(v.covariance.diagonal().maxCoeff())));
  CHECK(c.velocity_std >= v.speed_std);
  const std::uint32_t id = est.tracker().associations()[0].track_id;
  const auto p = est.predict(id, 4.0);
  REQUIRE(p);
  const NotchObservation<double> o = to_notch_observation(*p);
  CHECK(o.position == p->position);
  CHECK(o.time == 4.0);
  CHECK(o.position_std == p->sigma.maxCoeff());
}

TEST_CASE("an empty belt for a whole window clears the estimate; new notches start a new epoch",
          "[tracking][estimator]") {
  BeltScenario s;
  BeltGenerator gen(s, 123);
  ConveyorEstimatord est;
  for (const auto& f : gen.sequence(2.0)) est.update(test::view(f));
  REQUIRE(est.estimate());
  REQUIRE(est.estimate()->convergence_time);
  double t = 2.05;  // after the last jittered frame
  for (; t < 8.0; t += 1.0 / 30) REQUIRE(est.update(NotchFramed{t, nullptr, 0}) == TrackingStatus::Ok);
  CHECK(!est.estimate());
  CHECK(est.tracker().count(TrackState::Confirmed) == 0);
  // The same belt seen again from t = 8 s.
  BeltGenerator again(s, 124);
  bool seen_unconverged = false;
  for (const auto& f : again.sequence(3.0)) {
    REQUIRE(est.update(NotchFramed{t + f.timestamp, f.notches.data(), f.notches.size()}) ==
            TrackingStatus::Ok);
    if (est.estimate() && !est.estimate()->converged) seen_unconverged = true;
  }
  CHECK(seen_unconverged);
  REQUIRE(est.estimate());
  CHECK(est.estimate()->epoch_start >= t - 0.01);
  REQUIRE(est.estimate()->convergence_time);
  CHECK(*est.estimate()->convergence_time < 2.0);
  CHECK(std::abs(est.estimate()->velocity.speed - 0.019) / 0.019 < 0.005);
}

TEMPLATE_TEST_CASE("noise-free constant motion: both estimators return the exact velocity",
                   "[tracking][estimator]", float, double) {
  using S = TestType;
  const Vector3<S> v(S(0.001), S(0.021), S(-0.0005));  // a slightly skewed belt
  // ... in its own plane: the normal closest to +z_W that is orthogonal to v.
  const Vector3<S> n = (Vector3<S>::UnitZ() - v * (v.z() / v.squaredNorm())).normalized();
  ConveyorEstimatorParams<S> ep;
  ep.belt_normal = n;
  ConveyorEstimator<S> est(ep);
  ConsecutiveFrameParams<S> cp;
  cp.window = 10.0;
  cp.belt_normal = n;
  ConsecutiveFrameVelocity<S> thesis(cp);
  std::vector<NotchMeasurement<S>> m(4);
  for (int i = 0; i < 60; ++i) {
    const double t = i / 30.0 + (i % 2 ? 0.001 : -0.001);  // jittered but exact stamps
    for (int k = 0; k < 4; ++k) {
      m[static_cast<std::size_t>(k)].world = Vector3<S>(S(0.67), S(-0.155 * k), S(0.105)) + v * S(t);
    }
    REQUIRE(est.update(NotchFrame<S>{t, m.data(), m.size()}) == TrackingStatus::Ok);
    REQUIRE(thesis.update(est.tracker()) == TrackingStatus::Ok);
  }
  const S tol = std::is_same<S, float>::value ? S(2e-5) : S(1e-10);
  CHECK((est.estimate()->velocity.velocity - v).norm() < tol);
  CHECK((thesis.velocity()->velocity - v).norm() < tol);
  CHECK(std::abs(est.estimate()->velocity.normal_velocity) < tol);
  CHECK(est.estimate()->velocity.moving);
  CHECK(est.estimate()->velocity.speed == Approx(static_cast<double>(v.norm())).epsilon(1e-3));
  // Every notch is predicted exactly 2 s ahead.
  for (const auto& tr : est.tracker().slots()) {
    if (tr.id == 0) continue;
    const auto p = est.predict(tr.id, tr.last_seen + 2.0);
    REQUIRE(p);
    CHECK((p->position - (tr.position + v * S(2))).norm() < S(100) * tol);
  }
}

TEST_CASE("the thesis's windowed mean of differences telescopes to the end-point difference",
          "[tracking][estimator]") {
  // One notch, every frame seen: mean over frames of (p_k - p_{k-1})/dt equals
  // (p_last - p_first)/T only for equal dt; with equal dt it must hold exactly, which is
  // why averaging differences uses only the two end frames (docs/tracking.md).
  test::Random rng(5);
  ConveyorEstimatord est;
  ConsecutiveFrameParamsd cp;
  cp.window = 100.0;
  ConsecutiveFrameVelocityd thesis(cp);
  std::vector<Eigen::Vector3d> seen;
  const double dt = 1.0 / 30;
  for (int i = 0; i < 45; ++i) {
    NotchMeasurementd m;
    m.world = Eigen::Vector3d(0.67, 0.019 * i * dt, 0.105) + 0.0003 * rng.vector();
    REQUIRE(est.update(NotchFramed{i * dt, &m, 1}) == TrackingStatus::Ok);
    thesis.update(est.tracker());
    if (est.tracker().associations()[0].confirmed) seen.push_back(m.world);
  }
  const Eigen::Vector3d telescoped =
      (seen.back() - seen.front()) / (dt * static_cast<double>(seen.size() - 1));
  // Reported in the belt plane (z = 0), the normal component apart.
  const Eigen::Vector3d in_plane(telescoped.x(), telescoped.y(), 0.0);
  CHECK((thesis.velocity()->velocity - in_plane).norm() < 1e-12);
  CHECK(std::abs(thesis.velocity()->normal_velocity - telescoped.z()) < 1e-12);
}
