// Blended joint moves (motion/blended_move.hpp) against closed forms: one move is its
// rest-to-rest trapezoid sample for sample; two collinear trapezoids overlapped by their
// ramp are one trapezoid over both; a reversal cannot overlap; on seeded random sequences
// every sample is within the speed and acceleration limits, positions and velocities are
// continuous, and outside the overlap windows each move is unchanged.
#include <cmath>
#include <string>
#include <type_traits>
#include <vector>

#include <stackpick/motion/blended_move.hpp>
#include <stackpick/motion/trapezoidal_profile.hpp>

#include "catch.hpp"
#include "random.hpp"

using namespace stackpick;

namespace {

template <typename S>
using V6 = Eigen::Matrix<S, 6, 1>;

/// A synchronised joint-space trapezoid (a UR movej) from a to b, sampled every dt with
/// the last sample at its duration: the layout of TransferPlan.
template <typename S>
JointSamples<S, 6> movej(const V6<S>& a, const V6<S>& b, const V6<S>& vmax, S amax, S dt) {
  const V6<S> d = b - a;
  const V6<S> g = d.cwiseAbs().cwiseMax(V6<S>::Constant(S(1e-12)));
  const TrapezoidalProfile<S> prof((vmax.array() / g.array()).minCoeff(), (amax / g.array()).minCoeff());
  JointSamples<S, 6> m;
  m.start = a;
  const S T = prof.duration();
  const int n = std::max(1, static_cast<int>(std::ceil(T / dt - S(1e-9))));
  for (int k = 1; k <= n; ++k) {
    const S t = k == n ? T : S(k) * dt;
    m.time.push_back(t);
    m.q.push_back(k == n ? b : V6<S>(a + d * prof.evaluate(t).s));
  }
  return m;
}

/// Joints of a move at time t (its closed form: linear between its samples, held at the ends).
template <typename S>
V6<S> at(const JointSamples<S, 6>& m, S t) {
  if (t <= S(0)) return m.start;
  if (t >= m.time.back()) return m.q.back();
  std::size_t k = 0;
  while (m.time[k] < t) ++k;
  const S t0 = k == 0 ? S(0) : m.time[k - 1];
  const V6<S> q0 = k == 0 ? m.start : m.q[k - 1];
  return q0 + (t - t0) / (m.time[k] - t0) * (m.q[k] - q0);
}

/// Largest speed and acceleration ratios of uniform samples from rest at q0 to rest.
template <typename S>
void ratios(const V6<S>& q0, const BlendedMove<S, 6>& b, const V6<S>& vmax, S amax, S dt, S& vr, S& ar) {
  vr = ar = S(0);
  V6<S> prev = q0, pv = V6<S>::Zero();
  for (const auto& q : b.q) {
    const V6<S> v = (q - prev) / dt;
    vr = std::max(vr, (v.cwiseAbs().array() / vmax.array()).maxCoeff());
    ar = std::max(ar, (v - pv).cwiseAbs().maxCoeff() / (dt * amax));
    pv = v;
    prev = q;
  }
  ar = std::max(ar, pv.cwiseAbs().maxCoeff() / (dt * amax));
}

}  // namespace

