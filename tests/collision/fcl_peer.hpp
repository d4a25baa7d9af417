// FCL (0.7, MoveIt's default checker) as the peer of stackpick::collision's distances:
// the same capsule or box handed to FCL. Only compiled when STACKPICK_HAVE_FCL is set.
#pragma once

#if defined(STACKPICK_HAVE_FCL)
#include <memory>

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/distance.h>

#include <stackpick/collision/shapes.hpp>

namespace stackpick::test {

/// An FCL object for a capsule (FCL's capsule is centred, along its local z).
inline fcl::CollisionObjectd fcl_object(const Capsuled& c) {
  const Eigen::Vector3d axis = c.p1 - c.p0;
  const double len = axis.norm();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = (c.p0 + c.p1) / 2.0;
  if (len > 0)
    T.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis / len).toRotationMatrix();
  return fcl::CollisionObjectd(std::make_shared<fcl::Capsuled>(c.radius, len), T);
}

/// An FCL object for an oriented box.
inline fcl::CollisionObjectd fcl_object(const Obbd& b) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = b.center;
  T.linear() = b.rotation;
  const Eigen::Vector3d s = 2.0 * b.half_extents;
  return fcl::CollisionObjectd(std::make_shared<fcl::Boxd>(s.x(), s.y(), s.z()), T);
}

/// FCL's distance (its default libccd GJK, or the independent solver).
inline double fcl_distance(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b,
                           fcl::GJKSolverType solver = fcl::GST_LIBCCD) {
  fcl::DistanceRequestd req;
  req.gjk_solver_type = solver;
  fcl::DistanceResultd res;
  fcl::distance(&a, &b, req, res);
  return res.min_distance;
}

/// FCL's collision verdict.
inline bool fcl_collide(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b) {
  fcl::CollisionRequestd req;
  fcl::CollisionResultd res;
  fcl::collide(&a, &b, req, res);
  return res.isCollision();
}

}  // namespace stackpick::test
#endif
