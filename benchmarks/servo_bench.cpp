// One Cartesian servo step for the UR10 (thesis ch. 5: FK + Jacobian + DLS), ours
// against Orocos KDL (ChainFkSolverPos_recursive + ChainIkSolverVel_wdls, whose
// CartToJnt runs ChainJntToJacSolver itself) and against a hand-written minimal
// fixed-size Eigen step, on the same seeded joint configurations.
//
// Configuration sets by κ = cond(W·J): 0 far (κ ≤ 10), 1 mid (10 < κ ≤ 100), 2 near
// (100 < κ ≤ 1000), 3 all (κ ≤ 1000, uniform joint angles: the mixture the three come
// from). The servo and KDL run on each; the worst of the three banded ratios is the
// headline. Built with the default instruction set (see scripts/bench: KDL's Eigen ABI).
//
// Before any timing, the KDL agreement check: with a huge eps every singular value is
// damped by KDL's wdls and it must equal our normal-equations DLS (thesis formula, and
// the unit-weighted form with KDL's task-space weight) to 1e-12; the program aborts
// with a message otherwise. Tests cannot do this (KDL is linked into benchmarks only).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include <stackpick/kinematics/ur.hpp>
#include <stackpick/servo/extreme_eigen.hpp>
#include <stackpick/servo/servo.hpp>

#include "bench_main.hpp"

#if defined(STACKPICK_HAVE_KDL)
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolvervel_wdls.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#endif

