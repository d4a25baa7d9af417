// Damped least squares (thesis ch. 5, steps 3-4) against independent truth: the closed
// form (JᵀJ + λ²I)⁻¹JᵀV with a full-pivot LU, the SVD-filtered form Σ σᵢ/(σᵢ²+λ²) vᵢuᵢᵀV
// (what KDL's wdls computes when it damps every σ), and the undamped pseudo-inverse;
// float and double, square, short (N < 6) and redundant (N > 6) Jacobians, UR10 ones
// at and near singularities. The KDL agreement itself is in benchmarks/servo_bench.cpp.
#include <stackpick/kinematics/ur.hpp>
#include <stackpick/servo/dls.hpp>

#include "catch.hpp"
#include "random.hpp"
#include "reference_linalg.hpp"

using namespace stackpick;

namespace {

template <typename S, int N>
Eigen::Matrix<S, 6, N> random_jacobian(test::Random& rng) {
  Eigen::Matrix<double, 6, N> J;
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < 6; ++i) J(i, j) = rng.uniform(-1.0, 1.0);
  return J.template cast<S>();
}

// Closed form with a full-pivot LU (double, whatever S is: the truth).
template <int N>
Eigen::Matrix<double, N, 1> closed_form(const Eigen::Matrix<double, 6, N>& J, const Vector6<double>& V,
                                        double l2) {
  const Eigen::MatrixXd Jd = J;
  if constexpr (N <= 6) {
    Eigen::MatrixXd A = Jd.transpose() * Jd;
    A.diagonal().array() += l2;
    return test::lu_solve(A, Jd.transpose() * V);
  } else {
    Eigen::MatrixXd A = Jd * Jd.transpose();
    A.diagonal().array() += l2;
    return Jd.transpose() * test::lu_solve(A, V);
  }
}

template <int N>
Eigen::Matrix<double, N, 1> svd_filtered(const Eigen::Matrix<double, 6, N>& J, const Vector6<double>& V,
                                         double l2) {
  return test::svd_filtered_dls(J, V, l2);
}

template <typename S, int N>
void check_random_dls(std::uint64_t seed, int count) {
  test::Random rng(seed);
  // Error measured in units of (machine epsilon × condition number of JᵀJ + λ²I): the
  // accuracy any backward-stable solve of these normal equations can promise.
  const double eps = std::numeric_limits<S>::epsilon();
  double worst_lu = 0, worst_svd = 0;
  for (int k = 0; k < count; ++k) {
    const Eigen::Matrix<S, 6, N> J = random_jacobian<S, N>(rng);
    const Vector6<S> V = Vector6<double>::Random().template cast<S>();
    const double lambda = std::pow(10.0, rng.uniform(-2.0, 0.0));
    Eigen::Matrix<S, N, 1> q = Eigen::Matrix<S, N, 1>::Zero();
    REQUIRE(dls_solve(J, V, S(lambda * lambda), q));
    const Eigen::Matrix<double, 6, N> Jd = J.template cast<double>();
    const Vector6<double> Vd = V.template cast<double>();
    const Eigen::Matrix<double, N, 1> lu = closed_form<N>(Jd, Vd, lambda * lambda);
    const Eigen::Matrix<double, N, 1> sv = svd_filtered<N>(Jd, Vd, lambda * lambda);
    const Eigen::VectorXd sig = test::singular_values(Jd);
    const double smin = N <= 6 ? sig(sig.size() - 1) : sig(5);
    const double cond = (sig(0) * sig(0) + lambda * lambda) / (smin * smin + lambda * lambda);
    const double scale = std::max(1.0, lu.norm()) * eps * cond;
    worst_lu = std::max(worst_lu, (q.template cast<double>() - lu).norm() / scale);
    worst_svd = std::max(worst_svd, (q.template cast<double>() - sv).norm() / scale);
  }
  CHECK(worst_lu < 20.0);
  CHECK(worst_svd < 20.0);
}

}  // namespace

