// SerialChain FK and Jacobian against independent truth: the UR10's zero pose in closed
// form, hand-computed poses, central differences of FK, and a modified-DH table that
// describes the same arm. (KDL agreement is checked in benchmarks/kinematics_bench.cpp,
// the only target KDL is linked into.)
#include <cmath>

#include <stackpick/geometry/se3.hpp>
#include <stackpick/geometry/so3.hpp>
#include <stackpick/kinematics/serial_chain.hpp>
#include <stackpick/kinematics/ur.hpp>

#include "catch.hpp"
#include "random.hpp"

using namespace stackpick;

namespace {

template <typename S>
Eigen::Matrix<S, 6, 1> random_q(test::Random& rng, double range = pi<double>) {
  Eigen::Matrix<S, 6, 1> q;
  for (int i = 0; i < 6; ++i) q(i) = S(rng.uniform(-range, range));
  return q;
}

// Central-difference Jacobian of FK in the base frame: v from positions, ω from the
// log of the base-frame rotation difference R(q+h)·R(q−h)ᵀ.
template <int N>
Eigen::Matrix<double, 6, N> numeric_jacobian(const SerialChain<N, double>& chain,
                                             const Eigen::Matrix<double, N, 1>& q, double h = 1e-6) {
  Eigen::Matrix<double, 6, N> J;
  for (int i = 0; i < N; ++i) {
    Eigen::Matrix<double, N, 1> qp = q, qm = q;
    qp(i) += h;
    qm(i) -= h;
    const Posed Tp = chain.forward(qp), Tm = chain.forward(qm);
    J.template block<3, 1>(0, i) = (Tp.translation() - Tm.translation()) / (2 * h);
    const Eigen::Matrix3d dR = Tp.linear() * Tm.linear().transpose();
    J.template block<3, 1>(3, i) = log_so3(dR) / (2 * h);
  }
  return J;
}

Posed tool_pose() {
  return make_pose(exp_so3(Eigen::Vector3d(0.3, -0.2, 0.9)), Eigen::Vector3d(0.01, -0.02, 0.15), "tool");
}

}  // namespace

TEST_CASE("UR10 zero pose equals the closed form", "[kinematics]") {
  const UrChain ur = ur10();
  const Posed T = ur.forward(UrChain::JointVector::Zero());
  // q = 0: arm stretched along −x, flange at (a2 + a3, −(d4 + d6), d1 − d5), its axes
  // x = x_base, y = z_base, z = −y_base.
  const Eigen::Vector3d p(-0.612 - 0.5723, -(0.163941 + 0.0922), 0.1273 - 0.1157);
  CHECK((T.translation() - p).norm() < 1e-15);
  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  CHECK((T.linear() - R).cwiseAbs().maxCoeff() < 1e-15);
}

TEST_CASE("UR10 hand-computed poses", "[kinematics]") {
  const UrChain ur = ur10();
  const double d1 = 0.1273, a2 = -0.612, a3 = -0.5723, d4 = 0.163941, d5 = 0.1157, d6 = 0.0922;
  // Shoulder lifted by −π/2: upper arm and forearm point straight up (a2, a3 < 0).
  {
    UrChain::JointVector q = UrChain::JointVector::Zero();
    q(1) = -pi<double> / 2;
    const Posed T = ur.forward(q);
    // By hand: x₂ = x₃ = −z_base, so the elbow and wrist 1 rise to z = d1 − a2 − a3;
    // z₃ = −y_base carries d4, z₄ = −x_base carries d5, z₅ = −y_base carries d6.
    const Eigen::Vector3d p(-d5, -(d4 + d6), d1 - a2 - a3);
    CHECK((T.translation() - p).norm() < 1e-15);
  }
  // Base turned by π/2: the zero pose rotated about z.
  {
    UrChain::JointVector q = UrChain::JointVector::Zero();
    q(0) = pi<double> / 2;
    const Posed T = ur.forward(q);
    const Eigen::Vector3d p(d4 + d6, a2 + a3, d1 - d5);
    CHECK((T.translation() - p).norm() < 1e-15);
  }
  // Wrist 3 only spins the flange about its own z: position unchanged, x/y rotated.
  {
    UrChain::JointVector q = UrChain::JointVector::Zero();
    q(5) = 0.7;
    const Posed T0 = ur.forward(UrChain::JointVector::Zero());
    const Posed T = ur.forward(q);
    CHECK((T.translation() - T0.translation()).norm() < 1e-15);
    const Eigen::Matrix3d expected =
        T0.linear() * Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    CHECK((T.linear() - expected).cwiseAbs().maxCoeff() < 1e-15);
  }
}

