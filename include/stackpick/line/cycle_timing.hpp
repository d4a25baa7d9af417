/**
 * @file
 * @brief Per-phase durations of one arm's pick-and-place cycle (thesis chapter 5, steps
 * 1–17), the timed model the packing line uses for each arm.
 *
 * The defaults are the full-fidelity cell simulation's (examples/cell_sim,
 * `stackpick-cell-sim`, docs/cell-sim.md "Where every second of the cycle goes", seed 1,
 * 0.019 m/s, average per placed stack): joint_limit_cycle_timing() is its joint-limit
 * table (21.07 s), thesis_cycle_timing() its thesis-timing table (44.62 s, thesis Table
 * 6.2: 44.63–45.14 s). The servo phases do not depend on the belt speed (time-based
 * plan: fixed durations), so neither does the cycle; the simulation measured 21.07–21.10 s
 * and 44.62–44.64 s at the five speeds.
 */
#pragma once

#include <cmath>
#include <vector>

#include "stackpick/core/error.hpp"

namespace stackpick {

/// How long the grasp phase lasts.
enum class GraspTiming {
  Fixed,    ///< the grasp servo's fixed duration (step 13: "about 2 seconds")
  OnEvent,  ///< ends when the gripper reports full force: drawn per pick in [grasp_min, grasp_max]
};

/// A short snake_case name ("fixed", "on_event").
inline const char* to_string(GraspTiming g) noexcept {
  return g == GraspTiming::Fixed ? "fixed" : "on_event";
}

/// Extra move time when the touchdown is at @p u (m, along the belt from the arm's base)
/// instead of where the cell simulation measured the defaults.
struct MoveTimeSample {
  double u = 0;               ///< m, touchdown position of the notch relative to the arm's base
  double approach_extra = 0;  ///< s, added to the lead time (P_start → hover → touchdown)
  double transfer_extra = 0;  ///< s, added to the transfer (top of the lift → pre-place pose)
};

/**
 * @brief One cycle of an arm as it was observed (a full-fidelity run, or a real cell's
 * log), its times relative to the touchdown the line planned it for.
 *
 * The line plans a touchdown at t1 = plan + lead(u); what happens from there, including
 * a hover move that arrives late and is re-planned, a pick that fails, and whatever the
 * arm does between picks (a move back to its start joints, a settle), is in these times.
 */
struct ObservedCycle {
  double u = 0;            ///< m, planned touchdown position of the notch relative to the arm's base
  double delay = 0;        ///< s, actual touchdown − planned (> 0 after a late hover move was re-planned)
  double picked = 0;       ///< s, planned touchdown → end of the lift (a failed pick: back at P_start)
  double place_start = 0;  ///< s, planned touchdown → the move into the box starts (without a box wait)
  double placed = 0;       ///< s, planned touchdown → released in the box (a failed pick: back at P_start)
  double free = 0;         ///< s, planned touchdown → free to plan again at P_start
  bool packed = true;      ///< false: the pick failed and frees the arm at `free`
};

/// Durations (s) of the phases of one cycle; see the file comment for their source.
struct CycleTiming {
  /// s, t_d: plan at P_start → touchdown (to hover 0.52 + wait 0.05 + descend 0.33; the
  /// cell's fast_lead_time 0.90 s). The intercept is always planned this long before t1.
  double lead_time = 0.90;
  double probe = 1.24;      ///< s, probe (step 9): (standoff + d_def) / Δv_probe (docs/pick.md)
  double slice = 2.00;      ///< s, slice (step 10)
  double move_down = 1.50;  ///< s, move down (step 11)
  double slide = 1.00;      ///< s, slide notch (step 12)
  double grasp = 2.00;      ///< s, grasp servo (step 13, "about 2 seconds"), GraspTiming::Fixed
  GraspTiming grasp_timing = GraspTiming::Fixed;  ///< fixed, or ended by the gripper's full-force event
  double grasp_min = 1.0;    ///< s, shortest gripper closing time (thesis ch. 5 intro: 1–2 s to full force)
  double grasp_max = 2.0;    ///< s, longest gripper closing time (same source)
  double lift = 0.44;        ///< s, lift 0.20 m (step 13)
  double to_box = 1.14;      ///< s, movej to the pre-place pose (step 14)
  double into_box = 0.81;    ///< s, line into the box (step 15)
  double release = 0.50;     ///< s, gripper opens (step 16)
  double zigzag = 7.50;      ///< s, zig-zag retract 0.075 m at 0.01 m/s (step 16, Table 6.3)
  double out_of_box = 0.75;  ///< s, line out of the box (step 16)
  double to_start = 1.29;    ///< s, movej back to P_start (steps 1, 17)
  /// s, wait at P_start for perception frames before planning (thesis timing: 1 s of
  /// frames; joint-limit timing 0: the frames are taken during the return).
  double perception_wait = 0.0;
  int stacks_per_box = 5;  ///< stacks per box (1000 envelopes = 5 × 200, thesis 6.3.1)
  /// s, a full box is unavailable this long after the jaw leaves it (swap). 0 (default):
  /// swapped without stopping the arm — an assumption: an indexing box conveyor behind
  /// the arm, whose swap fits in the ≈ 11.5 s between the jaw leaving a full box and the
  /// next move into the box (to P_start + lead + servo + lift + to the box).
  double box_swap_time = 0.0;
  /// Extra move times against the touchdown position, sorted by u, linearly
  /// interpolated and held at the ends; empty: the moves take the same time wherever
  /// the touchdown is.
  std::vector<MoveTimeSample> move_extra;
  /// Observed cycles (a statistical model of the arm, fitted to a full-fidelity run or a
  /// cell's log). Non-empty: everything after the touchdown is drawn per pick from the
  /// `observed_neighbours` observations nearest in u (a nearest-neighbour bootstrap, Lall
  /// & Sharma, Water Resources Research 32(3):679–693, 1996), and the expected cycle at u
  /// is the lead plus the mean of those that packed; the phase durations then serve only the lead, the work
  /// areas (follow_time_max()) and the box. Empty (default): the phases above.
  std::vector<ObservedCycle> observed;
  int observed_neighbours =
      12;  ///< observations pooled per touchdown position (ours: ≈ 8 % of a 150-pick fit)

