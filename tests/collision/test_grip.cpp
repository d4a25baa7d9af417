// The held stack's grip margin against hand computations from thesis section 3.1.
#include <cmath>

#include <stackpick/collision/grip_check.hpp>
#include <stackpick/kinematics/ur.hpp>

#include "catch.hpp"

using namespace stackpick;

namespace {

// Tool z down (jaws vertical), tool y along +y_W: the pick orientation of frame A.
Eigen::Matrix3d jaws_down() {
  Eigen::Matrix3d R;
  R.col(1) = Eigen::Vector3d(0, 1, 0);
  R.col(2) = Eigen::Vector3d(0, 0, -1);
  R.col(0) = R.col(1).cross(R.col(2));
  return R;
}

// Poses p(t) = p0 + a·t²/2 at 500 Hz over 1 s.
std::vector<Posed> accelerating(const Eigen::Vector3d& a_world) {
  std::vector<Posed> T;
  for (int i = 0; i <= 500; ++i) {
    const double t = i / 500.0;
    Posed P = Posed::Identity();
    P.linear() = jaws_down();
    P.translation() = Eigen::Vector3d(0.8, 0, 0.3) + 0.5 * a_world * t * t;
    T.push_back(P);
  }
  return T;
}

}  // namespace

TEST_CASE("holding still, the grip margin is the thesis's safety factor", "[collision][grip]") {
  const GripReport r =
      check_grip(accelerating(Eigen::Vector3d::Zero()), 0.002, Eigen::Vector3d(0, 0.0775, -0.0175));
  CHECK_THAT(r.mass, WithinAbs(2.0, 1e-12));         // 200 × 10 g
  CHECK_THAT(r.thickness, WithinAbs(0.155, 1e-12));  // 200 × 0.775 mm
  CHECK(r.fits_stroke);
  CHECK_THAT(r.stroke_margin, WithinAbs(0.045, 1e-12));
  // F_grip·μ / (M·g) = 65.4·0.6 / 19.62 = 2 = S (thesis 3.1).
  CHECK_THAT(r.min_margin, WithinAbs(2.0, 1e-6));
  CHECK(r.holds);
  GripParams two;
  two.friction_contacts = 2;
  CHECK_THAT(
      check_grip(accelerating(Eigen::Vector3d::Zero()), 0.002, Eigen::Vector3d::Zero(), two).min_margin,
      WithinAbs(4.0, 1e-6));
}

TEST_CASE("grip margin under accelerations matches hand computations", "[collision][grip]") {
  const double cap = 0.6 * 65.4;  // N, one contact (thesis)
  // 5 m/s² sideways (along the jaw plane, tool x = −x_W): in-plane load 2·√(5² + 9.81²).
  GripReport r = check_grip(accelerating(Eigen::Vector3d(5, 0, 0)), 0.002, Eigen::Vector3d::Zero());
  CHECK_THAT(r.min_margin, WithinRel(cap / (2.0 * std::hypot(5.0, 9.81)), 1e-6));
  CHECK_THAT(r.peak_acceleration, WithinRel(5.0, 1e-6));
  // 5 m/s² up: 2·(9.81 + 5).
  r = check_grip(accelerating(Eigen::Vector3d(0, 0, 5)), 0.002, Eigen::Vector3d::Zero());
  CHECK_THAT(r.min_margin, WithinRel(cap / (2.0 * 14.81), 1e-6));
  // Free fall: nothing to carry.
  r = check_grip(accelerating(Eigen::Vector3d(0, 0, -9.81)), 0.002, Eigen::Vector3d::Zero());
  CHECK(r.min_margin > 1e6);
  // 10 m/s² toward −y_W = away from the moving jaw: the moving jaw must push 20 N of
  // the 65.4 N, capacity 0.6·45.4 against the 19.62 N weight.
  r = check_grip(accelerating(Eigen::Vector3d(0, -10, 0)), 0.002, Eigen::Vector3d::Zero());
  CHECK_THAT(r.min_margin, WithinRel(0.6 * (65.4 - 20.0) / 19.62, 1e-6));
  CHECK_THAT(r.force_at_min.y(), WithinRel(-20.0, 1e-6));
  // Toward the moving jaw: the fixed jaw takes it, the margin stays S.
  r = check_grip(accelerating(Eigen::Vector3d(0, 10, 0)), 0.002, Eigen::Vector3d::Zero());
  CHECK_THAT(r.min_margin, WithinRel(2.0, 1e-6));
  // Up at 20 m/s²: 2·29.81 = 59.6 N > 39.24 N, the stack slips.
  r = check_grip(accelerating(Eigen::Vector3d(0, 0, 20)), 0.002, Eigen::Vector3d::Zero());
  CHECK(!r.holds);
  CHECK(r.min_margin < 1.0);
}

TEST_CASE("a spinning base joint loads the stack centripetally", "[collision][grip]") {
  // Joint 1 at constant ω: the stack's centre of mass at radius ρ from the base axis
  // needs ω²ρ horizontally; margin = cap / (M·√((ω²ρ)² + g²)).
  const auto ur = ur10();
  Eigen::Matrix<double, 6, 1> q0;
  q0 << 0, -1.2, 1.6, -1.97, -1.5708, 0;
  const double w = 2.0;
  std::vector<Eigen::Matrix<double, 6, 1>> q;
  for (int i = 0; i <= 500; ++i) {
    Eigen::Matrix<double, 6, 1> qi = q0;
    qi(0) += w * i / 500.0;
    q.push_back(qi);
  }
  const GripReport r = check_grip(ur, q, 0.002, Eigen::Vector3d::Zero());
  const Eigen::Vector3d p = ur.forward(q0).translation();
  const double rho = std::hypot(p.x(), p.y());
  const Eigen::Matrix3d R = ur.forward(q0).linear();
  // In-plane part of M·(−ω²ρ r̂ + g ẑ) in the tool frame, as the model defines it.
  const Eigen::Vector3d f = R.transpose() * (2.0 * (Eigen::Vector3d(-w * w * p.x(), -w * w * p.y(), 9.81)));
  const double pressing = 65.4 - std::max(0.0, -f.y());
  CHECK_THAT(r.min_margin, WithinRel(0.6 * pressing / std::hypot(f.x(), f.z()), 1e-4));
  CHECK_THAT(r.peak_acceleration, WithinRel(w * w * rho, 1e-4));
}

TEST_CASE("stack thickness is checked against the stroke", "[collision][grip]") {
  GripParams p;
  p.envelopes = 300;  // 0.2325 m > 0.2 m
  const GripReport r = check_grip(accelerating(Eigen::Vector3d::Zero()), 0.002, Eigen::Vector3d::Zero(), p);
  CHECK(!r.fits_stroke);
  CHECK(!r.holds);
  CHECK_THAT(r.stroke_margin, WithinAbs(-0.0325, 1e-12));
  p.friction_contacts = 3;
  CHECK_THROWS_AS(check_grip(accelerating(Eigen::Vector3d::Zero()), 0.002, Eigen::Vector3d::Zero(), p),
                  InvalidArgument);
  CHECK_THROWS_AS(check_grip(std::vector<Posed>(2), 0.002, Eigen::Vector3d::Zero()), InvalidArgument);
}
