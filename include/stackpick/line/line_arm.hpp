/**
 * @file
 * @brief What the packing line needs to know about one arm, whatever executes its cycle:
 * is it free at time t, when can it intercept a stack, how long does its cycle take.
 *
 * The timed model (line/timed_arm.hpp) answers from per-phase durations; an externally
 * stepped cell (the full-fidelity simulation of examples/cell_sim, or a real arm's
 * controller) implements the same interface by reporting its own free time and the
 * times of the cycle it started. Time is always an argument; nothing here reads a clock.
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "stackpick/line/belt_queue.hpp"
#include "stackpick/line/work_area.hpp"

namespace stackpick {

/// A planned intercept: when the arm plans (leaves P_start) and where and when its jaw
/// touches down behind the notch.
struct LineIntercept {
  double plan_time = 0;           ///< s, the plan is made and the move to the hover pose starts
  double touchdown_time = 0;      ///< s, t1 = plan_time + lead time
  double touchdown_position = 0;  ///< m, the notch's belt coordinate at t1 (inside the work area)
};

/// The times of one pick-and-place cycle of one arm (s, on the line's clock).
struct ArmCycle {
  int arm = -1;                   ///< the arm's index on the line
  int stack = -1;                 ///< the stack's id
  double plan_time = 0;           ///< s, leaves P_start (hover move starts)
  double touchdown_time = 0;      ///< s, jaw touches down behind the notch (t1)
  double touchdown_position = 0;  ///< m, the notch's belt coordinate at t1
  double picked_time = 0;         ///< s, end of the lift: the stack is off the belt
  double place_start = 0;         ///< s, the move into the box starts
  double placed_time = 0;         ///< s, the gripper has opened in the box: the stack is packed
  double free_time = 0;           ///< s, back at P_start, ready to plan the next intercept
  double grasp_time = 0;          ///< s, duration of the grasp phase of this cycle
  double box_wait = 0;            ///< s, waited above the box for an empty one (box swap)
  /// true: the stack is in the box at placed_time; false: the pick failed, and the line
  /// books the stack as Skipped (SkipReason::PickFailed) at placed_time
  bool packed = true;
};

/**
 * @brief One arm on the line, as the dispatcher sees it.
 *
 * Invariants an implementation keeps: free_time() never decreases; start_cycle() is
 * called only with an intercept earliest_intercept() allows, and returns a cycle whose
 * free_time is the new free_time().
 */
class LineArm {
 public:
  virtual ~LineArm() = default;
  /// The arm's work area (absolute belt coordinates).
  virtual const WorkArea& work_area() const noexcept = 0;
  /// s, when the arm is (or was) back at P_start and free to plan.
  virtual double free_time() const noexcept = 0;
  /// True when the arm is free at @p t (s).
  bool free_at(double t) const noexcept { return free_time() <= t; }
  /// s, planning to touchdown for a touchdown at @p touchdown_position (m, belt coordinate).
  virtual double lead_time(double touchdown_position) const noexcept = 0;
  /// s, expected time from planning to being free again, for a touchdown at
  /// @p touchdown_position (m, belt coordinate): what a dispatcher plans with.
  virtual double expected_cycle_time(double touchdown_position) const noexcept = 0;

  /**
   * @brief The earliest intercept of stack @p s planned at or after @p not_before and
   * after the arm is free: touchdown inside [upstream, exit].
   *
   * A free arm waits at P_start for a stack still upstream of its area (the plan is made
   * t_d before the notch reaches the upstream limit).
   * @param[in] s          the stack
   * @param[in] not_before s, earliest planning time considered (e.g. now)
   * @param[in] free       s, when the arm is free (default: free_time()); a dispatcher
   *                       looking ahead passes a predicted free time
   * @return the intercept, or empty when the notch passes the exit limit first.
   */
  virtual std::optional<LineIntercept> earliest_intercept(
      const BeltStack& s, double not_before, double free = std::numeric_limits<double>::quiet_NaN()) const {
    const WorkArea& w = work_area();
    const double f = std::isnan(free) ? free_time() : free;
    double tp = std::max(not_before, f);
    double L = lead_time(s.position(tp + lead_time(s.position(tp + w.lead_time))));
    if (s.position(tp + L) < w.upstream) {
      L = lead_time(w.upstream);
      tp = std::max(tp, s.time_at(w.upstream) - L);
    }
    const double t1 = tp + L;
    const double p = s.position(t1);
    if (!(p <= w.exit + 1e-9) || !(p >= w.upstream - 1e-9)) return std::nullopt;
    return LineIntercept{tp, t1, p};
  }

  /// Starts the cycle for stack @p s planned at @p plan_time (from earliest_intercept());
  /// returns its times. After it, free_time() is the cycle's free_time.
  virtual ArmCycle start_cycle(const BeltStack& s, const LineIntercept& plan) = 0;
};

}  // namespace stackpick
