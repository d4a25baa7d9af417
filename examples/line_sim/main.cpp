// stackpick-line-sim: a packing line of several UR10 arms along one belt (docs/line.md).
//
//   stackpick-line-sim [--arms N] [--speed V] [--policy P] [--duration S] [--seed N]
//                      [--gaps MEAN] [--grasp fixed|event] [--timing joint_limit|thesis]
//                      [--box-swap S] [--spacing M] [--reach ik|shell] [--out DIR] [--size]
//
// Each arm is the timed model of the cell simulation's cycle (line/timed_arm.hpp), its
// work area is derived from the UR10's inverse kinematics at the pick poses (or the
// intercept's reach shell), arms stand --spacing apart so their swept volumes cannot
// meet, and each arm's inclined box is checked in its reach with the UR10 IK. Stacks are
// detected upstream of the first arm (a continuous envelope line: a stack every 0.155 m,
// or random gaps), the dispatcher assigns them, and every stack ends packed, skipped or
// passed out. Output in DIR: report.md, report.json, packed_vs_supplied.svg,
// arm_timeline.svg, pick_positions.svg. --size prints the sizing table instead of one run
// (and writes it to report.md / report.json). Exit code 0, 2 for bad arguments.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <random>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "../cell_sim/svg_plot.hpp"
#include "cell_arm.hpp"
#include "stackpick/core.hpp"

using namespace stackpick;
using nlohmann::json;

