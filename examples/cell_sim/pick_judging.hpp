// How the simulated cell judges a pick, shared by the cell simulation (cell_run.hpp,
// CellRun) and the line simulation's full-fidelity arms (examples/line_sim/cell_arm.hpp,
// CellArm): the geometric checks of the command that just completed, from the true notch
// (docs/cell-sim.md "Judging a pick": touchdown behind the notch and on its protrusion,
// the probe's deformation, the gripper closed at the lift), and the bookkeeping of the
// physics judge's findings (physics_judge.hpp): every finding listed, the first of the
// running command kept for its verdict, the first of an open pick failing it when the
// Config's physics verdict is on. Eigen and the library only: no OpenCV.
#pragma once

#include <cstddef>
#include <cstdio>
#include <string>
#include <vector>

#include <stackpick/pick/cycle.hpp>
#include <stackpick/sim/scene.hpp>

#include "cell_config.hpp"

namespace cellsim {

/// What the geometric checks measured for one pick (m, from the truth).
struct PickMeasures {
  double touchdown_gap = 0;   ///< the gripping face behind the notch's rear face at touchdown
  double edge_into_line = 0;  ///< the jaw's leading edge past the line's near face at touchdown
  double deformation = 0;     ///< the face ahead of the undeformed rear face at the end of the probe
};

/**
 * The geometric checks of the command of @p st that just completed (docs/cell-sim.md
 * "Judging a pick"): after the descent the gripping face behind the notch's rear face and
 * the jaw's edge on the protrusion, not over the line; after the probe a deformation in
 * [Config::min_deformation, Config::max_deformation]; at the lift the gripper closed.
 * The jaw–belt drift in the gap is the cell simulation's own (CellRun).
 * @param[in]     cfg            the cell's thresholds
 * @param[in]     line           the envelope line (thickness, width, notch protrusion, centre)
 * @param[in]     st             the state whose command just completed
 * @param[in]     tcp            m, W: the tool point now (truth)
 * @param[in]     notch_y        m, W: the true notch mid-plane along the belt now
 * @param[in]     closed_at_lift the gripper reported full force when the lift began
 * @param[in,out] m              the measures, filled for the states that measure them
 * @return the cause of a failed pick ("notch probing: …", "stack pickup: …"), or empty
 */
inline std::string judge_pick_geometry(const Config& cfg, const stackpick::EnvelopeLineParams& line,
                                       stackpick::CycleState st, const Eigen::Vector3d& tcp, double notch_y,
                                       bool closed_at_lift, PickMeasures& m) {
  using stackpick::CycleState;
  char buf[160];
  const double rear_face = notch_y - line.envelope_thickness / 2;
  if (st == CycleState::Descending) {  // touchdown at t1: behind the notch, on the protrusion only
    m.touchdown_gap = rear_face - tcp.y();
    m.edge_into_line = tcp.x() - (line.center_x - line.envelope_width / 2);
    if (m.touchdown_gap < 0) {
      std::snprintf(buf, sizeof buf, "notch probing: jaw came down %.1f mm past the notch's rear face",
                    -1e3 * m.touchdown_gap);
      return buf;
    }
    if (m.edge_into_line > cfg.max_into_line) {
      std::snprintf(buf, sizeof buf, "notch probing: jaw edge %.1f mm over the line (lands on envelopes)",
                    1e3 * m.edge_into_line);
      return buf;
    }
    if (m.edge_into_line < -(line.l_notch - cfg.min_notch_overlap)) {
      std::snprintf(buf, sizeof buf, "notch probing: jaw edge only %.1f mm into the protrusion",
                    1e3 * (line.l_notch + m.edge_into_line));
      return buf;
    }
  }
  if (st == CycleState::Probing) {
    m.deformation = tcp.y() - rear_face;
    if (m.deformation < cfg.min_deformation || m.deformation > cfg.max_deformation) {
      std::snprintf(buf, sizeof buf, "notch probing: deformation %.1f mm outside [%.1f, %.1f] mm",
                    1e3 * m.deformation, 1e3 * cfg.min_deformation, 1e3 * cfg.max_deformation);
      return buf;
    }
  }
  if (st == CycleState::Lifting && !closed_at_lift)
    return "stack pickup: the gripper had not reached full force when the lift began";
  return {};
}

/// The physics judge's findings of a run and the verdicts they give (see the file comment).
struct FindingBook {
  std::vector<std::string> findings;  ///< every finding, "<prefix>t = … s, <state>: <cause>"
  std::size_t max_kept = static_cast<std::size_t>(-1);  ///< findings beyond this many are not listed
  std::string pending;  ///< the first finding during the running command (cleared when it is judged)
  std::string verdict;  ///< the first finding while a pick was open, with the physics verdict on
  bool open = false;    ///< a pick is in progress: a collision or a slip fails it, even after the release

  /// A new pick: open, no verdict yet.
  void open_pick() {
    open = true;
    verdict.clear();
  }

  /**
   * Books @p finding (empty: nothing) made while @p st ran, at @p t (s).
   * @param[in] finding        the judge's finding
   * @param[in] st             the state whose command was running
   * @param[in] t              s, when it was booked
   * @param[in] physics_verdict the Config's physics_verdict: findings fail the open pick
   * @param[in] prefix         put before the time in the listing (e.g. "arm 2, ")
   */
  void note(const std::string& finding, stackpick::CycleState st, double t, bool physics_verdict,
            const std::string& prefix = {}) {
    if (finding.empty()) return;
    char buf[64];
    std::snprintf(buf, sizeof buf, "t = %.3f s, %s: ", t, stackpick::to_string(st));
    if (findings.size() < max_kept) findings.push_back(prefix + buf + finding);
    if (pending.empty()) pending = finding;
    if (physics_verdict && open && verdict.empty()) verdict = finding;
  }
};

}  // namespace cellsim
