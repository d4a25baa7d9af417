/**
 * @file
 * @brief The collision check a transfer planner may be given (TransferParams::obstacle_check):
 * an interface that takes a sampled joint trajectory and says whether it is clear of the
 * cell and by how much, and the clearance figures a plan reports.
 *
 * The planner needs only this interface; planning/checker_obstacle_check.hpp implements it
 * with the swept CollisionChecker (collision/checker.hpp), and a test or another cell model
 * can implement it otherwise. The trajectory is joint-linear between samples (what the
 * executor interpolates), so the check must certify the path between samples, not only
 * at them.
 */
#pragma once

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "stackpick/core/scalar.hpp"
#include "stackpick/geometry/types.hpp"

namespace stackpick {

/// @brief What a collision check of a sampled path found (TransferPlan::clearance).
template <typename Scalar_>
struct TransferClearance {
  using Scalar = Scalar_;
  bool checked = false;  ///< a check ran (TransferParams::obstacle_check was set)
  bool clear = true;     ///< the path is certified clear (no contact between samples either)
  /// m: the smallest exact distance the check evaluated on the path: an upper bound of the
  /// path's true minimum clearance (the certified bound below is a lower one)
  Scalar min_clearance = std::numeric_limits<Scalar>::infinity();
  /// m: the clearance is certified ≥ this everywhere on the joint-linear path (≤ 0 when
  /// not clear)
  Scalar certified_clearance = std::numeric_limits<Scalar>::infinity();
  Scalar time_of_min = Scalar(0);  ///< s since the path's start, when min_clearance was evaluated
  /// s since the path's start, the first contact found (NaN when clear)
  Scalar first_contact_time = std::numeric_limits<Scalar>::quiet_NaN();
  /// "body / obstacle" of the closest pair (the first contact's when not clear); empty when
  /// nothing came close enough to be evaluated exactly
  std::string closest_pair;
  int candidates = 0;  ///< candidate paths the planner checked for this result
};

STACKPICK_DOUBLE_ALIAS(TransferClearance);

/**
 * @brief A collision check of a sampled joint trajectory (the planner's hook).
 *
 * The path is @p q_start at absolute time @p t0, then q[k] at t0 + time[k], joint-linear
 * between consecutive samples. Implementations fill every field of TransferClearance
 * except candidates, with times relative to @p t0, and must not throw for a finite path.
 */
template <typename Scalar_>
class TransferObstacleCheck {
 public:
  using Scalar = Scalar_;                           ///< the planner's scalar
  using JointVector = Eigen::Matrix<Scalar, 6, 1>;  ///< joint angles (rad)
  virtual ~TransferObstacleCheck() = default;
  /**
   * @brief Checks the path.
   * @param[in] q_start rad, the joints at the start (time t0)
   * @param[in] q       rad, the samples after the start
   * @param[in] time    s since the start, one per sample, non-decreasing
   * @param[in] t0      s, absolute time of the start (places the obstacles that move)
   */
  virtual TransferClearance<Scalar> check(const JointVector& q_start, const std::vector<JointVector>& q,
                                          const std::vector<Scalar>& time, Scalar t0) const = 0;

 protected:
  TransferObstacleCheck() = default;                                         ///< for implementations
  TransferObstacleCheck(const TransferObstacleCheck&) = default;             ///< copyable
  TransferObstacleCheck& operator=(const TransferObstacleCheck&) = default;  ///< copyable
};

}  // namespace stackpick