namespace {

const double kSpeeds[] = {0.014, 0.017, 0.019, 0.022, 0.024};  // thesis section 6.3.1
constexpr int kTimedReplications = 16;  // timed runs averaged for --fidelity both (ours)

struct Options {
  int arms = 4;
  double speed = 0.024;
  std::string policy = "lookahead";
  double duration = 3600;
  std::uint64_t seed = 1;
  double gaps = 0;
  std::string grasp = "fixed";
  std::string timing = "joint_limit";
  double box_swap = 0;
  double spacing = 0;  // 0: the spacing rule
  std::string reach = "ik";
  std::string move_times = "ik";
  std::string fidelity = "full";           // full | timed | both
  std::string physics_verdict = "config";  // on | off | config (the cell Config's)
  std::string probe = "fixed";             // fixed | contact
  std::string cell_config;                 // a stackpick-cell-sim --config file
  bool calibrated = false;                 // timed arms from a full-fidelity calibration sweep
  std::uint64_t draw_stream = 0;           // the timed arms' draws: another stream, the same supply
};

/// The cell Config of the full-fidelity arms: the cell simulation's defaults, a --cell-config
/// file over them, then --physics-verdict.
cellsim::Config cell_config(const Options& o) {
  cellsim::Config c;
  if (!o.cell_config.empty()) cellsim::load_config(o.cell_config, c);
  if (o.physics_verdict == "on") c.physics_verdict = true;
  if (o.physics_verdict == "off") c.physics_verdict = false;
  return c;
}

/// m, farthest point of the cell's gripper and a held stack from the flange (the tool
/// length plus the flange offset, an upper bound).
double cell_gripper_reach(const Options& o) {
  const cellsim::Config c = cell_config(o);
  return gripper_reach(c.tool_length + std::hypot(c.flange_offset.at(0), c.flange_offset.at(1)));
}

CycleTiming make_timing(const Options& o) {
  CycleTiming t = o.timing == "thesis" ? thesis_cycle_timing() : joint_limit_cycle_timing();
  t.grasp_timing = o.grasp == "event" ? GraspTiming::OnEvent : GraspTiming::Fixed;
  t.box_swap_time = o.box_swap;
  return t;
}

std::unique_ptr<DispatchPolicy> make_policy(const std::string& name) {
  if (name == "round_robin") return std::make_unique<RoundRobinDispatch>();
  if (name == "first_reachable") return std::make_unique<FirstReachableDispatch>();
  return std::make_unique<LookaheadDispatch>();
}

/// The UR10 with the cell's gripper and base joint range (cell_setup.hpp), and
/// reachability of a tool point in frame-A orientation.
struct Ur10Reach {
  UrInverseKinematicsd ik;
  Matrix3<double> R_A;
  explicit Ur10Reach(const cellsim::Config& cfg) : ik(cellsim::ur10_with_tool(cfg)) {
    R_A = *frame_a_rotation(Vector3<double>(0, 1, 0));
  }
  bool operator()(const Vector3<double>& tcp) const {
    Posed T = Posed::Identity();
    T.linear() = R_A;
    T.translation() = tcp;
    return !ik.solve(T).empty();
  }
  bool reachable(const Posed& T) const { return !ik.solve(T).empty(); }
};

/// Joint-space (movej) time at the UR10's joint limits and 5 rad/s² (the cell's joint-limit
/// table, docs/cell-sim.md) from joints q to the IK solution of T nearest to q.
struct MovejTime {
  double duration = 0;
  Eigen::Matrix<double, 6, 1> q_end;
  bool ok = false;
};
MovejTime movej(const UrInverseKinematicsd& ik, const Eigen::Matrix<double, 6, 1>& q, const Posed& T) {
  TransferParamsd tp;
  tp.joint_acceleration = 5.0;
  tp.sample_period = 0.01;
  const auto plan = plan_joint_move(ik, q, T, 0.0, TransferTiming::JointLimits, tp);
  MovejTime m;
  if (!plan.ok() || plan.q.empty()) return m;
  m.ok = true;
  m.duration = plan.duration;
  m.q_end = plan.q.back();
  return m;
}

/// How the two long movejs of the cycle change with the touchdown position u (m along the
/// belt from the base): the cell's P_start → hover(u), and the top of the lift
/// (u + follow travel) → the box's first pre-place pose, against the cell simulation's
/// touchdowns near u = −0.39 m (notch 0 at −0.405 m when planned, 0.9 s before touchdown).
/// Returns the samples every 50 mm over the span; the unblended movej times (not the
/// cell's blended ones), used as differences only.
std::vector<MoveTimeSample> ik_move_extra(const cellsim::Config& cfg, const ReachSpan& span, double follow) {
  const Ur10Reach ur(cfg);
  const CycleParamsd cp = cellsim::cycle_params(cfg, cellsim::Timing::Fast);
  const auto pts = pick_points(PickGeometry{});
  auto pose = [&](const Vector3<double>& p, const Matrix3<double>& R) {
    Posed T = Posed::Identity();
    T.linear() = R;
    T.translation() = p;
    return T;
  };
  const std::optional<Eigen::Matrix<double, 6, 1>> q_start = cellsim::start_joints(ur.ik, cp);
  const Posed pre = place_poses(cp.box, 0.0).pre_place;
  auto times = [&](double u) -> std::optional<std::pair<double, double>> {
    const MovejTime a = movej(ur.ik, *q_start, pose(pts[0].tcp + Vector3<double>(0, u, 0), ur.R_A));
    if (!a.ok) return std::nullopt;
    const auto q_lift = ur.ik.nearest(pose(pts[3].tcp + Vector3<double>(0, u + follow, 0), ur.R_A), a.q_end);
    if (!q_lift) return std::nullopt;
    const MovejTime b = movej(ur.ik, *q_lift, pre);
    if (!b.ok) return std::nullopt;
    return std::make_pair(a.duration, b.duration);
  };
  const auto ref = times(-0.39);
  STACKPICK_CHECK(ref.has_value(), "move_times", "the cell's reference touchdown is not reachable");
  std::vector<MoveTimeSample> out;
  for (double u = span.upstream; u <= span.downstream + 1e-9; u += 0.05) {
    const auto t = times(u);
    if (!t) continue;
    out.push_back({u, t->first - ref->first, t->second - ref->second});
  }
  return out;
}

/// Everything fixed by the layout for one belt speed.
struct Layout {
  double spacing = 0, sweep_radius = 0;
  ReachSpan span;
  std::vector<WorkArea> areas;
  double detection_position = 0;
  bool boxes_reachable = true;
  int box_poses_checked = 0;
};

Layout make_layout(const Options& o, const CycleTiming& timing, double speed, int arms) {
  Layout L;
  const auto chain = ur10<double>();
  L.sweep_radius = arm_sweep_radius(chain.dh(), 0.08, cell_gripper_reach(o));
  L.spacing = o.spacing > 0 ? o.spacing : std::ceil(2 * L.sweep_radius * 10) / 10;
  PickGeometry g;
  const auto pts = pick_points(g);
  const double follow = speed * timing.follow_time_max();
  std::optional<ReachSpan> span;
  if (o.reach == "shell") {
    span = reach_span(pts, follow, ShellReachable{g.intercept.reach});
  } else {
    const Ur10Reach ur(cell_config(o));
    span = reach_span(pts, follow, ur);
  }
  STACKPICK_CHECK(span.has_value(), "reach", "no touchdown position along the belt reaches every pick pose");
  L.span = *span;
  // The cell's belt-synchronised descent starts v·t_down upstream of the hover point of
  // pick_points() (cell_setup.hpp synchronise_descent): the earliest touchdown moves that
  // far downstream; and touchdowns near the IK limits fail in the full-fidelity cell
  // (measured with the thesis gripper: the descent grazes notch_0 within 60 mm of the
  // upstream limit, and hover moves stay late after re-planning within 80 mm of the
  // downstream one): 60 mm more upstream, 80 mm less downstream.
  L.span.upstream += speed * cellsim::Config{}.fast_down_time + 0.060;
  L.span.downstream -= 0.080;
  for (int k = 0; k < arms; ++k)
    L.areas.push_back(make_work_area(k * L.spacing, L.span, speed, timing.lead_time));
  // The camera sees the stacks 0.5 m before the first arm can plan for them (ours).
  L.detection_position = L.areas.front().plan_start(speed) - 0.5;
  // Each arm's own box (the cell's InclinedBox in the arm's frame) in reach: pre-place
  // and place poses for every filled length of a box of 5 stacks.
  const Ur10Reach ur(cell_config(o));
  const InclinedBoxd box = cellsim::cycle_params(cell_config(o), cellsim::Timing::Fast).box;
  for (int k = 0; k <= timing.stacks_per_box - 1; ++k) {
    const PlacePosesd p = place_poses(box, std::min(box.length, k * 0.155 * box.packing_ratio));
    L.boxes_reachable = L.boxes_reachable && ur.reachable(p.pre_place) && ur.reachable(p.place);
    L.box_poses_checked += 2;
  }
  return L;
}

struct RunResult {
  Options o;
  double speed = 0;
  int arms = 0;
  StackCounts counts;
  std::vector<int> packed;
  std::vector<double> utilisation, mean_wait, mean_u, mean_cycle;
  double end_time = 0;
  std::vector<ArmCycle> cycles;
  std::vector<BeltStack> stacks;
  Layout layout;
  std::vector<MoveTimeSample> move_extra;
  CycleTiming timing;
  double wall_s = 0;
};

/// The timed model's phases for a run at @p speed: the table of --timing, and the IK move
/// extras of --move-times over the layout's span.
CycleTiming base_timing(const Options& o, const Layout& layout, double speed) {
  CycleTiming timing = make_timing(o);
  if (o.move_times == "ik")
    timing.move_extra = ik_move_extra(cell_config(o), layout.span, speed * timing.follow_time_max());
  return timing;
}

linesim::CellArmParams cell_arm_params(const Options& o, const CycleTiming& timing) {
  linesim::CellArmParams p;
  p.cfg = cell_config(o);
  p.timing = timing;
  p.probe_end = o.probe == "contact" ? ProbeEnd::OnDeformation : ProbeEnd::Fixed;
  p.grasp_on_closed = o.grasp == "event";
  p.stacks_per_box = timing.stacks_per_box;
  return p;
}

/// The cycle @p c of an arm whose base is at @p base, against the intercept @p plan the line
/// planned it for (times relative to the planned touchdown; docs/line.md "The timed model").
ObservedCycle observe(const LineIntercept& plan, const ArmCycle& c, double base) {
  const double t1 = plan.touchdown_time;
  ObservedCycle o;
  o.u = plan.touchdown_position - base;
  o.free = std::max(0.0, c.free_time - t1);
  o.placed = std::clamp(c.placed_time - t1, 0.0, o.free);
  o.place_start = std::clamp(c.place_start - t1, 0.0, o.placed);
  o.picked = std::clamp(c.picked_time - t1, 0.0, o.place_start);
  o.delay = std::clamp(c.touchdown_time - t1, 0.0, o.picked);
  o.packed = c.packed;
  return o;
}

/// A full-fidelity arm on the line that records each cycle against the intercept the line
/// planned (CellArm reports the re-planned one after a late hover move).
class RecordedCellArm : public LineArm {
 public:
  explicit RecordedCellArm(std::unique_ptr<linesim::CellArm> a) : a_(std::move(a)) {}
  const WorkArea& work_area() const noexcept override { return a_->work_area(); }
  double free_time() const noexcept override { return a_->free_time(); }
  double lead_time(double p) const noexcept override { return a_->lead_time(p); }
  double expected_cycle_time(double p) const noexcept override { return a_->expected_cycle_time(p); }
  std::optional<LineIntercept> earliest_intercept(const BeltStack& s, double not_before,
                                                  double free) const override {
    return a_->earliest_intercept(s, not_before, free);
  }
  ArmCycle start_cycle(const BeltStack& s, const LineIntercept& plan) override {
    const ArmCycle c = a_->start_cycle(s, plan);
    observed_.push_back(observe(plan, c, a_->work_area().arm_position));
    return c;
  }
  const linesim::CellArm& cell() const noexcept { return *a_; }
  const std::vector<ObservedCycle>& observed() const noexcept { return observed_; }

