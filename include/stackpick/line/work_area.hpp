/**
 * @file
 * @brief An arm's work area on a packing line: the stretch of belt where it can
 * intercept a stack, with upstream, allocation and exit limits derived from the arm's
 * reach and its cycle's intercept window (the conveyor-tracking systems' "tracking
 * boundaries": FANUC iRPickTool's upstream / allocation / discard lines, ABB PickMaster's
 * enter / start / exit limits), and the spacing rule that keeps neighbouring arms apart.
 *
 * The geometry is that of one reference cell (docs/cell-model.md, docs/pick.md): in the
 * arm's own frame W (origin at its base, belt along +y_W, line centre at x = 0.80 m), a
 * pick needs the tool point (TCP) at the hover and touchdown poses (docs/pick.md,
 * intercept) when the notch is at y = u, and at the end of the servo phases and the top
 * of the lift after the jaw has followed the belt for the follow time (probe, slice,
 * move down, slide, grasp). The reach span is the interval of touchdown positions u for
 * which every one of those points is reachable. A stack's notch must be at
 *   upstream = arm + span.upstream ≤ s(t1) ≤ exit = arm + span.downstream
 * at touchdown t1; since the intercept is planned t_d (the lead time) before t1, the arm
 * must commit to a stack before it passes allocation = exit − v·t_d.
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include "stackpick/core/error.hpp"
#include "stackpick/geometry/types.hpp"
#include "stackpick/packing/envelope.hpp"
#include "stackpick/pick/intercept.hpp"
#include "stackpick/pick/servo_phases.hpp"

namespace stackpick {

/// A tool-point position a pick passes through, with the notch at y = 0 at touchdown.
struct PickPoint {
  Vector3<double> tcp = Vector3<double>::Zero();  ///< m, in the arm's W, notch at y_W = 0 at touchdown
  bool after_follow = false;  ///< true: reached after the jaw followed the belt (add the belt travel along y)
};

/// What fixes the pick points: the line's place and the pick planners' parameters.
struct PickGeometry {
  double line_centre_x = 0.80;  ///< m, envelope line's centre across the belt in the arm's W (cell model)
  double lift_height = 0.20;    ///< m, vertical lift after the grasp (pick::CycleParams default, step 13)
  EnvelopeGeometryd envelope;   ///< envelope dimensions (cell model)
  InterceptParamsd intercept;   ///< hover height, touchdown depth, behind clearance, reach shell
  ServoPhaseParamsd servo;      ///< deformation, slice and move-down depths, slide
};

/**
 * @brief The four tool points of a pick (docs/pick.md, "Intercept" and "Servo phases").
 *
 * Touchdown: the line's near face across the belt (the jaw's leading edge), standoff =
 * thickness/2 + behind_clearance upstream of the notch, touchdown_depth below the top.
 * Hover: hover_height above it. Servo end: the line's centre (slice + slide), d_def +
 * the slide's extra travel downstream of the notch (the probe gains standoff + d_def on
 * it), slice_descent + move_down_distance lower. Lift: lift_height above the servo end.
 * @throws InvalidArgument for invalid envelope, intercept or servo parameters.
 */
inline std::vector<PickPoint> pick_points(const PickGeometry& g) {
  validate(g.envelope);
  validate(g.intercept);
  STACKPICK_CHECK(std::isfinite(g.line_centre_x), "line_centre_x", "must be finite");
  STACKPICK_CHECK(std::isfinite(g.lift_height) && g.lift_height > 0, "lift_height", "must be finite and > 0");
  const double standoff = g.envelope.thickness / 2 + g.intercept.behind_clearance;
  const double z_touch = g.envelope.height - g.intercept.touchdown_depth;
  const Vector3<double> touchdown(g.line_centre_x - g.envelope.width / 2, -standoff, z_touch);
  const Vector3<double> hover = touchdown + Vector3<double>(0, 0, g.intercept.hover_height);
  const Vector3<double> servo_end(g.line_centre_x,
                                  g.servo.deformation + g.servo.slide_extra_speed * g.servo.slide_time,
                                  z_touch - g.servo.slice_descent - g.servo.move_down_distance);
  const Vector3<double> lift = servo_end + Vector3<double>(0, 0, g.lift_height);
  return {{hover, false}, {touchdown, false}, {servo_end, true}, {lift, true}};
}