namespace {
using namespace stackpick;
using Vec6 = Eigen::Matrix<double, 6, 1>;

// 1024 configurations per set; twists shared by all sets.
constexpr std::size_t kCount = 1024;
struct Data {
  UrChain chain = ur10<double>();
  std::vector<Vec6> sets[4];
  std::vector<Vec6>& far_q = sets[0];
  std::vector<Vec6>& near_q = sets[2];
  std::vector<Twistd> twists;
  Posed base_T_A;
  Data() {
    std::mt19937_64 g(7);
    std::uniform_real_distribution<double> u(-3.0, 3.0), v(-0.05, 0.05);
    base_T_A = Posed::Identity();
    base_T_A.linear() = Eigen::AngleAxisd(3.141592653589793, Eigen::Vector3d::UnitX()).toRotationMatrix();
    base_T_A.translation() = Eigen::Vector3d(0.8, 0.0, 0.2);
    auto full = [&] {
      for (const auto& s : sets)
        if (s.size() < kCount) return false;
      return true;
    };
    while (!full()) {
      Vec6 q;
      for (int j = 0; j < 6; ++j) q(j) = u(g);
      const Eigen::Matrix<double, 6, 6> Jw = weight_jacobian(chain.jacobian(q), 0.5);
      Eigen::JacobiSVD<Eigen::Matrix<double, 6, 6>> svd(Jw);
      const double k = svd.singularValues()(0) / svd.singularValues()(5);
      if (!(k <= 1000)) continue;
      const int band = k <= 10 ? 0 : k <= 100 ? 1 : 2;
      if (sets[band].size() < kCount) sets[band].push_back(q);
      if (sets[3].size() < kCount) sets[3].push_back(q);
    }
    for (std::size_t i = 0; i < kCount; ++i)
      twists.emplace_back(Eigen::Vector3d(v(g), v(g), v(g)), Eigen::Vector3d(v(g), v(g), v(g)) * 4.0);
  }
};
const Data& data() {
  static const Data d;
  return d;
}

// The hand-written minimal step: UR10 standard DH written out for six joints, the
// geometric Jacobian from the joint axes, then (JᵀJ + λ²I) q̇ = JᵀV by a fixed 6×6 LLT.
// No checks, no limits, no measure: the floor a library step can be compared with.
struct MinimalUr10 {
  static constexpr double a[6] = {0, -0.612, -0.5723, 0, 0, 0};
  static constexpr double d[6] = {0.1273, 0, 0, 0.163941, 0.1157, 0.0922};
  static constexpr double ca[6] = {0, 1, 1, 0, 0, 1};
  static constexpr double sa[6] = {1, 0, 0, 1, -1, 0};
  static Vec6 step(const Vec6& q, const Vec6& V, double lambda_sq) {
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    Eigen::Matrix<double, 3, 6> z, o;
    for (int i = 0; i < 6; ++i) {
      z.col(i) = R.col(2);
      o.col(i) = p;
      const double c = std::cos(q(i)), s = std::sin(q(i));
      const Eigen::Vector3d x = c * R.col(0) + s * R.col(1);
      const Eigen::Vector3d y = c * R.col(1) - s * R.col(0);
      p += d[i] * R.col(2) + a[i] * x;
      const Eigen::Vector3d zz = R.col(2);
      R.col(0) = x;
      R.col(1) = ca[i] * y + sa[i] * zz;
      R.col(2) = ca[i] * zz - sa[i] * y;
    }
    Eigen::Matrix<double, 6, 6> J;
    for (int i = 0; i < 6; ++i) {
      J.block<3, 1>(0, i) = z.col(i).cross(p - o.col(i));
      J.block<3, 1>(3, i) = z.col(i);
    }
    Eigen::Matrix<double, 6, 6> A;
    A.noalias() = J.transpose() * J;
    A.diagonal().array() += lambda_sq;
    return Eigen::LLT<Eigen::Matrix<double, 6, 6>>(A).solve(J.transpose() * V);
  }
};

void BM_HandWritten_MinimalStep(benchmark::State& state) {
  const Data& d = data();
  std::size_t i = 0;
  for (auto _ : state) {
    Vec6 qd = MinimalUr10::step(d.far_q[i & 1023], d.twists[i & 1023].coeffs(), 1e-4);
    benchmark::DoNotOptimize(qd);
    ++i;
  }
}
BENCHMARK(BM_HandWritten_MinimalStep);

// The library's thesis step: forward_and_jacobian + dls_solve (fixed λ).
void BM_Stackpick_DlsStep(benchmark::State& state) {
  const Data& d = data();
  std::size_t i = 0;
  for (auto _ : state) {
    Posed T;
    Eigen::Matrix<double, 6, 6> J;
    d.chain.forward_and_jacobian(d.far_q[i & 1023], T, J);
    Vec6 qd = Vec6::Zero();
    dls_solve(J, d.twists[i & 1023].coeffs(), 1e-4, qd);
    benchmark::DoNotOptimize(qd);
    benchmark::DoNotOptimize(T);
    ++i;
  }
}
BENCHMARK(BM_Stackpick_DlsStep);

// The full Servo::step with the default parameters (σ_min damping, certified measure,
// singularity scaling, speed limits, margins, input checks), twist in frame A, on set
// state.range(0). ServoStepReference: the same with the full eigenvalue solver for the
// measure and the direction probe (the path the certified one replaces).
void run_servo(benchmark::State& state, bool reference) {
  const Data& d = data();
  const std::vector<Vec6>& qs = d.sets[state.range(0)];
  Servo6d servo(d.chain);
  detail::use_reference_measure(servo, reference);
  std::size_t i = 0;
  for (auto _ : state) {
    auto r = servo.step(qs[i & 1023], d.twists[i & 1023], d.base_T_A, 0.002);
    benchmark::DoNotOptimize(r);
    ++i;
  }
}
void BM_Stackpick_ServoStep(benchmark::State& state) { run_servo(state, false); }
BENCHMARK(BM_Stackpick_ServoStep)->DenseRange(0, 3);
void BM_Stackpick_ServoStepReference(benchmark::State& state) { run_servo(state, true); }
BENCHMARK(BM_Stackpick_ServoStepReference)->DenseRange(0, 3);

// The pieces of the near-singular step, on the Gram matrices G = (W·J)ᵀ(W·J) of set
// state.range(0): the certified extremes (cold start, as in the measure), the full
// eigenvalue solver they replace, and FK + Jacobian (the direction probe's Jacobian).
std::vector<Eigen::Matrix<double, 6, 6>> grams(int set) {
  const Data& d = data();
  std::vector<Eigen::Matrix<double, 6, 6>> gs;
  for (const Vec6& q : d.sets[set]) {
    const Eigen::Matrix<double, 6, 6> Jw = weight_jacobian(d.chain.jacobian(q), 0.5);
    gs.push_back(Jw.transpose() * Jw);
  }
  return gs;
}
void BM_Stackpick_ExtremeEigen(benchmark::State& state) {
  const auto gs = grams(static_cast<int>(state.range(0)));
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& G = gs[i & 1023];
    detail::ExtremeEigen<double, 6> e;
    const bool ok = e.compute(G, G.trace(), false);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(e);
    ++i;
  }
}
BENCHMARK(BM_Stackpick_ExtremeEigen)->DenseRange(0, 2);
void BM_Eigen_SelfAdjointEigenvalues(benchmark::State& state) {
  const auto gs = grams(static_cast<int>(state.range(0)));
  std::size_t i = 0;
  for (auto _ : state) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(gs[i & 1023], Eigen::EigenvaluesOnly);
    benchmark::DoNotOptimize(es.eigenvalues());
    ++i;
  }
}
BENCHMARK(BM_Eigen_SelfAdjointEigenvalues)->DenseRange(0, 2);
void BM_Stackpick_FkJacobian(benchmark::State& state) {
  const Data& d = data();
  std::size_t i = 0;
  for (auto _ : state) {
    Posed T;
    Eigen::Matrix<double, 6, 6> J;
    d.chain.forward_and_jacobian(d.sets[0][i & 1023], T, J);
    benchmark::DoNotOptimize(T);
    benchmark::DoNotOptimize(J);
    ++i;
  }
}
BENCHMARK(BM_Stackpick_FkJacobian);

