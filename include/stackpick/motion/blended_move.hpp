/**
 * @file
 * @brief Blending consecutive rest-to-rest joint trajectories so the arm does not stop at
 * the waypoints between them (UR's blend radius, Pilz's sequence blending), with the joint
 * speed and acceleration limits respected on every sample.
 *
 * Each move of a sequence is a sampled joint trajectory that starts and ends at rest
 * (a movej, a Cartesian line sampled through IK, ...). The blend overlaps the end of move
 * k with the start of move k+1 by a time τ_k and adds their joint displacements:
 *
 *     q(t) = q_start + Σ_k (q_k(t − t_k) − q_k(0)),   t_{k+1} = t_k + T_k − τ_k,
 *
 * where q_k(u) is move k (held at its start for u < 0, at its end for u > T_k). Outside
 * the overlap windows exactly one move is active, so the path there is that move's own
 * path, sample for sample: a line stays the same line. Inside a window the velocity is the
 * sum of a decelerating and an accelerating velocity; since both moves are continuous in
 * position and velocity and at rest at their ends, so is the blend (no velocity step at
 * the window's ends). For two trapezoids whose ramps have the same length and overlap
 * exactly, each joint's speed is a convex combination of the two cruise speeds, so speed
 * limits hold by construction; in general (a joint that reverses, a Cartesian line's
 * varying joint speeds) the overlap is the longest one, up to the caller's bound, for which
 * every sample's finite-difference speed and acceleration are within the limits and the
 * caller's predicate accepts every sample of the window (e.g. "the tool stays within the
 * blend radius of the waypoint"). τ = 0 (and, when even that fails the acceleration check
 * because a joint reverses, one rest sample) is always feasible: the moves stop at the
 * waypoint as before.
 *
 * What this matches of Pilz's sequence blending (industrial_motion_planner,
 * TrajectoryBlenderTransitionWindow): the blend radius defines a sphere around the
 * waypoint; outside it the two trajectories are unchanged; the sequence stops at a waypoint
 * whose radius is 0. What is different: Pilz blends the two trajectories' Cartesian poses
 * inside the sphere with a 5th-order blending function, solves IK and then *rejects* the
 * sequence when a joint limit is violated (users report failed blends for radii that are
 * "too large" or undercutting, e.g. PilzDE/pilz_industrial_motion#84); here the blend is
 * in joint space (no IK in the window, no branch switch possible) and the overlap is
 * shortened until the limits hold, so a blend never fails, it only saves less time.
 *
 * The output is on a uniform grid: sample i at i · sample_period. Each input move is
 * resampled on its own grid (linear interpolation between its samples; the last step
 * ends at ⌈T_k / period⌉ · period, at most one period later than T_k).
 * Planning allocates: call it at planning time, not in the servo loop.
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "stackpick/core/check.hpp"
#include "stackpick/core/error.hpp"
#include "stackpick/core/scalar.hpp"

namespace stackpick {

/// One rest-to-rest joint trajectory of a sequence (the layout of TransferPlan).
template <typename Scalar_, int Dof_>
struct JointSamples {
  using Scalar = Scalar_;
  using Vector = Eigen::Matrix<Scalar, Dof_, 1>;  ///< joint positions (rad)
  Vector start = Vector::Zero();                  ///< rad, the joints at t = 0 (at rest)
  std::vector<Scalar> time;  ///< s, strictly increasing, > 0; the last entry is the duration
  std::vector<Vector> q;     ///< rad, the joints at time[k]; q.back() is the end (at rest)
};

/// Parameters of blend_moves().
template <typename Scalar_>
struct BlendParams {
  using Scalar = Scalar_;
  /// s, the output's sampling period: the UR controller's 500 Hz (as TransferParams).
  Scalar sample_period = Scalar(0.002);
  /// rad/s², joint acceleration limit, all joints (as TransferParams::joint_acceleration).
  Scalar joint_acceleration = Scalar(3.0);
  /// Overlaps tried per waypoint on a coarse grid from the longest allowed down to 0,
  /// before the best one is refined to one sample period.
  int candidates = 40;
};

STACKPICK_SCALAR_ALIASES(BlendParams);

/// Whether blend_moves() produced a trajectory.
enum class BlendStatus {
  Ok,            ///< BlendedMove::q holds the trajectory
  InvalidInput,  ///< no moves, a move with no samples, non-increasing or non-finite times or joints, a move that does not start where the previous one ended, or a bound list of the wrong size
};

/// A short name for logs.
inline const char* to_string(BlendStatus s) noexcept {
  switch (s) {
    case BlendStatus::Ok: return "ok";
    case BlendStatus::InvalidInput: return "invalid input";
  }
  return "unknown";
}

/// A blended sequence: uniform samples from just after the start to the last move's end.
template <typename Scalar_, int Dof_>
struct BlendedMove {
  using Scalar = Scalar_;
  using Vector = Eigen::Matrix<Scalar, Dof_, 1>;   ///< joint positions (rad)
  BlendStatus status = BlendStatus::InvalidInput;  ///< Ok: time/q hold the trajectory
  std::vector<Scalar> time;        ///< s, (i + 1) · sample_period; the start (t = 0) is not stored
  std::vector<Vector> q;           ///< rad, the joints at time[i]; q.back() is the last move's end
  std::vector<Scalar> start_time;  ///< s, when each move starts (t_k)
  std::vector<Scalar> overlap;     ///< s, τ_k per waypoint (moves − 1 entries; 0: stops there)
  /// s, per move: when it hands over to the next one, the middle of the overlap window
  /// (the last entry is the duration); a report's per-move times are the differences.
  std::vector<Scalar> end_time;
  Scalar duration = Scalar(0);          ///< s
  Scalar stopped_duration = Scalar(0);  ///< s, the same moves resampled and stopping at every waypoint
  Scalar max_speed_ratio = Scalar(
      0);  ///< largest |Δq_i / Δt| / max_velocity_i over the samples (≤ 1 + 1e-9 when the inputs are within the limits)
  Scalar max_acceleration_ratio = Scalar(0);  ///< largest |Δq̇_i / Δt| / joint_acceleration, from rest to rest

  bool ok() const noexcept { return status == BlendStatus::Ok; }  ///< a trajectory exists
};

namespace detail::blend {

/// Move k resampled on its own grid j · dt, j = 0 … n (linear interpolation in time).
template <typename Scalar, int Dof>
std::vector<Eigen::Matrix<Scalar, Dof, 1>> resample(const JointSamples<Scalar, Dof>& m, Scalar dt) {
  using V = Eigen::Matrix<Scalar, Dof, 1>;
  const Scalar T = m.time.back();
  const int n = std::max(1, static_cast<int>(std::ceil(T / dt - Scalar(1e-9))));
  std::vector<V> g(static_cast<std::size_t>(n) + 1);
  g[0] = m.start;
  std::size_t k = 0;  // first sample with time ≥ t
  for (int j = 1; j <= n; ++j) {
    const Scalar t = Scalar(j) * dt;
    if (j == n || t >= T) {
      g[static_cast<std::size_t>(j)] = m.q.back();
      continue;
    }
    while (k < m.time.size() && m.time[k] < t) ++k;
    const Scalar t0 = k == 0 ? Scalar(0) : m.time[k - 1];
    const V& q0 = k == 0 ? m.start : m.q[k - 1];
    const Scalar w = (t - t0) / (m.time[k] - t0);
    g[static_cast<std::size_t>(j)] = q0 + w * (m.q[k] - q0);
  }
  return g;
}

/// The default predicate: every blended sample is acceptable.
struct AcceptAll {
  template <typename Vector>
  bool operator()(const Vector&, std::size_t) const noexcept {
    return true;
  }
};

}  // namespace detail::blend

/**
 * @brief Blends a sequence of rest-to-rest joint trajectories (file comment).
 * @param[in] moves        the moves; moves[k + 1].start must equal moves[k].q.back()
 *                         (within 1e-9 rad)
 * @param[in] max_overlap  s, per waypoint (moves.size() − 1 entries): the longest overlap
 *                         the caller allows, e.g. the time both moves spend inside the
 *                         blend sphere; 0 stops there
 * @param[in] max_velocity rad/s, per joint
 * @param[in] p            parameters
 * @param[in] accept       `bool(const Vector& q, std::size_t waypoint)`: whether a blended
 *                         sample inside waypoint's overlap window is acceptable (e.g. the
 *                         tool within the blend radius); called only inside windows.
 *                         Default: every sample (joint limits only).
 * @return the blended move; status InvalidInput for malformed moves (never NaN).
 * @throws InvalidArgument naming the field of @p p ("blend.sample_period",
 *   "blend.joint_acceleration", "blend.candidates") or "max_velocity" unless finite and > 0.
 */
