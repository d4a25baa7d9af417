/**
 * @file
 * @brief The stacks on a packing line's belt, each known by its notch position at
 * detection time and the belt travel since, and what became of each one (packed,
 * skipped with a reason, or passed out of the last work area).
 *
 * Belt coordinate s (m): distance along the belt's direction of travel from the line's
 * origin (any fixed point, e.g. the camera's optical axis). A stack is stored as
 * (s at detection, detection time, belt speed from the conveyor estimate at detection);
 * its position at time t is s_det + v·(t − t_det). No encoder count is accumulated, so
 * nothing wraps over a long shift; the simulation and the tests use double seconds
 * (an hour at 1 µs resolution needs more than float's 24 bits).
 *
 * The notch marks a stack's upstream end (docs/cell-model.md), so a stack occupies
 * [s_notch, s_notch + thickness] on the belt.
 */
#pragma once

#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "stackpick/core/error.hpp"
#include "stackpick/geometry/types.hpp"
#include "stackpick/pick/types.hpp"

namespace stackpick {

/// What became of a stack on the line. Every stack ends in exactly one of Packed,
/// Skipped or PassedOut.
enum class StackFate {
  OnBelt,     ///< detected, not taken by an arm yet
  Assigned,   ///< an arm committed to it (plan made), not in the box yet
  Packed,     ///< released in an arm's box
  Skipped,    ///< left unpicked on purpose while still reachable (see SkipReason)
  PassedOut,  ///< no arm could intercept it any more: it leaves the last work area unpicked
};

/// Why a stack was skipped (StackFate::Skipped).
enum class SkipReason {
  None,             ///< not skipped
  AssignedArmBusy,  ///< allocated to one arm (round-robin) that could not intercept it in its work area
  PickFailed,       ///< an arm took it and the pick failed (the judge, a refused plan): not packed
};

/// A short snake_case name ("on_belt", "packed", ...).
inline const char* to_string(StackFate f) noexcept {
  switch (f) {
    case StackFate::OnBelt: return "on_belt";
    case StackFate::Assigned: return "assigned";
    case StackFate::Packed: return "packed";
    case StackFate::Skipped: return "skipped";
    case StackFate::PassedOut: return "passed_out";
  }
  return "unknown";
}

/// A short snake_case name ("none", "assigned_arm_busy").
inline const char* to_string(SkipReason r) noexcept {
  switch (r) {
    case SkipReason::None: return "none";
    case SkipReason::AssignedArmBusy: return "assigned_arm_busy";
    case SkipReason::PickFailed: return "pick_failed";
  }
  return "unknown";
}

/// One stack on the belt, from its detection to its fate.
struct BeltStack {
  int id = -1;                ///< index in detection order (0, 1, ...)
  double notch_position = 0;  ///< m, belt coordinate of the notch at detection_time
  double detection_time = 0;  ///< s, when notch_position was true
  double speed = 0;           ///< m/s, belt speed along s from the conveyor estimate at detection (> 0)
  double thickness = 0.155;   ///< m, along the belt (200 × 0.775 mm, docs/cell-model.md)
  StackFate fate = StackFate::OnBelt;         ///< current state
  SkipReason skip_reason = SkipReason::None;  ///< why, when fate == Skipped
  int allocated_arm = -1;  ///< arm it was allocated to at detection (round-robin), −1: any
  int arm = -1;            ///< arm that took it (Assigned, Packed), −1: none
  double touchdown_time = std::numeric_limits<double>::quiet_NaN();  ///< s, jaw touchdown (Assigned, Packed)
  double touchdown_position = std::numeric_limits<double>::quiet_NaN();  ///< m, notch's s at touchdown
  /// s: Packed: released in the box; Skipped / PassedOut: when the decision was made.
  double resolved_time = std::numeric_limits<double>::quiet_NaN();

  /// m, the notch's belt coordinate at time @p t (s), from the detection and the belt travel since.
  double position(double t) const noexcept { return notch_position + speed * (t - detection_time); }
  /// s, when the notch is (or was) at belt coordinate @p s (m).
  double time_at(double s) const noexcept { return detection_time + (s - notch_position) / speed; }
  /// True once the fate is Packed, Skipped or PassedOut.
  bool resolved() const noexcept {
    return fate == StackFate::Packed || fate == StackFate::Skipped || fate == StackFate::PassedOut;
  }
};

/// How many stacks ended how. supplied = packed + skipped + passed_out + pending.
struct StackCounts {
  int supplied = 0;    ///< stacks detected
  int packed = 0;      ///< in a box
  int skipped = 0;     ///< skipped (any reason)
  int passed_out = 0;  ///< left the last work area unpicked
  int pending = 0;     ///< on the belt or assigned, not resolved yet
  int failed = 0;      ///< of the skipped: failed picks (SkipReason::PickFailed)
  /// Stacks lost (skipped + passed out).
  int missed() const noexcept { return skipped + passed_out; }
};

/**
 * @brief The stacks detected on the belt and their bookkeeping.
 *
 * Each transition is checked: a stack is assigned at most once, and resolved (packed,
 * skipped, passed out) exactly once; a second resolution throws, so no stack can be
 * counted twice.
 */
class BeltQueue {
 public:
  /// @param[in] belt_direction unit direction of the belt's travel in W (the cell's +y_W); the
  ///   conveyor estimate is projected on it. @throws InvalidArgument "belt_direction" when not finite and non-zero.
  explicit BeltQueue(const Vector3<double>& belt_direction = Vector3<double>::UnitY()) {
    STACKPICK_CHECK(detail::all_finite(belt_direction) && belt_direction.norm() > 1e-9, "belt_direction",
                    "must be finite and non-zero");
    direction_ = belt_direction.normalized();
  }

