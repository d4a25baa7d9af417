// One Cartesian servo step for the UR10 (thesis ch. 5: FK + Jacobian + DLS), ours
// against Orocos KDL (ChainFkSolverPos_recursive + ChainIkSolverVel_wdls, whose
// CartToJnt runs ChainJntToJacSolver itself) and against a hand-written minimal
// fixed-size Eigen step, on the same 1024 seeded joint configurations.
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

// Configurations a servo spends its time in: κ(W·J) below 10 (the belt workspace is
// there), and a second set near singularities (17 < κ < 40) where our step computes
// the exact eigenvalues and the direction probe.
struct Data {
  UrChain chain = ur10<double>();
  std::vector<Vec6> far_q, near_q;
  std::vector<Twistd> twists;
  Posed base_T_A;
  Data() {
    std::mt19937_64 g(7);
    std::uniform_real_distribution<double> u(-3.0, 3.0), v(-0.05, 0.05);
    base_T_A = Posed::Identity();
    base_T_A.linear() = Eigen::AngleAxisd(3.141592653589793, Eigen::Vector3d::UnitX()).toRotationMatrix();
    base_T_A.translation() = Eigen::Vector3d(0.8, 0.0, 0.2);
    while (far_q.size() < 1024 || near_q.size() < 1024) {
      Vec6 q;
      for (int j = 0; j < 6; ++j) q(j) = u(g);
      const Eigen::Matrix<double, 6, 6> Jw = weight_jacobian(chain.jacobian(q), 0.5);
      Eigen::JacobiSVD<Eigen::Matrix<double, 6, 6>> svd(Jw);
      const double k = svd.singularValues()(0) / svd.singularValues()(5);
      if (k < 10 && far_q.size() < 1024) far_q.push_back(q);
      if (k > 17 && k < 40 && near_q.size() < 1024) near_q.push_back(q);
    }
    for (int i = 0; i < 1024; ++i)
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
// singularity scaling, speed limits, margins, input checks), twist in frame A.
void run_servo(benchmark::State& state, const std::vector<Vec6>& qs) {
  const Data& d = data();
  Servo6d servo(d.chain);
  std::size_t i = 0;
  for (auto _ : state) {
    auto r = servo.step(qs[i & 1023], d.twists[i & 1023], d.base_T_A, 0.002);
    benchmark::DoNotOptimize(r);
    ++i;
  }
}
void BM_Stackpick_ServoStep(benchmark::State& state) { run_servo(state, data().far_q); }
BENCHMARK(BM_Stackpick_ServoStep);
void BM_Stackpick_ServoStepNearSingular(benchmark::State& state) { run_servo(state, data().near_q); }
BENCHMARK(BM_Stackpick_ServoStepNearSingular);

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
  const std::vector<Vec6>* sets[2] = {&d.far_q, &d.near_q};
  for (const auto* set : sets)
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
  std::printf("KDL agreement over %zu configurations (lambda = %.2f, eps = 1e10):\n", 2 * d.far_q.size(),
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
  const KDL::Chain chain = kdl_ur10();
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::ChainIkSolverVel_wdls ik(chain);
  ik.setLambda(0.05);
  std::vector<KDL::JntArray> qs;
  std::vector<KDL::Twist> vs;
  for (int k = 0; k < 1024; ++k) {
    qs.push_back(to_kdl(d.far_q[static_cast<std::size_t>(k)]));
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
BENCHMARK(BM_Kdl_ServoStep);

[[maybe_unused]] const bool kdl_checked = (check_against_kdl(), true);
#endif
}  // namespace

STACKPICK_BENCH_RATIO("servo step: KDL fk+wdls / Servo::step", "BM_Kdl_ServoStep", "BM_Stackpick_ServoStep");
STACKPICK_BENCH_RATIO("servo step: KDL fk+wdls / fk+jacobian+dls_solve", "BM_Kdl_ServoStep",
                      "BM_Stackpick_DlsStep");
STACKPICK_BENCH_RATIO("hand-written minimal step / Servo::step", "BM_HandWritten_MinimalStep",
                      "BM_Stackpick_ServoStep");
STACKPICK_BENCH_RATIO("hand-written minimal step / fk+jacobian+dls_solve", "BM_HandWritten_MinimalStep",
                      "BM_Stackpick_DlsStep");
STACKPICK_BENCH_RATIO("Servo::step near singular / far", "BM_Stackpick_ServoStepNearSingular",
                      "BM_Stackpick_ServoStep");
STACKPICK_BENCH_MAIN()
