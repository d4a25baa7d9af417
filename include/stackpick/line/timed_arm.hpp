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
 *
 * With observed cycles (CycleTiming::observed) the arm is a statistical model instead:
 * the lead is the timing's, everything after the touchdown is one observation drawn per
 * pick from those nearest in touchdown position (its delay, its pick failure, its moves
 * between picks), and the expected cycle a dispatcher plans with is the lead plus the
 * mean of those among them that packed their stack.
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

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
    build_pools();
  }

  const WorkArea& work_area() const noexcept override { return area_; }
  double free_time() const noexcept override { return free_; }
  double lead_time(double touchdown_position) const noexcept override {
    return timing_.lead_time + timing_.extra_at(touchdown_position - area_.arm_position).approach_extra;
  }
  double expected_cycle_time(double touchdown_position) const noexcept override {
    if (!pools_.empty())
      return lead_time(touchdown_position) + pool_mean_[pool_index(touchdown_position - area_.arm_position)];
    const MoveTimeSample e = timing_.extra_at(touchdown_position - area_.arm_position);
    return timing_.cycle_time() + e.approach_extra + e.transfer_extra;
  }

  /**
   * @brief s, the shortest expected cycle over the work area's touchdown positions
   * (scanned every 5 mm from upstream to exit): the cycle of an arm that always picks
   * where picking is cheapest, a lower bound on its mean cycle on any line.
   */
  double best_cycle_time() const noexcept {
    double best = std::numeric_limits<double>::infinity();
    for (double p = area_.upstream;; p += 0.005) {
      const double q = std::min(p, area_.exit);
      best = std::min(best, expected_cycle_time(q));
      if (q >= area_.exit) break;
    }
    return best;
  }

  ArmCycle start_cycle(const BeltStack& s, const LineIntercept& plan) override {
    STACKPICK_CHECK(plan.plan_time >= free_ - 1e-9, "plan.plan_time", "the arm is not free yet");
    if (!pools_.empty()) return start_observed(s, plan);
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
  static constexpr double kPoolStep = 0.005;  // m, grid of the precomputed neighbour pools

  // For each grid node over the observed u range, the observed_neighbours observations
  // nearest in u and the mean `free` of those that packed their stack.
  void build_pools() {
    const auto& obs = timing_.observed;
    if (obs.empty()) return;
    double lo = obs.front().u, hi = lo;
    for (const ObservedCycle& o : obs) lo = std::min(lo, o.u), hi = std::max(hi, o.u);
    pool_lo_ = lo;
    const auto nodes = static_cast<std::size_t>(std::floor((hi - lo) / kPoolStep)) + 1;
    const std::size_t k = std::min(obs.size(), static_cast<std::size_t>(timing_.observed_neighbours));
    std::vector<std::size_t> idx(obs.size());
    for (std::size_t n = 0; n < nodes; ++n) {
      const double u = lo + kPoolStep * static_cast<double>(n);
      for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
      std::partial_sort(idx.begin(), idx.begin() + static_cast<std::ptrdiff_t>(k), idx.end(),
                        [&](std::size_t a, std::size_t b) {
                          const double da = std::abs(obs[a].u - u), db = std::abs(obs[b].u - u);
                          return da < db || (da == db && a < b);
                        });
      pools_.emplace_back(idx.begin(), idx.begin() + static_cast<std::ptrdiff_t>(k));
      // planned for the pick to succeed: a failed pick frees the arm early but loses its
      // stack, and must not make a position look cheap
      double m = 0, m_all = 0;
      int packed = 0;
      for (std::size_t i = 0; i < k; ++i) {
        m_all += obs[idx[i]].free;
        if (obs[idx[i]].packed) m += obs[idx[i]].free, ++packed;
      }
      pool_mean_.push_back(packed > 0 ? m / packed : m_all / static_cast<double>(k));
    }
  }
  std::size_t pool_index(double u) const noexcept {
    const double f = std::round((u - pool_lo_) / kPoolStep);
    if (!(f > 0)) return 0;
    return std::min(pools_.size() - 1, static_cast<std::size_t>(f));
  }
  ArmCycle start_observed(const BeltStack& s, const LineIntercept& plan) {
    const std::vector<std::size_t>& pool = pools_[pool_index(plan.touchdown_position - area_.arm_position)];
    const auto j = std::min(pool.size() - 1,
                            static_cast<std::size_t>(rng_.uniform() * static_cast<double>(pool.size())));
    const ObservedCycle& o = timing_.observed[pool[j]];
    const double t1 = plan.touchdown_time;
    ArmCycle c;
    c.arm = index_;
    c.stack = s.id;
    c.plan_time = plan.plan_time;
    c.touchdown_time = t1 + o.delay;
    c.touchdown_position = s.position(c.touchdown_time);
    c.grasp_time = timing_.grasp_mean();
    c.picked_time = t1 + o.picked;
    c.packed = o.packed;
    double wait = 0;
    if (o.packed) wait = std::max(0.0, box_ready_ - (t1 + o.place_start));
    c.place_start = t1 + o.place_start + wait;
    c.box_wait = wait;
    c.placed_time = t1 + o.placed + wait;
    c.free_time = t1 + o.free + wait;
    if (o.packed && ++in_box_ == timing_.stacks_per_box) {
      in_box_ = 0;
      // the jaw leaves the box at about the end of the cycle less the way back
      box_ready_ = c.free_time - timing_.to_start - timing_.perception_wait + timing_.box_swap_time;
    }
    free_ = c.free_time;
    return c;
  }

  WorkArea area_;
  CycleTiming timing_;
  detail::SplitMix64 rng_;
  int index_ = 0;
  double free_ = -std::numeric_limits<double>::infinity();  // free from the start
  double box_ready_ = 0;
  int in_box_ = 0;
  double pool_lo_ = 0;
  std::vector<std::vector<std::size_t>> pools_;
  std::vector<double> pool_mean_;
};

}  // namespace stackpick
