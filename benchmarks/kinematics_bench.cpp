// UR10 kinematics (thesis ch. 5): FK + geometric Jacobian and inverse kinematics,
// stackpick against Orocos KDL on the same configurations and targets.
//
// Before any timing, when KDL is available, this program checks that both libraries
// compute the same thing: FK and Jacobian equal to 1e-12 on random configurations, for
// the UR10 with a tool from a standard-DH table and for the same arm from a modified-DH
// table, and every closed-form IK solution reproduces its target. A mismatch aborts
// with a message (KDL is linked only into benchmarks, so these agreement checks live
// here rather than in tests/kinematics).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include <stackpick/geometry/so3.hpp>
#include <stackpick/kinematics/ur.hpp>
#include <stackpick/kinematics/ur_ik.hpp>

#include "bench_main.hpp"

#if defined(STACKPICK_HAVE_KDL)
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_nr_jl.hpp>
#include <kdl/chainiksolvervel_pinv.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#endif

namespace {
using namespace stackpick;

constexpr int kCount = 1024;  // configurations / targets cycled through

// The thesis's UR10 with a suction gripper 0.2 m out, turned about the flange axis.
UrChain bench_chain() {
  UrChain c = ur10();
  c.set_tool(make_pose(exp_so3(Eigen::Vector3d(0.05, -0.1, 0.3)), Eigen::Vector3d(0.01, 0.0, 0.2), "tool"));
  return c;
}

struct Data {
  UrChain chain = bench_chain();
  std::vector<UrChain::JointVector> q;      // random configurations
  std::vector<UrChain::JointVector> seeds;  // q + up to ±0.2 rad per joint
  std::vector<Posed> targets;               // FK(q)
  Data() {
    std::mt19937_64 g(7);
    std::uniform_real_distribution<double> u(-pi<double>, pi<double>), n(-0.2, 0.2);
    for (int i = 0; i < kCount; ++i) {
      UrChain::JointVector qi;
      for (int j = 0; j < 6; ++j) qi(j) = u(g);
      UrChain::JointVector s = qi;
      for (int j = 0; j < 6; ++j) s(j) += n(g);
      q.push_back(qi);
      seeds.push_back(s);
      targets.push_back(chain.forward(qi));
    }
  }
};
const Data& data() {
  static const Data d;
  return d;
}

void BM_Stackpick_Fk(benchmark::State& state) {
  const Data& d = data();
  std::size_t i = 0;
  for (auto _ : state) {
    Posed T = d.chain.forward(d.q[i & (kCount - 1)]);
    benchmark::DoNotOptimize(T);
    ++i;
  }
}
BENCHMARK(BM_Stackpick_Fk);

void BM_Stackpick_FkJacobian(benchmark::State& state) {
  const Data& d = data();
  std::size_t i = 0;
  Posed T;
  UrChain::Jacobian J;
  for (auto _ : state) {
    d.chain.forward_and_jacobian(d.q[i & (kCount - 1)], T, J);
    benchmark::DoNotOptimize(T);
    benchmark::DoNotOptimize(J);
    ++i;
  }
}
BENCHMARK(BM_Stackpick_FkJacobian);

void BM_Stackpick_FkJacobianFloat(benchmark::State& state) {
  const Data& d = data();
  const UrChainf chain = ur10<float>();
  std::vector<UrChainf::JointVector> qf;
  for (const auto& q : d.q) qf.push_back(q.cast<float>());
  std::size_t i = 0;
  Posef T;
  UrChainf::Jacobian J;
  for (auto _ : state) {
    chain.forward_and_jacobian(qf[i & (kCount - 1)], T, J);
    benchmark::DoNotOptimize(T);
    benchmark::DoNotOptimize(J);
    ++i;
  }
}
BENCHMARK(BM_Stackpick_FkJacobianFloat);

void BM_Stackpick_IkAll(benchmark::State& state) {
  const Data& d = data();
  const UrInverseKinematicsd ik(d.chain);
  std::size_t i = 0;
  for (auto _ : state) {
    IkSolutionsd s = ik.solve(d.targets[i & (kCount - 1)]);
    benchmark::DoNotOptimize(s);
    ++i;
  }
}
BENCHMARK(BM_Stackpick_IkAll);

void BM_Stackpick_IkNearest(benchmark::State& state) {
  const Data& d = data();
  const UrInverseKinematicsd ik(d.chain);
  std::size_t i = 0;
  for (auto _ : state) {
    auto q = ik.nearest(d.targets[i & (kCount - 1)], d.seeds[i & (kCount - 1)]);
    benchmark::DoNotOptimize(q);
    ++i;
  }
}
BENCHMARK(BM_Stackpick_IkNearest);

#if defined(STACKPICK_HAVE_KDL)
KDL::Frame to_kdl(const Posed& T) {
  return KDL::Frame(
      KDL::Rotation(T(0, 0), T(0, 1), T(0, 2), T(1, 0), T(1, 1), T(1, 2), T(2, 0), T(2, 1), T(2, 2)),
      KDL::Vector(T(0, 3), T(1, 3), T(2, 3)));
}
Posed from_kdl(const KDL::Frame& F) {
  Posed T = Posed::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = F.M(static_cast<unsigned>(r), static_cast<unsigned>(c));
    T.translation()(r) = F.p(static_cast<unsigned>(r));
  }
  return T;
}
KDL::JntArray to_kdl(const UrChain::JointVector& q) {
  KDL::JntArray a(6);
  for (unsigned j = 0; j < 6; ++j) a(j) = q(static_cast<Eigen::Index>(j));
  return a;
}

