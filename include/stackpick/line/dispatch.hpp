/**
 * @file
 * @brief Dispatch policies of a packing line: which stack a free arm takes.
 *
 * The line (line/packing_line.hpp) asks the policy whenever an arm is free at P_start
 * and at least one stack can be intercepted by it now; it offers the candidates sorted
 * by deadline (the time the notch passes the arm's allocation limit: the most
 * downstream first). Three policies:
 *  - RoundRobinDispatch: stack i is allocated to arm i mod N at detection; an arm takes
 *    only its own stacks (a fixed load split, FANUC iRPickTool's "equal" load balance).
 *  - FirstReachableDispatch: a free arm takes the reachable stack with the earliest
 *    deadline; stacks it cannot reach pass on downstream, the last arm takes the rest
 *    (the conveyor-tracking systems' default "upstream robot first").
 *  - LookaheadDispatch: a rollout over the stacks in view (Bertsekas, Tsitsiklis & Wu,
 *    "Rollout algorithms for combinatorial optimization", J. Heuristics 3:245–262, 1997):
 *    each candidate is scored by simulating the line ahead with the earliest-deadline-
 *    first base policy (Liu & Layland, "Scheduling algorithms for multiprogramming in a
 *    hard-real-time environment", JACM 20(1):46–61, 1973), counting the stacks that would
 *    be lost; the candidate losing fewest wins (earliest deadline on ties).
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include "stackpick/core/error.hpp"
#include "stackpick/line/belt_queue.hpp"
#include "stackpick/line/line_arm.hpp"

namespace stackpick {

/// A stack a free arm can intercept now.
struct DispatchCandidate {
  int stack = -1;           ///< the stack's id
  LineIntercept intercept;  ///< the intercept planned now
  double deadline = 0;      ///< s, when its notch passes this arm's allocation limit
};

/// What a policy may look at when it decides (read-only).
struct DispatchContext {
  double now = 0;                                     ///< s, the decision time
  const std::vector<const LineArm*>* arms = nullptr;  ///< every arm, upstream first
  const BeltQueue* queue = nullptr;                   ///< every stack
  const std::vector<int>* pending =
      nullptr;  ///< ids of the stacks on the belt, not taken, in detection order
};

/// The interface of a dispatch policy.
class DispatchPolicy {
 public:
  virtual ~DispatchPolicy() = default;
  /// A short snake_case name ("round_robin", ...).
  virtual const char* name() const noexcept = 0;
  /// Called once per detected stack: the arm it is allocated to, or −1 (any arm may take it).
  /// @param[in] stack the new stack
  /// @param[in] arm_count arms on the line
  virtual int allocate(const BeltStack& stack, int arm_count) {
    (void)stack;
    (void)arm_count;
    return -1;
  }
  /**
   * @brief Which candidate free arm @p arm takes now.
   * @param[in] arm        index of the free arm
   * @param[in] candidates the stacks it can intercept now (non-empty), earliest deadline first
   * @param[in] ctx        the line's state
   * @return an index into @p candidates, or empty to take none now.
   */
  virtual std::optional<std::size_t> choose(int arm, const std::vector<DispatchCandidate>& candidates,
                                            const DispatchContext& ctx) = 0;
};

/// Stack i to arm i mod N, allocated at detection; each arm takes its own stacks, earliest deadline first.
class RoundRobinDispatch : public DispatchPolicy {
 public:
  const char* name() const noexcept override { return "round_robin"; }
  int allocate(const BeltStack& stack, int arm_count) override {
    (void)stack;
    return arm_count > 0 ? static_cast<int>(next_++ % static_cast<unsigned long long>(arm_count)) : -1;
  }
  std::optional<std::size_t> choose(int arm, const std::vector<DispatchCandidate>& candidates,
                                    const DispatchContext& ctx) override {
    (void)arm;
    (void)ctx;
    return candidates.empty() ? std::nullopt : std::optional<std::size_t>(0);
  }

 private:
  unsigned long long next_ = 0;
};

/// A free arm takes the reachable stack with the earliest deadline (the most downstream).
class FirstReachableDispatch : public DispatchPolicy {
 public:
  const char* name() const noexcept override { return "first_reachable"; }
  std::optional<std::size_t> choose(int arm, const std::vector<DispatchCandidate>& candidates,
                                    const DispatchContext& ctx) override {
    (void)arm;
    (void)ctx;
    return candidates.empty() ? std::nullopt : std::optional<std::size_t>(0);
  }
};

/// Parameters of the rollout.
struct LookaheadParams {
  double horizon = 60.0;   ///< s, how far ahead the base policy is simulated (≈ 3 cycles of 21 s; ours)
  int max_candidates = 4;  ///< candidates scored, earliest deadlines first (ours)
};

