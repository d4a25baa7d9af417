// Uses the installed core headers: the umbrella header and the twist frame change.
#include <cmath>
#include <cstdio>

#include <stackpick/core.hpp>

int main() {
  using namespace stackpick;
  Posed base_T_a =
      make_pose(exp_so3(Eigen::Vector3d(0.0, 0.0, pi<double> / 2)), Eigen::Vector3d(1.0, 0.0, 0.0));
  const Twistd v_a(Eigen::Vector3d(0.1, 0.0, 0.0), Eigen::Vector3d::Zero());
  const Twistd v_base = transform_twist(base_T_a, v_a);
  std::printf("stackpick %s: twist in A (0.1,0,0) is (%.3f,%.3f,%.3f) in the base\n", version_string,
              v_base.linear().x(), v_base.linear().y(), v_base.linear().z());
  bool threw = false;
  try {
    (void)make_pose(Eigen::Matrix3d::Zero(), Eigen::Vector3d::Zero(), "base_T_a");
  } catch (const InvalidArgument& e) {
    threw = e.argument() == "base_T_a";
  }
  return (std::abs(v_base.linear().y() - 0.1) < 1e-12 && threw) ? 0 : 1;
}