TEMPLATE_TEST_CASE("blend: a single move is its rest-to-rest trapezoid", "[blend]", double, float) {
  using S = TestType;
  const S dt = S(0.002), amax = S(5);
  const V6<S> vmax = (V6<S>() << S(2.09), S(2.09), S(3.14), S(3.14), S(3.14), S(3.14)).finished();
  const V6<S> a = (V6<S>() << S(0.1), S(-1.9), S(1.9), S(-1.57), S(-1.57), S(0)).finished();
  const V6<S> b = (V6<S>() << S(2.4), S(-1.2), S(1.1), S(-1.0), S(-1.57), S(0.5)).finished();
  const auto m = movej(a, b, vmax, amax, dt);
  BlendParams<S> p;
  p.joint_acceleration = amax;
  const auto out = blend_moves<S, 6>({m}, {}, vmax, p);
  REQUIRE(out.ok());
  const S T = m.time.back();
  const int n = static_cast<int>(std::ceil(T / dt - S(1e-9)));
  REQUIRE(out.q.size() == static_cast<std::size_t>(n));
  CHECK_THAT(double(out.duration), Catch::Matchers::WithinAbs(double(n) * double(dt), 1e-5));
  CHECK(out.duration < T + dt);
  const S tol = std::is_same<S, float>::value ? S(2e-5) : S(1e-12);
  for (int i = 0; i + 1 < n; ++i)  // on the grid: exactly the trapezoid's samples
    CHECK((out.q[static_cast<std::size_t>(i)] - m.q[static_cast<std::size_t>(i)]).cwiseAbs().maxCoeff() <=
          tol);
  CHECK(out.q.back() == b);
  S vr, ar;
  ratios(a, out, vmax, amax, dt, vr, ar);
  CHECK(vr <= S(1) + S(1e-4));
  CHECK(ar <= S(1) + (std::is_same<S, float>::value
                          ? S(0.05)
                          : S(1e-9)));  // float: second differences of rounded positions
  REQUIRE(out.end_time.size() == 1);
  CHECK(out.end_time[0] == out.duration);
  CHECK(out.overlap.empty());
}

TEST_CASE("blend: two collinear trapezoids overlapped by their ramp are one trapezoid", "[blend]") {
  const double dt = 0.002, amax = 5;
  const V6<double> vmax = V6<double>::Constant(1.0);
  const V6<double> u = (V6<double>() << 1.0, 0.5, -0.3, 0.0, 0.2, 0.1).finished();  // joint 0 leads
  const V6<double> q0 = V6<double>::Constant(0.2), q1 = q0 + 1.0 * u, q2 = q1 + 0.6 * u;
  const auto a = movej(q0, q1, vmax, amax, dt);  // cruise 1 rad/s, ramps 0.2 s, 1.2 s
  const auto b = movej(q1, q2, vmax, amax, dt);  // 0.8 s
  REQUIRE(a.time.back() == Approx(1.2));
  REQUIRE(b.time.back() == Approx(0.8));
  BlendParamsd p;
  p.joint_acceleration = amax;
  // a longer allowed overlap: the search must stop at the ramp (beyond it the sum exceeds 1 rad/s)
  for (double allowed : {0.2, 0.5}) {
    const auto out = blend_moves<double, 6>({a, b}, {allowed}, vmax, p);
    REQUIRE(out.ok());
    CHECK(out.overlap[0] == Approx(0.2).margin(1e-12));
    CHECK(out.duration == Approx(1.8).margin(1e-9));
    CHECK(out.stopped_duration == Approx(2.0).margin(1e-9));
    // closed form: one trapezoid q0 → q2 at 1 rad/s, 5 rad/s²
    const TrapezoidalProfiled whole(1.0 / 1.6, 5.0 / 1.6);
    REQUIRE(whole.duration() == Approx(1.8));
    double worst = 0;
    for (std::size_t i = 0; i < out.q.size(); ++i)
      worst =
          std::max(worst, (out.q[i] - (q0 + 1.6 * u * whole.evaluate(out.time[i]).s)).cwiseAbs().maxCoeff());
    CHECK(worst < 1e-9);
    // the hand-over is the middle of the overlap window
    CHECK(out.end_time[0] == Approx(1.1).margin(1e-9));
    CHECK(out.start_time[1] == Approx(1.0).margin(1e-9));
  }
}

