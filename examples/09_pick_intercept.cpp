// 09: planning one pick from a moving belt (thesis chapter 5, steps 5-13).
//
// A notch is seen at t = 0 s on a 0.019 m/s belt. The program plans the intercept
// (t1 = now + t_d, the hover pose above where the notch will be, the down move and the
// wait before it), then the five servo phases in frame A (probe, slice, move down,
// slide the notch in, grasp) and their base-frame twists V_base = Ad(base_T_A) V_A.
// It prints the plan and checks that the probe ends d_def ahead of the moving notch and
// that the jaw's leading edge ends on the envelopes' centre line. Run it with no arguments.
#include <cmath>
#include <cstdio>

#include <stackpick/pick/intercept.hpp>
#include <stackpick/pick/servo_phases.hpp>

namespace {

void print_pose(const char* name, const stackpick::Posed& T) {
  const Eigen::Vector3d p = T.translation();
  std::printf("  %-14s p = (%+.4f %+.4f %+.4f) m, tool z = (%+.2f %+.2f %+.2f)\n", name, p.x(), p.y(), p.z(),
              T.linear()(0, 2), T.linear()(1, 2), T.linear()(2, 2));
}

}  // namespace

int main() {
  using namespace stackpick;
  const EnvelopeGeometryd env;

  // Perception (any source): the notch's top edge, middle of the part that sticks out
  // toward the robot; the conveyor velocity as measured by hand (thesis 6.2.2).
  NotchObservationd notch;
  notch.position = Eigen::Vector3d(0.80 - env.width / 2 - env.notch_offset / 2, -0.20, env.height);
  notch.time = 0.0;
  notch.position_std = 0.002;
  ConveyorEstimated belt;
  belt.velocity = Eigen::Vector3d(0.0, 0.019, 0.0);
  belt.velocity_std = 0.0002;

  // The robot waits at P_start, jaws down, out of the camera's view.
  Posed start = Posed::Identity();
  start.linear() = Eigen::Vector3d(-1, 1, -1).asDiagonal();
  start.translation() = Eigen::Vector3d(0.45, 0.0, 0.5);

  const double now = 0.2;  // planning happens a little after the frame
  const InterceptParamsd ip;
  const InterceptPland plan = plan_intercept(notch, belt, now, start, ip, env);
  std::printf("intercept (steps 5-7): %s\n", to_string(plan.status));
  if (plan.status != InterceptStatus::Ok) return 1;
  std::printf("  now %.3f s, t1 = now + t_d = %.3f s\n", plan.now, plan.t1);
  std::printf("  notch at t1      (%+.4f %+.4f %+.4f) m, 1-sigma %.2f mm\n", plan.notch_at_t1.x(),
              plan.notch_at_t1.y(), plan.notch_at_t1.z(), plan.predicted_std * 1e3);
  print_pose("hover", plan.hover_move.end);
  print_pose("touchdown", plan.down_move.end);
  std::printf("  hover move %.3f s, then wait %.3f s, down move t_down %.3f s (starts at %.3f s)\n",
              plan.hover_move.duration, plan.wait, plan.down_move.duration, plan.down_start);

  const ServoPland servo = plan_servo_phases(plan.down_move.end, plan.belt_speed, plan.slice_sign,
                                             plan.standoff, ServoPhaseParamsd{}, env);
  std::printf("\nservo phases (steps 9-13), twists in frame A and in the base frame:\n");
  std::printf("  %-12s %7s %8s   %-26s %-26s\n", "phase", "start s", "dur s", "v_A (m/s)", "v_base (m/s)");
  for (int i = 0; i < 5; ++i) {
    const TwistSegmentd& seg = servo.phases[static_cast<std::size_t>(i)];
    const Eigen::Vector3d vA = seg.twist.linear();
    const Eigen::Vector3d vB = seg.base_twist().linear();
    std::printf("  %-12s %7.3f %8.3f   (%+.4f %+.4f %+.4f)  (%+.4f %+.4f %+.4f)\n",
                to_string(static_cast<ServoPhase>(i)),
                plan.t1 + servo.start_times[static_cast<std::size_t>(i)], seg.duration, vA.x(), vA.y(),
                vA.z(), vB.x(), vB.y(), vB.z());
  }
  print_pose("after grasp", servo.end_tool);

  // Checks: the probe gains standoff + d_def on the belt-moving notch; slice + slide bring
  // the jaw's leading edge to the envelopes' centre line (x = 0.80 m).
  const TwistSegmentd& probe = servo[ServoPhase::Probe];
  const double gain = (probe.twist.linear().y() - plan.belt_speed) * probe.duration - plan.standoff;
  const double edge_x = servo.end_tool.translation().x();
  std::printf("\nprobe ends %.2f mm ahead of the moving notch (d_def = 10 mm); jaw edge at x = %.4f m\n",
              gain * 1e3, edge_x);
  const bool ok = std::abs(gain - 0.010) < 1e-12 && std::abs(edge_x - 0.80) < 1e-12 && plan.wait > 0.0;
  std::printf("%s\n", ok ? "check passed" : "CHECK FAILED");
  return ok ? 0 : 1;
}
