// The belt velocity is constrained to the belt plane (ConveyorEstimatorParams::belt_normal).
// The detector fits one stack-top plane per frame, so all notch heights of a frame share
// an error: here every frame's notches are shifted by one random height (σ 0.5 mm) plus a
// slow drift, which the per-sample sigmas do not know about. A stopped belt must still
// read "not moving" and 0 within its σ; a moving belt's speed must be unchanged; a tilted
// belt with its normal configured is measured along its own plane.
#include <cmath>
#include <limits>
#include <random>

#include <stackpick/tracking/conveyor_estimator.hpp>
#include <stackpick/tracking/consecutive_frame_velocity.hpp>

#include "catch.hpp"
#include "synthetic_belt.hpp"

using namespace stackpick;
using stackpick::test::BeltGenerator;
using stackpick::test::BeltScenario;
using stackpick::test::SynthFrame;

namespace {

// Adds a frame-common error along @p axis: N(0, sigma) per frame plus drift·t.
void add_common_error(std::vector<SynthFrame>& frames, const Eigen::Vector3d& axis, double sigma,
                      double drift, std::uint64_t seed) {
  std::mt19937_64 gen(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  for (SynthFrame& f : frames) {
    const double e = sigma * n01(gen) + drift * f.true_time;
    for (NotchMeasurementd& m : f.notches) m.world += e * axis;
  }
}

// Rotation tilting the belt about x_W (the belt rises along its direction).
Eigen::Matrix3d tilt(double deg) {
  return Eigen::AngleAxisd(deg * pi<double> / 180.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
}

}  // namespace

TEST_CASE("a stopped belt with a frame-common height error reads not moving and 0 within its sigma",
          "[tracking][belt_plane]") {
  int moving = 0, raw_moving = 0;
  for (int seed = 0; seed < 12; ++seed) {
    BeltScenario s;
    s.speed = 0.0;
    BeltGenerator gen(s, 7000u + static_cast<std::uint64_t>(seed));
    auto frames = gen.sequence(3.0);
    // 0.5 mm per frame plus 0.3 mm/s of drift: the raw vertical fit reads several σ.
    const double drift = (seed % 2 ? 1.0 : -1.0) * 3e-4;
    add_common_error(frames, Eigen::Vector3d::UnitZ(), 5e-4, drift, 7100u + static_cast<std::uint64_t>(seed));
    ConveyorEstimatord est;
    ConsecutiveFrameVelocityd thesis;
    for (const auto& f : frames) {
      REQUIRE(est.update(test::view(f)) == TrackingStatus::Ok);
      REQUIRE(thesis.update(est.tracker()) == TrackingStatus::Ok);
    }
    REQUIRE(est.estimate());
    const auto& v = est.estimate()->velocity;
    INFO("seed " << seed << ": speed " << v.speed << " +- " << v.speed_std << ", normal " << v.normal_velocity
                 << " +- " << v.normal_velocity_std);
    CHECK(!v.moving);
    CHECK(std::abs(v.speed) <= 4 * v.speed_std);
    CHECK(v.direction == Eigen::Vector3d::UnitY());
    CHECK(v.velocity.z() == 0.0);
    CHECK(v.covariance.row(2).norm() == 0.0);
    CHECK(v.covariance.col(2).norm() == 0.0);
    CHECK(est.estimate()->converged);
    // The raw vertical component is kept: it sees the drift, often beyond 5 of its
    // (understated) σ, which the old 3-D test called "moving".
    CHECK(v.normal_velocity * drift > 0);
    raw_moving += std::abs(v.normal_velocity) > 5 * v.normal_velocity_std ? 1 : 0;
    moving += v.moving ? 1 : 0;
    // A notch on the belt is predicted at its mean height, not drifting.
    for (const auto& tr : est.tracker().slots()) {
      if (tr.id == 0 || tr.state != TrackState::Confirmed) continue;
      const auto now = est.predict(tr.id, tr.last_seen);
      const auto later = est.predict(tr.id, tr.last_seen + 2.0);
      REQUIRE((now && later));
      CHECK(later->position.z() == Approx(now->position.z()).margin(1e-12));
    }
    // The baseline shares the reporting: its normal component is apart too.
    REQUIRE(thesis.velocity());
    CHECK(thesis.velocity()->velocity.z() == 0.0);
  }
  CHECK(moving == 0);
  // The scenario does exercise the failure: the raw normal component beyond 5σ on 5–8 of
  // the 12 seeds depending on compiler and optimiser (a sanity check of the test itself).
  CHECK(raw_moving >= 3);
}

TEST_CASE("a moving belt's speed is unchanged by a frame-common height error", "[tracking][belt_plane]") {
  for (double speed : {0.014, 0.024}) {
    for (int seed = 0; seed < 6; ++seed) {
      BeltScenario s;
      s.speed = speed;
      BeltGenerator clean_gen(s, 7200u + static_cast<std::uint64_t>(seed));
      BeltGenerator noisy_gen(s, 7200u + static_cast<std::uint64_t>(seed));  // same frames
      const auto clean = clean_gen.sequence(3.0);
      auto noisy = noisy_gen.sequence(3.0);
      add_common_error(noisy, Eigen::Vector3d::UnitZ(), 5e-4, 3e-4, 7300u + static_cast<std::uint64_t>(seed));
      ConveyorEstimatord a, b;
      for (std::size_t i = 0; i < clean.size(); ++i) {
        REQUIRE(a.update(test::view(clean[i])) == TrackingStatus::Ok);
        REQUIRE(b.update(test::view(noisy[i])) == TrackingStatus::Ok);
      }
      REQUIRE((a.estimate() && b.estimate()));
      const auto& va = a.estimate()->velocity;
      const auto& vb = b.estimate()->velocity;
      CHECK(vb.moving);
      CHECK(vb.velocity.z() == 0.0);
      // The in-plane axes are fitted independently of z: the same numbers.
      CHECK_THAT(vb.speed, Catch::Matchers::WithinAbs(va.speed, 1e-12));
      CHECK_THAT(vb.speed_std, Catch::Matchers::WithinAbs(va.speed_std, 1e-12));
      CHECK(std::abs(vb.speed - speed) <= 4 * vb.speed_std);
      CHECK(std::abs(vb.speed - speed) / speed < 0.005);
    }
  }
}

TEST_CASE("a tilted belt: speed and direction along the configured plane", "[tracking][belt_plane]") {
  const Eigen::Matrix3d R = tilt(10.0);
  const Eigen::Vector3d dir = R * Eigen::Vector3d::UnitY(), n = R * Eigen::Vector3d::UnitZ();
  for (int seed = 0; seed < 6; ++seed) {
    for (double speed : {0.0, 0.019}) {
      BeltScenario s;
      s.speed = speed;
      s.direction = dir;
      BeltGenerator gen(s, 7400u + static_cast<std::uint64_t>(seed));
      auto frames = gen.sequence(3.0);
      add_common_error(frames, n, 5e-4, 3e-4, 7500u + static_cast<std::uint64_t>(seed));
      ConveyorEstimatorParamsd p;
      p.belt_normal = 2.0 * n;  // normalised on use
      p.belt_direction = dir;
      ConveyorEstimatord est(p);
      for (const auto& f : frames) REQUIRE(est.update(test::view(f)) == TrackingStatus::Ok);
      REQUIRE(est.estimate());
      const auto& v = est.estimate()->velocity;
      INFO("seed " << seed << ", speed " << speed << ": read " << v.speed << " +- " << v.speed_std);
      CHECK(std::abs(v.velocity.dot(n)) < 1e-12);
      CHECK((v.covariance * n).norm() < 1e-15);
      CHECK(std::abs(v.speed - speed) <= 4 * v.speed_std);
      if (speed > 0) {
        CHECK(v.moving);
        CHECK(std::abs(v.speed - speed) / speed < 0.005);
        CHECK((v.direction - dir).norm() < 0.01);
        // Predictions follow the tilted plane: 2 s ahead is 2·v along the belt direction.
        for (const auto& tr : est.tracker().slots()) {
          if (tr.id == 0 || tr.state != TrackState::Confirmed) continue;
          const auto now = est.predict(tr.id, tr.last_seen);
          const auto later = est.predict(tr.id, tr.last_seen + 2.0);
          REQUIRE((now && later));
          CHECK(((later->position - now->position) - 2.0 * v.velocity).norm() < 1e-12);
          CHECK(std::abs((later->position - now->position).dot(n)) < 1e-12);
        }
      } else {
        CHECK(!v.moving);
        CHECK((v.direction - dir).norm() < 1e-12);
      }
    }
  }
  // With the default (wrong) normal the same tilted belt reads only its horizontal part.
  BeltScenario s;
  s.direction = dir;
  BeltGenerator gen(s, 7600u);
  ConveyorEstimatord est;
  for (const auto& f : gen.sequence(3.0)) REQUIRE(est.update(test::view(f)) == TrackingStatus::Ok);
  REQUIRE(est.estimate());
  CHECK_THAT(est.estimate()->velocity.speed,
             Catch::Matchers::WithinRel(s.speed * std::cos(10.0 * pi<double> / 180.0), 0.005));
}

TEST_CASE("belt_normal is validated at configuration time", "[tracking][belt_plane]") {
  using Catch::Matchers::StartsWith;
  ConveyorEstimatorParamsd p;
  p.belt_normal.setZero();
  CHECK_THROWS_WITH(ConveyorEstimatord(p), StartsWith("params.belt_normal:"));
  p.belt_normal = Eigen::Vector3d(0, std::numeric_limits<double>::quiet_NaN(), 1);
  CHECK_THROWS_WITH(ConveyorEstimatord(p), StartsWith("params.belt_normal:"));
  p.belt_normal = Eigen::Vector3d(0, 0, std::numeric_limits<double>::infinity());
  CHECK_THROWS_WITH(ConveyorEstimatord(p), StartsWith("params.belt_normal:"));
  p.belt_normal = Eigen::Vector3d(0, -3, 0);  // the belt direction has no in-plane part
  CHECK_THROWS_WITH(ConveyorEstimatord(p), StartsWith("params.belt_direction:"));
  p.belt_normal = Eigen::Vector3d(0, 0, -1);  // either sign is a valid normal
  CHECK_NOTHROW(ConveyorEstimatord(p));
  ConsecutiveFrameParamsd c;
  c.belt_normal = Eigen::Vector3d(std::numeric_limits<double>::quiet_NaN(), 0, 1);
  CHECK_THROWS_WITH(ConsecutiveFrameVelocityd(c), StartsWith("params.belt_normal:"));
  c.belt_normal.setZero();
  CHECK_THROWS_WITH(ConsecutiveFrameVelocityd(c), StartsWith("params.belt_normal:"));
}
