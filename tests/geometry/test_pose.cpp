// Construction and checking of poses at the public boundary.
#include <limits>

#include <stackpick/geometry/pose.hpp>
#include <stackpick/geometry/twist.hpp>
#include <stackpick/version.hpp>

#include "catch.hpp"

using namespace stackpick;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

TEST_CASE("make_pose accepts rotations and normalises quaternions", "[geometry][pose]") {
  const Posed T = make_pose(Eigen::Quaterniond(2.0, 0.0, 0.0, 0.0), Eigen::Vector3d(1, 2, 3));
  CHECK(T.linear().isIdentity(1e-15));
  CHECK(T.translation() == Eigen::Vector3d(1, 2, 3));
  const Posef Tf = make_pose(Eigen::Matrix3f::Identity(), Eigen::Vector3f(1, 2, 3));
  CHECK(Tf.translation().z() == 3.0f);
}

TEST_CASE("bad rotations and translations are refused with the argument's name", "[geometry][pose][errors]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Eigen::Matrix3d sheared = Eigen::Matrix3d::Identity();
  sheared(0, 1) = 1e-3;
  CHECK_THROWS_WITH(make_pose(sheared, Eigen::Vector3d::Zero(), "base_T_tool"),
                    StartsWith("base_T_tool: rotation is not orthonormal"));
  CHECK_THROWS_WITH(make_pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(nan, 0, 0), "world_T_box"),
                    StartsWith("world_T_box: translation has non-finite"));
  CHECK_THROWS_WITH(make_pose(Eigen::Quaterniond(0, 0, 0, 0), Eigen::Vector3d::Zero(), "q"),
                    Contains("zero norm"));
  Eigen::Matrix3d mirror = Eigen::Matrix3d::Identity();
  mirror(2, 2) = -1;
  CHECK_THROWS_WITH(validate_rotation(mirror, "R"), Contains("reflection"));
  try {
    validate_rotation(sheared, "camera_R");
    FAIL("no throw");
  } catch (const InvalidArgument& e) {
    CHECK(e.argument() == "camera_R");
    const std::invalid_argument& base = e;  // usable as the standard exception
    CHECK(std::string(base.what()).find("camera_R") == 0);
  }
}

TEST_CASE("pose_from_matrix checks the homogeneous row and re-orthonormalises", "[geometry][pose]") {
  Eigen::Matrix4d M;
  M << 0, 1, 0, 0.80, 1, 0, 0, 0.0, 0, 0, -1, 1.0, 0, 0, 0, 1;
  const Posed T = pose_from_matrix(M, "world_T_camera");
  CHECK((T.matrix() - M).norm() < 1e-15);
  // Print rounding (7 digits of cos/sin 30°) is accepted and cleaned up.
  Eigen::Matrix4d P = Eigen::Matrix4d::Identity();
  P.topLeftCorner<2, 2>() << 0.8660254, -0.5, 0.5, 0.8660254;
  const Posed C = pose_from_matrix(P, "world_T_camera");
  CHECK((C.linear().transpose() * C.linear() - Eigen::Matrix3d::Identity()).norm() < 1e-15);
  Eigen::Matrix4d bad = M;
  bad(3, 0) = 0.5;
  CHECK_THROWS_WITH(pose_from_matrix(bad, "world_T_camera"), StartsWith("world_T_camera: last row"));
  bad = M;
  bad(0, 0) = 2;
  CHECK_THROWS_WITH(pose_from_matrix(bad, "world_T_camera"), Contains("not orthonormal"));
}

TEST_CASE("Twist layout is linear then angular", "[geometry][twist]") {
  const Twistd t(Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(4, 5, 6));
  CHECK(t.coeffs() == (Vector6<double>() << 1, 2, 3, 4, 5, 6).finished());
  CHECK((t * 2.0).angular() == Eigen::Vector3d(8, 10, 12));
  CHECK((t - t).coeffs().isZero(0));
  CHECK(t.cast<float>().linear().x() == 1.0f);
  CHECK(Twistd::Zero().coeffs().isZero(0));
}

TEST_CASE("the version header matches the project version", "[core]") {
  CHECK(std::string(version_string) == std::to_string(STACKPICK_VERSION_MAJOR) + "." +
                                           std::to_string(STACKPICK_VERSION_MINOR) + "." +
                                           std::to_string(STACKPICK_VERSION_PATCH));
}