TEST_CASE("blend: a reversing joint at its acceleration limit cannot overlap", "[blend]") {
  const double dt = 0.002, amax = 3;
  const V6<double> vmax = V6<double>::Constant(2.0);
  const V6<double> q0 = V6<double>::Zero();
  const V6<double> q1 = (V6<double>() << 1.0, 0.2, 0, 0, 0, 0).finished();
  const auto a = movej(q0, q1, vmax, amax, dt);
  const auto b = movej(q1, q0, vmax, amax, dt);  // straight back
  BlendParamsd p;
  p.joint_acceleration = amax;
  const auto out = blend_moves<double, 6>({a, b}, {0.5}, vmax, p);
  REQUIRE(out.ok());
  CHECK(out.overlap[0] == 0.0);  // the leading joint must stop anyway: stopping is optimal
  double vr, ar;
  ratios(q0, out, vmax, amax, dt, vr, ar);
  CHECK(vr <= 1 + 1e-9);
  CHECK(ar <= 1 + 1e-9);
  CHECK(out.q.back() == q0);
}

TEST_CASE("blend: random sequences keep the limits on every sample and the moves outside the windows",
          "[blend]") {
  test::Random rng(20261213);
  const double dt = 0.002;
  int blended = 0;
  for (int trial = 0; trial < 60; ++trial) {
    V6<double> vmax;
    for (int i = 0; i < 6; ++i) vmax(i) = rng.uniform(1.0, 3.2);
    const double amax = rng.uniform(1.5, 10.0);
    const std::size_t nm = 2 + static_cast<std::size_t>(trial % 3);
    std::vector<JointSamples<double, 6>> moves;
    std::vector<double> allowed;
    V6<double> q = V6<double>::Zero();
    for (std::size_t k = 0; k < nm; ++k) {
      V6<double> d;
      for (int i = 0; i < 6; ++i) d(i) = rng.uniform(-1.5, 1.5);
      moves.push_back(movej<double>(q, q + d, vmax, amax, dt));
      q += d;
      if (k + 1 < nm) allowed.push_back(rng.uniform(0.0, 0.6));
    }
    BlendParamsd p;
    p.joint_acceleration = amax;
    const auto out = blend_moves(moves, allowed, vmax, p);
    REQUIRE(out.ok());
    double vr, ar;
    ratios(moves[0].start, out, vmax, amax, dt, vr, ar);
    CHECK(vr <= 1 + 1e-9);
    CHECK(ar <= 1 + 1e-9);
    CHECK(out.max_speed_ratio == Approx(vr).margin(1e-9));
    CHECK(out.max_acceleration_ratio == Approx(ar).margin(1e-9));
    CHECK(out.q.back() == moves.back().q.back());
    double saved = 0;
    for (std::size_t k = 0; k + 1 < nm; ++k) {
      CHECK(out.overlap[k] <= allowed[k] + 1e-12);
      CHECK(out.end_time[k] <= out.end_time[k + 1]);
      saved += out.overlap[k];
      blended += out.overlap[k] > 0 ? 1 : 0;
    }
    CHECK(out.duration <= out.stopped_duration - saved + double(nm) * dt + 1e-9);
    // outside every window exactly one move is active: the blend is that move's own path
    for (std::size_t i = 0; i < out.q.size(); ++i) {
      const double t = out.time[i];
      std::size_t active = 0, count = 0;
      for (std::size_t k = 0; k < nm; ++k) {
        const double t0 = out.start_time[k];
        const double t1 = t0 + std::ceil(moves[k].time.back() / dt - 1e-9) * dt;
        if (t > t0 + 1e-9 && t < t1 - 1e-9) active = k, ++count;
      }
      if (count != 1) continue;
      const auto& m = moves[active];
      const double local = t - out.start_time[active];
      if (local >= m.time.back()) continue;  // the resampled last step
      CHECK((out.q[i] - at(m, local)).cwiseAbs().maxCoeff() < 1e-9);
    }
  }
  CHECK(blended > 20);  // most waypoints do blend
}

