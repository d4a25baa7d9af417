// Latency compensation: a frame's capture timestamp carries the camera's latency into
// the notch prediction (the intercept extrapolates from it), and the executor's
// command_lead carries the robot's tracking delay into the setpoints; both measured
// against the belt's ground truth at t1.
#include "catch.hpp"
#include "cell_loop.hpp"

using cell_loop::Loop;
using cell_loop::Timing;

namespace {
double worst(const std::vector<double>& v) {
  double w = 0;
  for (double x : v) w = std::max(w, x);
  return w;
}
}  // namespace

TEST_CASE("a 66 ms camera latency costs nothing at t1 when frames carry their capture time",
          "[execution][latency]") {
  const Timing timing = GENERATE(Timing::Thesis, Timing::JointLimits);
  Loop on_time(timing, 0.002);
  REQUIRE(on_time.run(1, 200));
  Loop late(timing, 0.002);
  late.observation_age = 0.066;  // a RealSense colour stream's latency (docs/execution.md)
  REQUIRE(late.run(1, 200));
  Loop arrival(timing, 0.002);  // the same frames stamped with their arrival time
  arrival.observation_age = 0.066;
  arrival.stamp_with_arrival = true;
  REQUIRE(arrival.run(1, 200));
  REQUIRE(!late.t1_error.empty());
  // belt travel in 66 ms at 0.019 m/s: 1.25 mm
  CHECK(worst(late.t1_error) < 1e-4);
  CHECK(worst(late.t1_error) < worst(on_time.t1_error) + 1e-5);
  CHECK(worst(arrival.t1_error) == Approx(0.019 * 0.066).margin(1e-4));
}

TEST_CASE("command_lead compensates a robot that lags its setpoints", "[execution][latency]") {
  const double lag =
      0.05;  // s, a servoj lookahead's delay (Universal_Robots_Client_Library #86: ~34 ms at 0.03 s)
  Loop uncompensated(Timing::Thesis, 0.002, lag);
  REQUIRE(uncompensated.run(1, 200));
  Loop compensated(Timing::Thesis, 0.002, lag, lag);
  REQUIRE(compensated.run(1, 200));
  // the descent brakes at 0.5 m/s² into t1: 50 ms late is ½·0.5·0.05² ≈ 0.6 mm above the touchdown point
  CHECK(worst(uncompensated.t1_error) > 4e-4);
  CHECK(worst(compensated.t1_error) < 2e-4);
}
