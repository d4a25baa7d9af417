// 13: a packing line of several arms on one belt (docs/line.md).
//
// Three timed arms (the cell simulation's 21.07 s joint-limit cycle) stand 4.1 m apart
// along a belt running at 0.022 m/s with a continuous envelope line: a stack every
// 0.155 m, i.e. every 7.05 s. Each arm's work area comes from the intercept's reach shell
// at the four pick points; the program runs one simulated hour with each dispatch
// policy and prints how many stacks were packed, skipped and passed out, then shows the
// bound ceil(cycle / period) and what one arm fewer packs. Run it with no arguments.
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <stackpick/line.hpp>

using namespace stackpick;

namespace {

std::unique_ptr<DispatchPolicy> policy(const std::string& name) {
  if (name == "round_robin") return std::make_unique<RoundRobinDispatch>();
  if (name == "first_reachable") return std::make_unique<FirstReachableDispatch>();
  return std::make_unique<LookaheadDispatch>();
}

StackCounts run(int arms, double speed, const std::string& name, bool print_areas) {
  const CycleTiming timing = joint_limit_cycle_timing();
  // Touchdown positions for which the hover, touchdown, servo-end and lift points are in
  // the reach shell, with the jaw following the belt for the longest grasp.
  const auto span =
      reach_span(pick_points(PickGeometry{}), speed * timing.follow_time_max(), ShellReachable{});
  if (!span) return {};
  std::vector<std::unique_ptr<LineArm>> line_arms;
  for (int k = 0; k < arms; ++k) {
    const WorkArea w = make_work_area(4.1 * k, *span, speed, timing.lead_time);
    if (print_areas)
      std::printf("  arm %d at %.1f m: upstream %.3f, allocation %.3f, exit %.3f m\n", k, w.arm_position,
                  w.upstream, w.allocation, w.exit);
    line_arms.push_back(std::make_unique<TimedArm>(w, timing, 1 + static_cast<std::uint64_t>(k), k));
  }
  PackingLine line(std::move(line_arms), policy(name));
  ConveyorEstimated conveyor;
  conveyor.velocity = Vector3<double>(0, speed, 0);  // +y_W, as the estimator reports it
  const double period = stack_period(0.155, speed);
  // The camera sees each notch 3 m upstream of the first arm; detections at its frame times.
  for (int k = 0; k * period <= 3600; ++k) line.detect(-3.0, k * period, conveyor);
  line.advance(3600);
  line.finish();  // no more stacks: run on until every one is packed or gone
  return line.counts();
}

}  // namespace

int main() {
  const double speed = 0.022;
  const CycleTiming timing = joint_limit_cycle_timing();
  const double period = stack_period(0.155, speed);
  const int bound = arms_bound(timing.cycle_time(), period);
  std::printf("belt %.3f m/s: a stack every %.2f s; cycle %.2f s; bound ceil(cycle / period) = %d arms\n",
              speed, period, timing.cycle_time(), bound);
  std::printf("work areas (reach shell):\n");
  run(bound, speed, "lookahead", true);
  int failures = 0;
  for (const char* name : {"round_robin", "first_reachable", "lookahead"}) {
    const StackCounts c = run(bound, speed, name, false);
    std::printf("%-16s %d arms: %d supplied, %d packed (%.1f %%), %d skipped, %d passed out\n", name, bound,
                c.supplied, c.packed, 100.0 * c.packed / c.supplied, c.skipped, c.passed_out);
    if (c.packed + c.skipped + c.passed_out != c.supplied || c.missed() != 0) ++failures;
  }
  const StackCounts fewer = run(bound - 1, speed, "lookahead", false);
  std::printf("lookahead        %d arms: %.1f %% packed (%d missed)\n", bound - 1,
              100.0 * fewer.packed / fewer.supplied, fewer.missed());
  if (fewer.missed() == 0) ++failures;  // fewer arms than the bound cannot keep up
  std::printf("%s\n", failures == 0 ? "ok" : "UNEXPECTED");
  return failures == 0 ? 0 : 1;
}
