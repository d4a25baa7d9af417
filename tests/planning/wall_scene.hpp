// A UR10 with the cell's gripper and a wall across a straight transfer (tests/planning,
// tests/collision): the line from A to B at x = 0.6 m, z = 0.25 m crosses a 0.30 m high
// wall at y = 0, too long to go round.
#pragma once

#include <vector>

#include <stackpick/collision/checker.hpp>
#include <stackpick/kinematics/ur.hpp>
#include <stackpick/planning/transfer.hpp>

namespace stackpick::test {

/// The cell's arm: UR10 with the gripper's tool length along the flange z.
inline SerialChain<6, double> wall_arm() {
  SerialChain<6, double> ur = ur10();
  Posed tool = Posed::Identity();
  tool.translation() = Eigen::Vector3d(0, 0, GripperGeometry{}.tool_length);
  ur.set_tool(tool);
  return ur;
}

/// Jaws down, tool y along +y_W (frame A of the reference cell), TCP at (x, y, z).
inline Posed wall_pose(double x, double y, double z) {
  Posed T = Posed::Identity();
  T.linear() = Eigen::Vector3d(-1, 1, -1).asDiagonal();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

/// A fixed box obstacle.
inline Obstacle wall_box(const char* name, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  Obstacle o;
  o.name = name;
  o.kind = ObstacleKind::Other;
  o.box = aabb_box<double>(lo, hi);
  return o;
}

/// The wall: 10 mm thick across y = 0, x from 0.2 to 1.1 m, up to z = 0.30 m.
inline Obstacle the_wall() { return wall_box("wall", {0.2, -0.005, 0.0}, {1.1, 0.005, 0.30}); }

/// The joints at pose T nearest the cell's nominal configuration.
inline Eigen::Matrix<double, 6, 1> wall_joints(const UrInverseKinematics<double>& ik, const Posed& T) {
  const Eigen::Matrix<double, 6, 1> nominal =
      (Eigen::Matrix<double, 6, 1>() << 0.0, -1.9, 1.9, -1.57, -1.57, 0.0).finished();
  return ik.nearest(T, nominal).value();
}

/// The smallest clearance of the checker over the plan's path, joint-linear between
/// samples, evaluated at @p sub points per sample step (the start included).
inline double sampled_clearance(const CollisionChecker& checker, const Eigen::Matrix<double, 6, 1>& q0,
                                const std::vector<Eigen::Matrix<double, 6, 1>>& q,
                                const std::vector<double>& time, double t0, int sub) {
  double best = checker.clearance(q0, t0).closest.distance;
  Eigen::Matrix<double, 6, 1> prev = q0;
  double prev_t = 0.0;
  for (std::size_t k = 0; k < q.size(); ++k) {
    for (int s = 1; s <= sub; ++s) {
      const double a = double(s) / double(sub);
      const Eigen::Matrix<double, 6, 1> qs = prev + a * (q[k] - prev);
      best = std::min(best, checker.clearance(qs, t0 + prev_t + a * (time[k] - prev_t)).closest.distance);
    }
    prev = q[k];
    prev_t = time[k];
  }
  return best;
}

}  // namespace stackpick::test
