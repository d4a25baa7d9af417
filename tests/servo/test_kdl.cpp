// The servo against Orocos KDL, when KDL is installed (tests/CMakeLists.txt links it
// into test_servo only): the Jacobian against ChainJntToJacSolver, and the fixed-damping
// Servo::step against ChainIkSolverVel_wdls (task-space weight W, an eps so large that
// every singular value is damped: then wdls is exactly (JᵀW²J + λ²I)⁻¹JᵀW²V) over the
// three κ bands up to 1000.
#include "catch.hpp"

#if defined(STACKPICK_HAVE_KDL)
#include <cmath>

#include <Eigen/Eigenvalues>
#include <kdl/chain.hpp>
#include <kdl/chainiksolvervel_wdls.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>

#include <stackpick/kinematics/ur.hpp>
#include <stackpick/servo/servo.hpp>

#include "random.hpp"

using namespace stackpick;

namespace {
using Vec6 = Eigen::Matrix<double, 6, 1>;

KDL::Chain kdl_ur10() {
  KDL::Chain c;
  const double a[6] = {0, -0.612, -0.5723, 0, 0, 0};
  const double hp = pi<double> / 2;
  const double alpha[6] = {hp, 0, 0, hp, -hp, 0};
  const double d[6] = {0.1273, 0, 0, 0.163941, 0.1157, 0.0922};
  for (int i = 0; i < 6; ++i)
    c.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotZ), KDL::Frame::DH(a[i], alpha[i], d[i], 0.0)));
  return c;
}
KDL::JntArray to_kdl(const Vec6& q) {
  KDL::JntArray k(6);
  for (unsigned j = 0; j < 6; ++j) k(j) = q(static_cast<Eigen::Index>(j));
  return k;
}
}  // namespace

TEST_CASE("fixed-damping Servo::step equals KDL's wdls DLS to 1e-9 over kappa <= 1000", "[servo][kdl]") {
  const UrChain chain = ur10<double>();
  const KDL::Chain kchain = kdl_ur10();
  KDL::ChainJntToJacSolver jac(kchain);
  const double lambda = 0.05, L = 0.5;
  KDL::ChainIkSolverVel_wdls wdls(kchain, 1e10);
  wdls.setLambda(lambda);
  Eigen::MatrixXd Mx = Eigen::MatrixXd::Identity(6, 6);
  Mx.diagonal().tail<3>().setConstant(L);
  wdls.setWeightTS(Mx);
  ServoParamsd p;
  p.damping = DampingMode::Fixed;
  p.lambda = lambda;
  p.characteristic_length = L;
  p.singularity_scaling = false;
  Servo6d servo(chain, p);
  test::Random rng(53);
  int in_band[3] = {0, 0, 0};
  double worst_jac = 0, worst_qdot = 0;
  while (in_band[0] < 300 || in_band[1] < 300 || in_band[2] < 300) {
    Vec6 q;
    for (int j = 0; j < 6; ++j) q(j) = rng.uniform(-3.0, 3.0);
    if (rng.integer(0, 2) == 0) q(4) = 0.01 * rng.uniform(-1.0, 1.0);  // more near-wrist samples
    const Eigen::Matrix<double, 6, 6> Jw = weight_jacobian(chain.jacobian(q), L);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(Jw.transpose() * Jw,
                                                                  Eigen::EigenvaluesOnly);
    const double k = std::sqrt(es.eigenvalues()(5) / es.eigenvalues()(0));
    if (!(k <= 1000)) continue;
    const int band = k <= 10 ? 0 : k <= 100 ? 1 : 2;
    if (in_band[band] >= 300) continue;
    ++in_band[band];
    KDL::Jacobian Jk(6);
    jac.JntToJac(to_kdl(q), Jk);
    worst_jac = std::max(worst_jac, (chain.jacobian(q) - Jk.data).cwiseAbs().maxCoeff());
    const Twistd V(rng.vector(0.005), rng.vector(0.02));  // small: no speed limit in play
    const KDL::Twist Vk(KDL::Vector(V.linear().x(), V.linear().y(), V.linear().z()),
                        KDL::Vector(V.angular().x(), V.angular().y(), V.angular().z()));
    KDL::JntArray qd(6);
    wdls.CartToJnt(to_kdl(q), Vk, qd);
    const auto r = servo.step(q, V, 0.002);
    REQUIRE(r.status == ServoStatus::Ok);
    worst_qdot = std::max(worst_qdot,
                          (r.joint_velocity - qd.data).cwiseAbs().maxCoeff() / std::max(1.0, qd.data.norm()));
  }
  CHECK(worst_jac < 1e-12);
  CHECK(worst_qdot < 1e-9);
}
#else
TEST_CASE("KDL comparison skipped: Orocos KDL not found at configure time", "[servo][kdl]") { SUCCEED(); }
#endif