TEST_CASE("blend: the caller's predicate bounds the windows", "[blend]") {
  const double dt = 0.002, amax = 5;
  const V6<double> vmax = V6<double>::Constant(1.0);
  const V6<double> u = (V6<double>() << 1.0, 0.5, -0.3, 0.0, 0.2, 0.1).finished();
  const V6<double> q0 = V6<double>::Zero(), q1 = q0 + u, q2 = q1 + 0.6 * u;
  const auto a = movej(q0, q1, vmax, amax, dt);
  const auto b = movej(q1, q2, vmax, amax, dt);
  BlendParamsd p;
  p.joint_acceleration = amax;
  std::size_t calls = 0;
  const auto none = blend_moves<double, 6>({a, b}, {0.2}, vmax, p, [&](const V6<double>&, std::size_t w) {
    CHECK(w == 0);
    ++calls;
    return false;
  });
  REQUIRE(none.ok());
  CHECK(calls > 0);
  CHECK(none.overlap[0] == 0.0);
  CHECK(none.duration == Approx(none.stopped_duration).margin(dt + 1e-12));
  // within 0.05 rad of the waypoint (joint 0): a shorter overlap than the ramp
  const auto near = blend_moves<double, 6>({a, b}, {0.2}, vmax, p, [&](const V6<double>& q, std::size_t) {
    return (q - q1).cwiseAbs().maxCoeff() <= 0.05;
  });
  REQUIRE(near.ok());
  CHECK(near.overlap[0] > 0.0);
  CHECK(near.overlap[0] < 0.2);
  const double t0 = near.start_time[1], t1 = t0 + near.overlap[0];
  for (std::size_t i = 0; i < near.q.size(); ++i)
    if (near.time[i] >= t0 && near.time[i] <= t1) CHECK((near.q[i] - q1).cwiseAbs().maxCoeff() <= 0.05);
}

TEST_CASE("blend: malformed input is a status, bad parameters throw", "[blend]") {
  const double dt = 0.002;
  const V6<double> vmax = V6<double>::Constant(1.0);
  const V6<double> q0 = V6<double>::Zero(), q1 = V6<double>::Constant(0.3);
  const auto a = movej(q0, q1, vmax, 5.0, dt);
  auto b = movej(q1, q0, vmax, 5.0, dt);
  CHECK(blend_moves<double, 6>({}, {}, vmax).status == BlendStatus::InvalidInput);
  CHECK(blend_moves<double, 6>({a, b}, {}, vmax).status ==
        BlendStatus::InvalidInput);  // one bound per waypoint
  CHECK(blend_moves<double, 6>({a, b}, {-0.1}, vmax).status == BlendStatus::InvalidInput);  // negative bound
  CHECK(blend_moves<double, 6>({a, a}, {0.1}, vmax).status ==
        BlendStatus::InvalidInput);  // a gap between the moves
  b.time[1] = b.time[0];
  CHECK(blend_moves<double, 6>({a, b}, {0.1}, vmax).status ==
        BlendStatus::InvalidInput);  // non-increasing time
  b = movej(q1, q0, vmax, 5.0, dt);
  b.q[3](2) = std::nan("");
  CHECK(blend_moves<double, 6>({a, b}, {0.1}, vmax).status == BlendStatus::InvalidInput);
  CHECK(std::string(to_string(BlendStatus::InvalidInput)) == "invalid input");
  const std::vector<JointSamples<double, 6>> one{a};
  BlendParamsd p;
  auto call = [&](const V6<double>& v) { return blend_moves(one, std::vector<double>(), v, p); };
  p.sample_period = 0;
  CHECK_THROWS_WITH(call(vmax), Catch::Matchers::StartsWith("blend.sample_period"));
  p = BlendParamsd();
  p.joint_acceleration = -1;
  CHECK_THROWS_WITH(call(vmax), Catch::Matchers::StartsWith("blend.joint_acceleration"));
  p = BlendParamsd();
  p.candidates = 0;
  CHECK_THROWS_WITH(call(vmax), Catch::Matchers::StartsWith("blend.candidates"));
  p = BlendParamsd();
  CHECK_THROWS_WITH(call(V6<double>::Zero()), Catch::Matchers::StartsWith("max_velocity"));
}
