// Closed-form UR IK: FK(IK(T)) = T over all solutions, 8 solutions for generic poses,
// the generating configuration among them, nearest-seed continuity on long linear moves
// (no 2π wrist flips), the wrist singularity, limits, unreachable and bad input.
#include <cmath>

#include <stackpick/geometry/so3.hpp>
#include <stackpick/kinematics/ur.hpp>
#include <stackpick/kinematics/ur_ik.hpp>

#include "catch.hpp"
#include "random.hpp"

using namespace stackpick;

namespace {

template <typename S>
Eigen::Matrix<S, 6, 1> random_q(test::Random& rng, double range) {
  Eigen::Matrix<S, 6, 1> q;
  for (int i = 0; i < 6; ++i) q(i) = S(rng.uniform(-range, range));
  return q;
}

template <typename S>
S pose_error(const Pose<S>& A, const Pose<S>& B) {
  return (A.matrix() - B.matrix()).cwiseAbs().maxCoeff();
}

// Largest |a − b| modulo 2π over the joints.
template <typename S>
S angular_distance(const Eigen::Matrix<S, 6, 1>& a, const Eigen::Matrix<S, 6, 1>& b) {
  S m = 0;
  for (int i = 0; i < 6; ++i) m = std::max(m, std::abs(std::remainder(a(i) - b(i), S(2) * pi<S>)));
  return m;
}

Posed gripper() {
  return make_pose(exp_so3(Eigen::Vector3d(0.1, -0.25, 0.4)), Eigen::Vector3d(0.0, 0.03, 0.21), "gripper");
}

}  // namespace

TEST_CASE("IK round trip over all solutions to 1e-10, every preset, with and without a tool",
          "[kinematics][ik]") {
  test::Random rng(501);
  const UrChain presets[] = {ur3(), ur5(), ur10(), ur10e()};
  double worst = 0.0;
  int generic = 0, eight = 0, found_source = 0;
  for (UrChain chain : presets) {
    for (int with_tool = 0; with_tool < 2; ++with_tool) {
      if (with_tool) chain.set_tool(gripper());
      const UrInverseKinematicsd ik(chain);
      for (int k = 0; k < 2500; ++k) {
        const UrChain::JointVector q = random_q<double>(rng, 2 * pi<double>);
        const Posed T = chain.forward(q);
        const IkSolutionsd sols = ik.solve(T);
        REQUIRE(sols.size() >= 1);
        bool has_source = false;
        for (const auto& s : sols) {
          const double err = pose_error(chain.forward(s), T);
          worst = std::max(worst, err);
          REQUIRE(err < 1e-10);
          REQUIRE(chain.within_limits(s));
          // solve() wraps to the equivalent value nearest 0: the principal value.
          REQUIRE(s.cwiseAbs().maxCoeff() <= pi<double> + 1e-12);
          if (angular_distance<double>(s, q) < 1e-7) has_source = true;
        }
        // Every branch exists when the 2R sub-chain reaches for every wrist choice: with
        // w = sqrt(|p5 - o1|^2 - d4^2), the shoulder-elbow distance of any branch lies in
        // [w - d5, w + d5] (z1 is normal to the arm plane, z4 in it), so w within
        // [|a2| - |a3| + d5, |a2| + |a3| - d5] (with margins) gives all 8; away from the
        // singular sets they are distinct and one of them is the source q.
        const auto& dh = chain.dh();
        const Posed flange = chain.forward_flange(q);
        const Eigen::Vector3d p5 = flange.translation() - dh[5].d * flange.linear().col(2);
        const double w = std::sqrt((p5 - Eigen::Vector3d(0, 0, dh[0].d)).squaredNorm() - dh[3].d * dh[3].d);
        const double a2 = std::abs(dh[1].a), a3 = std::abs(dh[2].a), d5 = dh[4].d;
        const bool all_branches = w > a2 - a3 + d5 + 0.01 && w < a2 + a3 - d5 - 0.01 &&
                                  std::abs(std::sin(q(4))) > 1e-2 && std::abs(std::sin(q(2))) > 1e-2;
        if (all_branches) {
          ++generic;
          if (sols.size() == 8) ++eight;
        }
        if (std::abs(std::sin(q(4))) > 1e-3 && std::abs(std::sin(q(2))) > 1e-3) {
          REQUIRE(has_source);
          ++found_source;
        }
      }
    }
  }
  CHECK(worst < 1e-10);
  CHECK(eight == generic);
  CHECK(generic > 5000);  // most of the 20000 random poses
  CHECK(found_source > 15000);
  INFO("worst round-trip error " << worst);
}

