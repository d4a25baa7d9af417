// SO(3)/SE(3) exp and log against closed forms and Eigen's matrix exponential.
#include <unsupported/Eigen/MatrixFunctions>

#include <stackpick/geometry/se3.hpp>
#include <stackpick/geometry/so3.hpp>

#include "catch.hpp"
#include "random.hpp"

using namespace stackpick;

TEMPLATE_TEST_CASE("hat and vee are inverse and hat is the cross product", "[geometry][so3]", float, double) {
  using S = TestType;
  const Vector3<S> w(S(0.3), S(-1.2), S(2.0));
  const Vector3<S> x(S(-0.7), S(0.4), S(1.5));
  CHECK((hat(w) * x - w.cross(x)).norm() < S(1e-6));
  CHECK((vee(hat(w)) - w).norm() == S(0));
  CHECK((hat(w) + hat(w).transpose()).norm() == S(0));
}

TEMPLATE_TEST_CASE("exp_so3 equals Eigen's AngleAxis", "[geometry][so3]", float, double) {
  using S = TestType;
  test::Random rng(11);
  const S tol = std::is_same<S, float>::value ? S(2e-6) : S(1e-14);
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3d axis = rng.unit();
    const double angle = rng.angle();
    const Matrix3<S> R = exp_so3(Vector3<S>((axis * angle).cast<S>()));
    const Matrix3<S> ref = Eigen::AngleAxis<S>(S(angle), axis.cast<S>()).toRotationMatrix();
    REQUIRE((R - ref).cwiseAbs().maxCoeff() < tol);
  }
}

TEST_CASE("log_so3 inverts exp_so3 to 1e-12 including rotations near pi", "[geometry][so3]") {
  test::Random rng(12);
  double worst = 0.0;
  for (int i = 0; i < 100000; ++i) {
    const Eigen::Vector3d w = rng.rotation_vector();
    const Eigen::Matrix3d R = exp_so3(w);
    const Eigen::Vector3d w2 = log_so3(R);
    // At π itself −w names the same rotation, so the vector is compared only below π;
    // the rotation it names is compared everywhere.
    const double err = (w2 - w).norm();
    worst = std::max(worst, (exp_so3(w2) - R).cwiseAbs().maxCoeff());
    if (w.norm() < pi<double> - 1e-6) REQUIRE(err < 1e-12);
    REQUIRE(w2.norm() <= pi<double> + 1e-15);
  }
  CHECK(worst < 1e-14);
}

TEST_CASE("log_so3 of exact half turns", "[geometry][so3]") {
  const Eigen::Vector3d axes[] = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                                  Eigen::Vector3d::UnitZ(), Eigen::Vector3d(1, 1, 1).normalized()};
  for (const Eigen::Vector3d& axis : axes) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(pi<double>, axis).toRotationMatrix();
    const Eigen::Vector3d w = log_so3(R);
    CHECK_THAT(w.norm(), WithinAbs(pi<double>, 1e-14));
    CHECK(std::abs(std::abs(w.normalized().dot(axis)) - 1.0) < 1e-14);
  }
}

TEST_CASE("exp_se3 equals the 4x4 matrix exponential of the twist", "[geometry][se3]") {
  test::Random rng(13);
  for (int i = 0; i < 2000; ++i) {
    const Twistd xi(rng.vector(2.0), rng.rotation_vector());
    Eigen::Matrix4d X = Eigen::Matrix4d::Zero();
    X.topLeftCorner<3, 3>() = hat(xi.angular());
    X.topRightCorner<3, 1>() = xi.linear();
    const Eigen::Matrix4d ref = X.exp();
    const Posed T = exp_se3(xi);
    REQUIRE((T.matrix() - ref).cwiseAbs().maxCoeff() < 1e-12);
  }
}

TEMPLATE_TEST_CASE("exp_se3(log_se3(T)) = T over 1e5 random poses", "[geometry][se3]", float, double) {
  using S = TestType;
  test::Random rng(14);
  const int n = std::is_same<S, float>::value ? 20000 : 100000;
  const S tol = std::is_same<S, float>::value ? S(5e-5) : S(1e-12);
  S worst = 0;
  for (int i = 0; i < n; ++i) {
    const Pose<S> T = rng.pose().cast<S>();
    const Twist<S> xi = log_se3(T);
    REQUIRE(detail::all_finite(xi.coeffs()));
    const Pose<S> T2 = exp_se3(xi);
    worst = std::max(worst, (T2.matrix() - T.matrix()).cwiseAbs().maxCoeff());
  }
  CHECK(worst < tol);
}

TEST_CASE("pure translations and pure rotations", "[geometry][se3]") {
  const Twistd t(Eigen::Vector3d(0.1, -0.2, 0.3), Eigen::Vector3d::Zero());
  const Posed T = exp_se3(t);
  CHECK(T.linear().isIdentity(0));
  CHECK((T.translation() - t.linear()).norm() == 0.0);
  CHECK((log_se3(T).coeffs() - t.coeffs()).norm() < 1e-15);
  const Posed Rz = make_pose(exp_so3(Eigen::Vector3d(0, 0, 0.5)), Eigen::Vector3d::Zero());
  CHECK(log_se3(Rz).linear().norm() < 1e-15);
}

TEST_CASE("exp and log reject bad input naming the argument", "[geometry][errors]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(exp_so3(Eigen::Vector3d(nan, 0, 0)), Catch::Matchers::StartsWith("w:"));
  CHECK_THROWS_AS(exp_se3(Twistd(Eigen::Vector3d(0, std::numeric_limits<double>::infinity(), 0),
                                 Eigen::Vector3d::Zero())),
                  InvalidArgument);
  Eigen::Matrix3d not_rotation = Eigen::Matrix3d::Identity();
  not_rotation(0, 1) = 0.01;
  CHECK_THROWS_WITH(log_so3(not_rotation), Catch::Matchers::StartsWith("R: rotation is not orthonormal"));
  CHECK_THROWS_WITH(log_so3(Eigen::Matrix3d(-Eigen::Matrix3d::Identity())),
                    Catch::Matchers::Contains("reflection"));
  Posed T = Posed::Identity();
  T.translation().x() = nan;
  CHECK_THROWS_WITH(log_se3(T), Catch::Matchers::StartsWith("T:"));
}