  /**
   * @brief Adds a detected stack.
   * @param[in] notch_position m, belt coordinate of its notch at @p time
   * @param[in] time           s, when that position was true (frame timestamp)
   * @param[in] conveyor       the conveyor estimate then (W); its component along the belt is the speed
   * @param[in] thickness      m, the stack's length along the belt
   * @return the new stack's id.
   * @throws InvalidArgument naming the argument: non-finite values, a speed along the belt
   *   ≤ 1 mm/s (nothing to track), or a thickness ≤ 0.
   */
  int add(double notch_position, double time, const ConveyorEstimated& conveyor, double thickness = 0.155) {
    STACKPICK_CHECK(std::isfinite(notch_position), "notch_position", "must be finite");
    STACKPICK_CHECK(std::isfinite(time), "time", "must be finite");
    STACKPICK_CHECK(detail::all_finite(conveyor.velocity), "conveyor.velocity", "must be finite");
    const double v = conveyor.velocity.dot(direction_);
    STACKPICK_CHECK(v > 1e-3, "conveyor.velocity", "must move along the belt direction at > 1 mm/s");
    STACKPICK_CHECK(std::isfinite(thickness) && thickness > 0, "thickness", "must be finite and > 0");
    BeltStack s;
    s.id = static_cast<int>(stacks_.size());
    s.notch_position = notch_position;
    s.detection_time = time;
    s.speed = v;
    s.thickness = thickness;
    stacks_.push_back(s);
    return s.id;
  }

  /// All stacks, by id.
  const std::vector<BeltStack>& stacks() const noexcept { return stacks_; }
  /// Stack @p id. @throws InvalidArgument "id" when out of range.
  const BeltStack& operator[](int id) const { return stacks_[index(id)]; }
  /// Number of stacks detected.
  int size() const noexcept { return static_cast<int>(stacks_.size()); }

  /// Allocates stack @p id to arm @p arm at detection (round-robin); it stays OnBelt.
  /// @throws InvalidArgument "id" when not on the belt.
  void allocate(int id, int arm) {
    BeltStack& s = stacks_[index(id)];
    STACKPICK_CHECK(s.fate == StackFate::OnBelt, "id", "stack is not on the belt");
    s.allocated_arm = arm;
  }
  /**
   * @brief Arm @p arm committed to stack @p id; its jaw touches down at @p touchdown_time.
   * @throws InvalidArgument "id" when the stack is not on the belt (already taken or resolved).
   */
  void assign(int id, int arm, double touchdown_time) {
    BeltStack& s = stacks_[index(id)];
    STACKPICK_CHECK(s.fate == StackFate::OnBelt, "id", "stack is not on the belt (taken twice?)");
    s.fate = StackFate::Assigned;
    s.arm = arm;
    s.touchdown_time = touchdown_time;
    s.touchdown_position = s.position(touchdown_time);
  }
  /// Stack @p id is in its arm's box at @p time. @throws InvalidArgument "id" unless Assigned.
  void pack(int id, double time) {
    BeltStack& s = stacks_[index(id)];
    STACKPICK_CHECK(s.fate == StackFate::Assigned, "id",
                    "only an assigned stack can be packed (packed twice?)");
    s.fate = StackFate::Packed;
    s.resolved_time = time;
  }
  /// Stack @p id is skipped for @p reason at @p time. @throws InvalidArgument "id" unless OnBelt.
  void skip(int id, SkipReason reason, double time) {
    BeltStack& s = stacks_[index(id)];
    STACKPICK_CHECK(s.fate == StackFate::OnBelt, "id", "only a stack on the belt can be skipped");
    s.fate = StackFate::Skipped;
    s.skip_reason = reason;
    s.resolved_time = time;
  }
  /// The pick of assigned stack @p id failed at @p time: Skipped (SkipReason::PickFailed).
  /// @throws InvalidArgument "id" unless Assigned.
  void fail(int id, double time) {
    BeltStack& s = stacks_[index(id)];
    STACKPICK_CHECK(s.fate == StackFate::Assigned, "id", "only an assigned stack can fail its pick");
    s.fate = StackFate::Skipped;
    s.skip_reason = SkipReason::PickFailed;
    s.resolved_time = time;
  }
  /// No arm can intercept stack @p id any more (decided at @p time). @throws InvalidArgument "id" unless OnBelt.
  void pass_out(int id, double time) {
    BeltStack& s = stacks_[index(id)];
    STACKPICK_CHECK(s.fate == StackFate::OnBelt, "id", "only a stack on the belt can pass out");
    s.fate = StackFate::PassedOut;
    s.resolved_time = time;
  }

  /// Counts by fate.
  StackCounts counts() const noexcept {
    StackCounts c;
    c.supplied = size();
    for (const auto& s : stacks_) {
      switch (s.fate) {
        case StackFate::Packed: ++c.packed; break;
        case StackFate::Skipped:
          ++c.skipped;
          c.failed += s.skip_reason == SkipReason::PickFailed;
          break;
        case StackFate::PassedOut: ++c.passed_out; break;
        default: ++c.pending; break;
      }
    }
    return c;
  }

 private:
  std::size_t index(int id) const {
    STACKPICK_CHECK(id >= 0 && id < size(), "id", "no such stack");
    return static_cast<std::size_t>(id);
  }
  Vector3<double> direction_;
  std::vector<BeltStack> stacks_;
};

}  // namespace stackpick