// A standard-DH chain as KDL segments: Rz(q) · DH(a, α, d, θ₀), then the tool.
KDL::Chain kdl_chain_standard(const UrChain& c) {
  KDL::Chain k;
  for (const auto& r : c.dh())
    k.addSegment(
        KDL::Segment(KDL::Joint(KDL::Joint::RotZ), KDL::Frame::DH(r.a, r.alpha, r.d, r.theta_offset)));
  k.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::None), to_kdl(c.flange_T_tool())));
  return k;
}

// A modified-DH chain as KDL segments: fixed Rx(αᵢ₋₁) Tx(aᵢ₋₁), then Rz(q + θ₀) Tz(d).
KDL::Chain kdl_chain_modified(const UrChain& c) {
  KDL::Chain k;
  for (const auto& r : c.dh()) {
    k.addSegment(
        KDL::Segment(KDL::Joint(KDL::Joint::None), KDL::Frame::DH_Craig1989(r.a, r.alpha, 0.0, 0.0)));
    k.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotZ),
                              KDL::Frame(KDL::Rotation::RotZ(r.theta_offset), KDL::Vector(0, 0, r.d))));
  }
  k.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::None), to_kdl(c.flange_T_tool())));
  return k;
}

[[noreturn]] void mismatch(const char* what, double err) {
  std::fprintf(stderr, "kinematics_bench: %s disagrees with KDL (max error %.3g > 1e-12): aborting\n", what,
               err);
  std::abort();
}

// FK and Jacobian of @p c against KDL's on random configurations; returns the worst errors.
void check_chain(const UrChain& c, const KDL::Chain& k, const char* label) {
  KDL::ChainFkSolverPos_recursive fk(k);
  KDL::ChainJntToJacSolver jac(k);
  std::mt19937_64 g(11);
  std::uniform_real_distribution<double> u(-2 * pi<double>, 2 * pi<double>);
  double fk_err = 0, jac_err = 0;
  for (int i = 0; i < 10000; ++i) {
    UrChain::JointVector q;
    for (int j = 0; j < 6; ++j) q(j) = u(g);
    const KDL::JntArray kq = to_kdl(q);
    KDL::Frame F;
    KDL::Jacobian J(6);
    fk.JntToCart(kq, F);
    jac.JntToJac(kq, J);
    Posed T;
    UrChain::Jacobian Jo;
    c.forward_and_jacobian(q, T, Jo);
    fk_err = std::max(fk_err, (T.matrix() - from_kdl(F).matrix()).cwiseAbs().maxCoeff());
    jac_err = std::max(jac_err, (Jo - J.data).cwiseAbs().maxCoeff());
  }
  std::printf("KDL agreement, %-28s FK %.2e, Jacobian %.2e (10000 random q in [-2pi, 2pi])\n", label, fk_err,
              jac_err);
  if (!(fk_err <= 1e-12)) mismatch("FK", fk_err);
  if (!(jac_err <= 1e-12)) mismatch("Jacobian", jac_err);
}

bool check_against_kdl() {
  const UrChain c = bench_chain();
  check_chain(c, kdl_chain_standard(c), "UR10 + tool, standard DH:");
  // The same arm as a modified-DH table: rows (aᵢ₋₁, αᵢ₋₁, dᵢ, θᵢ) and UR's a6 = α6 = 0.
  std::array<DhParametersd, 6> mdh;
  for (std::size_t i = 0; i < 6; ++i)
    mdh[i] = {i == 0 ? 0.0 : c.dh()[i - 1].a, i == 0 ? 0.0 : c.dh()[i - 1].alpha, c.dh()[i].d,
              c.dh()[i].theta_offset};
  const UrChain m(mdh, DhConvention::Modified, c.limits(), c.flange_T_tool());
  check_chain(m, kdl_chain_modified(m), "UR10 + tool, modified DH:");
  check_chain(m, kdl_chain_standard(c), "modified vs KDL standard:");
  // IK: every closed-form solution reproduces its target through KDL's FK.
  KDL::Chain k = kdl_chain_standard(c);
  KDL::ChainFkSolverPos_recursive fk(k);
  const UrInverseKinematicsd ik(c);
  const Data& d = data();
  double ik_err = 0;
  int solutions = 0;
  for (const Posed& T : d.targets)
    for (const auto& s : ik.solve(T)) {
      KDL::Frame F;
      fk.JntToCart(to_kdl(s), F);
      ik_err = std::max(ik_err, (from_kdl(F).matrix() - T.matrix()).cwiseAbs().maxCoeff());
      ++solutions;
    }
  std::printf(
      "KDL agreement, closed-form IK:            max |FK_kdl(IK(T)) - T| %.2e over %d solutions of %d "
      "targets\n",
      ik_err, solutions, kCount);
  if (!(ik_err <= 1e-10)) mismatch("IK round trip through KDL FK", ik_err);
  // How KDL's iterative solver fares on the same targets and seeds (for the docs).
  KDL::ChainIkSolverVel_pinv vel(k);
  const KDL::JntArray lo = to_kdl(c.limits().lower), hi = to_kdl(c.limits().upper);
  KDL::ChainIkSolverPos_NR_JL nr(k, lo, hi, fk, vel, 100, 1e-6);
  int ok = 0;
  double kdl_err = 0;
  for (int i = 0; i < kCount; ++i) {
    KDL::JntArray out(6);
    const int rc = nr.CartToJnt(to_kdl(d.seeds[static_cast<std::size_t>(i)]),
                                to_kdl(d.targets[static_cast<std::size_t>(i)]), out);
    if (rc >= 0) {
      ++ok;
      KDL::Frame F;
      fk.JntToCart(out, F);
      kdl_err = std::max(
          kdl_err,
          (from_kdl(F).matrix() - d.targets[static_cast<std::size_t>(i)].matrix()).cwiseAbs().maxCoeff());
    }
  }
  std::printf(
      "KDL ChainIkSolverPos_NR_JL (eps 1e-6, 100 iterations), seeds within 0.2 rad: %d/%d converged, "
      "max pose error %.2e\n\n",
      ok, kCount, kdl_err);
  return true;
}
// Runs before main(), hence before any timing.
[[maybe_unused]] const bool kdl_checked = check_against_kdl();