// How often the certified extremes are inconclusive (the step then runs the full
// eigenvalue solver), per set: printed before timing.
[[maybe_unused]] const bool fallbacks_printed = [] {
  {
    int by_band[3] = {0, 0, 0};
    for (const Vec6& q : data().sets[3]) {
      Eigen::JacobiSVD<Eigen::Matrix<double, 6, 6>> svd(weight_jacobian(data().chain.jacobian(q), 0.5));
      const double k = svd.singularValues()(0) / svd.singularValues()(5);
      ++by_band[k <= 10 ? 0 : k <= 100 ? 1 : 2];
    }
    std::printf("mixture set (all kappa <= 1000): %d with kappa <= 10, %d in (10, 100], %d in (100, 1000]\n",
                by_band[0], by_band[1], by_band[2]);
  }
  std::printf("certified extremes inconclusive (full eigenvalue solver used), cold start:\n");
  const char* names[3] = {"kappa <= 10", "10 < kappa <= 100", "100 < kappa <= 1000"};
  for (int set = 0; set < 3; ++set) {
    int failed = 0;
    long factorisations = 0;
    const auto gs = grams(set);
    for (const auto& G : gs) {
      detail::ExtremeEigen<double, 6> e;
      failed += !e.compute(G, G.trace(), false);
      factorisations += e.factorisations();
    }
    std::printf("  %-20s %4d of %zu, %.2f Cholesky factorisations per call\n", names[set], failed, gs.size(),
                double(factorisations) / double(gs.size()));
  }
  return true;
}();

// The same step with DampingMode::Fixed (thesis formula) and the exact measure every cycle.
void BM_Stackpick_ServoStepExactMeasure(benchmark::State& state) {
  const Data& d = data();
  ServoParamsd p;
  p.exact_measure = true;
  Servo6d servo(d.chain, p);
  std::size_t i = 0;
  for (auto _ : state) {
    auto r = servo.step(d.far_q[i & 1023], d.twists[i & 1023], d.base_T_A, 0.002);
    benchmark::DoNotOptimize(r);
    ++i;
  }
}
BENCHMARK(BM_Stackpick_ServoStepExactMeasure);

#if defined(STACKPICK_HAVE_KDL)
KDL::Chain kdl_ur10() {
  KDL::Chain c;
  const double a[6] = {0, -0.612, -0.5723, 0, 0, 0};
  const double hp = pi<double> / 2;
  const double alpha[6] = {hp, 0, 0, hp, -hp, 0};
  const double dd[6] = {0.1273, 0, 0, 0.163941, 0.1157, 0.0922};
  for (int i = 0; i < 6; ++i)
    c.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotZ), KDL::Frame::DH(a[i], alpha[i], dd[i], 0.0)));
  return c;
}
KDL::JntArray to_kdl(const Vec6& q) {
  KDL::JntArray k(6);
  for (int j = 0; j < 6; ++j) k(j) = q(j);
  return k;
}
KDL::Twist to_kdl(const Twistd& V) {
  return KDL::Twist(KDL::Vector(V.linear().x(), V.linear().y(), V.linear().z()),
                    KDL::Vector(V.angular().x(), V.angular().y(), V.angular().z()));
}

