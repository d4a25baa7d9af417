// NotchTracker: stable IDs through missed detections, dropped frames, jitter, notches
// entering and leaving the view and false detections; bad frames rejected with a status
// and no state change; bad parameters rejected with InvalidArgument.
#include <limits>
#include <map>
#include <set>

#include <stackpick/tracking/conveyor_estimator.hpp>
#include <stackpick/tracking/consecutive_frame_velocity.hpp>
#include <stackpick/tracking/notch_tracker.hpp>

#include "catch.hpp"
#include "synthetic_belt.hpp"
#include "trial.hpp"

using namespace stackpick;
using stackpick::test::BeltGenerator;
using stackpick::test::BeltScenario;

namespace {

NotchMeasurementd at(double x, double y, double z) {
  NotchMeasurementd m;
  m.world = Eigen::Vector3d(x, y, z);
  return m;
}

// Three notches 0.155 m apart on a 0.02 m/s belt at time t; @p skip leaves one out.
std::vector<NotchMeasurementd> three_notches(double t, int skip = -1) {
  std::vector<NotchMeasurementd> out;
  for (int k = 0; k < 3; ++k)
    if (k != skip) out.push_back(at(0.672, -0.155 * k + 0.02 * t, 0.105));
  return out;
}

NotchFramed frame(double t, const std::vector<NotchMeasurementd>& m) {
  return NotchFramed{t, m.data(), m.size()};
}

}  // namespace

TEST_CASE("IDs survive a missed detection, dropped frames and timestamp jitter", "[tracking][tracker]") {
  ConveyorEstimatord est;
  std::map<int, std::uint32_t> id_of;  // notch index -> track id
  auto feed = [&](double t, int skip) {
    const auto m = three_notches(t, skip);
    REQUIRE(est.update(frame(t, m)) == TrackingStatus::Ok);
    const auto& tr = est.tracker();
    for (std::size_t i = 0; i < tr.association_count(); ++i) {
      const auto& a = tr.associations()[i];
      const int k = static_cast<int>(std::lround((0.02 * t - a.measurement.world.y()) / 0.155));
      if (id_of.count(k) == 0) id_of[k] = a.track_id;
      CHECK(id_of[k] == a.track_id);
    }
  };
  double t = 0.0;
  for (int i = 0; i < 30; ++i, t += 1.0 / 30) feed(t + ((i % 3) - 1) * 0.002, -1);
  REQUIRE(est.tracker().count(TrackState::Confirmed) == 3);
  feed(t, 1);  // notch 1 missed in one frame
  t += 1.0 / 30;
  t += 10.0 / 30;  // ten frames dropped: the belt moves 6.7 mm meanwhile
  for (int i = 0; i < 10; ++i, t += 1.0 / 30) feed(t, -1);
  CHECK(id_of.size() == 3);
  CHECK(est.tracker().count(TrackState::Confirmed) == 3);
  CHECK(est.tracker().count(TrackState::Tentative) == 0);
}

TEST_CASE("without a velocity a long gap still keeps IDs while the gate covers max_speed",
          "[tracking][tracker]") {
  NotchTrackerd tracker;
  for (int i = 0; i < 5; ++i) {
    const auto m = three_notches(i / 30.0);
    REQUIRE(tracker.update(frame(i / 30.0, m)) == TrackingStatus::Ok);
  }
  const std::uint32_t id0 = tracker.associations()[0].track_id;
  const auto m = three_notches(0.5);  // 0.37 s gap, 7 mm of travel
  REQUIRE(tracker.update(frame(0.5, m)) == TrackingStatus::Ok);
  CHECK(tracker.associations()[0].track_id == id0);
  CHECK(tracker.summary().spawned == 0);
}

