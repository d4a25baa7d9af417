// 04: Cartesian velocity servoing with damped least squares past a wrist singularity
// (thesis chapter 5, "Cartesian velocity control", steps 1-4).
//
// A UR10 carries its tool along the conveyor at belt speed (0.019 m/s) for 0.7 m, the
// way the pick phases follow a stack. The command is a twist in the servo frame A
// (docs/cell-model.md: A_y along the belt velocity, A_z down; right-handed, so A_x =
// −x_W, across the belt toward the robot), at 500 Hz: belt-speed feed-forward along A_y
// plus a proportional correction of the pose error. The tool points along the belt,
// tilted down by β, so that on the way the wrist passes within β of its singularity
// (q5 = 0, tool axis parallel to the shoulder axis).
//
//   run 1  β = 0.20 rad, default parameters (moveit_servo's 17 / 30 / ×2 thresholds on
//          the unit-consistent condition number, σ_min damping): the servo slows down
//          near the singularity and recovers, without chatter.
//   run 2  β = 0.08 rad, much closer (κ ≈ 60). With the hard stop the arm brakes onto
//          κ = 30 and the stack runs away; with the damping alone (singularity scaling
//          off) the DLS passes through with a few millimetres of error.
//
// Run it with no arguments. It prints the status transitions and the tracking errors
// and exits 0 only when runs 1 and 2 (damped) track to within their bounds.
#include <cmath>
#include <cstdio>

#include <stackpick/geometry/pose.hpp>
#include <stackpick/geometry/so3.hpp>
#include <stackpick/kinematics/ur.hpp>
#include <stackpick/servo/servo.hpp>

namespace {
using namespace stackpick;
using Vec6 = Eigen::Matrix<double, 6, 1>;

constexpr double kBelt = 0.019;                  // m/s along +y_W (thesis: 0.014-0.024 m/s)
constexpr double kDt = 0.002;                    // 500 Hz
constexpr double kGain = 5.0;                    // 1/s, pose-error feedback
const Eigen::Vector3d kStart(0.8, -0.25, 0.25);  // over the belt centre line, 0.25 m up

// Tool axis along the belt, tilted down by beta; tool x across the belt.
Eigen::Matrix3d tool_orientation(double beta) {
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(1, 0, 0);
  R.col(2) = Eigen::Vector3d(0, std::cos(beta), -std::sin(beta));
  R.col(1) = R.col(2).cross(R.col(0));
  return R;
}

// Frame A over the belt: x_A = −x_W, y_A = +y_W (belt velocity), z_A = −z_W (down).
Posed frame_A() {
  return make_pose(Eigen::Matrix3d(Eigen::Vector3d(-1, 1, -1).asDiagonal()), Eigen::Vector3d(0.8, 0.0, 0.0),
                   "base_T_A");
}

// The twist in A: feed-forward plus proportional correction of the pose error.
Twistd command_in_A(const Posed& base_T_A, const Posed& base_T_tool, const Eigen::Vector3d& p_des,
                    const Eigen::Matrix3d& R_des) {
  const Eigen::Vector3d e_p = p_des - base_T_tool.translation();
  const Eigen::Vector3d e_r = log_so3(Eigen::Matrix3d(R_des * base_T_tool.linear().transpose()));
  const Eigen::Matrix3d A_R_base = base_T_A.linear().transpose();
  const Eigen::Vector3d v_base = Eigen::Vector3d(0, kBelt, 0) + kGain * e_p;
  return Twistd(Eigen::Vector3d(A_R_base * v_base), Eigen::Vector3d(A_R_base * (kGain * e_r)));
}

// Servo from a rough seed onto the start pose (resolved-rate IK with the same servo).
Vec6 start_configuration(const UrChain& ur10, const Eigen::Matrix3d& R_des) {
  Vec6 q;
  q << 2.56, -1.19, 1.66, -0.87, -0.88, -2.84;  // elbow up, arm toward the belt
  ServoParamsd p;
  p.singularity_scaling = false;
  Servo6d servo(ur10, p);
  for (int k = 0; k < 3000; ++k) {
    const Posed T = ur10.forward(q);
    const Twistd V(Eigen::Vector3d(2.0 * (kStart - T.translation())),
                   Eigen::Vector3d(2.0 * log_so3(Eigen::Matrix3d(R_des * T.linear().transpose()))));
    q = servo.step(q, V, 0.01).next_position;
  }
  return q;
}

struct RunResult {
  double max_error = 0, final_error = 0, max_condition = 0, min_q5 = 10;
  int transitions = 0;
  bool within_limits = true, rejected = false;
};

RunResult run(const char* title, const UrChain& ur10, double beta, const ServoParamsd& params) {
  std::printf("\n%s\n", title);
  const Eigen::Matrix3d R_des = tool_orientation(beta);
  const Posed base_T_A = frame_A();
  Vec6 q = start_configuration(ur10, R_des);
  Servo6d servo(ur10, params);
  RunResult out;
  ServoStatus last = ServoStatus::RejectedInput;
  const int steps = static_cast<int>(0.7 / kBelt / kDt);
  for (int k = 0; k <= steps; ++k) {
    const double t = k * kDt;
    const Eigen::Vector3d p_des = kStart + Eigen::Vector3d(0, kBelt * t, 0);
    const Posed T = ur10.forward(q);
    const auto r = servo.step(q, command_in_A(base_T_A, T, p_des, R_des), base_T_A, kDt);
    const double err = (p_des - T.translation()).norm();
    out.max_error = std::max(out.max_error, err);
    out.final_error = err;
    if (r.measure_exact) out.max_condition = std::max(out.max_condition, r.condition);
    out.min_q5 = std::min(out.min_q5, std::abs(std::remainder(q(4), 2 * pi<double>)));
    for (int j = 0; j < 6; ++j)
      out.within_limits = out.within_limits && std::abs(r.joint_velocity(j)) <= ur10.limits().max_velocity(j);
    out.rejected = out.rejected || r.status == ServoStatus::RejectedInput;
    if (r.status != last) {
      std::printf(
          "  t = %6.3f s  y = %+.3f m  %-30s kappa %s%6.1f  scale %.3f  lambda %.4f m  error %.2f mm\n", t,
          T.translation().y(), to_string(r.status), r.measure_exact ? "" : "<", r.condition,
          r.singularity_scale, r.damping, 1e3 * err);
      if (k > 0) ++out.transitions;
      last = r.status;
    }
    q = r.next_position;
  }
  std::printf("  closest to the wrist singularity: |q5| = %.3f rad, largest kappa %.1f\n", out.min_q5,
              out.max_condition);
  std::printf("  tracking error: largest %.2f mm, final %.4f mm\n", 1e3 * out.max_error,
              1e3 * out.final_error);
  return out;
}
}  // namespace