TEMPLATE_TEST_CASE("dls_solve equals the closed form and the SVD-filtered form", "[servo][dls]", float,
                   double) {
  check_random_dls<TestType, 6>(101, 20000);
  check_random_dls<TestType, 4>(102, 5000);  // short chain: N×N normal equations
  check_random_dls<TestType, 7>(103, 5000);  // redundant chain: 6×6 form
}

TEMPLATE_TEST_CASE("dls_solve on UR10 Jacobians, including exact singularities", "[servo][dls]", float,
                   double) {
  using S = TestType;
  const auto chain = ur10<double>();
  test::Random rng(104);
  const double tol = std::is_same<S, float>::value ? 1e-3 : 1e-9;
  double worst = 0;
  for (int k = 0; k < 20000; ++k) {
    Eigen::Matrix<double, 6, 1> q;
    for (int j = 0; j < 6; ++j) q(j) = rng.uniform(-pi<double>, pi<double>);
    if (k % 3 == 0) q(4) = 0.0;  // wrist
    if (k % 3 == 1) q(2) = 0.0;  // elbow
    const Eigen::Matrix<double, 6, 6> J = chain.jacobian(q);
    const Vector6<double> V = Vector6<double>::Random();
    const double lambda = 0.05;
    Eigen::Matrix<S, 6, 1> qd = Eigen::Matrix<S, 6, 1>::Zero();
    REQUIRE(dls_solve(J.cast<S>().eval(), V.cast<S>().eval(), S(lambda * lambda), qd));
    const Eigen::Matrix<double, 6, 1> sv = svd_filtered<6>(J, V, lambda * lambda);
    worst = std::max(worst, (qd.template cast<double>() - sv).norm() / std::max(1.0, sv.norm()));
  }
  CHECK(worst < tol);
}

TEMPLATE_TEST_CASE("undamped DLS is the pseudo-inverse far from singularities", "[servo][dls]", float,
                   double) {
  using S = TestType;
  const auto chain = ur10<S>();
  test::Random rng(105);
  int tested = 0;
  double worst = 0;
  while (tested < 2000) {
    Eigen::Matrix<S, 6, 1> q;
    for (int j = 0; j < 6; ++j) q(j) = S(rng.uniform(-pi<double>, pi<double>));
    const Eigen::Matrix<S, 6, 6> J = chain.jacobian(q);
    const Eigen::MatrixXd Jd = J.template cast<double>();
    const Eigen::VectorXd sig = test::singular_values(Jd);
    if (sig(0) / sig(5) > 20) continue;  // far only
    ++tested;
    const Vector6<S> V = Vector6<double>::Random().template cast<S>();
    Eigen::Matrix<S, 6, 1> qd = Eigen::Matrix<S, 6, 1>::Zero();
    REQUIRE(dls_solve(J, V, S(0), qd));
    const Eigen::VectorXd pinv = test::pinv_solve(Jd, V.template cast<double>());
    worst = std::max(worst, (qd.template cast<double>() - pinv).norm() / std::max(1.0, pinv.norm()));
    // and it reproduces the twist exactly: J q̇ = V
    worst = std::max(
        worst, (J.template cast<double>() * qd.template cast<double>() - V.template cast<double>()).norm());
  }
  CHECK(worst < (std::is_same<S, float>::value ? 5e-3 : 1e-10));
}

TEST_CASE("undamped DLS of a rank-deficient Jacobian reports failure with a zero result", "[servo][dls]") {
  const auto chain = ur10<double>();
  Eigen::Matrix<double, 6, 1> q;
  q << 0.3, -1.0, 0.8, -1.2, 0.7, 0.1;
  Eigen::Matrix<double, 6, 6> J = chain.jacobian(q);
  J.col(3).setZero();  // a joint that moves nothing: JᵀJ has an exactly zero pivot
  Eigen::Matrix<double, 6, 1> qd = Eigen::Matrix<double, 6, 1>::Ones();
  CHECK_FALSE(dls_solve(J, Vector6<double>::Ones().eval(), 0.0, qd));
  CHECK(qd.isZero(0.0));
  // with damping it is well defined, and the dead joint gets nothing
  CHECK(dls_solve(J, Vector6<double>::Ones().eval(), 1e-4, qd));
  CHECK(std::isfinite(qd.norm()));
  CHECK(qd(3) == 0.0);
}