TEST_CASE("Jacobian equals central differences of FK, all UR presets, with a tool", "[kinematics]") {
  test::Random rng(401);
  const UrChain chains[] = {ur3(), ur5(), ur10(), ur10e()};
  double worst = 0.0;
  for (UrChain chain : chains) {
    chain.set_tool(tool_pose());
    for (int k = 0; k < 300; ++k) {
      const UrChain::JointVector q = random_q<double>(rng, 2 * pi<double>);
      Posed T;
      UrChain::Jacobian J;
      chain.forward_and_jacobian(q, T, J);
      CHECK((T.matrix() - chain.forward(q).matrix()).cwiseAbs().maxCoeff() < 1e-15);
      CHECK((J - chain.jacobian(q)).cwiseAbs().maxCoeff() == 0.0);
      const double err = (J - numeric_jacobian(chain, q)).cwiseAbs().maxCoeff();
      worst = std::max(worst, err);
      REQUIRE(err < 1e-8);
    }
  }
  CHECK(worst < 1e-8);
}

TEST_CASE("Tool-frame Jacobian maps q-dot to the tool twist in tool axes", "[kinematics]") {
  test::Random rng(402);
  UrChain chain = ur10();
  chain.set_tool(tool_pose());
  for (int k = 0; k < 200; ++k) {
    const UrChain::JointVector q = random_q<double>(rng);
    const UrChain::JointVector qd = random_q<double>(rng, 1.0);
    const Posed T = chain.forward(q);
    const Vector6<double> V_base = chain.jacobian(q) * qd;
    const Vector6<double> V_tool = chain.jacobian_tool(q) * qd;
    CHECK((V_tool.head<3>() - T.linear().transpose() * V_base.head<3>()).norm() < 1e-14);
    CHECK((V_tool.tail<3>() - T.linear().transpose() * V_base.tail<3>()).norm() < 1e-14);
    // Independent: the body twist from symmetric differences of tool_T(q)⁻¹·tool_T(q ± h q̇).
    const double h = 1e-6;
    const Posed T0inv = T.inverse();
    const Twistd xp = log_se3(Posed(T0inv * chain.forward(q + h * qd)));
    const Twistd xm = log_se3(Posed(T0inv * chain.forward(q - h * qd)));
    const Vector6<double> body = (xp.coeffs() - xm.coeffs()) / (2 * h);
    CHECK((body - V_tool).norm() < 1e-8);
  }
}

TEST_CASE("Modified-DH table of the same arm gives the same FK and Jacobian", "[kinematics]") {
  test::Random rng(403);
  for (int trial = 0; trial < 50; ++trial) {
    // A random 6R arm; standard rows (aᵢ, αᵢ, dᵢ, offᵢ).
    std::array<DhParametersd, 6> sdh;
    for (auto& r : sdh)
      r = {rng.uniform(-0.7, 0.7), rng.uniform(-pi<double>, pi<double>), rng.uniform(-0.5, 0.5),
           rng.uniform(-pi<double>, pi<double>)};
    // Π Rz Tz Tx Rx regrouped as Rz Tz · Π (Tx Rx Rz Tz) · Tx(a6) Rx(α6): modified rows
    // (aᵢ₋₁, αᵢ₋₁, dᵢ, offᵢ) with a₀ = α₀ = 0, and the last Tx Rx moves into the tool.
    std::array<DhParametersd, 6> mdh;
    for (std::size_t i = 0; i < 6; ++i)
      mdh[i] = {i == 0 ? 0.0 : sdh[i - 1].a, i == 0 ? 0.0 : sdh[i - 1].alpha, sdh[i].d, sdh[i].theta_offset};
    Posed last = Posed::Identity();
    last.translate(Eigen::Vector3d(sdh[5].a, 0, 0));
    last.rotate(Eigen::AngleAxisd(sdh[5].alpha, Eigen::Vector3d::UnitX()));
    const JointLimits<6> lim = ur10().limits();
    const Posed tool = tool_pose();
    const UrChain s(sdh, DhConvention::Standard, lim, tool);
    const UrChain m(mdh, DhConvention::Modified, lim, last * tool);
    for (int k = 0; k < 20; ++k) {
      const UrChain::JointVector q = random_q<double>(rng);
      REQUIRE((s.forward(q).matrix() - m.forward(q).matrix()).cwiseAbs().maxCoeff() < 1e-14);
      REQUIRE((s.jacobian(q) - m.jacobian(q)).cwiseAbs().maxCoeff() < 1e-14);
      REQUIRE((m.jacobian(q) - numeric_jacobian(m, q)).cwiseAbs().maxCoeff() < 1e-8);
    }
  }
}

