/**
 * @file
 * @brief One sample of a Cartesian trajectory: pose, twist and acceleration at a time.
 */
#pragma once

#include <cstddef>

#include "stackpick/core/scalar.hpp"
#include "stackpick/geometry/twist.hpp"
#include "stackpick/geometry/types.hpp"

namespace stackpick {

/**
 * @brief The tool's pose, velocity and acceleration at one instant of a segment.
 *
 * Frames: `pose` is base_T_tcp. `twist` and `acceleration` have base-frame axes and the
 * TCP as reference point: their linear parts are the velocity (m/s) and acceleration
 * (m/s²) of the TCP point itself, like KDL's Path::Vel/Acc and what a servo commanding
 * the tool wants. (For the base-origin reference of docs/conventions.md, use
 * shift_twist(twist, −pose.translation()).) Angular parts are ω (rad/s) and ω̇ (rad/s²).
 */
template <typename Scalar_>
struct CartesianSample {
  using Scalar = Scalar_;
  Scalar time = Scalar(0);                       ///< s, from the start of the segment
  Pose<Scalar> pose = Pose<Scalar>::Identity();  ///< base_T_tcp
  Twist<Scalar> twist;                           ///< (v_tcp, ω), base axes
  Twist<Scalar> acceleration;                    ///< (a_tcp, ω̇), base axes
};

STACKPICK_SCALAR_ALIASES(CartesianSample);

namespace detail {

/// Samples per block in the fixed-period samplers: amortises the anchor's libm call and
/// the loop setup, and keeps the structure-of-arrays scratch on the stack.
constexpr std::size_t kSampleBlock = 32;

/// Writes the pose of unit quaternion (x, y, z, w) @p q and position @p p into @p T, entry
/// by entry. Scalar stores straight into the destination: going through Eigen's
/// toRotationMatrix() and a returned temporary costs a store-forwarding stall per sample
/// (GCC 12 reloads the 8-byte stores as 16-byte packets), a third of the sampler's time.
template <typename Scalar>
inline void write_pose(const Scalar* q, const Vector3<Scalar>& p, Pose<Scalar>& T) noexcept {
  const Scalar x = q[0], y = q[1], z = q[2], w = q[3];
  const Scalar tx = x + x, ty = y + y, tz = z + z;
  const Scalar twx = tx * w, twy = ty * w, twz = tz * w;
  const Scalar txx = tx * x, txy = ty * x, txz = tz * x;
  const Scalar tyy = ty * y, tyz = tz * y, tzz = tz * z;
  Scalar* m = T.matrix().data();  // column-major 4×4
  m[0] = Scalar(1) - (tyy + tzz);
  m[1] = txy + twz;
  m[2] = txz - twy;
  m[3] = Scalar(0);
  m[4] = txy - twz;
  m[5] = Scalar(1) - (txx + tzz);
  m[6] = tyz + twx;
  m[7] = Scalar(0);
  m[8] = txz + twy;
  m[9] = tyz - twx;
  m[10] = Scalar(1) - (txx + tyy);
  m[11] = Scalar(0);
  m[12] = p.x();
  m[13] = p.y();
  m[14] = p.z();
  m[15] = Scalar(1);
}

/// Writes @p m ≤ kSampleBlock poses from structure-of-arrays quaternions (qx…qw, unit) and positions
/// (px…pz): the rotation entries are computed in vectorisable loops, then stored.
template <typename Scalar>
inline void write_pose_block(const Scalar* qx, const Scalar* qy, const Scalar* qz, const Scalar* qw,
                             const Scalar* px, const Scalar* py, const Scalar* pz, std::size_t m,
                             Pose<Scalar>* out) noexcept {
  constexpr std::size_t B = kSampleBlock;
  Scalar r[9][B];
  for (std::size_t j = 0; j < m; ++j) {
    const Scalar x = qx[j], y = qy[j], z = qz[j], w = qw[j];
    const Scalar tx = x + x, ty = y + y, tz = z + z;
    const Scalar twx = tx * w, twy = ty * w, twz = tz * w;
    const Scalar txx = tx * x, txy = ty * x, txz = tz * x;
    const Scalar tyy = ty * y, tyz = tz * y, tzz = tz * z;
    r[0][j] = Scalar(1) - (tyy + tzz);
    r[1][j] = txy + twz;
    r[2][j] = txz - twy;
    r[3][j] = txy - twz;
    r[4][j] = Scalar(1) - (txx + tzz);
    r[5][j] = tyz + twx;
    r[6][j] = txz + twy;
    r[7][j] = tyz - twx;
    r[8][j] = Scalar(1) - (txx + tyy);
  }
  for (std::size_t j = 0; j < m; ++j) {
    Scalar* d = out[j].matrix().data();
    d[0] = r[0][j];
    d[1] = r[1][j];
    d[2] = r[2][j];
    d[3] = Scalar(0);
    d[4] = r[3][j];
    d[5] = r[4][j];
    d[6] = r[5][j];
    d[7] = Scalar(0);
    d[8] = r[6][j];
    d[9] = r[7][j];
    d[10] = r[8][j];
    d[11] = Scalar(0);
    d[12] = px[j];
    d[13] = py[j];
    d[14] = pz[j];
    d[15] = Scalar(1);
  }
}

/// write_pose_block() for a segment's block at path parameters @p s, then the ends copied
/// bit for bit (s ≤ 0 → @p start, s ≥ 1 → @p end) so a sampled path meets its neighbours
/// exactly. The arrays are filled for j < m by the caller, which GCC cannot see through
/// the call (hence the local -Wmaybe-uninitialized suppression).
template <typename Scalar>
inline void finish_pose_block(const Scalar* qx, const Scalar* qy, const Scalar* qz, const Scalar* qw,
                              const Scalar* px, const Scalar* py, const Scalar* pz, const Scalar* s,
                              std::size_t m, const Pose<Scalar>& start, const Pose<Scalar>& end,
                              Pose<Scalar>* out) noexcept {
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
  write_pose_block(qx, qy, qz, qw, px, py, pz, m, out);
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
  for (std::size_t j = 0; j < m; ++j) {
    if (!(s[j] > Scalar(0)))
      out[j] = start;
    else if (s[j] >= Scalar(1))
      out[j] = end;
  }
}

}  // namespace detail
}  // namespace stackpick
