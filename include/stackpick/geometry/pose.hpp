/**
 * @file
 * @brief Building and checking poses at the public boundary.
 *
 * Algorithms take stackpick::Pose (an Eigen isometry) and assume it is rigid; the
 * functions here are where user-supplied matrices and quaternions are checked, so the
 * check happens once, at configuration time, with an error that names the argument.
 */
#pragma once

#include <string>

#include "stackpick/core/error.hpp"
#include "stackpick/core/scalar.hpp"
#include "stackpick/geometry/types.hpp"

namespace stackpick {

/**
 * @brief Checks that @p R is a proper rotation: finite, ‖RᵀR − I‖∞ ≤ tol, det R > 0.
 * @param[in] R    candidate rotation matrix
 * @param[in] name argument name used in the error message
 * @param[in] tol  orthonormality tolerance (default Tolerance<Scalar>::rotation())
 * @throws InvalidArgument naming @p name when the check fails
 */
template <typename Derived>
void validate_rotation(const Eigen::MatrixBase<Derived>& R, const char* name,
                       typename Derived::Scalar tol = Tolerance<typename Derived::Scalar>::rotation()) {
  using Scalar = typename Derived::Scalar;
  static_assert(Derived::RowsAtCompileTime == 3 && Derived::ColsAtCompileTime == 3,
                "validate_rotation expects a 3x3 matrix");
  STACKPICK_CHECK(detail::all_finite(R), name, "rotation has non-finite entries");
  const Matrix3<Scalar> Rm = R;
  const Scalar err = (Rm.transpose() * Rm - Matrix3<Scalar>::Identity()).cwiseAbs().maxCoeff();
  STACKPICK_CHECK(err <= tol, name,
                  "rotation is not orthonormal (max |R^T R - I| = " + std::to_string(err) + ")");
  STACKPICK_CHECK(Rm.determinant() > Scalar(0), name, "rotation has determinant -1 (a reflection)");
}

/**
 * @brief Checks that a pose is rigid: finite translation and a proper rotation.
 * @throws InvalidArgument naming @p name when it is not.
 */
template <typename Scalar>
void validate_pose(const Pose<Scalar>& T, const char* name, Scalar tol = Tolerance<Scalar>::rotation()) {
  STACKPICK_CHECK(detail::all_finite(T.translation()), name, "translation has non-finite entries");
  validate_rotation(T.linear(), name, tol);
}

/**
 * @brief A pose from a rotation matrix and a translation (metres), checked.
 * @throws InvalidArgument naming @p name for a non-finite or non-orthonormal input.
 */
template <typename DR, typename Dp>
Pose<typename DR::Scalar> make_pose(const Eigen::MatrixBase<DR>& R, const Eigen::MatrixBase<Dp>& p,
                                    const char* name = "pose") {
  using Scalar = typename DR::Scalar;
  validate_rotation(R, name);
  STACKPICK_CHECK(detail::all_finite(p), name, "translation has non-finite entries");
  Pose<Scalar> T = Pose<Scalar>::Identity();
  T.linear() = R;
  T.translation() = p;
  return T;
}

/**
 * @brief A pose from a quaternion (normalised here) and a translation (metres), checked.
 * @throws InvalidArgument naming @p name for a non-finite or (near-)zero quaternion.
 */
template <typename Scalar, typename Dp>
Pose<Scalar> make_pose(const Eigen::Quaternion<Scalar>& q, const Eigen::MatrixBase<Dp>& p,
                       const char* name = "pose") {
  STACKPICK_CHECK(detail::all_finite(q.coeffs()), name, "quaternion has non-finite entries");
  const Scalar n = q.norm();
  STACKPICK_CHECK(n > Scalar(1e-6), name, "quaternion has (near) zero norm");
  STACKPICK_CHECK(detail::all_finite(p), name, "translation has non-finite entries");
  Pose<Scalar> T = Pose<Scalar>::Identity();
  T.linear() = Eigen::Quaternion<Scalar>(q.coeffs() / n).toRotationMatrix();
  T.translation() = p;
  return T;
}

/**
 * @brief A pose from a 4×4 homogeneous matrix (e.g. `world_T_camera` from a file), checked:
 * finite, rigid rotation block, last row (0 0 0 1).
 * @param[in] M    the homogeneous matrix, row-major as printed in files
 * @param[in] name argument name used in the error message (e.g. "camera.yaml: world_T_camera")
 * @param[in] tol  orthonormality tolerance; the rotation block is re-orthonormalised
 *                (nearest rotation, via SVD) so that small print rounding does not
 *                accumulate downstream.
 * @throws InvalidArgument naming @p name otherwise.
 */
template <typename Derived>
Pose<typename Derived::Scalar> pose_from_matrix(
    const Eigen::MatrixBase<Derived>& M, const char* name,
    typename Derived::Scalar tol = Tolerance<typename Derived::Scalar>::rotation()) {
  using Scalar = typename Derived::Scalar;
  static_assert(Derived::RowsAtCompileTime == 4 && Derived::ColsAtCompileTime == 4,
                "pose_from_matrix expects a 4x4 matrix");
  STACKPICK_CHECK(detail::all_finite(M), name, "matrix has non-finite entries");
  const Scalar row_err =
      (M.template block<1, 4>(3, 0) - Eigen::Matrix<Scalar, 1, 4>(Scalar(0), Scalar(0), Scalar(0), Scalar(1)))
          .cwiseAbs()
          .maxCoeff();
  STACKPICK_CHECK(row_err <= tol, name, "last row is not (0 0 0 1): not a rigid transform");
  const Matrix3<Scalar> R = M.template block<3, 3>(0, 0);
  validate_rotation(R, name, tol);
  Eigen::JacobiSVD<Matrix3<Scalar>> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Pose<Scalar> T = Pose<Scalar>::Identity();
  T.linear() = svd.matrixU() * svd.matrixV().transpose();
  T.translation() = M.template block<3, 1>(0, 3);
  return T;
}

}  // namespace stackpick