TEMPLATE_TEST_CASE("float chain agrees with double", "[kinematics]", float, double) {
  using S = TestType;
  test::Random rng(404);
  const SerialChain<6, S> c = ur10<S>();
  const UrChain d = ur10();
  const S tol = std::is_same<S, float>::value ? S(5e-6) : S(1e-15);
  for (int k = 0; k < 500; ++k) {
    const Eigen::Matrix<double, 6, 1> q = random_q<double>(rng);
    const Eigen::Matrix<S, 6, 1> qs = q.cast<S>();
    Pose<S> T;
    typename SerialChain<6, S>::Jacobian J;
    c.forward_and_jacobian(qs, T, J);
    REQUIRE((T.matrix().template cast<double>() - d.forward(qs.template cast<double>()).matrix())
                .cwiseAbs()
                .maxCoeff() < double(tol));
    REQUIRE((J.template cast<double>() - d.jacobian(qs.template cast<double>())).cwiseAbs().maxCoeff() <
            double(tol));
  }
}

TEST_CASE("UR presets carry the data-sheet limits", "[kinematics]") {
  const double deg = pi<double> / 180;
  const UrChain u10 = ur10(), u10e = ur10e(), u5 = ur5(), u3 = ur3();
  for (const UrChain* c : {&u10, &u10e, &u5, &u3}) {
    CHECK(c->limits().lower.isApprox(-2 * pi<double> * UrChain::JointVector::Ones()));
    CHECK(c->limits().upper.isApprox(2 * pi<double> * UrChain::JointVector::Ones()));
  }
  CHECK(u10.limits().max_velocity.isApprox(
      (UrChain::JointVector() << 120, 120, 180, 180, 180, 180).finished() * deg));
  CHECK(u10e.limits().max_velocity.isApprox(
      (UrChain::JointVector() << 120, 120, 180, 180, 180, 180).finished() * deg));
  CHECK(u5.limits().max_velocity.isApprox(UrChain::JointVector::Constant(180 * deg)));
  CHECK(u3.limits().max_velocity.isApprox(
      (UrChain::JointVector() << 180, 180, 180, 360, 360, 360).finished() * deg));
  CHECK(u10.within_limits(UrChain::JointVector::Zero()));
  UrChain::JointVector q = UrChain::JointVector::Zero();
  q(3) = 7.0;
  CHECK_FALSE(u10.within_limits(q));
  q(3) = std::nan("");
  CHECK_FALSE(u10.within_limits(q));
}

TEST_CASE("Bad chain input throws InvalidArgument naming the field", "[kinematics]") {
  const UrChain good = ur10();
  auto expect_field = [&](auto mutate, const std::string& field) {
    auto dh = good.dh();
    auto lim = good.limits();
    Posed tool = Posed::Identity();
    mutate(dh, lim, tool);
    try {
      UrChain c(dh, DhConvention::Standard, lim, tool);
      FAIL("no exception for " << field);
    } catch (const InvalidArgument& e) {
      CHECK(e.argument() == field);
      CHECK_THAT(std::string(e.what()), Catch::Matchers::StartsWith(field + ": "));
    }
  };
  const double nan = std::nan(""), inf = HUGE_VAL;
  using Dh = std::array<DhParametersd, 6>;
  using Lim = JointLimits<6>;
  expect_field([&](Dh& d, Lim&, Posed&) { d[2].a = nan; }, "dh[2].a");
  expect_field([&](Dh& d, Lim&, Posed&) { d[0].alpha = inf; }, "dh[0].alpha");
  expect_field([&](Dh& d, Lim&, Posed&) { d[5].d = -inf; }, "dh[5].d");
  expect_field([&](Dh& d, Lim&, Posed&) { d[4].theta_offset = nan; }, "dh[4].theta_offset");
  expect_field([&](Dh&, Lim& l, Posed&) { l.lower(3) = 1.0, l.upper(3) = 0.5; }, "limits.upper[3]");
  expect_field([&](Dh&, Lim& l, Posed&) { l.lower(1) = nan; }, "limits.lower[1]");
  expect_field([&](Dh&, Lim& l, Posed&) { l.upper(0) = inf; }, "limits.upper[0]");
  expect_field([&](Dh&, Lim& l, Posed&) { l.max_velocity(4) = 0.0; }, "limits.max_velocity[4]");
  expect_field([&](Dh&, Lim& l, Posed&) { l.max_velocity(2) = -1.0; }, "limits.max_velocity[2]");
  expect_field([&](Dh&, Lim& l, Posed&) { l.max_velocity(5) = nan; }, "limits.max_velocity[5]");
  expect_field([&](Dh&, Lim&, Posed& t) { t.linear() *= 1.1; }, "flange_T_tool");
  expect_field([&](Dh&, Lim&, Posed& t) { t.translation().x() = nan; }, "flange_T_tool");
  UrChain c = ur10();
  Posed bad = Posed::Identity();
  bad.linear()(0, 0) = -1.0;  // a reflection
  CHECK_THROWS_AS(c.set_tool(bad), InvalidArgument);
  CHECK(c.flange_T_tool().isApprox(Posed::Identity()));
}

