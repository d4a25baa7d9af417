/**
 * @file
 * @brief Twist: a 6-D spatial velocity, linear part first, angular part second.
 */
#pragma once

#include "stackpick/core/scalar.hpp"
#include "stackpick/geometry/types.hpp"

namespace stackpick {

/**
 * @brief A twist V = (v, ω): linear velocity v (m/s) then angular velocity ω (rad/s).
 *
 * The order matches the thesis (chapter 5, "3D linear velocity and 3D angular velocity"),
 * KDL::Twist and ROS geometry_msgs/Twist. A twist is always *expressed in* some frame;
 * its linear part is the velocity of the body point that coincides with that frame's
 * origin. Use transform_twist() (the adjoint) to move it to another frame.
 * The same type also carries a twist displacement (metres, radians) for exp/log on SE(3).
 */
template <typename Scalar_>
class Twist {
 public:
  using Scalar = Scalar_;
  using Vector3Type = Vector3<Scalar>;
  using Vector6Type = Vector6<Scalar>;

  /// Zero twist.
  Twist() : coeffs_(Vector6Type::Zero()) {}
  /// From linear (m/s) and angular (rad/s) parts.
  template <typename D1, typename D2>
  Twist(const Eigen::MatrixBase<D1>& linear, const Eigen::MatrixBase<D2>& angular) {
    coeffs_ << linear, angular;
  }
  /// From the stacked 6-vector (v, ω).
  template <typename D>
  explicit Twist(const Eigen::MatrixBase<D>& coeffs) : coeffs_(coeffs) {}

  static Twist Zero() { return Twist(); }

  auto linear() { return coeffs_.template head<3>(); }
  auto linear() const { return coeffs_.template head<3>(); }
  auto angular() { return coeffs_.template tail<3>(); }
  auto angular() const { return coeffs_.template tail<3>(); }
  /// The stacked 6-vector (v, ω).
  const Vector6Type& coeffs() const { return coeffs_; }
  Vector6Type& coeffs() { return coeffs_; }

  Twist operator+(const Twist& o) const { return Twist(Vector6Type(coeffs_ + o.coeffs_)); }
  Twist operator-(const Twist& o) const { return Twist(Vector6Type(coeffs_ - o.coeffs_)); }
  Twist operator-() const { return Twist(Vector6Type(-coeffs_)); }
  Twist operator*(Scalar s) const { return Twist(Vector6Type(coeffs_ * s)); }
  friend Twist operator*(Scalar s, const Twist& t) { return t * s; }

  template <typename NewScalar>
  Twist<NewScalar> cast() const {
    return Twist<NewScalar>(coeffs_.template cast<NewScalar>());
  }

 private:
  Vector6Type coeffs_;
};

STACKPICK_SCALAR_ALIASES(Twist);

}  // namespace stackpick
