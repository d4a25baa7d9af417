/**
 * @file
 * @brief Sampling a timed Cartesian segment through UR IK at a fixed period, and the peak
 * joint speed/acceleration ratios of a sampled joint path (planning/transfer.hpp).
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "stackpick/geometry/types.hpp"
#include "stackpick/kinematics/ur_ik.hpp"
#include "stackpick/planning/transfer_types.hpp"

namespace stackpick {

namespace detail::transfer {

template <typename Scalar>
using Joints = Eigen::Matrix<Scalar, 6, 1>;

/// Most samples a plan may hold (10⁷: 5.5 h at 500 Hz); a longer duration is invalid input.
template <typename Scalar>
constexpr Scalar max_samples() noexcept {
  return Scalar(1e7);
}

/// A finite, rigid pose (validate_pose() without the throw: goals are run-time data).
template <typename Scalar>
bool rigid(const Pose<Scalar>& T) noexcept {
  if (!detail::all_finite(T.matrix())) return false;
  const Matrix3<Scalar> R = T.linear();
  return (R.transpose() * R - Matrix3<Scalar>::Identity()).cwiseAbs().maxCoeff() <=
             Tolerance<Scalar>::rotation() &&
         R.determinant() > Scalar(0);
}

/// Appends the samples of a timed line from q0; false (with the reason) when the line
/// cannot be followed by IK.
template <typename Seg, typename Scalar>
bool sample_line(const UrInverseKinematics<Scalar>& ik, const Seg& seg, const Joints<Scalar>& q0, Scalar dt,
                 const TransferParams<Scalar>& p, std::vector<Joints<Scalar>>& qs, std::vector<Scalar>& ts,
                 TransferReason& why) {
  const Scalar T = seg.duration();
  const int n = std::max(1, static_cast<int>(std::ceil(T / dt - Scalar(1e-9))));
  qs.clear();
  ts.clear();
  qs.reserve(static_cast<std::size_t>(n));
  ts.reserve(static_cast<std::size_t>(n));
  Joints<Scalar> q = q0;
  for (int k = 1; k <= n; ++k) {
    const Scalar t = k == n ? T : Scalar(k) * dt;
    const auto s = ik.nearest(seg.pose(t), q);
    if (!s) {
      why = TransferReason::NoSolution;
      return false;
    }
    if ((*s - q).cwiseAbs().maxCoeff() > p.max_joint_step) {
      why = TransferReason::BranchSwitch;
      return false;
    }
    q = *s;
    qs.push_back(q);
    ts.push_back(t);
  }
  return true;
}

/// Speed and acceleration ratios of samples (ts, qs) that start and end at rest at q0 /
/// qs.back(). Speeds are the average over each sample interval; accelerations the
/// difference of consecutive average speeds over the distance between the interval
/// centres (from rest at t = 0, to rest at the end), so uneven last steps are exact for a
/// trapezoid.
template <typename Scalar>
void ratios(const Joints<Scalar>& q0, const std::vector<Joints<Scalar>>& qs, const std::vector<Scalar>& ts,
            const Joints<Scalar>& vmax, Scalar amax, Scalar dt, Scalar& vr, Scalar& ar) {
  vr = Scalar(0);
  ar = Scalar(0);
  Joints<Scalar> prev = q0, prev_v = Joints<Scalar>::Zero();
  Scalar prev_t = Scalar(0), prev_c = Scalar(0);
  Scalar last_h = Scalar(0);
  for (std::size_t k = 0; k < qs.size(); ++k) {
    const Scalar h = ts[k] - prev_t;
    if (h <= Scalar(0)) continue;
    const Joints<Scalar> v = (qs[k] - prev) / h;
    const Scalar c = prev_t + h / Scalar(2);
    vr = std::max(vr, (v.cwiseAbs().array() / vmax.array()).maxCoeff());
    ar = std::max(ar, (v - prev_v).cwiseAbs().maxCoeff() / ((c - prev_c) * amax));
    prev_v = v;
    prev = qs[k];
    prev_t = ts[k];
    prev_c = c;
    last_h = h;
  }
  // to rest at the end (skipped after a sliver of a step: its average speed is rounding)
  if (last_h > Scalar(0.5) * dt) ar = std::max(ar, prev_v.cwiseAbs().maxCoeff() / ((prev_t - prev_c) * amax));
}

}  // namespace detail::transfer

}  // namespace stackpick