TEST_CASE("20 s at 0.024 m/s: one ID per notch as notches enter and leave, false detections never confirmed",
          "[tracking][tracker]") {
  for (std::uint64_t seed : {7u, 8u, 9u}) {
    BeltScenario s;
    s.speed = 0.024;
    s.p_false = 0.05;
    s.p_drop = 0.02;
    BeltGenerator gen(s, seed);
    const auto frames = gen.sequence(20.0);
    ConveyorEstimatord est;
    std::map<std::uint32_t, int> notch_of;
    std::map<int, std::set<std::uint32_t>> ids_of;
    int confirmed_false = 0;
    for (const auto& f : frames) {
      REQUIRE(est.update(test::view(f)) == TrackingStatus::Ok);
      const auto& tr = est.tracker();
      for (std::size_t i = 0; i < tr.association_count(); ++i) {
        const auto& a = tr.associations()[i];
        if (!a.confirmed) continue;
        const int k = test::truth_of(f, a.measurement);
        if (k <= test::kFalseDetection) {
          ++confirmed_false;
          continue;
        }
        if (notch_of.count(a.track_id) == 0) notch_of[a.track_id] = k;
        CHECK(notch_of[a.track_id] == k);
        ids_of[k].insert(a.track_id);
      }
    }
    // 0.48 m of travel: the ~6 notches in view plus 3 that entered.
    CHECK(ids_of.size() >= 8);
    for (const auto& [k, ids] : ids_of) CHECK(ids.size() == 1);
    CHECK(confirmed_false == 0);
  }
}

TEST_CASE("a notch that left the view is deleted after max_coast and IDs are never reused",
          "[tracking][tracker]") {
  NotchTrackerParamsd p;
  p.max_coast = 0.5;
  NotchTrackerd tracker(p);
  double t = 0;
  for (int i = 0; i < 10; ++i, t += 1.0 / 30) {
    const auto m = three_notches(t);
    tracker.update(frame(t, m));
  }
  REQUIRE(tracker.count(TrackState::Confirmed) == 3);
  std::uint32_t max_id = 0;
  for (const auto& tr : tracker.slots()) max_id = std::max(max_id, tr.id);
  for (int i = 0; i < 20; ++i, t += 1.0 / 30) {
    const auto m = three_notches(t, 0);  // notch 0 gone
    tracker.update(frame(t, m));
  }
  CHECK(tracker.count(TrackState::Confirmed) == 2);
  const std::vector<NotchMeasurementd> newcomer{at(0.672, 0.40, 0.105)};
  tracker.update(frame(t, newcomer));
  CHECK(tracker.associations()[0].track_id == max_id + 1);
  CHECK(tracker.associations()[0].new_track);
}