/**
 * @brief Rollout dispatch (see the file comment). The base policy simulated ahead: each
 * arm, when (predicted) free, takes the stack it can intercept first, the earliest
 * deadline on ties; cycles last LineArm::expected_cycle_time(). Only stacks already
 * detected are considered (no knowledge of the supply beyond the view).
 */
class LookaheadDispatch : public DispatchPolicy {
 public:
  /// @throws InvalidArgument "lookahead.horizon" (finite, > 0) or "lookahead.max_candidates" (≥ 1).
  explicit LookaheadDispatch(const LookaheadParams& p = {}) : p_(p) {
    STACKPICK_CHECK(std::isfinite(p_.horizon) && p_.horizon > 0, "lookahead.horizon",
                    "must be finite and > 0");
    STACKPICK_CHECK(p_.max_candidates >= 1, "lookahead.max_candidates", "must be >= 1");
  }
  const char* name() const noexcept override { return "lookahead"; }
  std::optional<std::size_t> choose(int arm, const std::vector<DispatchCandidate>& candidates,
                                    const DispatchContext& ctx) override {
    if (candidates.empty()) return std::nullopt;
    if (candidates.size() == 1) return 0;
    const std::size_t k_max = std::min(candidates.size(), static_cast<std::size_t>(p_.max_candidates));
    std::size_t best = 0;
    double best_score = std::numeric_limits<double>::infinity();
    const LineArm& self = *(*ctx.arms)[static_cast<std::size_t>(arm)];
    for (std::size_t k = 0; k < k_max; ++k) {
      // Fewest predicted losses first; among equals the cheaper pick (a 21 s cycle weighs
      // 0.021, less than one stack); exact ties keep the earliest deadline.
      const double score = rollout(arm, candidates[k], ctx) +
                           1e-3 * self.expected_cycle_time(candidates[k].intercept.touchdown_position);
      if (score < best_score) best_score = score, best = k;
    }
    return best;
  }
  /// The parameters.
  const LookaheadParams& params() const noexcept { return p_; }

 private:
  // Stacks lost if free arm `arm` takes `c` now and the base policy runs for the horizon.
  double rollout(int arm, const DispatchCandidate& c, const DispatchContext& ctx) {
    const auto& arms = *ctx.arms;
    const BeltQueue& q = *ctx.queue;
    free_.assign(arms.size(), 0.0);
    for (std::size_t i = 0; i < arms.size(); ++i) free_[i] = std::max(ctx.now, arms[i]->free_time());
    const std::size_t a = static_cast<std::size_t>(arm);
    free_[a] = c.intercept.plan_time + arms[a]->expected_cycle_time(c.intercept.touchdown_position);
    left_.clear();
    for (int id : *ctx.pending)
      if (id != c.stack) left_.push_back(id);
    const double end = ctx.now + p_.horizon;
    for (;;) {
      // The next commitment of the base policy: the arm that can plan first.
      double t_best = std::numeric_limits<double>::infinity();
      std::size_t arm_best = 0, slot_best = 0;
      double tie_best = 0;
      LineIntercept ic_best;
      for (std::size_t i = 0; i < arms.size(); ++i) {
        if (free_[i] > end) continue;
        for (std::size_t j = 0; j < left_.size(); ++j) {
          const BeltStack& s = q[left_[j]];
          if (s.allocated_arm >= 0 && s.allocated_arm != static_cast<int>(i)) continue;
          const auto ic = arms[i]->earliest_intercept(s, free_[i], free_[i]);
          if (!ic) continue;
          const double tie = -s.position(ic->plan_time);  // most downstream first
          if (ic->plan_time < t_best - 1e-9 || (ic->plan_time < t_best + 1e-9 && tie < tie_best)) {
            t_best = ic->plan_time, arm_best = i, slot_best = j, tie_best = tie, ic_best = *ic;
          }
        }
      }
      if (!(t_best <= end)) break;
      free_[arm_best] = ic_best.plan_time + arms[arm_best]->expected_cycle_time(ic_best.touchdown_position);
      left_.erase(left_.begin() + static_cast<std::ptrdiff_t>(slot_best));
    }
    // Lost: stacks no arm can intercept any more with the predicted free times.
    double lost = 0;
    for (int id : left_) {
      const BeltStack& s = q[id];
      bool ok = false;
      for (std::size_t i = 0; i < arms.size() && !ok; ++i)
        if (s.allocated_arm < 0 || s.allocated_arm == static_cast<int>(i))
          ok = arms[i]->earliest_intercept(s, free_[i], free_[i]).has_value();
      if (!ok) lost += 1;
    }
    return lost;
  }

  LookaheadParams p_;
  std::vector<double> free_;
  std::vector<int> left_;
};

}  // namespace stackpick
