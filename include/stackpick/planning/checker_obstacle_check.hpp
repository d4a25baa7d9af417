/**
 * @file
 * @brief TransferObstacleCheck (planning/obstacle_check.hpp) implemented by the swept
 * CollisionChecker (collision/checker.hpp): the arm model against the cell's obstacles,
 * with the checker's guarantee that no contact between two samples is missed.
 *
 * The checker is held by pointer and read at every check, so the integrator may change
 * its state between plans (CollisionChecker::set_holding() when the gripper closes on a
 * stack, allowed contacts while gripping or placing, the tool state). The planner's
 * scalar is converted to double for the checker.
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "stackpick/collision/checker.hpp"
#include "stackpick/core/error.hpp"
#include "stackpick/planning/obstacle_check.hpp"

namespace stackpick {

/**
 * @brief The swept CollisionChecker as a transfer planner's obstacle check.
 *
 * The path is clear when CollisionChecker::check_path() finds no contact: every
 * evaluated distance stays above SweptParams::contact_tolerance and every interval
 * between evaluations is certified by the motion bound, so the clearance is ≥
 * contact_tolerance everywhere on the joint-linear path. Set contact_tolerance to the
 * margin the cell needs (default 0.1 mm). certified_fraction defaults to 0.75 here (the
 * checker's 0.5 re-evaluates a pair only once its motion bound reaches half its distance):
 * the reported minimum is then within a quarter of the bound of the true one.
 */
template <typename Scalar_ = double>
class CheckerObstacleCheck final : public TransferObstacleCheck<Scalar_> {
 public:
  using Scalar = Scalar_;                                                   ///< the planner's scalar
  using JointVector = typename TransferObstacleCheck<Scalar>::JointVector;  ///< joint angles (rad)

  /**
   * @brief A check by @p checker (not owned; it must outlive this object).
   * @param[in] checker the arm and the cell's obstacles
   * @param[in] sp      the swept check's parameters (contact_tolerance is the margin)
   * @throws InvalidArgument ("checker") for a null checker.
   */
  explicit CheckerObstacleCheck(const CollisionChecker* checker, const SweptParams& sp = default_params())
      : checker_(checker), sp_(sp) {
    STACKPICK_CHECK(checker != nullptr, "checker", "must not be null");
  }

  /// The swept check's default parameters here: SweptParams with certified_fraction 0.75.
  static SweptParams default_params() noexcept {
    SweptParams sp;
    sp.certified_fraction = 0.75;
    return sp;
  }

  /// The checker.
  const CollisionChecker& checker() const noexcept { return *checker_; }
  /// The swept check's parameters.
  const SweptParams& params() const noexcept { return sp_; }

  /**
   * @brief Checks the path (TransferObstacleCheck::check()).
   * @param[in] q_start rad, the joints at t0
   * @param[in] q       rad, the samples after the start
   * @param[in] time    s since the start, one per sample
   * @param[in] t0      s, absolute time of the start
   */
  TransferClearance<Scalar> check(const JointVector& q_start, const std::vector<JointVector>& q,
                                  const std::vector<Scalar>& time, Scalar t0) const override {
    TransferClearance<Scalar> out;
    out.checked = true;
    const std::size_t n = std::min(q.size(), time.size());
    std::vector<Eigen::Matrix<double, 6, 1>> qd(n + 1);
    std::vector<double> td(n + 1);
    qd[0] = q_start.template cast<double>();
    td[0] = static_cast<double>(t0);
    for (std::size_t k = 0; k < n; ++k) {
      qd[k + 1] = q[k].template cast<double>();
      td[k + 1] = td[0] + static_cast<double>(time[k]);
    }
    SweptReport r;
    try {
      r = checker_->check_path(qd, td, sp_);
    } catch (const InvalidArgument&) {  // a non-finite or unordered path: not clear
      out.clear = false;
      out.certified_clearance = Scalar(0);
      out.first_contact_time = Scalar(0);
      return out;
    }
    out.clear = r.collision_free;
    out.certified_clearance = static_cast<Scalar>(r.certified_clearance);
    if (std::isfinite(r.min_evaluated)) {
      out.min_clearance = static_cast<Scalar>(r.min_evaluated);
      out.time_of_min = static_cast<Scalar>(r.min_evaluated_time - td[0]);
      out.closest_pair = checker_->pair_name(r.min_pair.pair);
    }
    if (!r.collision_free) {
      out.first_contact_time = static_cast<Scalar>(r.first_contact_time - td[0]);
      out.closest_pair = checker_->pair_name(r.first_contact.pair);
      out.min_clearance = std::min(out.min_clearance, static_cast<Scalar>(r.first_contact.distance));
    }
    return out;
  }

 private:
  const CollisionChecker* checker_;
  SweptParams sp_;
};

}  // namespace stackpick