TEMPLATE_TEST_CASE("Planar 3R chain: FK and Jacobian equal the textbook closed form", "[kinematics]", float,
                   double) {
  using S = TestType;
  const S l1 = S(0.5), l2 = S(0.4), l3 = S(0.25);
  const std::array<DhParameters<S>, 3> dh = {
      {{l1, S(0), S(0), S(0)}, {l2, S(0), S(0), S(0)}, {l3, S(0), S(0), S(0)}}};
  JointLimits<3, S> lim;
  lim.lower.setConstant(-S(4));
  lim.upper.setConstant(S(4));
  lim.max_velocity.setConstant(S(1));
  const SerialChain<3, S> chain(dh, DhConvention::Standard, lim);
  STATIC_REQUIRE(SerialChain<3, S>::dof == 3);
  test::Random rng(405);
  const S tol = std::is_same<S, float>::value ? S(2e-6) : S(1e-15);
  for (int k = 0; k < 1000; ++k) {
    Eigen::Matrix<S, 3, 1> q;
    for (int i = 0; i < 3; ++i) q(i) = S(rng.uniform(-3.0, 3.0));
    const S t1 = q(0), t12 = q(0) + q(1), t123 = q(0) + q(1) + q(2);
    const Vector3<S> p(l1 * std::cos(t1) + l2 * std::cos(t12) + l3 * std::cos(t123),
                       l1 * std::sin(t1) + l2 * std::sin(t12) + l3 * std::sin(t123), S(0));
    const Pose<S> T = chain.forward(q);
    REQUIRE((T.translation() - p).norm() < tol);
    REQUIRE((T.linear() - Eigen::AngleAxis<S>(t123, Vector3<S>::UnitZ()).toRotationMatrix())
                .cwiseAbs()
                .maxCoeff() < tol);
    Eigen::Matrix<S, 6, 3> J = Eigen::Matrix<S, 6, 3>::Zero();
    const S x3 = l3 * std::cos(t123), y3 = l3 * std::sin(t123);
    const S x2 = x3 + l2 * std::cos(t12), y2 = y3 + l2 * std::sin(t12);
    const S x1 = p.x(), y1 = p.y();
    J.col(0) << -y1, x1, S(0), S(0), S(0), S(1);
    J.col(1) << -y2, x2, S(0), S(0), S(0), S(1);
    J.col(2) << -y3, x3, S(0), S(0), S(0), S(1);
    REQUIRE((chain.jacobian(q) - J).cwiseAbs().maxCoeff() < tol);
  }
}

TEST_CASE("A 7-joint modified-DH chain: Jacobian equals central differences", "[kinematics]") {
  // Franka-Panda-like table (Craig convention): exercises N != 6 and the modified path.
  const double hp = pi<double> / 2;
  const std::array<DhParametersd, 7> dh = {{{0, 0, 0.333, 0},
                                            {0, -hp, 0, 0},
                                            {0, hp, 0.316, 0},
                                            {0.0825, hp, 0, 0},
                                            {-0.0825, -hp, 0.384, 0},
                                            {0, hp, 0, 0},
                                            {0.088, hp, 0, 0}}};
  JointLimits<7> lim;
  lim.lower.setConstant(-2.9);
  lim.upper.setConstant(2.9);
  lim.max_velocity.setConstant(2.0);
  const SerialChain<7> chain(dh, DhConvention::Modified, lim, tool_pose());
  test::Random rng(406);
  for (int k = 0; k < 300; ++k) {
    Eigen::Matrix<double, 7, 1> q;
    for (int i = 0; i < 7; ++i) q(i) = rng.uniform(-2.9, 2.9);
    REQUIRE((chain.jacobian(q) - numeric_jacobian(chain, q)).cwiseAbs().maxCoeff() < 1e-8);
  }
}
