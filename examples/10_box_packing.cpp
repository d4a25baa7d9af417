// 10: packing five stacks into the inclined box (thesis Figure 5.3, Algorithm 1).
//
// The default box (0.568 x 0.254 x 0.35 m, inclined 0.3785 rad) takes 1000 envelopes:
// five stacks of 200. For each stack the program prints the pre-place and place poses
// of the tool point (the fixed jaw's tip), compares the thesis's equations with the
// rigid box frame, books the filled length, and finally shows that a sixth stack is
// refused. It also sizes the gripper cylinder (thesis 3.1). Run it with no arguments.
#include <cmath>
#include <cstdio>

#include <stackpick/packing/gripper_sizing.hpp>
#include <stackpick/packing/inclined_box.hpp>

int main() {
  using namespace stackpick;
  const EnvelopeGeometryd env;
  BoxFilld fill;  // default InclinedBox
  const InclinedBoxd& box = fill.box();
  const double stack = env.stack_thickness();
  std::printf("box %.3f x %.3f x %.3f m at %.4f rad, floor centre (%+.3f %+.3f %+.3f) m\n", box.length,
              box.breadth, box.height, box.inclination, box.origin.x(), box.origin.y(), box.origin.z());
  std::printf("stack of %d envelopes: %.4f m on the belt, %.4f m packed\n\n", env.envelopes_per_stack, stack,
              fill.packed_length(stack));

  bool ok = true;
  for (int i = 0; fill.fits(stack); ++i) {
    const PlacePosesd p = fill.next_place(env);
    const Eigen::Vector3d pre = p.pre_place.translation(), pl = p.place.translation();
    // The thesis's equations with its example b = envelope height, and ours, agree for θ > 0.
    const Eigen::Vector3d thesis = thesis_box_point(box, p.a, env.height);
    const double diff = (thesis - box_point(box, p.a, env.height)).norm();
    ok = ok && diff < 1e-12;
    std::printf("stack %d: a = %.4f m\n", i + 1, p.a);
    std::printf("  pre-place (%+.4f %+.4f %+.4f) m   place (%+.4f %+.4f %+.4f) m  (b = %.3f m)\n", pre.x(),
                pre.y(), pre.z(), pl.x(), pl.y(), pl.z(), p.depth_place);
    std::printf("  Fig 5.3 point at b = h: (%+.4f %+.4f %+.4f) m, |thesis - rigid| = %.1e m\n", thesis.x(),
                thesis.y(), thesis.z(), diff);
    fill.add(stack);
    std::printf("  filled length %.4f m, room left %.4f m\n", fill.filled_length(), fill.room_left());
  }
  const Eigen::Vector3d tool_z = place_rotation(box).col(2);
  std::printf("\ntool z at place (%+.4f %+.4f %+.4f): tilted %.4f rad from vertical, like the box\n",
              tool_z.x(), tool_z.y(), tool_z.z(), std::acos(-tool_z.z()));
  std::printf("box full: %s after %d stacks (%d envelopes); a sixth stack fits: %s\n",
              fill.full() ? "yes" : "no", fill.stacks(), fill.stacks() * env.envelopes_per_stack,
              fill.fits(stack) ? "yes" : "no");

  const GripperSizingd g = size_gripper<double>();
  std::printf("\ngripper (3.1): F = %.2f N, F_n = %.1f N, F_grip = %.1f N, D_min = %.1f mm -> %.0f mm bore\n",
              g.weight, g.normal_force, g.grip_force, g.min_bore * 1e3,
              g.standard_bore ? *g.standard_bore * 1e3 : 0.0);

  ok = ok && fill.stacks() == 5 && fill.full() && std::abs(fill.filled_length() - 0.568) < 1e-9 &&
       g.standard_bore && std::abs(*g.standard_bore - 0.016) < 1e-12;
  std::printf("%s\n", ok ? "check passed" : "CHECK FAILED");
  return ok ? 0 : 1;
}