/// Touchdown positions of the notch (m, along the belt, relative to the arm's base) for
/// which the whole pick is reachable.
struct ReachSpan {
  double upstream = 0;    ///< m, lowest u
  double downstream = 0;  ///< m, highest u
  /// m, downstream − upstream.
  double length() const noexcept { return downstream - upstream; }
};

/**
 * @brief The longest interval of touchdown positions u for which every pick point is
 * reachable: point p is checked at p.tcp + (0, u, 0), plus (0, follow_travel, 0) when
 * p.after_follow.
 *
 * Scanned at 10 mm over [−search, search], both ends refined by bisection to
 * @p resolution. The predicate decides reachability: the intercept's coarse shell
 * (shell_reachable()) or the arm's inverse kinematics (the line simulation uses UR10 IK).
 * @param[in] points        pick_points()
 * @param[in] follow_travel m, belt travel while the jaw follows the stack (v · follow time)
 * @param[in] reachable     bool(const Vector3<double>& tcp): can the TCP be there (pick orientation)
 * @param[in] search        m, half-length of the interval scanned
 * @param[in] resolution    m, accuracy of the ends
 * @return the span, or empty when no u in the interval works.
 * @throws InvalidArgument "follow_travel", "search" or "resolution" when not finite, negative or zero.
 */
template <typename Reachable>
std::optional<ReachSpan> reach_span(const std::vector<PickPoint>& points, double follow_travel,
                                    Reachable&& reachable, double search = 2.0, double resolution = 1e-4) {
  STACKPICK_CHECK(std::isfinite(follow_travel) && follow_travel >= 0, "follow_travel",
                  "must be finite and >= 0");
  STACKPICK_CHECK(std::isfinite(search) && search > 0, "search", "must be finite and > 0");
  STACKPICK_CHECK(std::isfinite(resolution) && resolution > 0, "resolution", "must be finite and > 0");
  auto ok = [&](double u) {
    for (const auto& p : points) {
      Vector3<double> q = p.tcp;
      q.y() += u + (p.after_follow ? follow_travel : 0.0);
      if (!reachable(q)) return false;
    }
    return true;
  };
  const double step = 0.01;
  const int n = static_cast<int>(std::ceil(2 * search / step));
  int best_lo = -1, best_hi = -1, lo = -1;
  for (int i = 0; i <= n + 1; ++i) {
    const bool good = i <= n && ok(-search + step * i);
    if (good && lo < 0) lo = i;
    if (!good && lo >= 0) {
      if (best_lo < 0 || (i - 1 - lo) > (best_hi - best_lo)) best_lo = lo, best_hi = i - 1;
      lo = -1;
    }
  }
  if (best_lo < 0) return std::nullopt;
  auto refine = [&](double good, double bad) {
    while (std::abs(good - bad) > resolution) {
      const double mid = 0.5 * (good + bad);
      (ok(mid) ? good : bad) = mid;
    }
    return good;
  };
  ReachSpan s;
  s.upstream = refine(-search + step * best_lo, -search + step * (best_lo - 1));
  s.downstream = refine(-search + step * best_hi, -search + step * (best_hi + 1));
  return s;
}

/// The intercept planner's reach shell as a reach_span() predicate (docs/pick.md: UR10
/// 1.3 m around the shoulder, 0.2 m inner radius). Coarse: inverse kinematics has the last word.
struct ShellReachable {
  ReachModeld shell;  ///< the shell
  /// True when @p tcp (m, arm's W) lies in the shell.
  bool operator()(const Vector3<double>& tcp) const noexcept { return shell.contains(tcp); }
};

/**
 * @brief An arm's work area along the belt (absolute belt coordinates, m).
 *
 * Invariant: upstream < exit and allocation = exit − v·t_d. The arm can plan an
 * intercept for a stack whose notch is in [upstream − v·t_d, allocation] at the planning
 * time (the touchdown then falls in [upstream, exit]).
 */
struct WorkArea {
  double arm_position = 0;  ///< m, belt coordinate of the arm's base (its W origin's y)
  double upstream = 0;      ///< m, earliest touchdown position of a notch
  double allocation = 0;    ///< m, latest notch position at which the arm may still commit (plan)
  double exit = 0;          ///< m, latest touchdown position: the rest of the pick stays in reach
  double lead_time = 0;     ///< s, t_d: planning to touchdown
  /// m, earliest notch position at which a plan can be made (upstream − v·t_d).
  double plan_start(double speed) const noexcept { return upstream - speed * lead_time; }
};