void BM_Kdl_Fk(benchmark::State& state) {
  const Data& d = data();
  const KDL::Chain k = kdl_chain_standard(d.chain);
  KDL::ChainFkSolverPos_recursive fk(k);
  std::vector<KDL::JntArray> q;
  for (const auto& qi : d.q) q.push_back(to_kdl(qi));
  std::size_t i = 0;
  KDL::Frame F;
  for (auto _ : state) {
    fk.JntToCart(q[i & (kCount - 1)], F);
    benchmark::DoNotOptimize(F);
    ++i;
  }
}
BENCHMARK(BM_Kdl_Fk);

void BM_Kdl_FkJacobian(benchmark::State& state) {
  const Data& d = data();
  const KDL::Chain k = kdl_chain_standard(d.chain);
  KDL::ChainFkSolverPos_recursive fk(k);
  KDL::ChainJntToJacSolver jac(k);
  std::vector<KDL::JntArray> q;
  for (const auto& qi : d.q) q.push_back(to_kdl(qi));
  std::size_t i = 0;
  KDL::Frame F;
  KDL::Jacobian J(6);
  for (auto _ : state) {
    fk.JntToCart(q[i & (kCount - 1)], F);
    jac.JntToJac(q[i & (kCount - 1)], J);
    benchmark::DoNotOptimize(F);
    benchmark::DoNotOptimize(J.data);
    ++i;
  }
}
BENCHMARK(BM_Kdl_FkJacobian);

void BM_Kdl_IkNrJl(benchmark::State& state) {
  const Data& d = data();
  const KDL::Chain k = kdl_chain_standard(d.chain);
  KDL::ChainFkSolverPos_recursive fk(k);
  KDL::ChainIkSolverVel_pinv vel(k);
  KDL::ChainIkSolverPos_NR_JL nr(k, to_kdl(d.chain.limits().lower), to_kdl(d.chain.limits().upper), fk, vel,
                                 100, 1e-6);
  std::vector<KDL::JntArray> seeds;
  std::vector<KDL::Frame> targets;
  for (int i = 0; i < kCount; ++i) {
    seeds.push_back(to_kdl(d.seeds[static_cast<std::size_t>(i)]));
    targets.push_back(to_kdl(d.targets[static_cast<std::size_t>(i)]));
  }
  std::size_t i = 0;
  KDL::JntArray out(6);
  for (auto _ : state) {
    const int rc = nr.CartToJnt(seeds[i & (kCount - 1)], targets[i & (kCount - 1)], out);
    benchmark::DoNotOptimize(rc);
    benchmark::DoNotOptimize(out.data);
    ++i;
  }
}
BENCHMARK(BM_Kdl_IkNrJl);
#endif
}  // namespace

STACKPICK_BENCH_RATIO("UR10 FK: KDL ChainFkSolverPos_recursive / ours", "BM_Kdl_Fk", "BM_Stackpick_Fk");
STACKPICK_BENCH_RATIO("UR10 FK+Jacobian: KDL FkPos+JntToJac / ours", "BM_Kdl_FkJacobian",
                      "BM_Stackpick_FkJacobian");
STACKPICK_BENCH_RATIO("UR10 IK: KDL NR_JL (1 sol.) / ours nearest-seed", "BM_Kdl_IkNrJl",
                      "BM_Stackpick_IkNearest");
STACKPICK_BENCH_RATIO("UR10 IK: KDL NR_JL (1 sol.) / ours all 8", "BM_Kdl_IkNrJl", "BM_Stackpick_IkAll");
STACKPICK_BENCH_MAIN()
