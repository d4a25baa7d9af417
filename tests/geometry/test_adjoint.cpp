// Adjoint and twist frame changes against their closed forms and the rigid-body
// point-velocity rule, over 1e5 seeded random poses (rotations near π included).
#include <stackpick/geometry/adjoint.hpp>
#include <stackpick/geometry/se3.hpp>

#include "catch.hpp"
#include "random.hpp"

using namespace stackpick;

TEST_CASE("Ad(T1 T2) = Ad(T1) Ad(T2) and Ad(T^-1) = Ad(T)^-1", "[geometry][adjoint]") {
  test::Random rng(21);
  double worst_product = 0, worst_inverse = 0;
  for (int i = 0; i < 100000; ++i) {
    const Posed T1 = rng.pose(), T2 = rng.pose();
    worst_product =
        std::max(worst_product, (adjoint(Posed(T1 * T2)) - adjoint(T1) * adjoint(T2)).cwiseAbs().maxCoeff());
    worst_inverse = std::max(worst_inverse, (adjoint(Posed(T1.inverse(Eigen::Isometry))) * adjoint(T1) -
                                             Matrix6<double>::Identity())
                                                .cwiseAbs()
                                                .maxCoeff());
  }
  CHECK(worst_product < 1e-13);
  CHECK(worst_inverse < 1e-13);
}

TEST_CASE("transform_twist equals Ad(T) times the twist and the point-velocity rule", "[geometry][adjoint]") {
  test::Random rng(22);
  for (int i = 0; i < 100000; ++i) {
    const Posed a_T_b = rng.pose();
    const Twistd V_b(rng.vector(), rng.vector());
    const Twistd V_a = transform_twist(a_T_b, V_b);
    REQUIRE((V_a.coeffs() - adjoint(a_T_b) * V_b.coeffs()).cwiseAbs().maxCoeff() < 1e-14);
    // Any body point p (given in b): its velocity computed in b and rotated to a must equal
    // v_a + ω_a × r_a, with r_a the point's position in a.
    const Eigen::Vector3d p_b = rng.vector();
    const Eigen::Vector3d vel_in_b = V_b.linear() + V_b.angular().cross(p_b);
    const Eigen::Vector3d r_a = a_T_b * p_b;
    const Eigen::Vector3d vel_rule = V_a.linear() + V_a.angular().cross(r_a);
    REQUIRE((a_T_b.linear() * vel_in_b - vel_rule).norm() < 1e-13);
    REQUIRE((shift_twist(V_a, r_a).linear() - vel_rule).norm() < 1e-15);
  }
}

TEST_CASE("the adjoint is the derivative of a moving frame (finite difference)", "[geometry][adjoint]") {
  // A body frame moving with constant body twist V_b: T(t) = a_T_b exp(t V_b). Its spatial
  // twist in a, vee(dT/dt T^-1), must equal Ad(a_T_b) V_b.
  test::Random rng(23);
  for (int i = 0; i < 200; ++i) {
    const Posed a_T_b = rng.pose();
    const Twistd V_b(rng.vector(), rng.vector());
    const double h = 1e-6;
    const Eigen::Matrix4d Tp = (a_T_b * exp_se3(Twistd(V_b * h))).matrix();
    const Eigen::Matrix4d Tm = (a_T_b * exp_se3(Twistd(V_b * -h))).matrix();
    const Eigen::Matrix4d X = (Tp - Tm) / (2 * h) * a_T_b.inverse(Eigen::Isometry).matrix();
    const Vector6<double> numeric =
        (Vector6<double>() << X.topRightCorner<3, 1>(), vee(X.topLeftCorner<3, 3>())).finished();
    REQUIRE((numeric - transform_twist(a_T_b, V_b).coeffs()).norm() < 1e-7);
  }
}

TEMPLATE_TEST_CASE("rotate_twist keeps the reference point, float and double", "[geometry][adjoint]", float,
                   double) {
  using S = TestType;
  const Matrix3<S> R = Eigen::AngleAxis<S>(S(0.5) * pi<S>, Vector3<S>::UnitZ()).toRotationMatrix();
  const Twist<S> V(Vector3<S>(S(1), S(0), S(0)), Vector3<S>(S(0), S(0), S(2)));
  const Twist<S> W = rotate_twist(R, V);
  CHECK((W.linear() - Vector3<S>(0, 1, 0)).norm() < S(1e-6));
  CHECK((W.angular() - Vector3<S>(0, 0, 2)).norm() < S(1e-6));
  Pose<S> T = Pose<S>::Identity();
  T.linear() = R;
  CHECK((transform_twist(T, V).coeffs() - W.coeffs()).norm() < S(1e-6));
}

TEST_CASE("thesis step 1: a velocity along frame A's x, with A rotated and offset", "[geometry][adjoint]") {
  // Frame A of chapter 5: y along the belt velocity (+y_W), z down; right-handed, so x
  // points across the belt toward the robot (−x_W): a rotation by π about y_W.
  Posed base_T_A = make_pose(exp_so3(Eigen::Vector3d(0, pi<double>, 0)), Eigen::Vector3d(0.8, 0.1, 0.2));
  CHECK((base_T_A.linear() - Eigen::Vector3d(-1, 1, -1).asDiagonal().toDenseMatrix()).norm() < 1e-15);
  const Twistd V_A(Eigen::Vector3d(0.002, 0.019, 0.005), Eigen::Vector3d::Zero());  // belt speed, down 5 mm/s
  const Twistd V_base = transform_twist(base_T_A, V_A);
  CHECK_THAT(V_base.linear().x(), WithinAbs(-0.002, 1e-15));  // A_x = −x_W
  CHECK_THAT(V_base.linear().y(), WithinAbs(0.019, 1e-15));   // A_y = +y_W, along the belt
  CHECK_THAT(V_base.linear().z(), WithinAbs(-0.005, 1e-15));  // A_z points down
  CHECK(V_base.angular().norm() == 0.0);
}