/**
 * @brief Work area of an arm at @p arm_position from its reach span.
 * @param[in] arm_position m, belt coordinate of the arm's base
 * @param[in] span         reach_span() (relative to the base), computed for this belt speed's follow travel
 * @param[in] speed        m/s, belt speed (> 0)
 * @param[in] lead_time    s, t_d (≥ 0)
 * @throws InvalidArgument naming the argument: non-finite values, speed ≤ 0,
 *   lead_time < 0, or an empty span.
 */
inline WorkArea make_work_area(double arm_position, const ReachSpan& span, double speed, double lead_time) {
  STACKPICK_CHECK(std::isfinite(arm_position), "arm_position", "must be finite");
  STACKPICK_CHECK(
      std::isfinite(span.upstream) && std::isfinite(span.downstream) && span.downstream > span.upstream,
      "span", "must be finite with downstream > upstream");
  STACKPICK_CHECK(std::isfinite(speed) && speed > 0, "speed", "must be finite and > 0");
  STACKPICK_CHECK(std::isfinite(lead_time) && lead_time >= 0, "lead_time", "must be finite and >= 0");
  WorkArea w;
  w.arm_position = arm_position;
  w.upstream = arm_position + span.upstream;
  w.exit = arm_position + span.downstream;
  w.allocation = w.exit - speed * lead_time;
  w.lead_time = lead_time;
  return w;
}

/**
 * @brief Radius around an arm's shoulder that contains everything the arm can sweep:
 * every link, the tool and what the gripper holds.
 *
 * By the triangle inequality along the chain, every joint origin lies within
 * Σ_{i≥2} (|a_i| + |d_i|) + |a_1| of the shoulder (joint 2's origin, d1 above the base);
 * links are tubes of @p link_radius around the segments between them; the gripper and
 * its load lie within @p gripper_reach of the flange. UR10: 1.556 m of chain.
 * @param[in] dh            the chain's DH rows (SerialChain::dh(), standard convention)
 * @param[in] link_radius   m, link tube radius (UR10 upper-arm tube ≈ 0.075 m; ours 0.08)
 * @param[in] gripper_reach m, farthest point of gripper + held stack from the flange
 * @throws InvalidArgument "link_radius" / "gripper_reach" when negative or not finite.
 */
template <typename DhTable>
double arm_sweep_radius(const DhTable& dh, double link_radius, double gripper_reach) {
  STACKPICK_CHECK(std::isfinite(link_radius) && link_radius >= 0, "link_radius", "must be finite and >= 0");
  STACKPICK_CHECK(std::isfinite(gripper_reach) && gripper_reach >= 0, "gripper_reach",
                  "must be finite and >= 0");
  double r = 0;
  bool first = true;
  for (const auto& row : dh) {
    r += std::abs(static_cast<double>(row.a)) + (first ? 0.0 : std::abs(static_cast<double>(row.d)));
    first = false;
  }
  return r + link_radius + gripper_reach;
}

/**
 * @brief Farthest point of the reference gripper and the stack it holds from the flange
 * (m): the stack's far corner, sqrt(thickness² + width² + (tool_length + height −
 * grasp_depth)²) with the TCP at grasp_depth below its top, or the open moving jaw
 * (stroke along the tool y, docs/cell-model.md), whichever is farther.
 * @param[in] tool_length  m, flange to jaw tip (cell simulation: 0.25 m)
 * @param[in] stack        m, the held stack's thickness along the jaw opening
 * @param[in] env          envelope dimensions
 * @param[in] grasp_depth  m, TCP below the stack's top (packing::PlaceParams, 0.07 m)
 * @param[in] stroke       m, moving jaw's stroke (≈ 0.2 m, cell model)
 */
inline double gripper_reach(double tool_length = 0.25, double stack = 0.155,
                            const EnvelopeGeometryd& env = {}, double grasp_depth = 0.07,
                            double stroke = 0.2) {
  const double below = tool_length + env.height - grasp_depth;
  const double corner = std::sqrt(stack * stack + env.width * env.width + below * below);
  const double jaw = std::sqrt(stroke * stroke + tool_length * tool_length);
  return std::max(corner, jaw);
}

}  // namespace stackpick
