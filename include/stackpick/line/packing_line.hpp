/**
 * @file
 * @brief A packing line: several arms along one belt, the stacks detected upstream,
 * a dispatch policy, and the accounting of every stack (packed, skipped, passed out).
 *
 * Discrete-event and clock-free: the caller reports detections (detect()) and moves
 * time forward (advance(t)); between two calls the line processes its own events in
 * time order (an arm comes free, a stack comes within an idle arm's planning window, a
 * stack is placed in a box). At each event time it
 *  1. books the stacks whose release in the box is due (Packed);
 *  2. offers every free arm, upstream first, the stacks it can intercept now (earliest
 *     deadline first) and starts the cycle the policy chooses;
 *  3. resolves the stacks that can no longer be taken: Skipped (AssignedArmBusy) when
 *     its allocated arm cannot intercept it, PassedOut when no arm can.
 * A stack is resolved exactly once (BeltQueue enforces it).
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "stackpick/core/error.hpp"
#include "stackpick/line/belt_queue.hpp"
#include "stackpick/line/dispatch.hpp"
#include "stackpick/line/line_arm.hpp"

namespace stackpick {

/// Several arms on one belt with a dispatcher (see the file comment).
class PackingLine {
 public:
  /**
   * @param[in] arms           the arms, upstream first (work areas in increasing belt coordinate)
   * @param[in] policy         the dispatch policy
   * @param[in] belt_direction belt's direction of travel in W (conveyor estimates are projected on it)
   * @throws InvalidArgument "arms" (empty, a null arm, or not ordered upstream first) or "policy" (null).
   */
  PackingLine(std::vector<std::unique_ptr<LineArm>> arms, std::unique_ptr<DispatchPolicy> policy,
              const Vector3<double>& belt_direction = Vector3<double>::UnitY())
      : arms_(std::move(arms)), policy_(std::move(policy)), queue_(belt_direction) {
    STACKPICK_CHECK(!arms_.empty(), "arms", "needs at least one arm");
    STACKPICK_CHECK(policy_ != nullptr, "policy", "must not be null");
    for (std::size_t i = 0; i < arms_.size(); ++i) {
      STACKPICK_CHECK(arms_[i] != nullptr, "arms", "must not hold a null arm");
      STACKPICK_CHECK(i == 0 || arms_[i]->work_area().upstream >= arms_[i - 1]->work_area().upstream, "arms",
                      "must be ordered upstream first");
      view_.push_back(arms_[i].get());
    }
  }

  /**
   * @brief A stack was detected: its notch was at @p notch_position at @p time.
   * Processes the line's events up to max(now, time) first; the stack is offered to the
   * arms at the next advance() (so that stacks detected together are dispatched together).
   * @param[in] notch_position m, belt coordinate
   * @param[in] time           s, when that was true
   * @param[in] conveyor       conveyor estimate (W)
   * @param[in] thickness      m, stack length along the belt
   * @return its id. @throws InvalidArgument as BeltQueue::add().
   */
  int detect(double notch_position, double time, const ConveyorEstimated& conveyor,
             double thickness = 0.155) {
    if (time > now_) advance(time);
    const int id = queue_.add(notch_position, time, conveyor, thickness);
    const int a = policy_->allocate(queue_[id], static_cast<int>(arms_.size()));
    if (a >= 0) queue_.allocate(id, a);
    pending_.push_back(id);
    return id;
  }

  /// Processes every event up to @p t (s) and sets the time to @p t.
  /// @throws InvalidArgument "t" when earlier than now() or not finite.
  void advance(double t) {
    STACKPICK_CHECK(std::isfinite(t) && t >= now_, "t", "must be finite and not before now()");
    for (;;) {
      process();
      const double next = next_event();
      if (!(next <= t)) break;
      now_ = next;
    }
    now_ = t;
    process();
  }

  /// Runs on with no more detections until every stack is resolved; returns the time then.
  double finish() {
    for (;;) {
      process();
      if (pending_.empty() && in_progress_.empty()) break;
      const double next = next_event();
      if (!std::isfinite(next)) break;
      now_ = next;
    }
    return now_;
  }

  /// s, the line's time.
  double now() const noexcept { return now_; }
  /// The stacks and their fates.
  const BeltQueue& queue() const noexcept { return queue_; }
  /// Every cycle started, in start order.
  const std::vector<ArmCycle>& cycles() const noexcept { return cycles_; }
  /// Number of arms.
  int arm_count() const noexcept { return static_cast<int>(arms_.size()); }
  /// Arm @p i (upstream first). @throws InvalidArgument "i" when out of range.
  const LineArm& arm(int i) const {
    STACKPICK_CHECK(i >= 0 && i < arm_count(), "i", "no such arm");
    return *arms_[static_cast<std::size_t>(i)];
  }
  /// The dispatch policy.
  const DispatchPolicy& policy() const noexcept { return *policy_; }
  /// Counts by fate.
  StackCounts counts() const noexcept { return queue_.counts(); }

 private:
  static constexpr double kEps = 1e-9;

  bool allowed(const BeltStack& s, std::size_t arm) const noexcept {
    return s.allocated_arm < 0 || s.allocated_arm == static_cast<int>(arm);
  }

  void process() {
    // 1. releases in the box that are due
    for (std::size_t k = 0; k < in_progress_.size();) {
      const ArmCycle& c = cycles_[in_progress_[k]];
      if (c.placed_time <= now_ + kEps) {
        if (c.packed)
          queue_.pack(c.stack, c.placed_time);
        else
          queue_.fail(c.stack, c.placed_time);
        in_progress_.erase(in_progress_.begin() + static_cast<std::ptrdiff_t>(k));
      } else {
        ++k;
      }
    }
    // 2. free arms choose, upstream first
    for (std::size_t i = 0; i < arms_.size(); ++i) {
      LineArm& arm = *arms_[i];
      if (!arm.free_at(now_ + kEps) || pending_.empty()) continue;
      candidates_.clear();
      for (int id : pending_) {
        const BeltStack& s = queue_[id];
        if (!allowed(s, i)) continue;
        const auto ic = arm.earliest_intercept(s, now_);
        if (!ic || ic->plan_time > now_ + kEps) continue;
        candidates_.push_back({id, *ic, s.time_at(arm.work_area().allocation)});
      }
      if (candidates_.empty()) continue;
      std::stable_sort(
          candidates_.begin(), candidates_.end(),
          [](const DispatchCandidate& a, const DispatchCandidate& b) { return a.deadline < b.deadline; });
      const DispatchContext ctx{now_, &view_, &queue_, &pending_};
      const auto pick = policy_->choose(static_cast<int>(i), candidates_, ctx);
      if (!pick || *pick >= candidates_.size()) continue;
      const DispatchCandidate& c = candidates_[*pick];
      const ArmCycle cycle = arm.start_cycle(queue_[c.stack], c.intercept);
      queue_.assign(c.stack, static_cast<int>(i), cycle.touchdown_time);
      cycles_.push_back(cycle);
      cycles_.back().arm = static_cast<int>(i);
      in_progress_.push_back(cycles_.size() - 1);
      pending_.erase(std::find(pending_.begin(), pending_.end(), c.stack));
    }
    // 3. stacks no arm can take any more
    for (std::size_t k = 0; k < pending_.size();) {
      const BeltStack& s = queue_[pending_[k]];
      bool reachable = false;
      for (std::size_t i = 0; i < arms_.size() && !reachable; ++i)
        if (allowed(s, i)) reachable = arms_[i]->earliest_intercept(s, now_).has_value();
      if (reachable) {
        ++k;
        continue;
      }
      if (s.allocated_arm >= 0)
        queue_.skip(s.id, SkipReason::AssignedArmBusy, now_);
      else
        queue_.pass_out(s.id, now_);
      pending_.erase(pending_.begin() + static_cast<std::ptrdiff_t>(k));
    }
  }

  double next_event() const {
    double t = std::numeric_limits<double>::infinity();
    for (std::size_t k : in_progress_) t = std::min(t, cycles_[k].placed_time);
    for (std::size_t i = 0; i < arms_.size(); ++i) {
      const LineArm& arm = *arms_[i];
      if (arm.free_time() > now_ + kEps) {
        t = std::min(t, arm.free_time());
        continue;
      }
      for (int id : pending_) {
        const BeltStack& s = queue_[id];
        if (!allowed(s, i)) continue;
        const auto ic = arm.earliest_intercept(s, now_);
        if (ic && ic->plan_time > now_ + kEps) t = std::min(t, ic->plan_time);
      }
    }
    return t;
  }

  std::vector<std::unique_ptr<LineArm>> arms_;
  std::vector<const LineArm*> view_;
  std::unique_ptr<DispatchPolicy> policy_;
  BeltQueue queue_;
  std::vector<int> pending_;
  std::vector<ArmCycle> cycles_;
  std::vector<std::size_t> in_progress_;
  std::vector<DispatchCandidate> candidates_;
  double now_ = 0;
};

}  // namespace stackpick