template <typename Scalar, int Dof, typename Accept = detail::blend::AcceptAll>
BlendedMove<Scalar, Dof> blend_moves(const std::vector<JointSamples<Scalar, Dof>>& moves,
                                     const std::vector<Scalar>& max_overlap,
                                     const Eigen::Matrix<Scalar, Dof, 1>& max_velocity,
                                     const BlendParams<Scalar>& p = {}, Accept&& accept = {}) {
  using V = Eigen::Matrix<Scalar, Dof, 1>;
  stackpick::check_positive(p.sample_period, "blend.sample_period");
  stackpick::check_positive(p.joint_acceleration, "blend.joint_acceleration");
  STACKPICK_CHECK(p.candidates >= 1, "blend.candidates", "must be >= 1");
  STACKPICK_CHECK(detail::all_finite(max_velocity) && (max_velocity.array() > Scalar(0)).all(),
                  "max_velocity", "must be finite and > 0");
  BlendedMove<Scalar, Dof> out;
  const std::size_t nm = moves.size();
  if (nm == 0 || max_overlap.size() + 1 != nm) return out;
  for (std::size_t k = 0; k < nm; ++k) {
    const auto& m = moves[k];
    if (m.time.empty() || m.time.size() != m.q.size() || !detail::all_finite(m.start)) return out;
    Scalar prev = Scalar(0);
    for (std::size_t i = 0; i < m.time.size(); ++i) {
      if (!std::isfinite(m.time[i]) || m.time[i] <= prev || !detail::all_finite(m.q[i])) return out;
      prev = m.time[i];
    }
    if (m.time.back() > Scalar(1e7) * p.sample_period) return out;
    if (k > 0 && (m.start - moves[k - 1].q.back()).cwiseAbs().maxCoeff() > Scalar(1e-9)) return out;
    if (k + 1 < nm && !(std::isfinite(max_overlap[k]) && max_overlap[k] >= Scalar(0))) return out;
  }
  const Scalar dt = p.sample_period;
  std::vector<std::vector<V>> grid(nm);
  std::vector<long> n(nm), off(nm, 0);
  for (std::size_t k = 0; k < nm; ++k) {
    grid[k] = detail::blend::resample(moves[k], dt);
    n[k] = static_cast<long>(grid[k].size()) - 1;
  }
  // The blended joints at grid step i, given the offsets of the moves planned so far
  // (moves after `last` have not started yet: their displacement is 0).
  auto q_at = [&](long i, std::size_t last) {
    V q = moves[0].start;
    for (std::size_t k = 0; k <= last; ++k) {
      const long j = std::clamp(i - off[k], 0L, n[k]);
      q += grid[k][static_cast<std::size_t>(j)] - moves[k].start;
    }
    return q;
  };
  // rounding allowance of the finite differences (float: second differences at 500 Hz
  // carry ~1 % noise, plan in double)
  const Scalar tol = Scalar(1) + std::max(Scalar(1e-9), Scalar(64) * std::numeric_limits<Scalar>::epsilon());
  const V vmax_dt = max_velocity * dt;
  const Scalar amax_dt2 = p.joint_acceleration * dt * dt;
  // Samples lo … hi (with one before and after for the differences) within the limits?
  auto within = [&](long lo, long hi, std::size_t last, std::size_t waypoint, bool check_accept) {
    V prev = q_at(lo - 2, last), cur = q_at(lo - 1, last);
    for (long i = lo; i <= hi + 1; ++i) {
      const V next = q_at(i, last);
      const V v1 = cur - prev, v2 = next - cur;
      if ((v2.cwiseAbs().array() > tol * vmax_dt.array()).any()) return false;
      if ((v2 - v1).cwiseAbs().maxCoeff() > tol * amax_dt2) return false;
      if (check_accept && i <= hi && !accept(next, waypoint)) return false;
      prev = cur;
      cur = next;
    }
    return true;
  };

  out.overlap.assign(nm - 1, Scalar(0));
  long used_head = 0;  // steps of move k already taken by the previous window
  for (std::size_t k = 0; k + 1 < nm; ++k) {
    // at most two moves active at once, with two samples between windows
    long mmax = static_cast<long>(std::floor(max_overlap[k] / dt + Scalar(1e-9)));
    mmax = std::min({mmax, n[k] - used_head - 2, k + 2 < nm ? n[k + 1] / 2 : n[k + 1] - 2});
    mmax = std::max(mmax, 0L);
    long chosen = -1;  // -1: one rest sample between the moves
    auto feasible = [&](long m) {
      off[k + 1] = off[k] + n[k] - m;
      const long lo = off[k + 1], hi = off[k] + n[k];
      return within(lo, std::max(lo, hi), k + 1, k, m > 0);
    };
    const long step = std::max(1L, (mmax + p.candidates - 1) / p.candidates);
    for (long m = mmax; m >= 0 && chosen < 0; m -= step)
      if (feasible(m)) chosen = m;
    if (chosen < 0 && mmax % step != 0 && feasible(0)) chosen = 0;
    if (chosen >= 0)
      for (long m = std::min(mmax, chosen + step - 1); m > chosen; --m)
        if (feasible(m)) {
          chosen = m;
          break;
        }
    if (chosen < 0) {
      off[k + 1] = off[k] + n[k] + 1;
      used_head = 0;
    } else {
      off[k + 1] = off[k] + n[k] - chosen;
      used_head = chosen;
    }
    out.overlap[k] = Scalar(std::max(chosen, 0L)) * dt;
  }

  const long total = off[nm - 1] + n[nm - 1];
  out.time.resize(static_cast<std::size_t>(total));
  out.q.resize(static_cast<std::size_t>(total));
  V prev_v = V::Zero(), prev_q = moves[0].start;
  Scalar vr = Scalar(0), ar = Scalar(0);
  const V inv_vmax_dt = vmax_dt.cwiseInverse();
  for (long i = 1; i <= total; ++i) {
    const V q = q_at(i, nm - 1);
    const V v = q - prev_q;
    vr = std::max(vr, v.cwiseAbs().cwiseProduct(inv_vmax_dt).maxCoeff());
    ar = std::max(ar, (v - prev_v).cwiseAbs().maxCoeff() / amax_dt2);
    out.time[static_cast<std::size_t>(i - 1)] = Scalar(i) * dt;
    out.q[static_cast<std::size_t>(i - 1)] = q;
    prev_v = v;
    prev_q = q;
  }
  ar = std::max(ar, prev_v.cwiseAbs().maxCoeff() / amax_dt2);  // to rest at the end
  out.q.back() = moves[nm - 1].q.back();
  out.max_speed_ratio = vr;
  out.max_acceleration_ratio = ar;
  out.duration = Scalar(total) * dt;
  out.start_time.resize(nm);
  out.end_time.resize(nm);
  Scalar stopped = Scalar(0);
  for (std::size_t k = 0; k < nm; ++k) {
    out.start_time[k] = Scalar(off[k]) * dt;
    out.end_time[k] = k + 1 < nm ? (Scalar(off[k + 1]) + Scalar(off[k] + n[k] - off[k + 1]) / Scalar(2)) * dt
                                 : out.duration;
    if (k + 1 < nm && off[k + 1] > off[k] + n[k]) out.end_time[k] = Scalar(off[k] + n[k]) * dt;
    stopped += Scalar(n[k]) * dt;
  }
  out.stopped_duration = stopped;
  out.status = BlendStatus::Ok;
  return out;
}

}  // namespace stackpick