TEST_CASE("IK round trip with theta offsets in the DH table", "[kinematics][ik]") {
  // The same UR10 with θ offsets folded into the table: joint zero moves, geometry does not.
  const UrChain base = ur10();
  auto dh = base.dh();
  const double off[6] = {0.3, -pi<double> / 2, 0.2, -pi<double> / 2, 1.0, -2.5};
  for (std::size_t i = 0; i < 6; ++i) dh[i].theta_offset = off[i];
  const UrChain chain(dh, DhConvention::Standard, base.limits(), gripper());
  const UrInverseKinematicsd ik(chain);
  test::Random rng(502);
  for (int k = 0; k < 2000; ++k) {
    const UrChain::JointVector q = random_q<double>(rng, pi<double>);
    const Posed T = chain.forward(q);
    const IkSolutionsd sols = ik.solve(T);
    REQUIRE(!sols.empty());
    for (const auto& s : sols) REQUIRE(pose_error(chain.forward(s), T) < 1e-10);
    const auto n = ik.nearest(T, q);
    REQUIRE(n);
    REQUIRE((*n - q).cwiseAbs().maxCoeff() < 1e-7);
  }
}

TEST_CASE("ik_nearest returns the seed's own configuration, 2pi choice included", "[kinematics][ik]") {
  test::Random rng(503);
  const UrChain chain = ur10();
  const UrInverseKinematicsd ik(chain);
  for (int k = 0; k < 3000; ++k) {
    // Over the full ±2π range: a seed at q5 = 5 must get 5, not 5 − 2π.
    const UrChain::JointVector q = random_q<double>(rng, 2 * pi<double>);
    // Away from singularities (where sibling solutions come close to each other).
    if (std::abs(std::sin(q(4))) < 0.2 || std::abs(std::sin(q(2))) < 0.2) continue;
    const UrChain::JointVector seed = q + random_q<double>(rng, 0.02);
    const auto n = ik.nearest(chain.forward(q), seed);
    REQUIRE(n);
    REQUIRE((*n - q).cwiseAbs().maxCoeff() < 1e-8);
  }
  // The free-function forms agree with the solver.
  const UrChain::JointVector q = (UrChain::JointVector() << 0.4, -1.2, 1.5, -1.9, -1.57, 0.3).finished();
  const auto a = ik_nearest(chain, chain.forward(q), q);
  REQUIRE(a);
  CHECK((*a - q).norm() < 1e-9);
  CHECK(ik_solutions(chain, chain.forward(q)).size() == 8);
}

TEST_CASE("ik_nearest is the minimum over all solutions and all their 2pi-equivalents in the limits",
          "[kinematics][ik]") {
  // Brute force: every solution of solve(), every joint shifted by −4π..4π, kept when
  // inside the limits; the distance to the seed is minimised over all combinations.
  const UrChain chain = ur10();
  const UrInverseKinematicsd ik(chain);
  test::Random rng(509);
  for (int k = 0; k < 300; ++k) {
    const UrChain::JointVector q = random_q<double>(rng, pi<double>);
    const UrChain::JointVector seed = random_q<double>(rng, 2 * pi<double>);
    const Posed T = chain.forward(q);
    const auto n = ik.nearest(T, seed);
    REQUIRE(n);
    double best = HUGE_VAL;
    for (const auto& s : ik.solve(T, seed(5))) {
      double d2 = 0;
      for (int i = 0; i < 6; ++i) {
        double joint_best = HUGE_VAL;
        for (int m = -2; m <= 2; ++m) {
          const double v = s(i) + 2 * pi<double> * m;
          if (v >= chain.limits().lower(i) && v <= chain.limits().upper(i))
            joint_best = std::min(joint_best, (v - seed(i)) * (v - seed(i)));
        }
        d2 += joint_best;
      }
      best = std::min(best, d2);
    }
    REQUIRE(chain.within_limits(*n));
    REQUIRE(pose_error(chain.forward(*n), T) < 1e-10);
    REQUIRE((*n - seed).squaredNorm() == Approx(best).epsilon(1e-12));
  }
}