TEMPLATE_TEST_CASE("bad frames are rejected with a status and change nothing", "[tracking][tracker]", float,
                   double) {
  using S = TestType;
  ConveyorEstimator<S> est;
  std::vector<NotchMeasurement<S>> m(2);
  m[0].world = Vector3<S>(S(0.672), S(0.0), S(0.105));
  m[1].world = Vector3<S>(S(0.672), S(-0.155), S(0.105));
  for (int i = 0; i < 10; ++i) {
    for (auto& x : m) x.world.y() += S(0.0006);
    REQUIRE(est.update(NotchFrame<S>{i / 30.0, m.data(), m.size()}) == TrackingStatus::Ok);
  }
  const auto before = *est.estimate();
  const double t_last = 9 / 30.0;
  auto bad = m;
  bad[1].world.x() = std::numeric_limits<S>::quiet_NaN();
  CHECK(est.update(NotchFrame<S>{1.0, bad.data(), bad.size()}) == TrackingStatus::NonFiniteMeasurement);
  bad = m;
  bad[0].world.z() = std::numeric_limits<S>::infinity();
  CHECK(est.update(NotchFrame<S>{1.0, bad.data(), bad.size()}) == TrackingStatus::NonFiniteMeasurement);
  bad = m;
  bad[0].sigma = Vector3<S>(S(-1), S(0), S(0));
  CHECK(est.update(NotchFrame<S>{1.0, bad.data(), bad.size()}) == TrackingStatus::InvalidSigma);
  CHECK(est.update(NotchFrame<S>{t_last, m.data(), m.size()}) == TrackingStatus::NonIncreasingTimestamp);
  CHECK(est.update(NotchFrame<S>{t_last - 0.01, m.data(), m.size()}) ==
        TrackingStatus::NonIncreasingTimestamp);
  CHECK(est.update(NotchFrame<S>{std::numeric_limits<double>::quiet_NaN(), m.data(), m.size()}) ==
        TrackingStatus::NonFiniteTimestamp);
  CHECK(est.update(NotchFrame<S>{1.0, nullptr, 2}) == TrackingStatus::NullMeasurements);
  std::vector<NotchMeasurement<S>> many(NotchTracker<S>::kMaxMeasurements + 1, m[0]);
  CHECK(est.update(NotchFrame<S>{1.0, many.data(), many.size()}) == TrackingStatus::TooManyMeasurements);
  CHECK(std::string(to_string(TrackingStatus::NonIncreasingTimestamp)).find("timestamp") !=
        std::string::npos);
  // Nothing changed: same estimate, same tracks, and the next good frame is accepted.
  const auto after = *est.estimate();
  CHECK(after.velocity.velocity == before.velocity.velocity);
  CHECK(est.tracker().last_timestamp() == t_last);
  CHECK(est.tracker().count(TrackState::Confirmed) == 2);
  for (auto& x : m) x.world.y() += S(0.0006);
  CHECK(est.update(NotchFrame<S>{10 / 30.0, m.data(), m.size()}) == TrackingStatus::Ok);
  // An empty frame is valid: no notch in view.
  CHECK(est.update(NotchFrame<S>{11 / 30.0, nullptr, 0}) == TrackingStatus::Ok);
}

TEST_CASE("invalid parameters throw InvalidArgument naming the member", "[tracking][tracker]") {
  using Catch::Matchers::StartsWith;
  NotchTrackerParamsd p;
  p.gate_radius = 0;
  CHECK_THROWS_WITH(NotchTrackerd(p), StartsWith("params.gate_radius:"));
  p = NotchTrackerParamsd();
  p.default_sigma.z() = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(NotchTrackerd(p), StartsWith("params.default_sigma:"));
  p = NotchTrackerParamsd();
  p.confirm_hits = 0;
  CHECK_THROWS_AS(NotchTrackerd(p), InvalidArgument);
  p = NotchTrackerParamsd();
  p.max_coast = -1;
  CHECK_THROWS_WITH(NotchTrackerd(p), StartsWith("params.max_coast:"));

  ConveyorEstimatorParamsd e;
  e.window = 0;
  CHECK_THROWS_WITH(ConveyorEstimatord(e), StartsWith("params.window:"));
  e = ConveyorEstimatorParamsd();
  e.change_window = 10;  // longer than the window
  CHECK_THROWS_WITH(ConveyorEstimatord(e), StartsWith("params.change_window:"));
  e = ConveyorEstimatorParamsd();
  e.belt_direction.setZero();
  CHECK_THROWS_WITH(ConveyorEstimatord(e), StartsWith("params.belt_direction:"));
  e = ConveyorEstimatorParamsd();
  e.position_bias.y() = -1e-4;
  CHECK_THROWS_WITH(ConveyorEstimatord(e), StartsWith("params.position_bias:"));
  e = ConveyorEstimatorParamsd();
  e.tracker.max_speed = -1;
  try {
    ConveyorEstimatord bad(e);
    FAIL("no throw");
  } catch (const InvalidArgument& ex) {
    CHECK(ex.argument() == "params.max_speed");
  }
  ConsecutiveFrameParamsd c;
  c.window = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(ConsecutiveFrameVelocityd(c), StartsWith("params.window:"));
}
