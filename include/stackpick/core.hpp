/**
 * @file
 * @brief Umbrella header of stackpick::core (Eigen only): errors, geometry, motion,
 * kinematics, servo, pick and packing. Never includes OpenCV.
 */
#pragma once

#include "stackpick/core/error.hpp"
#include "stackpick/core/scalar.hpp"
#include "stackpick/geometry/adjoint.hpp"
#include "stackpick/geometry/pose.hpp"
#include "stackpick/geometry/se3.hpp"
#include "stackpick/geometry/so3.hpp"
#include "stackpick/geometry/twist.hpp"
#include "stackpick/geometry/types.hpp"
#include "stackpick/kinematics/serial_chain.hpp"
#include "stackpick/kinematics/ur.hpp"
#include "stackpick/kinematics/ur_ik.hpp"
#include "stackpick/motion/cartesian_sample.hpp"
#include "stackpick/motion/circular_segment.hpp"
#include "stackpick/motion/constant_velocity_profile.hpp"
#include "stackpick/motion/double_s_profile.hpp"
#include "stackpick/motion/linear_segment.hpp"
#include "stackpick/motion/slerp.hpp"
#include "stackpick/motion/time_scaling.hpp"
#include "stackpick/motion/timed_segment.hpp"
#include "stackpick/motion/trapezoidal_profile.hpp"
#include "stackpick/packing/envelope.hpp"
#include "stackpick/packing/gripper_sizing.hpp"
#include "stackpick/packing/inclined_box.hpp"
#include "stackpick/pick/cycle.hpp"
#include "stackpick/pick/intercept.hpp"
#include "stackpick/pick/servo_phases.hpp"
#include "stackpick/pick/transfer.hpp"
#include "stackpick/pick/types.hpp"
#include "stackpick/pick/zigzag.hpp"
#include "stackpick/servo/dls.hpp"
#include "stackpick/servo/servo.hpp"
#include "stackpick/version.hpp"