int main() {
  const UrChain ur10 = stackpick::ur10<double>();
  std::printf("UR10 tool along the belt at %.3f m/s, %d Hz, frame A commands (see the header comment)\n",
              kBelt, static_cast<int>(1 / kDt));

  const ServoParamsd defaults;
  const RunResult r1 = run("run 1: beta = 0.20 rad, default parameters", ur10, 0.20, defaults);
  const RunResult r2a =
      run("run 2a: beta = 0.08 rad, default parameters (hard stop at kappa 30)", ur10, 0.08, defaults);
  ServoParamsd damped;
  damped.singularity_scaling = false;
  const RunResult r2b =
      run("run 2b: beta = 0.08 rad, DLS damping alone (singularity_scaling = false)", ur10, 0.08, damped);

  // Checks: run 1 slows down and recovers (ok → decelerating → ok, no chatter) and
  // tracks; run 2a is held back by the hard stop; run 2b passes closer and tracks.
  bool ok = true;
  auto expect = [&](bool cond, const char* what) {
    if (!cond) std::printf("CHECK FAILED: %s\n", what);
    ok = ok && cond;
  };
  expect(r1.transitions == 2, "run 1: exactly two status transitions (ok -> decelerating -> ok)");
  expect(r1.max_condition > 17.0 && r1.max_condition < 30.0,
         "run 1: decelerated without reaching the hard stop");
  expect(r1.max_error < 0.01 && r1.final_error < 1e-4,
         "run 1: tracking within 10 mm, final error below 0.1 mm");
  expect(r2a.max_error > 0.05, "run 2a: the hard stop holds the tool back");
  expect(r2b.max_condition > 30.0, "run 2b: passes beyond moveit_servo's hard stop");
  expect(r2b.max_error < 0.01 && r2b.final_error < 1e-4,
         "run 2b: tracking within 10 mm, final error below 0.1 mm");
  for (const RunResult* r : {&r1, &r2a, &r2b}) {
    expect(r->within_limits, "joint speeds within the UR10 limits");
    expect(!r->rejected, "no rejected input");
  }
  std::printf("\n%s\n", ok ? "all checks passed" : "some checks FAILED");
  return ok ? 0 : 1;
}
