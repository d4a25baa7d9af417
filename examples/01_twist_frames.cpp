// 01: moving a twist between frames (thesis chapter 5, Cartesian velocity control step 1).
//
// The pick phases command the gripper in frame A (x across the belt, y along it, z
// down). The servo needs the twist in the robot's base frame: V_base = Ad(base_T_A) V_A.
// Run it with no arguments; it prints the twist in both frames and checks the
// rigid-body rule v_p = v + ω × r for the tool point.
#include <cstdio>

#include <stackpick/core.hpp>

int main() {
  using namespace stackpick;
  // Frame A over the belt, 0.8 m out: A_y along the belt (+y_W), A_z down, so the
  // right-handed A_x points across the belt toward the robot (−x_W): π about y_W.
  const Posed base_T_A =
      make_pose(exp_so3(Eigen::Vector3d(0.0, pi<double>, 0.0)), Eigen::Vector3d(0.8, 0.0, 0.2), "base_T_A");
  // Match a 0.019 m/s belt along A_y while slicing along A_x at 0.01 m/s and yawing slowly.
  const Twistd V_A(Eigen::Vector3d(0.01, 0.019, 0.0), Eigen::Vector3d(0.0, 0.0, 0.05));
  const Twistd V_base = transform_twist(base_T_A, V_A);

  std::printf("twist in A    : v = (%+.4f %+.4f %+.4f) m/s, w = (%+.4f %+.4f %+.4f) rad/s\n",
              V_A.linear().x(), V_A.linear().y(), V_A.linear().z(), V_A.angular().x(), V_A.angular().y(),
              V_A.angular().z());
  std::printf("twist in base : v = (%+.4f %+.4f %+.4f) m/s, w = (%+.4f %+.4f %+.4f) rad/s\n",
              V_base.linear().x(), V_base.linear().y(), V_base.linear().z(), V_base.angular().x(),
              V_base.angular().y(), V_base.angular().z());
  std::printf("(the base-frame linear part is the velocity of the body point at the base origin)\n");

  // The velocity of A's origin itself, seen from the base: v + ω × r.
  const Eigen::Vector3d v_origin = shift_twist(V_base, base_T_A.translation()).linear();
  const Eigen::Vector3d expected = base_T_A.linear() * V_A.linear();
  std::printf("A's origin moves at (%+.4f %+.4f %+.4f) m/s in the base frame\n", v_origin.x(), v_origin.y(),
              v_origin.z());
  return (v_origin - expected).norm() < 1e-12 ? 0 : 1;
}