[[noreturn]] void mismatch(const char* what, double err, double tol) {
  std::fprintf(stderr, "servo_bench: KDL agreement check FAILED: %s differs by %.3e (tolerance %.1e)\n", what,
               err, tol);
  std::abort();
}

// KDL agreement, before timing. Tolerances are relative to the size of q̇.
void check_against_kdl() {
  const Data& d = data();
  const KDL::Chain chain = kdl_ur10();
  KDL::ChainJntToJacSolver jac_solver(chain);
  const double lambda = 0.05, L = 0.5;
  KDL::ChainIkSolverVel_wdls plain(chain, 1e10);  // eps so large that every σ is damped
  plain.setLambda(lambda);
  KDL::ChainIkSolverVel_wdls weighted(chain, 1e10);
  weighted.setLambda(lambda);
  Eigen::MatrixXd Mx = Eigen::MatrixXd::Identity(6, 6);
  Mx.diagonal().tail<3>().setConstant(L);
  weighted.setWeightTS(Mx);
  ServoParamsd p;
  p.damping = DampingMode::Fixed;
  p.lambda = lambda;
  p.characteristic_length = L;
  p.singularity_scaling = false;
  Servo6d servo(d.chain, p);
  double worst_jac = 0, worst_plain = 0, worst_weighted = 0, worst_servo = 0;
  std::size_t count = 0;
  for (int band = 0; band < 3; ++band) {
    const std::vector<Vec6>* set = &d.sets[band];
    count += set->size();
    for (std::size_t i = 0; i < set->size(); ++i) {
      const Vec6& q = (*set)[i];
      const Twistd V(d.twists[i].coeffs() * 0.1);  // small: no speed limiting in the servo
      KDL::Jacobian Jk(6);
      jac_solver.JntToJac(to_kdl(q), Jk);
      const Eigen::Matrix<double, 6, 6> J = d.chain.jacobian(q);
      worst_jac = std::max(worst_jac, (J - Jk.data).cwiseAbs().maxCoeff());
      KDL::JntArray qd(6);
      plain.CartToJnt(to_kdl(q), to_kdl(V), qd);
      Vec6 ours = Vec6::Zero();
      dls_solve(J, V.coeffs(), lambda * lambda, ours);
      worst_plain =
          std::max(worst_plain, (ours - qd.data).cwiseAbs().maxCoeff() / std::max(1.0, ours.norm()));
      weighted.CartToJnt(to_kdl(q), to_kdl(V), qd);
      dls_solve(weight_jacobian(J, L), weight_twist(V.coeffs(), L), lambda * lambda, ours);
      worst_weighted =
          std::max(worst_weighted, (ours - qd.data).cwiseAbs().maxCoeff() / std::max(1.0, ours.norm()));
      // The full servo step, twist in the base frame, no limits in play.
      const auto r = servo.step(q, V, 0.002);
      if (r.status != ServoStatus::Ok) mismatch("servo status (expected ok)", 1.0, 0.0);
      worst_servo = std::max(worst_servo,
                             (r.joint_velocity - qd.data).cwiseAbs().maxCoeff() / std::max(1.0, ours.norm()));
    }
  }
  std::printf("KDL agreement over %zu configurations, kappa <= 1000 (lambda = %.2f, eps = 1e10):\n", count,
              lambda);
  std::printf("  Jacobian vs ChainJntToJacSolver            max |diff| = %.2e\n", worst_jac);
  std::printf("  dls_solve vs wdls (thesis, W = I)          max rel    = %.2e\n", worst_plain);
  std::printf("  dls_solve(W J, W V) vs wdls(weight_ts = W) max rel    = %.2e\n", worst_weighted);
  std::printf("  Servo::step (fixed lambda) vs wdls(W)      max rel    = %.2e\n", worst_servo);
  if (worst_jac > 1e-12) mismatch("Jacobian", worst_jac, 1e-12);
  if (worst_plain > 1e-12) mismatch("DLS (W = I)", worst_plain, 1e-12);
  if (worst_weighted > 1e-12) mismatch("DLS (weighted)", worst_weighted, 1e-12);
  if (worst_servo > 1e-12) mismatch("Servo::step", worst_servo, 1e-12);
}