TEST_CASE("Sampled long linear moves stay joint-continuous with ik_nearest (no 2pi wrist flips)",
          "[kinematics][ik]") {
  UrChain chain = ur10();
  // A suction gripper 0.2 m out along the flange axis, turned 0.3 rad about it.
  chain.set_tool(make_pose(exp_so3(Eigen::Vector3d(0, 0, 0.3)), Eigen::Vector3d(0, 0, 0.2), "gripper"));
  const UrInverseKinematicsd ik(chain);
  test::Random rng(504);
  int seam_crossings = 0;
  for (int path = 0; path < 40; ++path) {
    // A pick-like move: tool pointing down, from one point of the annulus 0.6..0.85 m
    // around the base to another up to 80° away (0.8 m chords), while the tool turns by
    // ±2 rad about its axis: inside the workspace and away from the singular sets.
    const double az0 = rng.uniform(-pi<double>, pi<double>);
    const double az1 = az0 + rng.uniform(0.6, 1.4) * (rng.integer(0, 1) ? 1 : -1);
    const double r0 = rng.uniform(0.6, 0.85), r1 = rng.uniform(0.6, 0.85);
    const Eigen::Vector3d p0(r0 * std::cos(az0), r0 * std::sin(az0), rng.uniform(-0.1, 0.4));
    const Eigen::Vector3d p1(r1 * std::cos(az1), r1 * std::sin(az1), rng.uniform(-0.1, 0.4));
    const Eigen::Matrix3d down = Eigen::AngleAxisd(pi<double>, Eigen::Vector3d::UnitX()).toRotationMatrix();
    Posed T0 = Posed::Identity();
    T0.linear() = down;
    T0.translation() = p0;
    const IkSolutionsd start = ik.solve(T0);
    REQUIRE(!start.empty());
    UrChain::JointVector q = start[rng.integer(0, start.size() - 1)];
    // Turn the start about the tool axis so that q6 sits 0.3 rad short of the ±π seam
    // in the direction of the turn: its principal value must wrap on the way.
    // ±2 rad: more than the ≤ 1.4 rad the base azimuth change can take back from q6.
    const double turn = (path % 2 ? 2.0 : -2.0);
    const double q6_start = (turn > 0 ? 1.0 : -1.0) * (pi<double> - 0.3);
    const double yaw0 = q6_start - q(5);
    q(5) = q6_start;
    T0.linear() = T0.linear() * Eigen::AngleAxisd(yaw0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    REQUIRE(pose_error(chain.forward(q), T0) < 1e-10);
    const int steps = 800;
    double max_step = 0.0;
    bool crossed = false;
    for (int s = 1; s <= steps; ++s) {
      const double t = double(s) / steps;
      Posed T = T0;
      T.translation() = (1 - t) * p0 + t * p1;
      T.linear() = T0.linear() * Eigen::AngleAxisd(turn * t, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const auto next = ik.nearest(T, q);
      REQUIRE(next);
      REQUIRE(pose_error(chain.forward(*next), T) < 1e-10);
      max_step = std::max(max_step, (*next - q).cwiseAbs().maxCoeff());
      // The principal-value answer of the same branch jumps by 2π here.
      for (const auto& c : ik.solve(T))
        if (angular_distance<double>(c, *next) < 1e-9 && (c - *next).cwiseAbs().maxCoeff() > 1.0)
          crossed = true;
      q = *next;
    }
    // 1 mm steps away from singularities move no joint by more than a few mrad.
    CHECK(max_step < 0.02);
    seam_crossings += crossed;
  }
  CHECK(seam_crossings == 40);
}

TEST_CASE("Wrist singularity: q6 kept at the seed's, q2..q4 solved for it", "[kinematics][ik]") {
  // At sin q5 = 0 the wrist-3 axis is parallel to the shoulder, elbow and wrist-1 axes
  // (four parallel axes, a one-parameter family of solutions): the solver keeps q6 at
  // the hint and solves q2, q3, q4 for it.
  const UrChain chain = ur10();
  const UrInverseKinematicsd ik(chain);
  test::Random rng(505);
  int hinted = 0, nearest_kept = 0;
  for (int k = 0; k < 500; ++k) {
    UrChain::JointVector q = random_q<double>(rng, pi<double>);
    q(4) = (k % 2) ? 0.0 : pi<double>;  // both singular sets (q5 = 0, π)
    const Posed T = chain.forward(q);
    UrChain::JointVector seed = q;
    seed(5) = q(5) + rng.uniform(-0.2, 0.2);
    const IkSolutionsd all = ik.solve(T, seed(5));
    bool has_hinted = false;
    for (const auto& c : all) {
      REQUIRE(pose_error(chain.forward(c), T) < 1e-10);
      const bool singular_branch = std::abs(std::sin(c(4))) < 1e-9;
      if (singular_branch) REQUIRE(std::abs(std::remainder(c(5) - seed(5), 2 * pi<double>)) < 1e-12);
      if (singular_branch && std::abs(std::remainder(c(0) - q(0), 2 * pi<double>)) < 1e-9) has_hinted = true;
    }
    hinted += has_hinted;
    // Two θ5 choices of the singular shoulder branch coincide and are listed once.
    CHECK(all.size() <= 6);
    const auto n = ik.nearest(T, seed);
    REQUIRE(n.has_value() == !all.empty());
    if (!n) continue;
    REQUIRE(pose_error(chain.forward(*n), T) < 1e-10);
    if (std::abs(std::sin((*n)(4))) < 1e-9) {
      CHECK((*n)(5) == Approx(seed(5)).margin(1e-12));
      ++nearest_kept;
    }
  }
  // The hint can push the 2R sub-chain out of reach near the workspace boundary; that
  // is rare for hints within 0.2 rad of a reachable configuration's q6.
  CHECK(hinted > 450);
  CHECK(nearest_kept > 400);
}

TEST_CASE("Elbow and shoulder boundaries: straight elbow and r = d4", "[kinematics][ik]") {
  const UrChain chain = ur10();
  const UrInverseKinematicsd ik(chain);
  test::Random rng(506);
  for (int k = 0; k < 500; ++k) {
    UrChain::JointVector q = random_q<double>(rng, pi<double>);
    q(2) = 0.0;  // elbow straight: c3 = 1 exactly, a few ulps outside after FK
    const Posed T = chain.forward(q);
    const IkSolutionsd all = ik.solve(T);
    REQUIRE(!all.empty());
    for (const auto& sol : all) REQUIRE(pose_error(chain.forward(sol), T) < 1e-9);
  }
  // Beyond reach: the wrist centre 2 m out.
  Posed far = chain.forward(UrChain::JointVector::Zero());
  far.translation() = Eigen::Vector3d(2.0, 0.3, 0.2);
  CHECK(ik.solve(far).empty());
  CHECK_FALSE(ik.nearest(far, UrChain::JointVector::Zero()));
  // Inside the shoulder cylinder r < d4 around the base axis.
  Posed inside = Posed::Identity();
  inside.translation() = Eigen::Vector3d(0.02, 0.01, 0.5);
  CHECK(ik.solve(inside).empty());
}

TEST_CASE("Joint limits: solutions outside are dropped or wrapped inside", "[kinematics][ik]") {
  const UrChain ur = ur10();
  JointLimits<6> lim = ur.limits();
  lim.lower << -1.0, -pi<double>, -pi<double>, -pi<double>, -pi<double>, 2.0;
  lim.upper << 1.0, 0.0, pi<double>, pi<double>, pi<double>, 2.0 + 2 * pi<double> - 0.1;
  const UrChain chain(ur.dh(), DhConvention::Standard, lim);
  const UrInverseKinematicsd ik(chain);
  const UrInverseKinematicsd ik_full(ur);
  test::Random rng(507);
  int fewer = 0;
  for (int k = 0; k < 1000; ++k) {
    const UrChain::JointVector q = random_q<double>(rng, pi<double>);
    const Posed T = ur.forward(q);
    const IkSolutionsd all = ik.solve(T);
    const IkSolutionsd full = ik_full.solve(T);
    // Each limited solution is a full solution modulo 2π, and within the limits.
    for (const auto& s : all) {
      REQUIRE(chain.within_limits(s));
      REQUIRE(pose_error(chain.forward(s), T) < 1e-10);
      bool match = false;
      for (const auto& f : full) match = match || angular_distance<double>(s, f) < 1e-9;
      REQUIRE(match);
    }
    // Every full solution whose joints fit the limits modulo 2π appears.
    int expected = 0;
    for (const auto& f : full) {
      bool fits = true;
      for (int i = 0; i < 6; ++i)
        fits = fits &&
               detail::kin::nearest_equivalent<double>(f(i), 0.0, lim.lower(i), lim.upper(i)).has_value();
      expected += fits;
    }
    REQUIRE(all.size() == expected);
    if (all.size() < full.size()) ++fewer;
  }
  CHECK(fewer > 100);
}

TEST_CASE("Non-finite targets and seeds give no solution, not NaN", "[kinematics][ik]") {
  const UrChain chain = ur10();
  const UrInverseKinematicsd ik(chain);
  Posed T = chain.forward((UrChain::JointVector() << 0.4, -1.2, 1.5, -1.9, -1.57, 0.3).finished());
  UrChain::JointVector seed = UrChain::JointVector::Zero();
  CHECK(ik.solve(T).size() == 8);
  seed(2) = std::nan("");
  CHECK_FALSE(ik.nearest(T, seed));
  T.translation().x() = HUGE_VAL;
  CHECK(ik.solve(T).empty());
  CHECK_FALSE(ik.nearest(T, UrChain::JointVector::Zero()));
}

TEST_CASE("Chains without the UR geometry are rejected at construction", "[kinematics][ik]") {
  const UrChain ur = ur10();
  auto reject = [&](auto mutate) {
    auto dh = ur.dh();
    mutate(dh);
    const UrChain c(dh, DhConvention::Standard, ur.limits());
    try {
      UrInverseKinematicsd ik(c);
      FAIL("accepted a non-UR chain");
    } catch (const InvalidArgument& e) {
      CHECK(e.argument() == "chain");
    }
  };
  using Dh = std::array<DhParametersd, 6>;
  reject([](Dh& d) { d[0].alpha = 0.0; });
  reject([](Dh& d) { d[3].a = 0.01; });
  reject([](Dh& d) { d[1].d = 0.02; });
  reject([](Dh& d) { d[2].a = 0.0; });
  reject([](Dh& d) { d[3].d = 0.0; });
  const UrChain modified(ur.dh(), DhConvention::Modified, ur.limits());
  CHECK_THROWS_AS(UrInverseKinematicsd(modified), InvalidArgument);
}

TEMPLATE_TEST_CASE("IK in float and double", "[kinematics][ik]", float, double) {
  using S = TestType;
  const SerialChain<6, S> chain = ur10<S>();
  const UrInverseKinematics<S> ik(chain);
  test::Random rng(508);
  const S tol = std::is_same<S, float>::value ? S(2e-4) : S(1e-10);
  S worst = 0;
  for (int k = 0; k < 2000; ++k) {
    const Eigen::Matrix<S, 6, 1> q = random_q<S>(rng, pi<double>);
    const Pose<S> T = chain.forward(q);
    const IkSolutions<S> all = ik.solve(T);
    REQUIRE(!all.empty());
    for (const auto& s : all) worst = std::max(worst, pose_error(chain.forward(s), T));
    REQUIRE(worst < tol);
  }
  INFO("worst " << worst);
  CHECK(worst < tol);
}

TEST_CASE("Solver tool changes follow set_tool; solve_near wraps toward the reference", "[kinematics][ik]") {
  UrChain chain = ur10();
  UrInverseKinematicsd ik(chain);
  const UrChain::JointVector q = (UrChain::JointVector() << 0.4, -1.2, 1.5, -1.9, -1.57, 0.3).finished();
  ik.set_tool(gripper());
  chain.set_tool(gripper());
  CHECK(ik.chain().flange_T_tool().isApprox(gripper()));
  const Posed T = chain.forward(q);
  const IkSolutionsd all = ik.solve(T);
  REQUIRE(all.size() == 8);
  for (const auto& s : all) CHECK(pose_error(chain.forward(s), T) < 1e-10);
  // With a reference of +5 rad on every joint, each joint of each solution is the
  // equivalent within ±2π nearest 5: no other turn inside the limits is closer.
  const IkSolutionsd near5 = ik.solve_near(T, UrChain::JointVector::Constant(5.0), 0.0);
  REQUIRE(near5.size() == 8);
  for (int k = 0; k < 8; ++k) {
    CHECK(angular_distance<double>(near5[k], all[k]) < 1e-12);
    for (int i = 0; i < 6; ++i)
      for (int m : {-1, 1}) {
        const double w = near5[k](i) + 2 * pi<double> * m;
        if (std::abs(w) <= 2 * pi<double>) CHECK(std::abs(w - 5.0) >= std::abs(near5[k](i) - 5.0));
      }
    CHECK(near5[k].maxCoeff() > 3.0);  // at least one joint moved up a turn
    CHECK(near5.branch[static_cast<std::size_t>(k)] == all.branch[static_cast<std::size_t>(k)]);
  }
  CHECK_THROWS_AS(ik.set_tool(Posed(Eigen::Scaling(2.0) * Eigen::Matrix3d::Identity())), InvalidArgument);
}