TEST_CASE("weighting the angular rows by L: with L = 1 nothing changes", "[servo][dls]") {
  test::Random rng(106);
  const Eigen::Matrix<double, 6, 6> J = random_jacobian<double, 6>(rng);
  CHECK(weight_jacobian(J, 1.0) == J);
  const Eigen::Matrix<double, 6, 6> Jw = weight_jacobian(J, 0.5);
  CHECK(Jw.topRows<3>() == J.topRows<3>());
  CHECK((Jw.bottomRows<3>() - 0.5 * J.bottomRows<3>()).norm() == 0.0);
  // Weighted DLS minimises ‖W(J q̇ − V)‖² + λ²‖q̇‖²: its gradient vanishes at the solution.
  const Vector6<double> V = Vector6<double>::Random();
  Eigen::Matrix<double, 6, 1> q = Eigen::Matrix<double, 6, 1>::Zero();
  REQUIRE(dls_solve(Jw, weight_twist(V, 0.5), 0.01, q));
  Matrix6<double> W2 = Matrix6<double>::Identity();
  W2.diagonal().tail<3>().setConstant(0.25);
  const Eigen::Matrix<double, 6, 1> grad = J.transpose() * W2 * (J * q - V) + 0.01 * q;
  CHECK(grad.norm() < 1e-13);
}

TEST_CASE("the adaptive damping laws", "[servo][dls]") {
  // Chiaverini / KDL wdls: λ² = (1 − (σ/ε)²) λ_max² below ε.
  CHECK(chiaverini_damping_sq(0.0, 0.04, 0.05) == Approx(0.0025));
  CHECK(chiaverini_damping_sq(0.02, 0.04, 0.05) == Approx(0.75 * 0.0025));
  CHECK(chiaverini_damping_sq(0.04, 0.04, 0.05) == 0.0);
  CHECK(chiaverini_damping_sq(0.5, 0.04, 0.05) == 0.0);
  // continuous at ε
  CHECK(chiaverini_damping_sq(0.04 * (1 - 1e-9), 0.04, 0.05) < 1e-11);
  // Nakamura–Hanafusa: λ = λ_max (1 − w/w0)²
  CHECK(manipulability_damping_sq(0.0, 1e-4, 0.05) == Approx(0.0025));
  CHECK(manipulability_damping_sq(0.5e-4, 1e-4, 0.05) == Approx(0.0025 / 16));
  CHECK(manipulability_damping_sq(2e-4, 1e-4, 0.05) == 0.0);
}

TEST_CASE("the unrolled Cholesky equals Eigen's LLT and its bounds hold", "[servo][dls]") {
  test::Random rng(107);
  for (int k = 0; k < 2000; ++k) {
    const Eigen::Matrix<double, 6, 6> J = random_jacobian<double, 6>(rng);
    Matrix6<double> A = J.transpose() * J;
    A.diagonal().array() += 1e-3;
    detail::FixedCholesky<double, 6> f;
    REQUIRE(f.compute(A));
    Vector6<double> b = Vector6<double>::Random();
    const Vector6<double> x_eigen = A.llt().solve(b);
    f.solve_in_place(b);
    REQUIRE((b - x_eigen).norm() < 1e-9 * std::max(1.0, x_eigen.norm()));
    const double lmin = test::symmetric_eigenvalues(A)(0);
    const double bound = 1.0 / f.inverse_frobenius_sq();
    REQUIRE(bound <= lmin * (1 + 1e-9));
    REQUIRE(bound >= lmin / 6 * (1 - 1e-9));
    REQUIRE(f.sqrt_determinant() == Approx(std::sqrt(A.determinant())).epsilon(1e-9));
  }
  // Not positive definite, or NaN: refused.
  detail::FixedCholesky<double, 3> f3;
  Matrix3<double> M = Matrix3<double>::Identity();
  M(2, 2) = -1e-12;
  CHECK_FALSE(f3.compute(M));
  M(2, 2) = std::numeric_limits<double>::quiet_NaN();
  CHECK_FALSE(f3.compute(M));
}