// KDL's servo step: FK for the tool pose, then wdls (which computes the Jacobian inside
// CartToJnt with its own ChainJntToJacSolver), default eps (1e-5) and λ = 0.05.
void BM_Kdl_ServoStep(benchmark::State& state) {
  const Data& d = data();
  const std::vector<Vec6>& set = d.sets[state.range(0)];
  const KDL::Chain chain = kdl_ur10();
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::ChainIkSolverVel_wdls ik(chain);
  ik.setLambda(0.05);
  std::vector<KDL::JntArray> qs;
  std::vector<KDL::Twist> vs;
  for (int k = 0; k < 1024; ++k) {
    qs.push_back(to_kdl(set[static_cast<std::size_t>(k)]));
    vs.push_back(to_kdl(d.twists[static_cast<std::size_t>(k)]));
  }
  KDL::JntArray qd(6);
  KDL::Frame T;
  std::size_t i = 0;
  for (auto _ : state) {
    fk.JntToCart(qs[i & 1023], T);
    ik.CartToJnt(qs[i & 1023], vs[i & 1023], qd);
    benchmark::DoNotOptimize(qd.data.data());
    benchmark::DoNotOptimize(T);
    ++i;
  }
}
BENCHMARK(BM_Kdl_ServoStep)->DenseRange(0, 3);

[[maybe_unused]] const bool kdl_checked = (check_against_kdl(), true);
#endif
}  // namespace

STACKPICK_BENCH_RATIO("servo step vs KDL, kappa <= 10:          KDL / ours", "BM_Kdl_ServoStep/0",
                      "BM_Stackpick_ServoStep/0");
STACKPICK_BENCH_RATIO("servo step vs KDL, 10 < kappa <= 100:    KDL / ours", "BM_Kdl_ServoStep/1",
                      "BM_Stackpick_ServoStep/1");
STACKPICK_BENCH_RATIO("servo step vs KDL, 100 < kappa <= 1000:  KDL / ours", "BM_Kdl_ServoStep/2",
                      "BM_Stackpick_ServoStep/2");
STACKPICK_BENCH_HEADLINE("servo step vs KDL, HEADLINE (worst band): KDL / ours", "servo step vs KDL, ");
STACKPICK_BENCH_RATIO("servo step, all kappa <= 1000 (mixture): KDL / ours", "BM_Kdl_ServoStep/3",
                      "BM_Stackpick_ServoStep/3");
STACKPICK_BENCH_RATIO("reference (eigen solver) / certified, 10 < kappa <= 100",
                      "BM_Stackpick_ServoStepReference/1", "BM_Stackpick_ServoStep/1");
STACKPICK_BENCH_RATIO("reference (eigen solver) / certified, 100 < kappa <= 1000",
                      "BM_Stackpick_ServoStepReference/2", "BM_Stackpick_ServoStep/2");
STACKPICK_BENCH_RATIO("eigenvalue solver / certified extremes, 10 < kappa <= 100",
                      "BM_Eigen_SelfAdjointEigenvalues/1", "BM_Stackpick_ExtremeEigen/1");
STACKPICK_BENCH_RATIO("eigenvalue solver / certified extremes, 100 < kappa <= 1000",
                      "BM_Eigen_SelfAdjointEigenvalues/2", "BM_Stackpick_ExtremeEigen/2");
STACKPICK_BENCH_RATIO("Servo::step 100 < kappa <= 1000 / kappa <= 10", "BM_Stackpick_ServoStep/2",
                      "BM_Stackpick_ServoStep/0");
STACKPICK_BENCH_RATIO("KDL fk+wdls / fk+jacobian+dls_solve (kappa <= 10)", "BM_Kdl_ServoStep/0",
                      "BM_Stackpick_DlsStep");
STACKPICK_BENCH_RATIO("hand-written minimal step / Servo::step (kappa <= 10)", "BM_HandWritten_MinimalStep",
                      "BM_Stackpick_ServoStep/0");
STACKPICK_BENCH_RATIO("hand-written minimal step / fk+jacobian+dls_solve", "BM_HandWritten_MinimalStep",
                      "BM_Stackpick_DlsStep");
STACKPICK_BENCH_MAIN()