  /// s, the servo phases before the grasp (probe + slice + move down + slide).
  double servo_time() const noexcept { return probe + slice + move_down + slide; }
  /// s, the longest the jaw follows the belt (servo phases + the longest grasp).
  double follow_time_max() const noexcept {
    return servo_time() + (grasp_timing == GraspTiming::Fixed ? grasp : grasp_max);
  }
  /// s, the mean grasp phase.
  double grasp_mean() const noexcept {
    return grasp_timing == GraspTiming::Fixed ? grasp : 0.5 * (grasp_min + grasp_max);
  }
  /// s, the whole cycle (planning to free again) with the mean grasp, no extras, no box wait.
  double cycle_time() const noexcept {
    return lead_time + servo_time() + grasp_mean() + lift + to_box + into_box + release + zigzag +
           out_of_box + to_start + perception_wait;
  }
  /// s, the cycle with the longest grasp.
  double cycle_time_max() const noexcept {
    return cycle_time() - grasp_mean() + (follow_time_max() - servo_time());
  }
  /// The interpolated extras at @p u (m, relative to the arm's base): {approach, transfer}, s.
  MoveTimeSample extra_at(double u) const noexcept {
    MoveTimeSample r;
    r.u = u;
    if (move_extra.empty()) return r;
    if (u <= move_extra.front().u)
      return {u, move_extra.front().approach_extra, move_extra.front().transfer_extra};
    if (u >= move_extra.back().u)
      return {u, move_extra.back().approach_extra, move_extra.back().transfer_extra};
    for (std::size_t i = 1; i < move_extra.size(); ++i) {
      const MoveTimeSample& a = move_extra[i - 1];
      const MoveTimeSample& b = move_extra[i];
      if (u <= b.u) {
        const double f = (u - a.u) / (b.u - a.u);
        return {u, a.approach_extra + f * (b.approach_extra - a.approach_extra),
                a.transfer_extra + f * (b.transfer_extra - a.transfer_extra)};
      }
    }
    return r;
  }
};

/**
 * @brief Checks the timing.
 * @throws InvalidArgument naming the field ("timing.probe", ...): durations finite and
 * ≥ 0 (lead_time and zigzag may be 0 too), grasp_min ≤ grasp_max, stacks_per_box ≥ 1,
 * move_extra finite and strictly increasing in u, keeping the lead and (without observed
 * cycles, which time everything after the touchdown themselves) the transfer ≥ 0,
 * observed_neighbours ≥ 1, observed cycles ordered in time.
 */
inline void validate(const CycleTiming& c) {
  auto nn = [](double x) { return std::isfinite(x) && x >= 0; };
  STACKPICK_CHECK(nn(c.lead_time), "timing.lead_time", "must be finite and >= 0");
  STACKPICK_CHECK(nn(c.probe), "timing.probe", "must be finite and >= 0");
  STACKPICK_CHECK(nn(c.slice), "timing.slice", "must be finite and >= 0");
  STACKPICK_CHECK(nn(c.move_down), "timing.move_down", "must be finite and >= 0");
  STACKPICK_CHECK(nn(c.slide), "timing.slide", "must be finite and >= 0");
  STACKPICK_CHECK(nn(c.grasp), "timing.grasp", "must be finite and >= 0");
  STACKPICK_CHECK(nn(c.grasp_min) && nn(c.grasp_max) && c.grasp_min <= c.grasp_max, "timing.grasp_min",
                  "needs 0 <= grasp_min <= grasp_max");
  STACKPICK_CHECK(nn(c.lift), "timing.lift", "must be finite and >= 0");
  STACKPICK_CHECK(nn(c.to_box), "timing.to_box", "must be finite and >= 0");
  STACKPICK_CHECK(nn(c.into_box), "timing.into_box", "must be finite and >= 0");
  STACKPICK_CHECK(nn(c.release), "timing.release", "must be finite and >= 0");
  STACKPICK_CHECK(nn(c.zigzag), "timing.zigzag", "must be finite and >= 0");
  STACKPICK_CHECK(nn(c.out_of_box), "timing.out_of_box", "must be finite and >= 0");
  STACKPICK_CHECK(nn(c.to_start), "timing.to_start", "must be finite and >= 0");
  STACKPICK_CHECK(nn(c.perception_wait), "timing.perception_wait", "must be finite and >= 0");
  STACKPICK_CHECK(c.stacks_per_box >= 1, "timing.stacks_per_box", "must be >= 1");
  STACKPICK_CHECK(nn(c.box_swap_time), "timing.box_swap_time", "must be finite and >= 0");
  STACKPICK_CHECK(c.cycle_time() > 0, "timing", "the cycle must take some time");
  for (std::size_t i = 0; i < c.move_extra.size(); ++i) {
    const MoveTimeSample& m = c.move_extra[i];
    STACKPICK_CHECK(std::isfinite(m.u) && std::isfinite(m.approach_extra) &&
                        std::isfinite(m.transfer_extra) && c.lead_time + m.approach_extra >= 0 &&
                        (c.to_box + m.transfer_extra >= 0 || !c.observed.empty()),
                    "timing.move_extra", "must be finite and keep the move times >= 0");
    STACKPICK_CHECK(i == 0 || m.u > c.move_extra[i - 1].u, "timing.move_extra",
                    "must be sorted by u, no repeats");
  }
  STACKPICK_CHECK(c.observed_neighbours >= 1, "timing.observed_neighbours", "must be >= 1");
  for (const ObservedCycle& o : c.observed)
    STACKPICK_CHECK(std::isfinite(o.u) && std::isfinite(o.delay) && o.delay >= 0 && std::isfinite(o.free) &&
                        o.delay <= o.picked && o.picked <= o.place_start && o.place_start <= o.placed &&
                        o.placed <= o.free,
                    "timing.observed",
                    "needs finite times with 0 <= delay <= picked <= place_start <= placed <= free");
}

/// The cell simulation's joint-limit table (21.07 s; docs/cell-sim.md): the defaults of
/// CycleTiming. The cell as the cell simulation measures it; a line's full-fidelity arm adds
/// its moves between picks and its failures, which a model fitted to it carries
/// (CycleTiming::observed; docs/line.md "Calibration of the timed model").
inline CycleTiming joint_limit_cycle_timing() { return CycleTiming{}; }

/// The cell simulation's thesis-timing table (44.62 s + 1 s of perception at P_start;
/// docs/cell-sim.md; thesis Table 6.2: 44.63–45.14 s): t_d = 6 s (to hover 1.98, wait
/// 2.02, descend 2.00), lift 1.26, to the box 5.72, into it 7.90, zig-zag 0.10 m in 10 s,
/// out 1.54, to P_start 3.96 s.
inline CycleTiming thesis_cycle_timing() {
  CycleTiming c;
  c.lead_time = 6.00;
  c.lift = 1.26;
  c.to_box = 5.72;
  c.into_box = 7.90;
  c.zigzag = 10.00;
  c.out_of_box = 1.54;
  c.to_start = 3.96;
  c.perception_wait = 1.00;
  return c;
}

}  // namespace stackpick
