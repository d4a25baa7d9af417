/**
 * @file
 * @brief The timed model of one arm on the packing line: its cycle as a sequence of
 * phases of given durations (line/cycle_timing.hpp), with the grasp drawn per pick from
 * a seeded generator when it ends on the gripper's full-force event, and the box swap.
 *
 * Phases after the plan at P_start (time t_p): lead (hover, wait, descent) → touchdown
 * t1 → probe, slice, move down, slide, grasp (the jaw follows the belt) → lift (the
 * stack is off the belt) → to the box → [wait for an empty box] → into the box →
 * release (packed) → zig-zag → out of the box → to P_start [→ perception wait] → free.
 */
#pragma once

#include <cstdint>
#include <limits>

#include "stackpick/core/error.hpp"
#include "stackpick/line/cycle_timing.hpp"
#include "stackpick/line/line_arm.hpp"

namespace stackpick {
namespace detail {
/// SplitMix64 (Steele, Lea & Flood, "Fast splittable pseudorandom number generators",
/// OOPSLA 2014): a tiny generator whose stream is the same on every standard library.
struct SplitMix64 {
  std::uint64_t state;  ///< current state
  /// Next 64 random bits.
  std::uint64_t next() noexcept {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1).
  double uniform() noexcept { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
};
}  // namespace detail

/// An arm whose cycle is the timed model (line/cycle_timing.hpp).
class TimedArm : public LineArm {
 public:
  /**
   * @param[in] area   its work area
   * @param[in] timing the phase durations
   * @param[in] seed   seed of the grasp-time draws (GraspTiming::OnEvent)
   * @param[in] index  the arm's index on the line (copied into its cycles)
   * @throws InvalidArgument for an invalid timing (validate(CycleTiming)).
   */
  TimedArm(const WorkArea& area, const CycleTiming& timing, std::uint64_t seed = 1, int index = 0)
      : area_(area), timing_(timing), rng_{seed}, index_(index) {
    validate(timing_);
  }

  const WorkArea& work_area() const noexcept override { return area_; }
  double free_time() const noexcept override { return free_; }
  double lead_time(double touchdown_position) const noexcept override {
    return timing_.lead_time + timing_.extra_at(touchdown_position - area_.arm_position).approach_extra;
  }
  double expected_cycle_time(double touchdown_position) const noexcept override {
    const MoveTimeSample e = timing_.extra_at(touchdown_position - area_.arm_position);
    return timing_.cycle_time() + e.approach_extra + e.transfer_extra;
  }

  ArmCycle start_cycle(const BeltStack& s, const LineIntercept& plan) override {
    STACKPICK_CHECK(plan.plan_time >= free_ - 1e-9, "plan.plan_time", "the arm is not free yet");
    const MoveTimeSample e = timing_.extra_at(plan.touchdown_position - area_.arm_position);
    ArmCycle c;
    c.arm = index_;
    c.stack = s.id;
    c.plan_time = plan.plan_time;
    c.touchdown_time = plan.touchdown_time;
    c.touchdown_position = plan.touchdown_position;
    c.grasp_time = timing_.grasp_timing == GraspTiming::Fixed
                       ? timing_.grasp
                       : timing_.grasp_min + (timing_.grasp_max - timing_.grasp_min) * rng_.uniform();
    c.picked_time = c.touchdown_time + timing_.servo_time() + c.grasp_time + timing_.lift;
    const double at_box = c.picked_time + timing_.to_box + e.transfer_extra;
    c.place_start = std::max(at_box, box_ready_);
    c.box_wait = c.place_start - at_box;
    c.placed_time = c.place_start + timing_.into_box + timing_.release;
    const double out = c.placed_time + timing_.zigzag + timing_.out_of_box;
    if (++in_box_ == timing_.stacks_per_box) {
      in_box_ = 0;
      box_ready_ = out + timing_.box_swap_time;
    }
    c.free_time = out + timing_.to_start + timing_.perception_wait;
    free_ = c.free_time;
    return c;
  }

  /// The phase durations.
  const CycleTiming& timing() const noexcept { return timing_; }
  /// Stacks in the current box.
  int stacks_in_box() const noexcept { return in_box_; }

 private:
  WorkArea area_;
  CycleTiming timing_;
  detail::SplitMix64 rng_;
  int index_ = 0;
  double free_ = -std::numeric_limits<double>::infinity();  // free from the start
  double box_ready_ = 0;
  int in_box_ = 0;
};

}  // namespace stackpick
