// 03: UR10 kinematics for a pick over the conveyor (thesis ch. 5; cell in docs/cell-model.md).
//
// The thesis's arm is a UR10 carrying a gripper. This program
//   1. computes forward kinematics of the usual "tool down" home configuration,
//   2. asks for a pick pose above the belt (0.80 m out, gripper axis down, jaws along
//      the belt) and lists all 8 closed-form IK solutions with their arm branches,
//   3. picks the solution nearest the home configuration (the one a joint move from
//      home would take, with each joint's 2π-equivalent chosen to move least),
//   4. checks that FK of every solution gives the pick pose back.
// Run it with no arguments; it exits 0 when every round trip is within 1e-10.
#include <cmath>
#include <cstdio>

#include <stackpick/geometry/pose.hpp>
#include <stackpick/geometry/so3.hpp>
#include <stackpick/kinematics/ur.hpp>
#include <stackpick/kinematics/ur_ik.hpp>

namespace {
using namespace stackpick;

void print_pose(const char* label, const Posed& T) {
  const Eigen::Vector3d p = T.translation();
  const Eigen::Vector3d z = T.linear().col(2);
  std::printf("%s: p = (%+.4f %+.4f %+.4f) m, tool z axis = (%+.3f %+.3f %+.3f)\n", label, p.x(), p.y(),
              p.z(), z.x(), z.y(), z.z());
}

void print_q(const char* label, const UrChain::JointVector& q) {
  std::printf("%s (%+.4f %+.4f %+.4f %+.4f %+.4f %+.4f) rad", label, q(0), q(1), q(2), q(3), q(4), q(5));
}

}  // namespace

int main() {
  // The thesis's UR10 with an example gripper whose grasp point (TCP) sits 0.20 m out
  // along the flange axis.
  UrChain ur = ur10();
  ur.set_tool(make_pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, 0.20), "flange_T_tool"));
  const UrInverseKinematicsd ik(ur);

  // 1. Forward kinematics of the home configuration.
  UrChain::JointVector home;
  // (UR arms stretch along −x of the base at q = 0: q1 = π faces the belt at +x.)
  home << pi<double>, -pi<double> / 2, pi<double> / 2, -pi<double> / 2, -pi<double> / 2, 0.0;
  print_q("home q =", home);
  std::printf("\n");
  print_pose("FK(home)     ", ur.forward(home));

  // 2. A pick pose over the belt centre line (x = 0.80 m), 0.05 m above a 0.105 m
  // stack: tool z down, tool y along the belt (+y_W), i.e. the servo frame A's axes.
  const Posed pick =
      make_pose(exp_so3(Eigen::Vector3d(0.0, pi<double>, 0.0)), Eigen::Vector3d(0.80, 0.10, 0.155), "pick");
  print_pose("pick pose    ", pick);
  const IkSolutionsd all = ik.solve(pick);
  std::printf("\n%d IK solutions (shoulder / wrist / elbow branch, FK round-trip error):\n", all.size());
  double worst = 0.0;
  for (int k = 0; k < all.size(); ++k) {
    const double err = (ur.forward(all[k]).matrix() - pick.matrix()).cwiseAbs().maxCoeff();
    worst = std::max(worst, err);
    const std::uint8_t b = all.branch[static_cast<std::size_t>(k)];
    std::printf("  #%d ", k);
    print_q("q =", all[k]);
    std::printf("  %s/%s/%s  err %.1e\n", (b & IkSolutionsd::kShoulder) ? "B" : "A",
                (b & IkSolutionsd::kWrist) ? "-" : "+", (b & IkSolutionsd::kElbow) ? "-" : "+", err);
  }

  // 3. The solution a joint move from home should use.
  const auto nearest = ik.nearest(pick, home);
  if (!nearest) {
    std::printf("no IK solution within the joint limits\n");
    return 1;
  }
  std::printf("\nnearest to home: ");
  print_q("q =", *nearest);
  std::printf(", joint distance %.4f rad\n", (*nearest - home).norm());
  // The same query seeded with wrist 3 wound one turn back (q6 = −2π, the same physical
  // pose as home): the answer stays on that turn instead of unwinding joint 6 by 2π.
  UrChain::JointVector wound = home;
  wound(5) -= 2 * pi<double>;
  const auto nearest_wound = ik.nearest(pick, wound);
  if (nearest_wound)
    std::printf("seeded with q6 - 2π:   q6 = %+.4f rad (vs %+.4f)\n", (*nearest_wound)(5), (*nearest)(5));

  // 4. Round trips.
  const double err_nearest = (ur.forward(*nearest).matrix() - pick.matrix()).cwiseAbs().maxCoeff();
  worst = std::max(worst, err_nearest);
  std::printf("\nworst FK(IK(pick)) error over all solutions: %.2e (limit 1e-10)\n", worst);
  const bool ok = all.size() == 8 && worst < 1e-10 && nearest_wound &&
                  std::abs((*nearest_wound)(5) - (*nearest)(5) + 2 * pi<double>) < 1e-9;
  std::printf("%s\n", ok ? "OK" : "FAILED");
  return ok ? 0 : 1;
}
