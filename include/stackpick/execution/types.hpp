/**
 * @file
 * @brief Plain data between the motion executor and the hardware: the measured joint
 * state with the robot's safety status, the joint command of one control period
 * (position and velocity, as UR's servoj / speedj take them) and the gripper's state.
 */
#pragma once

#include <Eigen/Core>

#include "stackpick/core/scalar.hpp"

namespace stackpick {

/// The robot's safety status (UR: the safety mode of the RTDE robot state).
enum class RobotSafety {
  Normal,          ///< the arm follows commands
  ProtectiveStop,  ///< stopped by the controller (a collision, a limit, a too abrupt command)
  EmergencyStop,   ///< stopped by the emergency stop circuit
};

/// A short name for logs.
inline const char* to_string(RobotSafety s) noexcept {
  switch (s) {
    case RobotSafety::Normal: return "normal";
    case RobotSafety::ProtectiveStop: return "protective_stop";
    case RobotSafety::EmergencyStop: return "emergency_stop";
  }
  return "unknown";
}

/// What the robot reports every control period.
template <typename Scalar_>
struct JointState {
  using Scalar = Scalar_;
  using JointVector = Eigen::Matrix<Scalar, 6, 1>;  ///< six joints
  Scalar time = Scalar(0);                          ///< s, when it was measured, on the integrator's clock
  JointVector q = JointVector::Zero();              ///< rad, measured joint positions
  JointVector qdot = JointVector::Zero();           ///< rad/s, measured joint speeds
  RobotSafety safety = RobotSafety::Normal;         ///< stops
};

/// The joint command of one control period (UR servoj: q reached at `time`; speedj: qdot).
template <typename Scalar_>
struct JointCommand {
  using Scalar = Scalar_;
  using JointVector = Eigen::Matrix<Scalar, 6, 1>;  ///< six joints
  Scalar time = Scalar(0);                 ///< s, when the arm should be at q (one control period ahead)
  JointVector q = JointVector::Zero();     ///< rad, position setpoint
  JointVector qdot = JointVector::Zero();  ///< rad/s, velocity over the period (feed-forward or speedj)
  bool hold = true;                        ///< no motion commanded: q is where the arm holds (qdot = 0)
};

/// What the gripper reports.
template <typename Scalar_>
struct GripperState {
  using Scalar = Scalar_;
  Scalar opening = Scalar(0);  ///< m, distance between the jaws
  bool closed = false;         ///< closed at full force (the grasp holds)
  bool open = true;            ///< fully open
  Scalar force = Scalar(0);    ///< N, gripping force (0 when the gripper does not measure it)
};

STACKPICK_DOUBLE_ALIAS(JointState);
STACKPICK_DOUBLE_ALIAS(JointCommand);
STACKPICK_DOUBLE_ALIAS(GripperState);

}  // namespace stackpick
