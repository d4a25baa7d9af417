// 02: Cartesian moves with trapezoidal timing (thesis chapter 5, "linear and circular
// trajectories").
//
// The pick cycle approaches the conveyor on straight lines and swings between belt and
// box on arcs. This program plans both with the library's segments, times them with
// Pilz-style trapezoidal profiles (the slower of translation and rotation sets the
// duration), samples them at the 1 kHz servo rate into preallocated storage and prints a
// few waypoints. Run it with no arguments; it exits 0 only if every sampled waypoint is
// where the geometry says (on the line / on the circle), the speeds respect the limits,
// and both segments start and end exactly at the requested poses.
#include <cmath>
#include <cstdio>
#include <vector>

#include <stackpick/core.hpp>
#include <stackpick/motion/circular_segment.hpp>
#include <stackpick/motion/linear_segment.hpp>
#include <stackpick/motion/timed_segment.hpp>

namespace {
using namespace stackpick;

Posed tool_pose(double x, double y, double z, double yaw) {
  // Gripper pointing down (tool z along -z_W), turned by yaw about the vertical.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(pi<double>, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return make_pose(R, Eigen::Vector3d(x, y, z), "tool_pose");
}

void print_sample(const char* label, const CartesianSampled& s) {
  const Eigen::Vector3d p = s.pose.translation();
  std::printf("  %-6s t = %6.3f s  p = (%+.4f %+.4f %+.4f) m  |v| = %.4f m/s  |w| = %.4f rad/s\n", label,
              s.time, p.x(), p.y(), p.z(), s.twist.linear().norm(), s.twist.angular().norm());
}

template <typename Traj>
void print_segment(const char* name, const Traj& traj) {
  std::printf("%s: duration %.4f s\n", name, traj.duration());
  const double fractions[] = {0.0, 0.25, 0.5, 0.75, 1.0};
  const char* labels[] = {"start", "1/4", "1/2", "3/4", "end"};
  for (int i = 0; i < 5; ++i) print_sample(labels[i], traj.sample(fractions[i] * traj.duration()));
}
}  // namespace

int main() {
  using namespace stackpick;
  CartesianLimitsd limits;  // 0.25 m/s, 0.5 m/s², 0.5 rad/s, 1 rad/s² (cautious defaults)
  bool ok = true;

  // 1. Linear approach: from the camera-clear pose down to just behind a notch,
  //    turning the gripper by 0.3 rad on the way (thesis ch. 5, pick steps 1 and 7).
  const Posed hover = tool_pose(0.55, -0.30, 0.45, 0.0);
  const Posed behind_notch = tool_pose(0.78, 0.05, 0.15, 0.3);
  const auto approach = time_trapezoidal(LinearSegmentd(hover, behind_notch), limits);
  print_segment("linear approach", approach);

  // 2. Circular swing to the box: a half circle (180°) about a centre above the cell,
  //    in the vertical plane through both ends, over the top (its normal given explicitly:
  //    a half circle has no unique plane otherwise).
  const Posed lift = tool_pose(0.78, 0.05, 0.45, 0.3);
  const Posed over_box = tool_pose(0.78, -0.55, 0.45, 1.2);
  const Eigen::Vector3d centre(0.78, -0.25, 0.45);
  const auto swing = time_trapezoidal(
      CircularSegmentd::from_centre(lift, over_box, centre, Eigen::Vector3d(1, 0, 0)), limits);
  print_segment("circular swing", swing);
  std::printf("  arc: radius %.3f m, angle %.1f deg, highest point z = %.3f m\n", swing.path().radius(),
              swing.path().arc_angle() * 180 / pi<double>,
              swing.pose(swing.duration() / 2).translation().z());

  // 3. Waypoints at the 1 kHz servo rate, into storage allocated once.
  const double period = 0.001;
  std::vector<CartesianSampled> waypoints(
      std::max(approach.sample_count(period), swing.sample_count(period)));
  const SampleResult a = approach.sample_all(period, waypoints.data(), waypoints.size());
  double worst_line = 0, worst_speed = 0, worst_w = 0;
  const Eigen::Vector3d d = (behind_notch.translation() - hover.translation()).normalized();
  for (std::size_t k = 0; k < a.count; ++k) {
    const Eigen::Vector3d r = waypoints[k].pose.translation() - hover.translation();
    worst_line = std::max(worst_line, (r - r.dot(d) * d).norm());
    worst_speed = std::max(worst_speed, waypoints[k].twist.linear().norm());
    worst_w = std::max(worst_w, waypoints[k].twist.angular().norm());
  }
  ok = ok && a.status == SampleStatus::Ok && waypoints[0].pose.matrix() == hover.matrix() &&
       waypoints[a.count - 1].pose.matrix() == behind_notch.matrix();
  std::printf(
      "approach: %zu waypoints at 1 kHz, max distance from the line %.1e m, peak %.4f m/s, %.4f rad/s\n",
      a.count, worst_line, worst_speed, worst_w);
  ok = ok && worst_line < 1e-12 && worst_speed <= limits.linear_velocity * (1 + 1e-12) &&
       worst_w <= limits.angular_velocity * (1 + 1e-12);

  const SampleResult b = swing.sample_all(period, waypoints.data(), waypoints.size());
  double worst_circle = 0;
  worst_speed = 0;
  for (std::size_t k = 0; k < b.count; ++k) {
    worst_circle = std::max(
        worst_circle, std::abs((waypoints[k].pose.translation() - centre).norm() - swing.path().radius()));
    worst_speed = std::max(worst_speed, waypoints[k].twist.linear().norm());
  }
  ok = ok && b.status == SampleStatus::Ok && waypoints[0].pose.matrix() == lift.matrix() &&
       waypoints[b.count - 1].pose.matrix() == over_box.matrix();
  std::printf("swing:    %zu waypoints at 1 kHz, max distance from the circle %.1e m, peak %.4f m/s\n",
              b.count, worst_circle, worst_speed);
  ok = ok && worst_circle < 1e-12 && worst_speed <= limits.linear_velocity * (1 + 1e-12);

  std::printf("%s\n", ok ? "endpoints exact, geometry and limits check out" : "CHECK FAILED");
  return ok ? 0 : 1;
}
