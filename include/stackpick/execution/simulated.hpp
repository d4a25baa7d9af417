/**
 * @file
 * @brief Simulated hardware (Eigen only): a UR arm that follows its setpoints with an
 * optional tracking delay and obeys stops, a gripper with a closing time and the probe's
 * contact measurement. The cell
 * simulation (examples/cell_sim) adds the camera.
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>

#include "stackpick/core/check.hpp"
#include "stackpick/execution/interfaces.hpp"

namespace stackpick {

/**
 * @brief An arm that reaches each setpoint at its time, linearly in between (an ideal
 * servoj), optionally delayed by `lag` seconds (a servoj lookahead_time's lag), and
 * stops dead on stop().
 */
template <typename Scalar_>
class SimulatedRobot : public RobotInterface<Scalar_> {
 public:
  using Scalar = Scalar_;                           ///< float or double
  using JointVector = Eigen::Matrix<Scalar, 6, 1>;  ///< rad

  /**
   * @param[in] q0  rad, initial joints
   * @param[in] lag s, the arm is at the setpoint of time t at t + lag (≥ 0)
   * @throws InvalidArgument for a negative or non-finite lag
   */
  explicit SimulatedRobot(const JointVector& q0 = JointVector::Zero(), Scalar lag = Scalar(0)) : lag_(lag) {
    check_non_negative(lag, "lag");
    state_.q = q0;
    history_.push_back({Scalar(0), q0});
  }

  JointState<Scalar> read() override { return state_; }  ///< the state at the last advance()

  /// Takes the setpoint (ignored while stopped); a setpoint for a time already commanded replaces it.
  void send(const JointCommand<Scalar>& c) override {
    if (state_.safety != RobotSafety::Normal || !std::isfinite(c.time)) return;
    while (history_.size() > 1 && history_.back().time >= c.time - Scalar(1e-12)) history_.pop_back();
    if (c.time > history_.back().time) history_.push_back({c.time, c.q});
  }

  /// Moves the simulated time to @p t (≥ the current one): the arm is at the setpoints
  /// interpolated at t − lag.
  void advance(Scalar t) {
    const JointVector prev = state_.q;
    const Scalar dt = t - state_.time;
    if (state_.safety == RobotSafety::Normal) {
      const Scalar tau = t - lag_;
      while (history_.size() > 1 && history_[1].time <= tau) history_.pop_front();
      if (history_.size() > 1 && tau > history_[0].time) {
        const Scalar w = (tau - history_[0].time) / (history_[1].time - history_[0].time);
        state_.q = history_[0].q + w * (history_[1].q - history_[0].q);
      } else if (history_.size() == 1 || tau >= history_[0].time) {
        state_.q = history_[0].q;
      }
    }
    state_.qdot = dt > Scalar(0) ? ((state_.q - prev) / dt).eval() : JointVector::Zero().eval();
    state_.time = t;
  }

  /// A protective (or emergency) stop: the arm stops where it is.
  void stop(RobotSafety s = RobotSafety::ProtectiveStop) {
    state_.safety = s;
    state_.qdot.setZero();
    history_.clear();
    history_.push_back({state_.time, state_.q});
  }
  /// The operator clears the stop.
  void clear_stop() {
    state_.safety = RobotSafety::Normal;
    history_.clear();
    history_.push_back({state_.time, state_.q});
  }

 private:
  struct Setpoint {
    Scalar time;
    JointVector q;
  };
  Scalar lag_;
  JointState<Scalar> state_;
  std::deque<Setpoint> history_;
};

/// A gripper that closes to full force in close_time and opens in open_time.
template <typename Scalar_>
class SimulatedGripper : public GripperInterface<Scalar_> {
 public:
  using Scalar = Scalar_;            ///< float or double
  Scalar close_time = Scalar(1.5);   ///< s, to full force (chapter 5: 1–2 s for the pneumatic gripper)
  Scalar open_time = Scalar(0.5);    ///< s, to fully open
  Scalar max_opening = Scalar(0.2);  ///< m, fully open
  Scalar full_force = Scalar(100);   ///< N, at full pressure

  /// Starts an action at the current time.
  void command(GripperAction a) override {
    if (a == GripperAction::None) return;
    action_ = a;
    since_ = now_;
  }
  /// Moves the simulated time to @p t.
  void advance(Scalar t) { now_ = t; }
  /// The state at the current time.
  GripperState<Scalar> read() override {
    GripperState<Scalar> s;
    const Scalar e = now_ - since_ + Scalar(1e-9);
    if (action_ == GripperAction::Close) {
      const Scalar w = std::min(Scalar(1), e / close_time);
      s.closed = e >= close_time;
      s.open = false;
      s.opening = max_opening * (Scalar(1) - w);
      s.force = s.closed ? full_force : Scalar(0);
    } else {
      s.open = action_ == GripperAction::None || e >= open_time;
      s.closed = false;
      s.opening = s.open ? max_opening : max_opening * std::min(Scalar(1), e / open_time);
    }
    return s;
  }

 private:
  GripperAction action_ = GripperAction::None;
  Scalar now_ = Scalar(0), since_ = Scalar(0);
};

/**
 * @brief The probe's contact measurement (step 9) from the true geometry: how far the
 * gripping face (the tool point) has pushed the notch envelope ahead of its undeformed
 * rear face, which rides the belt. The measurement a force sensor gives as force /
 * stiffness, or a contact switch with the jaw's travel since; it feeds
 * RobotState::probe_deformation (ProbeEnd::OnDeformation).
 */
template <typename Scalar_>
class SimulatedNotchContact {
 public:
  using Scalar = Scalar_;                       ///< float or double
  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;  ///< m, W

  /**
   * @brief The rear face to push: at @p position (m, along @p direction in W) at time
   * @p time (s), moving at @p speed (m/s) along @p direction (unit, the belt's travel).
   */
  void set_face(Scalar position, Scalar time, Scalar speed, const Vector3& direction = Vector3::UnitY()) {
    face_ = position;
    time_ = time;
    speed_ = speed;
    direction_ = direction;
    active_ = true;
  }
  /// No face to push (between picks): deformation() is NaN.
  void clear() noexcept { active_ = false; }
  /// m, the deformation at time @p t (s) with the tool point at @p tcp (W): ≥ 0, NaN without a face.
  Scalar deformation(Scalar t, const Vector3& tcp) const noexcept {
    if (!active_) return std::numeric_limits<Scalar>::quiet_NaN();
    return std::max(Scalar(0), direction_.dot(tcp) - (face_ + speed_ * (t - time_)));
  }

 private:
  Scalar face_ = Scalar(0), time_ = Scalar(0), speed_ = Scalar(0);
  Vector3 direction_ = Vector3::UnitY();
  bool active_ = false;
};

STACKPICK_DOUBLE_ALIAS(SimulatedRobot);
STACKPICK_DOUBLE_ALIAS(SimulatedGripper);
STACKPICK_DOUBLE_ALIAS(SimulatedNotchContact);

}  // namespace stackpick