 private:
  std::unique_ptr<linesim::CellArm> a_;
  std::vector<ObservedCycle> observed_;
};

/// What the full-fidelity arms of a run did.
struct FullStats {
  long steps = 0;
  int picks = 0, failed = 0, late = 0;
  int collisions = 0, notch_contacts = 0;
  double min_clearance = std::numeric_limits<double>::infinity(),
         grip_margin = std::numeric_limits<double>::infinity();
  double min_notch_clearance = std::numeric_limits<double>::infinity();
  std::vector<std::string> failures;  // the first few, with the arm
  std::vector<std::string> findings;  // the physics judge's first few
  std::vector<std::string> lates;     // the first few re-planned picks
  std::vector<linesim::CellPick> picks_list;
  std::vector<ObservedCycle> observed;  // every cycle against the intercept the line planned
  int faults = 0, rehomes = 0;
  void add(const RecordedCellArm& r, int k) {
    const linesim::CellArm& a = r.cell();
    observed.insert(observed.end(), r.observed().begin(), r.observed().end());
    steps += a.steps();
    for (const auto& p : a.picks()) {
      ++picks;
      late += p.late;
      if (p.late && lates.size() < 12) {
        char b[96];
        std::snprintf(b, sizeof b, "arm %d, stack %d: touchdown u = %+.3f m after %d late, lead %.2f s", k,
                      p.stack, p.u, p.late, p.touchdown_time - p.plan_time);
        lates.push_back(b);
      }
      if (!p.success) {
        ++failed;
        char b[96];
        std::snprintf(b, sizeof b, "arm %d, stack %d (touchdown u = %+.3f m, %d late): ", k, p.stack, p.u,
                      p.late);
        if (failures.size() < 12) failures.push_back(b + p.failure);
      }
      picks_list.push_back(p);
    }
    const auto& j = a.judge_stats();
    collisions += j.collisions;
    notch_contacts += j.notch_contacts;
    min_clearance = std::min(min_clearance, j.min_clearance);
    min_notch_clearance = std::min(min_notch_clearance, j.min_notch_clearance);  // before the probe
    grip_margin = std::min(grip_margin, j.grip_margin);
    for (const auto& f : a.findings())
      if (findings.size() < 12) findings.push_back(f);
    faults += static_cast<int>(a.faults().size());
    rehomes += a.rehomes();
  }
};

template <typename Progress>
RunResult run_line(const Options& o, double speed, int arms, Progress&& progress, bool full = false,
                   const CycleTiming* given = nullptr, FullStats* stats = nullptr) {
  const auto t0 = std::chrono::steady_clock::now();
  RunResult r;
  r.o = o;
  r.speed = speed;
  r.arms = arms;
  r.layout = make_layout(o, make_timing(o), speed, arms);
  const CycleTiming timing = given ? *given : base_timing(o, r.layout, speed);
  r.move_extra = timing.move_extra;
  r.timing = timing;
  std::vector<std::unique_ptr<LineArm>> arm_models;
  std::vector<const RecordedCellArm*> cells;
  for (int k = 0; k < arms; ++k) {
    const WorkArea& area = r.layout.areas[static_cast<std::size_t>(k)];
    const std::uint64_t seed = o.seed * 7919 + static_cast<std::uint64_t>(k) + o.draw_stream * 104723;
    if (full) {
      linesim::CellArmParams ap = cell_arm_params(o, timing);
      if (given) ap.lead_margin = 0;  // a calibrated lead has it already
      auto a =
          std::make_unique<RecordedCellArm>(std::make_unique<linesim::CellArm>(ap, area, speed, k, seed));
      cells.push_back(a.get());
      arm_models.push_back(std::move(a));
    } else {
      arm_models.push_back(std::make_unique<TimedArm>(area, timing, seed, k));
    }
  }
  PackingLine line(std::move(arm_models), make_policy(o.policy));
  ConveyorEstimated conv;
  conv.velocity = Vector3<double>(0, speed, 0);
  detail::SplitMix64 gaps{o.seed * 104729 + 17};
  const double thickness = 0.155;  // 200 × 0.775 mm
  double s_next = 0;               // belt travel before the next notch reaches the camera
  int n = 0;
  const int expected = static_cast<int>(o.duration * speed / (thickness + o.gaps)) + 1;
  for (;;) {
    const double t = s_next / speed;
    if (t > o.duration) break;
    line.detect(r.layout.detection_position, t, conv, thickness);
    ++n;
    if (n % 100 == 0) progress(n, expected);
    s_next += thickness + (o.gaps > 0 ? 2 * o.gaps * gaps.uniform() : 0.0);
  }
  line.advance(o.duration);
  r.end_time = line.finish();
  r.counts = line.counts();
  r.cycles = line.cycles();
  r.stacks = line.queue().stacks();
  r.packed.assign(static_cast<std::size_t>(arms), 0);
  r.utilisation.assign(static_cast<std::size_t>(arms), 0);
  r.mean_wait.assign(static_cast<std::size_t>(arms), 0);
  r.mean_u.assign(static_cast<std::size_t>(arms), 0);
  r.mean_cycle.assign(static_cast<std::size_t>(arms), 0);
  std::vector<double> prev_free(static_cast<std::size_t>(arms), 0.0);
  std::vector<int> n_cycles(static_cast<std::size_t>(arms), 0);
  for (const ArmCycle& c : r.cycles) {
    const auto a = static_cast<std::size_t>(c.arm);
    ++r.packed[a];
    r.utilisation[a] += std::max(0.0, std::min(c.free_time, o.duration) - std::min(c.plan_time, o.duration));
    r.mean_wait[a] += std::max(0.0, c.plan_time - prev_free[a]);
    prev_free[a] = c.free_time;
    r.mean_u[a] += c.touchdown_position - r.layout.areas[a].arm_position;
    r.mean_cycle[a] += c.free_time - c.plan_time;
    ++n_cycles[a];
  }
  for (std::size_t a = 0; a < r.packed.size(); ++a) {
    r.utilisation[a] /= o.duration;
    if (n_cycles[a])
      r.mean_wait[a] /= n_cycles[a], r.mean_u[a] /= n_cycles[a], r.mean_cycle[a] /= n_cycles[a];
  }
  if (stats)
    for (std::size_t k = 0; k < cells.size(); ++k) stats->add(*cells[k], static_cast<int>(k));
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

/// The calibration of the timed model from full-fidelity picks: one arm, touchdowns every
/// 33 mm over its work area in a random order, its phases' mean durations and, against the
/// touchdown position, the lead that reached the touchdown in time and what the whole
/// cycle took beyond the phase means (into the transfer extra).
struct Calibration {
  CycleTiming timing;
  std::vector<linesim::CellPick> picks;
  int failed = 0;
  double wall_s = 0;
};

/// @p t with the observed cycles @p obs as its statistical model (CycleTiming::observed),
/// and its transfer extra set so that the expected cycle a phase-timed planner reads
/// (cycle_time() + approach + transfer, the full-fidelity arm's) is the model's: the lead
/// plus the mean of the observations nearest in u.
CycleTiming with_observed(CycleTiming t, std::vector<ObservedCycle> obs) {
  t.observed = std::move(obs);
  t.observed_neighbours = std::clamp(static_cast<int>(t.observed.size()) / 8, 4, 16);
  validate(t);
  const TimedArm model(WorkArea{}, t);
  for (MoveTimeSample& m : t.move_extra)
    m.transfer_extra = model.expected_cycle_time(m.u) - (t.cycle_time() + m.approach_extra);
  validate(t);
  return t;
}

/// The timed model from full-fidelity picks @p picks (touchdown u relative to their arm's
/// base): the phases' mean durations, by u the lead that reached the touchdown in time, and
/// the picks themselves, each timed from the touchdown it reached, as its observed cycles
/// (with_observed()). @p lead0: the constant part of the lead (s).
CycleTiming fit_timing(const Options& o, const CycleTiming& base, const std::vector<linesim::CellPick>& picks,
                       int& failed, double lead0) {
  CycleTiming t = base;
  t.lead_time = lead0;
  std::array<double, kCycleStateCount> mean{};
  int n = 0;
  for (const auto& p : picks) {
    if (!p.success) {
      ++failed;
      continue;
    }
    for (std::size_t k = 0; k < kCycleStateCount; ++k) mean[k] += p.state_time[k];
    ++n;
  }
  STACKPICK_CHECK(n >= 3, "calibration", "fewer than 3 full-fidelity picks succeeded");
  for (auto& m : mean) m /= n;
  auto at = [&](CycleState st) { return mean[static_cast<std::size_t>(st)]; };
  t.probe = at(CycleState::Probing);
  t.slice = at(CycleState::Slicing);
  t.move_down = at(CycleState::MovingDown);
  t.slide = at(CycleState::SlidingNotch);
  t.grasp = at(CycleState::Grasping);
  if (o.grasp == "event") t.grasp_timing = GraspTiming::OnEvent;
  t.lift = at(CycleState::Lifting);
  t.to_box = at(CycleState::MovingToPrePlace);
  t.into_box = at(CycleState::MovingToPlace);
  t.release = at(CycleState::Releasing);
  t.zigzag = at(CycleState::ZigzagRetract);
  t.out_of_box = at(CycleState::LeavingBox);
  t.to_start = at(CycleState::MovingToStart);
  // Per pick (by touchdown position u): the lead that reached the touchdown in time
  // (re-planned with more lead where the hover move was late).
  struct Sample {
    double u, lead;
  };
  std::vector<Sample> smp;
  std::vector<ObservedCycle> obs;
  for (const auto& p : picks) {
    if (p.success) smp.push_back({p.u, p.touchdown_time - p.plan_time});
    // timed from the touchdown it reached: the fitted lead reaches it in time
    ArmCycle c;
    c.touchdown_time = p.touchdown_time;
    c.picked_time = p.success ? p.picked_time : p.free_time;
    c.place_start = p.success ? p.place_start : p.free_time;
    c.placed_time = p.success ? p.placed_time : p.free_time;
    c.free_time = p.free_time;
    c.packed = p.success;
    obs.push_back(observe(LineIntercept{p.plan_time, p.touchdown_time, p.u}, c, 0.0));
  }
  std::sort(smp.begin(), smp.end(), [](const Sample& a, const Sample& b) { return a.u < b.u; });
  std::vector<MoveTimeSample> extra;
  for (std::size_t j = 0; j < smp.size(); ++j) {
    if (!extra.empty() && smp[j].u <= extra.back().u + 1e-6) continue;
    // the lead at u_j: the largest of it and its neighbours', so that the interpolated lead
    // between two samples is never shorter than what either needed
    double lead = smp[j].lead;
    if (j > 0) lead = std::max(lead, smp[j - 1].lead);
    if (j + 1 < smp.size()) lead = std::max(lead, smp[j + 1].lead);
    extra.push_back({smp[j].u, lead - t.lead_time, 0.0});
  }
  t.move_extra = extra;
  return with_observed(t, obs);
}

Calibration calibrate(const Options& o, double speed) {
  const auto t0 = std::chrono::steady_clock::now();
  const Layout layout = make_layout(o, make_timing(o), speed, 1);
  const CycleTiming base = base_timing(o, layout, speed);
  const WorkArea& area = layout.areas.front();
  linesim::CellArmParams ap = cell_arm_params(o, base);
  // the run's physics verdict: its failed picks are part of the model (the phase means
  // come from the picks that packed)
  ap.late_step = 0.1;  // finer steps of the lead where the timed model's is too short
  linesim::CellArm arm(ap, area, speed, 0, o.seed * 31337 + 5);
  Calibration c;
  int id = 0;
  // touchdowns every 33 mm over the area, visited in a seeded random order: what a pick
  // costs depends on where the previous one was (the arm's joints at P_start), and the
  // line's picks come in no particular order either
  std::vector<double> us;
  for (double u = area.upstream + 0.02; u <= area.exit - 0.02; u += 0.1 / 3) us.push_back(u);
  std::shuffle(us.begin(), us.end(), std::mt19937_64(o.seed * 2654435761u + 3));
  {
    for (double u : us) {
      const double tp = arm.free_time();  // as the line plans: as soon as the arm is free
      const double lead = arm.lead_time(u);
      BeltStack s;
      s.id = id++;
      s.speed = speed;
      s.detection_time = tp;
      s.notch_position = u - speed * lead;
      arm.start_cycle(s, LineIntercept{tp, tp + lead, u});
    }
  }
  c.picks = arm.picks();
  c.timing = fit_timing(o, base, c.picks, c.failed, base.lead_time + ap.lead_margin);
  c.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return c;
}

/// The observed cycles as [u (m), delay, picked, place start, placed, free (s), packed].
json observed_json(const std::vector<ObservedCycle>& obs) {
  json a = json::array();
  for (const auto& x : obs) a.push_back({x.u, x.delay, x.picked, x.place_start, x.placed, x.free, x.packed});
  return a;
}

json calibration_json(const Calibration& c) {
  json picks = json::array();
  for (const auto& p : c.picks)
    picks.push_back({{"u_m", p.u},
                     {"success", p.success},
                     {"failure", p.failure},
                     {"lead_s", p.touchdown_time - p.plan_time},
                     {"cycle_s", p.free_time - p.plan_time},
                     {"late", p.late}});
  const CycleTiming& t = c.timing;
  json extra = json::array();
  for (const auto& e : t.move_extra)
    extra.push_back({{"u", e.u}, {"approach_extra", e.approach_extra}, {"transfer_extra", e.transfer_extra}});
  return {{"picks", picks},
          {"failed", c.failed},
          {"wall_s", c.wall_s},
          {"timing",
           {{"lead_time", t.lead_time},
            {"probe", t.probe},
            {"slice", t.slice},
            {"move_down", t.move_down},
            {"slide", t.slide},
            {"grasp", t.grasp},
            {"lift", t.lift},
            {"to_box", t.to_box},
            {"into_box", t.into_box},
            {"release", t.release},
            {"zigzag", t.zigzag},
            {"out_of_box", t.out_of_box},
            {"to_start", t.to_start},
            {"cycle_time", t.cycle_time()},
            {"move_extra", extra}}}};
}

std::string calibration_markdown(const Calibration& c) {
  const CycleTiming& t = c.timing;
  std::ostringstream m;
  char b[768];
  std::snprintf(
      b, sizeof b,
      "# Calibration of the timed model (full fidelity, one arm, %zu picks over the work area, %d "
      "failed or late, %.1f s wall)\n\n| phase | lead | probe | slice | move down | slide | grasp | lift | "
      "to box | into box | release | zig-zag | out | to P_start | cycle |\n|---|---|---|---|---|---|---|"
      "---|---|---|---|---|---|---|---|\n| s | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | "
      "%.2f | %.2f | %.2f | %.2f | %.2f | %.2f |\n\n",
      c.picks.size(), c.failed, c.wall_s, t.lead_time, t.probe, t.slice, t.move_down, t.slide, t.grasp,
      t.lift, t.to_box, t.into_box, t.release, t.zigzag, t.out_of_box, t.to_start, t.cycle_time());
  m << b << "| touchdown u (m) | lead (s) | cycle (s) | result |\n|---|---|---|---|\n";
  for (const auto& p : c.picks) {
    std::snprintf(b, sizeof b, "| %+.3f | %.2f | %.2f | %s |\n", p.u, p.touchdown_time - p.plan_time,
                  p.free_time - p.plan_time, p.success ? "placed" : p.failure.c_str());
    m << b;
  }
  m << "\n";
  return m.str();
}

json full_json(const FullStats& s) {
  json j = {{"servo_steps", s.steps},
            {"picks", s.picks},
            {"failed_picks", s.failed},
            {"late_hover_moves", s.late},
            {"judge_collisions", s.collisions},
            {"judge_notch_contacts", s.notch_contacts},
            {"judge_min_clearance_m", std::isfinite(s.min_clearance) ? s.min_clearance : -1.0},
            {"judge_grip_margin", std::isfinite(s.grip_margin) ? s.grip_margin : -1.0},
            {"failures", s.failures},
            {"findings", s.findings},
            {"arm_faults", s.faults},
            {"rehomes", s.rehomes}};
  j["judge_min_notch_clearance_m"] = std::isfinite(s.min_notch_clearance) ? s.min_notch_clearance : -1.0;
  return j;
}

std::string full_markdown(const FullStats& s) {
  std::ostringstream m;
  char b[512];
  std::snprintf(
      b, sizeof b,
      "Full fidelity: %d picks (%d failed, %d late hover moves re-planned), %ld loop steps; physics "
      "judge: %d colliding command segments, %d notch contacts, min clearance %.1f mm (to the notch "
      "plates before the probe: %.2f mm), lowest grip margin %.2f.\n\n",
      s.picks, s.failed, s.late, s.steps, s.collisions, s.notch_contacts,
      std::isfinite(s.min_clearance) ? 1e3 * s.min_clearance : -1.0,
      std::isfinite(s.min_notch_clearance) ? 1e3 * s.min_notch_clearance : -1.0,
      std::isfinite(s.grip_margin) ? s.grip_margin : -1.0);
  m << b;
  if (!s.failures.empty()) {
    m << "First failed picks:\n\n";
    for (const auto& f : s.failures) m << "- " << f << "\n";
    m << "\n";
  }
  if (!s.lates.empty()) {
    m << "First picks re-planned after a late hover move:\n\n";
    for (const auto& f : s.lates) m << "- " << f << "\n";
    m << "\n";
  }
  if (!s.findings.empty()) {
    m << "First findings of the physics judge:\n\n";
    for (const auto& f : s.findings) m << "- " << f << "\n";
    m << "\n";
  }
  std::snprintf(
      b, sizeof b,
      "Moves back to the start joints: %d (arrived at P_start on another IK branch), after a failed "
      "recovery move: %d.\n\n",
      s.rehomes, s.faults);
  m << b;
  return m.str();
}

json run_json(const RunResult& r) {
  json per_arm = json::array();
  for (std::size_t a = 0; a < r.packed.size(); ++a)
    per_arm.push_back({{"packed", r.packed[a]},
                       {"utilisation", r.utilisation[a]},
                       {"mean_wait_s", r.mean_wait[a]},
                       {"mean_touchdown_u_m", r.mean_u[a]},
                       {"mean_cycle_s", r.mean_cycle[a]},
                       {"work_area",
                        {{"arm_position", r.layout.areas[a].arm_position},
                         {"upstream", r.layout.areas[a].upstream},
                         {"allocation", r.layout.areas[a].allocation},
                         {"exit", r.layout.areas[a].exit}}}});
  const CycleTiming& t = r.timing;
  return {{"arms", r.arms},
          {"belt_speed", r.speed},
          {"policy", r.o.policy},
          {"duration_s", r.o.duration},
          {"gaps_mean_m", r.o.gaps},
          {"grasp", to_string(t.grasp_timing)},
          {"timing", r.o.timing},
          {"move_times", r.o.move_times},
          {"cycle_time_s", t.cycle_time()},
          {"stack_period_s", stack_period(0.155, r.speed)},
          {"bound", arms_bound(t.cycle_time(), stack_period(0.155, r.speed))},
          {"stacks_supplied", r.counts.supplied},
          {"stacks_packed", r.counts.packed},
          {"packed_fraction", r.counts.supplied ? double(r.counts.packed) / r.counts.supplied : 0.0},
          {"stacks_missed", r.counts.missed()},
          {"stacks_skipped", r.counts.skipped},
          {"stacks_passed_out", r.counts.passed_out},
          {"stacks_failed", r.counts.failed},
          {"spacing_m", r.layout.spacing},
          {"sweep_radius_m", r.layout.sweep_radius},
          {"reach_span_m", {r.layout.span.upstream, r.layout.span.downstream}},
          {"boxes_reachable", r.layout.boxes_reachable},
          {"last_resolved_s", r.end_time},
          {"per_arm", per_arm}};
}

void write_plots(const RunResult& r, const std::string& out) {
  using cellsim::Plot;
  using cellsim::Series;
  const char* colors[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728",
                          "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"};
  {  // packed vs supplied
    Plot p{"Stacks supplied and packed", "time (s)", "stacks", {}, false, 760, 460};
    Series sup{"supplied", "#7f7f7f", {}, {}, true}, pk{"packed", "#1f77b4", {}, {}, false};
    std::vector<double> det, pkt;
    for (const auto& s : r.stacks) {
      det.push_back(s.detection_time);
      if (s.fate == StackFate::Packed) pkt.push_back(s.resolved_time);
    }
    std::sort(det.begin(), det.end());
    std::sort(pkt.begin(), pkt.end());
    for (std::size_t i = 0; i < det.size(); ++i) sup.x.push_back(det[i]), sup.y.push_back(double(i + 1));
    for (std::size_t i = 0; i < pkt.size(); ++i) pk.x.push_back(pkt[i]), pk.y.push_back(double(i + 1));
    p.series = {sup, pk};
    cellsim::write_svg(p, out + "/packed_vs_supplied.svg");
  }
  {  // busy / idle timeline, arm k at y = k (busy: k + 0.8), first 600 s
    Plot p{"Arm busy (high) / idle (low), first 600 s", "time (s)", "arm", {}, false, 760, 460};
    for (int a = 0; a < r.arms; ++a) {
      Series s{"arm " + std::to_string(a), colors[a % 8], {0}, {double(a)}, false};
      for (const auto& c : r.cycles) {
        if (c.arm != a || c.plan_time > 600) continue;
        s.x.insert(s.x.end(), {c.plan_time, c.plan_time, c.free_time, c.free_time});
        s.y.insert(s.y.end(), {double(a), a + 0.8, a + 0.8, double(a)});
      }
      s.x.push_back(600), s.y.push_back(a);
      p.series.push_back(s);
    }
    cellsim::write_svg(p, out + "/arm_timeline.svg");
  }
  {  // where along the belt: touchdown positions per arm, losses, 50 mm bins
    Plot p{"Where stacks were picked (touchdown) or lost",
           "belt position (m)",
           "stacks per 50 mm",
           {},
           false,
           760,
           460};
    double lo = r.layout.areas.front().plan_start(r.speed) - 0.2, hi = r.layout.areas.back().exit + 0.2;
    const int bins = static_cast<int>((hi - lo) / 0.05) + 1;
    auto hist = [&](auto pred, auto pos) {
      std::vector<double> h(static_cast<std::size_t>(bins), 0.0);
      for (const auto& s : r.stacks)
        if (pred(s)) {
          const int b = static_cast<int>((pos(s) - lo) / 0.05);
          if (b >= 0 && b < bins) h[static_cast<std::size_t>(b)] += 1;
        }
      return h;
    };
    for (int a = 0; a < r.arms; ++a) {
      const auto h = hist([a](const BeltStack& s) { return s.fate == StackFate::Packed && s.arm == a; },
                          [](const BeltStack& s) { return s.touchdown_position; });
      Series s{"arm " + std::to_string(a), colors[a % 8], {}, {}, false};
      for (int b = 0; b < bins; ++b)
        s.x.push_back(lo + 0.05 * (b + 0.5)), s.y.push_back(h[static_cast<std::size_t>(b)]);
      p.series.push_back(s);
    }
    const auto h = hist(
        [](const BeltStack& s) { return s.fate == StackFate::Skipped || s.fate == StackFate::PassedOut; },
        [](const BeltStack& s) { return s.position(s.resolved_time); });
    Series lost{"lost", "#000000", {}, {}, true};
    for (int b = 0; b < bins; ++b)
      lost.x.push_back(lo + 0.05 * (b + 0.5)), lost.y.push_back(h[static_cast<std::size_t>(b)]);
    p.series.push_back(lost);
    cellsim::write_svg(p, out + "/pick_positions.svg");
  }
}

std::string run_markdown(const RunResult& r) {
  std::ostringstream m;
  char b[512];
  const CycleTiming& t = r.timing;
  std::snprintf(
      b, sizeof b,
      "## %d arms at %.3f m/s, policy %s\n\n%.0f s of supply, %s line (mean gap %.3f m), grasp %s, cycle "
      "%.2f s (%s timing), stack period %.2f s, bound ceil(cycle / period) = %d arms.\n\n",
      r.arms, r.speed, r.o.policy.c_str(), r.o.duration, r.o.gaps > 0 ? "gapped" : "continuous", r.o.gaps,
      to_string(t.grasp_timing), t.cycle_time(), r.o.timing.c_str(), stack_period(0.155, r.speed),
      arms_bound(t.cycle_time(), stack_period(0.155, r.speed)));
  m << b;
  std::snprintf(b, sizeof b,
                "| supplied | packed | packed (%%) | skipped | passed out |\n|---|---|---|---|---|\n| %d | "
                "%d | %.2f | %d "
                "| %d |\n\n",
                r.counts.supplied, r.counts.packed,
                r.counts.supplied ? 100.0 * r.counts.packed / r.counts.supplied : 0.0, r.counts.skipped,
                r.counts.passed_out);
  m << b;
  m << "| arm | base at (m) | work area: upstream / allocation / exit (m) | packed | utilisation (%) | mean "
       "wait (s) "
       "| mean touchdown from the base (m) | mean cycle (s) |\n|---|---|---|---|---|---|---|---|\n";
  for (std::size_t a = 0; a < r.packed.size(); ++a) {
    const WorkArea& w = r.layout.areas[a];
    std::snprintf(b, sizeof b, "| %zu | %.2f | %.3f / %.3f / %.3f | %d | %.1f | %.2f | %+.3f | %.2f |\n", a,
                  w.arm_position, w.upstream, w.allocation, w.exit, r.packed[a], 100 * r.utilisation[a],
                  r.mean_wait[a], r.mean_u[a], r.mean_cycle[a]);
    m << b;
  }
  std::snprintf(
      b, sizeof b,
      "\nLayout: arms %.1f m apart (spacing rule: 2 × sweep radius %.3f m = %.3f m); reach span of the "
      "touchdown (%s) [%.3f, %.3f] m around each base; each arm's box: %d pre-place/place poses %s by "
      "UR10 IK.\n\n",
      r.layout.spacing, r.layout.sweep_radius, 2 * r.layout.sweep_radius,
      r.o.reach == "shell" ? "reach shell" : "UR10 IK", r.layout.span.upstream, r.layout.span.downstream,
      r.layout.box_poses_checked, r.layout.boxes_reachable ? "all reachable" : "NOT all reachable");
  m << b;
  if (!r.move_extra.empty()) {
    m << "Move times against the touchdown position (UR10 IK, movej at the joint limits and 5 rad/s², "
         "relative to "
         "the cell's touchdowns at u = -0.39 m):\n\n| u (m) | approach extra (s) | transfer extra (s) "
         "|\n|---|---|---|\n";
    for (const auto& e : r.move_extra) {
      std::snprintf(b, sizeof b, "| %.2f | %+.3f | %+.3f |\n", e.u, e.approach_extra, e.transfer_extra);
      m << b;
    }
    m << "\n";
  }
  return m.str();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "stackpick-line-sim: several UR10 arms along one belt packing a continuous envelope line "
      "(docs/line.md).\n"
      "Each arm is the timed model of the cell simulation's cycle; a dispatcher assigns the stacks; every "
      "stack\n"
      "ends packed, skipped or passed out. Writes report.md, report.json and SVG plots into --out."};
  Options o;
  std::string out = "line-sim-output";
  bool size = false;
  app.add_option("--arms", o.arms, "arms on the line")->check(CLI::Range(1, 12))->capture_default_str();
  app.add_option("--speed", o.speed, "belt speed (m/s)")
      ->check(CLI::Range(0.003, 0.2))
      ->capture_default_str();
  app.add_option("--policy", o.policy, "dispatch policy")
      ->check(CLI::IsMember({"round_robin", "first_reachable", "lookahead"}))
      ->capture_default_str();
  double duration = 0;
  app.add_option("--duration", duration,
                 "simulated seconds of supply (the line then runs on until every stack is resolved); "
                 "default 600 with full fidelity, 3600 timed")
      ->check(CLI::Range(1.0, 1e6));
  app.add_option("--seed", o.seed, "seed of the gaps and the grasp times")->capture_default_str();
  app.add_option("--gaps", o.gaps,
                 "mean gap between stacks (m), uniform in [0, 2 mean]; 0: a continuous line")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--grasp", o.grasp,
                 "grasp phase: fixed 2 s, or event (gripper closes in 1-2 s, drawn per pick)")
      ->check(CLI::IsMember({"fixed", "event"}))
      ->capture_default_str();
  app.add_option("--timing", o.timing,
                 "phase durations: the cell simulation's joint-limit (21.07 s) or thesis (44.62 s) table")
      ->check(CLI::IsMember({"joint_limit", "thesis"}))
      ->capture_default_str();
  app.add_option("--box-swap", o.box_swap,
                 "s a full box is unavailable after the jaw leaves it (0: swapped without stopping)")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  app.add_option("--spacing", o.spacing, "m between arm bases (default: the spacing rule, 2 x sweep radius)")
      ->check(CLI::Range(0.0, 100.0));
  app.add_option("--reach", o.reach, "work-area reach from the UR10 IK or the intercept's reach shell")
      ->check(CLI::IsMember({"ik", "shell"}))
      ->capture_default_str();
  app.add_option("--move-times", o.move_times,
                 "none: moves take the cell's times wherever the touchdown is; ik: the movejs to the hover "
                 "pose and to "
                 "the box timed from UR10 IK against the touchdown position")
      ->check(CLI::IsMember({"none", "ik"}))
      ->capture_default_str();
  app.add_option("--fidelity", o.fidelity,
                 "full: every arm runs the cell simulation's PickCycle + MotionExecutor at 500 Hz, judged "
                 "as the cell is; timed: the timed model; both: a calibration, then both on the same "
                 "window, and their agreement")
      ->check(CLI::IsMember({"full", "timed", "both"}))
      ->capture_default_str();
  app.add_option("--physics-verdict", o.physics_verdict,
                 "full fidelity: the physics judge's findings fail a pick (on), are only counted (off), or "
                 "as the cell Config says (config)")
      ->check(CLI::IsMember({"on", "off", "config"}))
      ->capture_default_str();
  app.add_option("--probe", o.probe,
                 "full fidelity: the probe lasts its fixed time, or ends on contact when the measured "
                 "deformation reaches d_def")
      ->check(CLI::IsMember({"fixed", "contact"}))
      ->capture_default_str();
  app.add_option("--cell-config", o.cell_config,
                 "full fidelity: a stackpick-cell-sim --config file for the cell")
      ->check(CLI::ExistingFile);
  app.add_flag(
      "--calibrated", o.calibrated,
      "timed fidelity: phase durations from a full-fidelity calibration sweep (one arm over its work "
      "area) instead of the cell simulation's table (with --size: a sweep at each speed)");
  app.add_option("--out", out, "output folder (created)")->capture_default_str();
  app.add_flag("--size", size,
               "sizing table: fewest arms packing 100 % for one hour at each thesis speed, and the "
               "highest speed each arm count sustains");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (size) o.fidelity = "timed";
  o.duration = duration > 0 ? duration : (o.fidelity == "timed" ? 3600.0 : 600.0);
  if (o.fidelity != "timed" && o.timing == "thesis") {
    std::cerr << "stackpick-line-sim: --timing thesis is timed fidelity only (the full-fidelity arm runs the "
                 "cell's joint-limit table)\n";
    return 2;
  }
  const auto t_start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  };
  try {
    std::filesystem::create_directories(out);
    const CycleTiming timing = make_timing(o);
    validate(timing);
    if (o.spacing > 0) {
      const double rule = 2 * arm_sweep_radius(ur10<double>().dh(), 0.08, cell_gripper_reach(o));
      if (o.spacing < rule)
        std::fprintf(stderr,
                     "stackpick-line-sim: warning: --spacing %.2f m is below the spacing rule %.3f m: the "
                     "arms' swept volumes may meet\n",
                     o.spacing, rule);
    }
    json report;
    std::ostringstream md;
    md << "# stackpick-line-sim report\n\n";
    if (!size) {
      auto progress = [&](int n, int expected) {
        const double el = elapsed();
        std::fprintf(stderr, "[line %d arms, %.3f m/s, %s] %d/%d stacks, %.1f s elapsed, ETA %.1f s\n",
                     o.arms, o.speed, o.policy.c_str(), n, expected, el, el / n * std::max(0, expected - n));
      };
      std::optional<Calibration> cal;
      if (o.fidelity != "timed" || o.calibrated) {
        std::fprintf(stderr, "[calibration] one full-fidelity arm over its work area ...\n");
        cal = calibrate(o, o.speed);
        md << calibration_markdown(*cal);
        report["calibration"] = calibration_json(*cal);
      }
      // The timed model of --fidelity both / --calibrated: fitted to a full-fidelity line
      // on another window (seed + 1000: other perception errors, gripper times and arm
      // paths), the same arms, speed and policy, so that it sees the line's mix of touchdown
      // positions and the moves back to the start joints it causes.
      std::optional<CycleTiming> line_timing;
      if (cal && (o.fidelity == "both" || o.calibrated)) {
        std::fprintf(stderr, "[calibration] a full-fidelity line on another window ...\n");
        Options oc = o;
        oc.seed = o.seed + 1000;
        // the same verdict as the line it models: its failed picks are part of the model
        FullStats st;
        run_line(
            oc, o.speed, o.arms, [](int, int) {}, true, &cal->timing, &st);
        const int failed = st.failed;
        // the line's cycles, and the sweep's for the touchdown positions the line did not visit
        std::vector<ObservedCycle> obs = cal->timing.observed;
        obs.insert(obs.end(), st.observed.begin(), st.observed.end());
        line_timing = with_observed(cal->timing, obs);
        char b[256];
        std::snprintf(
            b, sizeof b,
            "Timed model fitted to the %d cycles of a full-fidelity line on another window (seed %llu; %d "
            "picks failed), drawn from the %d nearest in touchdown position.\n\n",
            st.picks, static_cast<unsigned long long>(oc.seed), failed, line_timing->observed_neighbours);
        md << b;
        report["calibration"]["line_fit"] = {{"seed", oc.seed},
                                             {"cycles", st.picks},
                                             {"failed", failed},
                                             {"neighbours", line_timing->observed_neighbours},
                                             {"observed", observed_json(line_timing->observed)}};
      }
      json runs = json::array();
      std::optional<RunResult> full_r, timed_r;
      double timed_mean = 0;
      if (o.fidelity != "timed") {
        FullStats st;
        // planned with the timed model's expected cycles, so both lines dispatch alike
        full_r =
            run_line(o, o.speed, o.arms, progress, true, line_timing ? &*line_timing : &cal->timing, &st);
        json j = run_json(*full_r);
        j["fidelity"] = "full";
        j["full"] = full_json(st);
        runs.push_back(j);
        md << "# Full fidelity\n\n" << run_markdown(*full_r) << full_markdown(st);
        write_plots(*full_r, out);
      }
      if (o.fidelity != "full") {
        timed_r = run_line(o, o.speed, o.arms, progress, false, line_timing ? &*line_timing : nullptr);
        // --fidelity both: the timed model's expected count, the mean over independent
        // streams of its draws on the same supply (its own sampling noise averaged out)
        if (full_r) {
          double sum = timed_r->counts.packed;
          json reps = json::array({timed_r->counts.packed});
          for (int rep = 1; rep < kTimedReplications; ++rep) {
            Options orep = o;
            orep.draw_stream = static_cast<std::uint64_t>(rep);
            const int p = run_line(
                              orep, o.speed, o.arms, [](int, int) {}, false, &*line_timing)
                              .counts.packed;
            sum += p;
            reps.push_back(p);
          }
          timed_mean = sum / kTimedReplications;
          report["timed_replications"] = reps;
        }
        json j = run_json(*timed_r);
        j["fidelity"] = line_timing ? "timed_calibrated" : "timed";
        runs.push_back(j);
        md << "# Timed" << (line_timing ? " (calibrated from full fidelity)" : "") << "\n\n"
           << run_markdown(*timed_r);
        if (!full_r) write_plots(*timed_r, out);
      }
      report["runs"] = runs;
      if (full_r && timed_r) {
        const int a = full_r->counts.packed;
        const double b = timed_mean;
        const double diff = a > 0 ? std::abs(a - b) / double(a) : (b == 0 ? 0.0 : 1.0);
        report["agreement"] = {{"packed_full", a},
                               {"packed_timed", b},
                               {"supplied", full_r->counts.supplied},
                               {"packed_fraction_full", double(a) / std::max(1, full_r->counts.supplied)},
                               {"packed_fraction_timed", double(b) / std::max(1, timed_r->counts.supplied)},
                               {"relative_difference", diff}};
        char b2[256];
        std::snprintf(
            b2, sizeof b2,
            "# Agreement\n\nStacks packed: full fidelity %d, timed (calibrated) %.1f of %d supplied "
            "(the mean of %d streams of its draws): they differ by %.2f %%.\n\n",
            a, b, full_r->counts.supplied, kTimedReplications, 100 * diff);
        md << b2;
      }
      md << "Plots (" << (full_r ? "full fidelity" : "timed")
         << "): `packed_vs_supplied.svg`, `arm_timeline.svg`, `pick_positions.svg`.\n";
    } else {
      // Sizing: continuous line, one simulated hour per run.
      Options so = o;
      so.duration = 3600;
      so.gaps = 0;
      // --calibrated: each speed's timed arms from a full-fidelity calibration sweep at
      // that speed (the highest-speed search uses the one at --speed)
      std::optional<Calibration> cal;
      // The sizing model is the cycle of picks that pack: a failed pick loses its stack
      // whatever the arm count (report.md "Calibration" gives the failure rate).
      auto packed_only = [](Calibration c) {
        std::vector<ObservedCycle> obs;
        for (const ObservedCycle& x : c.timing.observed)
          if (x.packed) obs.push_back(x);
        c.timing = with_observed(c.timing, obs);
        return c;
      };
      if (o.calibrated) cal = packed_only(calibrate(so, o.speed));
      // The bound's cycle: the shortest expected cycle over the work area's touchdown
      // positions, the cycle of an arm that always picks where picking is cheapest (a
      // lower bound on any line's mean cycle per arm).
      auto best_cycle = [&](double v, const Calibration* c) {
        const Layout L = make_layout(so, make_timing(so), v, 1);
        const CycleTiming t = c ? c->timing : base_timing(so, L, v);
        return TimedArm(L.areas.front(), t).best_cycle_time();
      };
      // The least mean time per stack an arm of a continuous line can reach, whatever the
      // dispatcher: when it is free, the touchdowns it can have now are a lattice 0.155 m
      // apart (one per stack, every stack in its area free to take), and waiting w s for a
      // stack to come to a cheaper position costs w. Averaged over the lattice's offset:
      // E_phi min_{j, w >= 0} (cycle(phi + j 0.155 + v w) + w).
      auto reachable_cycle = [&](double v, const Calibration* c) {
        const Layout L = make_layout(so, make_timing(so), v, 1);
        const CycleTiming t = c ? c->timing : base_timing(so, L, v);
        const WorkArea& w = L.areas.front();
        const TimedArm arm(w, t);
        double sum = 0;
        int n = 0;
        for (double phi = 0; phi < 0.155 - 1e-9; phi += 0.005, ++n) {
          double best = std::numeric_limits<double>::infinity();
          for (double p = w.upstream + phi; p <= w.exit; p += 0.155)
            for (double q = p; q <= w.exit; q += 0.005)
              best = std::min(best, arm.expected_cycle_time(q) + (q - p) / v);
          sum += best;
        }
        return sum / n;
      };
      const double cycle = reachable_cycle(o.speed, cal ? &*cal : nullptr);
      json sizing = json::array();
      md << "## Sizing (continuous line, one simulated hour, policy " << so.policy << ", grasp "
         << to_string(timing.grasp_timing) << ", least mean time per stack at --speed " << cycle << " s"
         << (cal ? ", calibrated from full fidelity at each speed" : "") << ")\n\n"
         << "| belt (m/s) | stack period (s) | best cycle over positions (s) | least mean time per stack an "
            "arm can reach (s) | bound ceil(that / period) | "
            "arms needed | calibration picks failed (not in the model) | packed with one arm fewer (%) |\n"
         << "|---|---|---|---|---|---|---|---|\n";
      const int runs_expected = 5 * 4 + 5 * 14;
      int runs = 0;
      auto tick = [&](const char* what) {
        ++runs;
        const double el = elapsed();
        std::fprintf(stderr, "[sizing] %s: %d/%d runs, %.1f s elapsed, ETA %.1f s\n", what, runs,
                     runs_expected, el, el / runs * std::max(0, runs_expected - runs));
      };
      auto none = [](int, int) {};
      for (double v : kSpeeds) {
        std::optional<Calibration> cal_v;
        if (o.calibrated) cal_v = packed_only(calibrate(so, v));
        const double cycle_v = best_cycle(v, cal_v ? &*cal_v : nullptr);
        const double reach_v = reachable_cycle(v, cal_v ? &*cal_v : nullptr);
        // the bound on the least mean time per stack an arm can reach (reachable_cycle)
        const int bound = arms_bound(reach_v, stack_period(0.155, v));
        int needed = -1;
        const int failed_at = cal_v ? cal_v->failed : 0;
        const int supplied_at = cal_v ? static_cast<int>(cal_v->picks.size()) : 0;
        double fewer = 100.0;
        for (int n = 1; n <= bound + 4; ++n) {
          const RunResult r = run_line(so, v, n, none, false, cal_v ? &cal_v->timing : nullptr);
          tick("arms needed");
          if (r.counts.missed() == 0 && r.counts.packed == r.counts.supplied) {
            needed = n;
            break;
          }
          fewer = 100.0 * r.counts.packed / r.counts.supplied;
        }
        char b[256];
        std::snprintf(b, sizeof b, "| %.3f | %.2f | %.2f | %.2f | %d | %d | %d of %d | %.1f |\n", v,
                      stack_period(0.155, v), cycle_v, reach_v, bound, needed, failed_at, supplied_at, fewer);
        md << b;
        std::printf("speed %.3f m/s: period %.2f s, bound %d, arms needed %d\n", v, stack_period(0.155, v),
                    bound, needed);
        sizing.push_back({{"speed", v},
                          {"cycle_time", cycle_v},
                          {"arms_needed", needed},
                          {"bound", bound},
                          {"reachable_cycle_time", reach_v},
                          {"calibration_failed_picks", failed_at}});
      }
      md << "\n| arms | highest speed packing 100 % for an hour (m/s) | bound arms · 0.155 / cycle (m/s) "
            "|\n|---|---|---|\n";
      json sustain = json::array();
      for (int n = 1; n <= 5; ++n) {
        double lo = 0.003, hi = 0.05;
        for (int it = 0; it < 14; ++it) {
          const double mid = 0.5 * (lo + hi);
          const RunResult r = run_line(so, mid, n, none, false, cal ? &cal->timing : nullptr);
          tick("highest speed");
          (r.counts.missed() == 0 ? lo : hi) = mid;
        }
        char b[256];
        std::snprintf(b, sizeof b, "| %d | %.4f | %.4f |\n", n, lo, max_speed_bound(n, cycle));
        md << b;
        std::printf("%d arms: highest speed %.4f m/s (bound %.4f m/s)\n", n, lo, max_speed_bound(n, cycle));
        sustain.push_back({{"arms", n}, {"max_speed", lo}, {"bound", max_speed_bound(n, cycle)}});
      }
      report["sizing"] = sizing;
      report["max_speed"] = sustain;
      report["policy"] = so.policy;
    }
    char b[128];
    std::snprintf(b, sizeof b, "\nWall time %.1f s.\n", elapsed());
    md << b;
    std::ofstream(out + "/report.json") << report.dump(2) << "\n";
    std::ofstream(out + "/report.md") << md.str();
    std::cout << md.str();
    std::fprintf(stderr, "stackpick-line-sim: wrote %s/report.md, report.json in %.1f s\n", out.c_str(),
                 elapsed());
  } catch (const std::exception& e) {
    std::cerr << "stackpick-line-sim: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
