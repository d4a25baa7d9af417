/**
 * @file
 * @brief Fixed-size Eigen aliases used throughout stackpick, and the Pose type.
 *
 * A pose is an Eigen isometry `a_T_b` that maps points expressed in frame b to frame a
 * (p_a = a_T_b · p_b). Translations are metres.
 */
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "stackpick/core/scalar.hpp"

namespace stackpick {

template <typename Scalar>
using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
template <typename Scalar>
using Vector6 = Eigen::Matrix<Scalar, 6, 1>;
template <typename Scalar>
using Matrix3 = Eigen::Matrix<Scalar, 3, 3>;
template <typename Scalar>
using Matrix4 = Eigen::Matrix<Scalar, 4, 4>;
template <typename Scalar>
using Matrix6 = Eigen::Matrix<Scalar, 6, 6>;
template <typename Scalar>
using Quaternion = Eigen::Quaternion<Scalar>;

/// A rigid transform a_T_b (rotation and translation in metres), Eigen's Isometry.
template <typename Scalar>
using Pose = Eigen::Transform<Scalar, 3, Eigen::Isometry>;
STACKPICK_SCALAR_ALIASES(Pose);

}  // namespace stackpick
