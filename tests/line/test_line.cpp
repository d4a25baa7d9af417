// Packing line: belt queue and accounting, work areas, the timed arm model, the dispatch
// policies on hand-computable cases, the arms bound, and seeded property tests of the
// accounting invariant (every stack resolved exactly once).
#include <cmath>
#include <memory>
#include <set>
#include <vector>

#include <stackpick/kinematics/ur.hpp>
#include <stackpick/kinematics/ur_ik.hpp>
#include <stackpick/packing/inclined_box.hpp>
#include <stackpick/line.hpp>

#include "catch.hpp"

using namespace stackpick;

namespace {

ConveyorEstimated belt(double v) {
  ConveyorEstimated c;
  c.velocity = Vector3<double>(0, v, 0);
  return c;
}

// A timing whose cycle is `cycle` s: every phase 0 but the zig-zag, no lead time.
CycleTiming bare_timing(double cycle) {
  CycleTiming t;
  t.lead_time = 0;
  t.probe = t.slice = t.move_down = t.slide = t.grasp = 0;
  t.grasp_min = t.grasp_max = 0;
  t.lift = t.to_box = t.into_box = t.release = t.out_of_box = t.to_start = 0;
  t.zigzag = cycle;
  return t;
}

WorkArea area(double arm, double up, double exit, double v, double lead = 0) {
  return make_work_area(arm, ReachSpan{up, exit}, v, lead);
}

PackingLine make_line(const std::vector<WorkArea>& areas, const CycleTiming& t,
                      std::unique_ptr<DispatchPolicy> p) {
  std::vector<std::unique_ptr<LineArm>> arms;
  for (std::size_t k = 0; k < areas.size(); ++k)
    arms.push_back(std::make_unique<TimedArm>(areas[k], t, 1 + k, static_cast<int>(k)));
  return PackingLine(std::move(arms), std::move(p));
}

// Every stack resolved exactly once; packed stacks have exactly one cycle, touched down
// inside their arm's work area; an arm's cycles do not overlap.
void check_invariants(const PackingLine& line) {
  const StackCounts c = line.counts();
  REQUIRE(c.pending == 0);
  REQUIRE(c.packed + c.skipped + c.passed_out == c.supplied);
  std::vector<int> cycles_per_stack(static_cast<std::size_t>(c.supplied), 0);
  std::vector<double> last_free(static_cast<std::size_t>(line.arm_count()), -1e300);
  for (const ArmCycle& cy : line.cycles()) {
    ++cycles_per_stack[static_cast<std::size_t>(cy.stack)];
    const WorkArea& w = line.arm(cy.arm).work_area();
    REQUIRE(cy.touchdown_position >= w.upstream - 1e-6);
    REQUIRE(cy.touchdown_position <= w.exit + 1e-6);
    REQUIRE(cy.plan_time >= last_free[static_cast<std::size_t>(cy.arm)] - 1e-9);
    last_free[static_cast<std::size_t>(cy.arm)] = cy.free_time;
  }
  int packed = 0;
  for (const BeltStack& s : line.queue().stacks()) {
    REQUIRE(s.resolved());
    if (s.fate == StackFate::Packed) {
      ++packed;
      REQUIRE(cycles_per_stack[static_cast<std::size_t>(s.id)] == 1);
    } else {
      REQUIRE(cycles_per_stack[static_cast<std::size_t>(s.id)] == 0);
    }
  }
  REQUIRE(packed == c.packed);
}

}  // namespace

TEST_CASE("belt queue: position from detection time and belt travel, no accumulated count", "[line]") {
  BeltQueue q;
  const int id = q.add(-0.5, 1e6, belt(0.019));  // a million seconds into a shift: no wrap, no drift
  CHECK(q[id].position(1e6) == -0.5);
  CHECK_THAT(q[id].position(1e6 + 100), WithinAbs(-0.5 + 1.9, 1e-9));
  CHECK_THAT(q[id].time_at(0.0), WithinAbs(1e6 + 0.5 / 0.019, 1e-6));
  // The speed is the estimate's component along the belt.
  ConveyorEstimated c;
  c.velocity = Vector3<double>(0.003, 0.024, 0.0);
  CHECK(q[q.add(0, 0, c)].speed == 0.024);
  CHECK_THROWS_AS(q.add(0, 0, belt(0.0)), InvalidArgument);
  CHECK_THROWS_AS(q.add(0, 0, belt(-0.02)), InvalidArgument);
  CHECK_THROWS_AS(q.add(std::nan(""), 0, belt(0.02)), InvalidArgument);
}

TEST_CASE("belt queue: every stack is resolved once, never twice", "[line]") {
  BeltQueue q;
  for (int k = 0; k < 4; ++k) q.add(-0.155 * k, 0, belt(0.02));
  q.assign(0, 0, 1.0);
  CHECK_THROWS_AS(q.assign(0, 1, 1.0), InvalidArgument);  // taken twice
  q.pack(0, 10.0);
  CHECK_THROWS_AS(q.pack(0, 11.0), InvalidArgument);  // packed twice
  CHECK_THROWS_AS(q.skip(0, SkipReason::AssignedArmBusy, 11.0), InvalidArgument);
  CHECK_THROWS_AS(q.pack(1, 1.0), InvalidArgument);  // packed without an arm
  q.skip(1, SkipReason::AssignedArmBusy, 2.0);
  CHECK_THROWS_AS(q.pass_out(1, 3.0), InvalidArgument);
  q.pass_out(2, 3.0);
  const StackCounts c = q.counts();
  CHECK(c.supplied == 4);
  CHECK(c.packed == 1);
  CHECK(c.skipped == 1);
  CHECK(c.passed_out == 1);
  CHECK(c.pending == 1);
  CHECK(c.missed() == 2);
  CHECK(std::string(to_string(q[1].skip_reason)) == "assigned_arm_busy");
}

TEST_CASE("work area: reach span of a point in the shell is the closed-form chord", "[line]") {
  ReachModeld shell;  // 1.3 m around (0, 0, 0.1273)
  const std::vector<PickPoint> one{{Vector3<double>(0.8, 0.0, 0.1273), false}};
  const auto s = reach_span(one, 0.0, ShellReachable{shell});
  REQUIRE(s.has_value());
  const double half = std::sqrt(1.3 * 1.3 - 0.8 * 0.8);
  CHECK_THAT(s->upstream, WithinAbs(-half, 2e-4));
  CHECK_THAT(s->downstream, WithinAbs(half, 2e-4));
  // A point reached after following the belt by 0.2 m moves the downstream end in by 0.2 m.
  const std::vector<PickPoint> two{{Vector3<double>(0.8, 0.0, 0.1273), false},
                                   {Vector3<double>(0.8, 0.0, 0.1273), true}};
  const auto f = reach_span(two, 0.2, ShellReachable{shell});
  REQUIRE(f.has_value());
  CHECK_THAT(f->upstream, WithinAbs(-half, 2e-4));
  CHECK_THAT(f->downstream, WithinAbs(half - 0.2, 2e-4));
  // Out of reach everywhere: empty.
  const std::vector<PickPoint> far{{Vector3<double>(2.0, 0.0, 0.1), false}};
  CHECK_FALSE(reach_span(far, 0.0, ShellReachable{shell}).has_value());
  // The reference cell's four pick points in the shell: the lift top (highest, at the line
  // centre) and the touchdown limit the span.
  const auto ref = reach_span(pick_points(PickGeometry{}), 0.024 * 7.74, ShellReachable{shell});
  REQUIRE(ref.has_value());
  CHECK(ref->length() > 1.5);
  CHECK(ref->length() < 2.1);
}

TEST_CASE("work area: the UR10 IK span lies inside the reach shell's, its limits reachable, the box too",
          "[line]") {
  UrInverseKinematicsd ik(ur10<double>());
  Posed tool = Posed::Identity();
  tool.translation() = Vector3<double>(0, 0, 0.25);  // the cell simulation's jaw tip
  ik.set_tool(tool);
  const Matrix3<double> R_A = *frame_a_rotation(Vector3<double>(0, 1, 0));
  auto reachable = [&](const Vector3<double>& p) {
    Posed T = Posed::Identity();
    T.linear() = R_A;
    T.translation() = p;
    return !ik.solve(T).empty();
  };
  const auto pts = pick_points(PickGeometry{});
  for (double v : {0.014, 0.024}) {
    const double follow = v * joint_limit_cycle_timing().follow_time_max();
    const auto by_ik = reach_span(pts, follow, reachable);
    const auto by_shell = reach_span(pts, follow, ShellReachable{});
    REQUIRE(by_ik.has_value());
    REQUIRE(by_shell.has_value());
    CHECK(by_ik->upstream >= by_shell->upstream - 1e-3);
    CHECK(by_ik->downstream <= by_shell->downstream + 1e-3);
    CHECK(by_ik->length() > 1.5);  // ≈ 11 stack periods of buffer at 0.024 m/s
    // Every pick point has an IK solution at both limits; 5 mm beyond, one does not.
    for (double u : {by_ik->upstream, by_ik->downstream})
      for (const auto& p : pts) {
        Vector3<double> q = p.tcp;
        q.y() += u + (p.after_follow ? follow : 0.0);
        CHECK(reachable(q));
      }
    for (double u : {by_ik->upstream - 0.005, by_ik->downstream + 0.005}) {
      bool all = true;
      for (const auto& p : pts) {
        Vector3<double> q = p.tcp;
        q.y() += u + (p.after_follow ? follow : 0.0);
        all = all && reachable(q);
      }
      CHECK_FALSE(all);
    }
  }
  // Each arm's box (the cell's, behind its base) is in its own reach for every filled length.
  BoxFilld fill;
  for (int k = 0; k < 5; ++k) {
    const PlacePosesd pp = place_poses(fill.box(), k * 0.155 * fill.box().packing_ratio);
    CHECK_FALSE(ik.solve(pp.pre_place).empty());
    CHECK_FALSE(ik.solve(pp.place).empty());
  }
  // And inside the arm's sweep sphere, far from the next arm (4.1 m along the belt).
  const double r = arm_sweep_radius(ur10<double>().dh(), 0.08, gripper_reach());
  CHECK_THAT(r, WithinAbs(2.040, 1e-3));
  CHECK((fill.box().origin - Vector3<double>(0, 0, 0.1273)).norm() + 0.6 < r);
}

TEST_CASE("work area: limits from the span, the speed and the lead time", "[line]") {
  const WorkArea w = make_work_area(4.0, ReachSpan{-1.0, 0.7}, 0.02, 0.9);
  CHECK(w.upstream == 3.0);
  CHECK(w.exit == 4.7);
  CHECK_THAT(w.allocation, WithinAbs(4.7 - 0.018, 1e-12));
  CHECK_THAT(w.plan_start(0.02), WithinAbs(3.0 - 0.018, 1e-12));
  CHECK_THROWS_AS(make_work_area(0, ReachSpan{0.5, 0.5}, 0.02, 0.9), InvalidArgument);
  CHECK_THROWS_AS(make_work_area(0, ReachSpan{-1, 1}, 0.0, 0.9), InvalidArgument);
  // Spacing rule: UR10 chain 1.556 m (|a2| + |a3| + d4 + d5 + d6).
  const auto dh = ur10<double>().dh();
  CHECK_THAT(arm_sweep_radius(dh, 0, 0), WithinAbs(0.612 + 0.5723 + 0.163941 + 0.1157 + 0.0922, 1e-9));
}

TEST_CASE("timed arm: the cell simulation's cycle tables add up", "[line]") {
  CHECK_THAT(joint_limit_cycle_timing().cycle_time(), WithinAbs(21.07, 1e-9));   // docs/cell-sim.md
  CHECK_THAT(thesis_cycle_timing().cycle_time(), WithinAbs(44.62 + 1.0, 1e-9));  // + 1 s of frames
  CycleTiming e = joint_limit_cycle_timing();
  e.grasp_timing = GraspTiming::OnEvent;
  CHECK_THAT(e.cycle_time(), WithinAbs(20.57, 1e-9));  // mean closing 1.5 s
  CHECK_THAT(e.cycle_time_max(), WithinAbs(21.07, 1e-9));
  CHECK_THAT(e.follow_time_max(), WithinAbs(7.74, 1e-9));
  CycleTiming bad;
  bad.grasp_min = 3;
  CHECK_THROWS_AS(validate(bad), InvalidArgument);
}

TEST_CASE("timed arm: phase times of one cycle, the grasp drawn on the event, the box swap", "[line]") {
  const double v = 0.02;
  const WorkArea w = area(0, -1.0, 0.7, v, 0.9);
  TimedArm arm(w, joint_limit_cycle_timing());
  BeltQueue q;
  const int id = q.add(-2.0, 0.0, belt(v));
  // Upstream of the area: the plan waits until the notch is t_d before the upstream limit.
  const auto ic = arm.earliest_intercept(q[id], 0.0);
  REQUIRE(ic.has_value());
  CHECK_THAT(ic->touchdown_position, WithinAbs(-1.0, 1e-9));
  CHECK_THAT(ic->plan_time, WithinAbs(1.0 / v - 0.9, 1e-9));
  const ArmCycle c = arm.start_cycle(q[id], *ic);
  CHECK_THAT(c.picked_time - c.touchdown_time, WithinAbs(7.74 + 0.44, 1e-9));
  CHECK_THAT(c.placed_time - c.plan_time, WithinAbs(0.9 + 7.74 + 0.44 + 1.14 + 0.81 + 0.5, 1e-9));
  CHECK_THAT(c.free_time - c.plan_time, WithinAbs(21.07, 1e-9));
  CHECK(arm.free_time() == c.free_time);
  // Past the exit limit by the time the arm is free: no intercept.
  const int late = q.add(0.69, 0.0, belt(v));
  CHECK_FALSE(arm.earliest_intercept(q[late], 0.0).has_value());

  // Grasp on the event: drawn in [1, 2] s, same draws for the same seed.
  CycleTiming e = joint_limit_cycle_timing();
  e.grasp_timing = GraspTiming::OnEvent;
  TimedArm a1(w, e, 42), a2(w, e, 42);
  double sum = 0;
  for (int k = 0; k < 200; ++k) {
    const int s = q.add(-1.0, a1.free_time() > 0 ? a1.free_time() : 0.0, belt(v));
    const auto p1 = a1.earliest_intercept(q[s], 0.0);
    const auto p2 = a2.earliest_intercept(q[s], 0.0);
    REQUIRE(p1.has_value());
    const double g1 = a1.start_cycle(q[s], *p1).grasp_time, g2 = a2.start_cycle(q[s], *p2).grasp_time;
    CHECK(g1 == g2);
    CHECK(g1 >= 1.0);
    CHECK(g1 <= 2.0);
    sum += g1;
  }
  CHECK_THAT(sum / 200, WithinAbs(1.5, 0.08));

  // Box swap: 5 stacks back to back; the sixth move into the box waits for the new box.
  // The jaw leaves the full box at the 5th placed time + zig-zag + out; the 6th arrives
  // above the box 1.29 + 0.9 + 7.74 + 0.44 + 1.14 = 11.51 s later.
  CycleTiming s = joint_limit_cycle_timing();
  s.box_swap_time = 20.0;
  TimedArm b(w, s);
  ArmCycle last;
  for (int k = 0; k < 6; ++k) {
    const int sid = q.add(-0.9, std::max(0.0, b.free_time()), belt(v));
    const auto p = b.earliest_intercept(q[sid], std::max(0.0, b.free_time()));
    REQUIRE(p.has_value());
    last = b.start_cycle(q[sid], *p);
    if (k < 5) CHECK(last.box_wait == 0);
  }
  CHECK_THAT(last.box_wait, WithinAbs(20.0 - 11.51, 1e-9));
}

TEST_CASE("timed arm: observed cycles drawn by touchdown position, failures, the best cycle", "[line]") {
  const double v = 0.02;
  const WorkArea w = area(0, -1.0, 0.7, v, 0.9);
  // Two clusters of observations: at u = -0.5 every cycle frees the arm 20 s after the
  // touchdown; at u = +0.5 half of them pack (free after 12 s), half fail (free after 3 s).
  CycleTiming t = joint_limit_cycle_timing();
  auto obs = [](double u, double free, bool packed) {
    ObservedCycle o;
    o.u = u;
    o.picked = packed ? 8.0 : free;
    o.place_start = packed ? 9.0 : free;
    o.placed = packed ? 10.0 : free;
    o.free = free;
    o.packed = packed;
    return o;
  };
  t.observed = {obs(-0.5, 20.0, true), obs(-0.5, 20.0, true), obs(0.5, 12.0, true), obs(0.5, 3.0, false)};
  t.observed_neighbours = 2;
  TimedArm arm(w, t, 7);
  // The expected cycle is the lead plus the mean of the packed neighbours: a failure frees
  // the arm early but must not make the position look cheap.
  CHECK_THAT(arm.expected_cycle_time(-0.5), WithinAbs(arm.lead_time(-0.5) + 20.0, 1e-9));
  CHECK_THAT(arm.expected_cycle_time(0.5), WithinAbs(arm.lead_time(0.5) + 12.0, 1e-9));
  CHECK_THAT(arm.best_cycle_time(), WithinAbs(0.9 + 12.0, 1e-9));  // no move extras: lead 0.9 s
  BeltQueue q;
  int failed = 0;
  for (int k = 0; k < 200; ++k) {
    const double t0 = std::max(0.0, arm.free_time());
    const int id = q.add(0.5 - v * 0.9, t0, belt(v));  // touchdown at u = +0.5 when planned at t0
    const auto ic = arm.earliest_intercept(q[id], t0);
    REQUIRE(ic.has_value());
    const ArmCycle c = arm.start_cycle(q[id], *ic);
    if (c.packed) {
      CHECK_THAT(c.free_time - c.touchdown_time, WithinAbs(12.0, 1e-9));
      CHECK_THAT(c.placed_time - c.touchdown_time, WithinAbs(10.0, 1e-9));
    } else {
      ++failed;
      CHECK_THAT(c.free_time - c.touchdown_time, WithinAbs(3.0, 1e-9));
    }
  }
  // Binomial(200, 1/2): 100 ± 7 (1σ); 5σ either side.
  CHECK(failed > 65);
  CHECK(failed < 135);
  // Observations out of time order are refused.
  CycleTiming bad = t;
  bad.observed[0].placed = 30.0;
  CHECK_THROWS_AS(validate(bad), InvalidArgument);
}

TEST_CASE("dispatch: first-reachable, upstream arm first, the last arm takes the rest", "[line]") {
  const double v = 0.1;
  // Two arms, areas [0, 1] and [2, 3] m, cycle 10 s, no lead: a stack crosses an area in 10 s.
  auto line = make_line({area(0, 0, 1, v), area(2, 0, 1, v)}, bare_timing(10),
                        std::make_unique<FirstReachableDispatch>());
  // Three stacks 0.2 m apart (2 s): arm 0 takes the first at t = 0 (free at 10 s, when the
  // second is 0.8 m in and the third 0.6 m: it takes the second, the more downstream).
  line.detect(0.0, 0.0, belt(v));
  line.detect(-0.2, 0.0, belt(v));
  line.detect(-0.4, 0.0, belt(v));
  line.finish();
  const auto& s = line.queue().stacks();
  CHECK(s[0].arm == 0);
  CHECK(s[1].arm == 0);
  CHECK_THAT(s[1].touchdown_position, WithinAbs(0.8, 1e-9));
  CHECK(s[2].arm == 1);  // passed arm 0's exit at 14 s, taken by arm 1 when it enters at 24 s
  CHECK_THAT(s[2].touchdown_time, WithinAbs(24.0, 1e-9));
  check_invariants(line);
  CHECK(line.counts().packed == 3);
}

TEST_CASE("dispatch: round-robin allocates at detection and skips what its arm misses", "[line]") {
  const double v = 0.1;
  // Stacks at 0.5, 0.3 and 0.2 m at t = 0, allocated to arms 0, 1, 0. Arm 0 takes stack 0
  // (free at 10 s); stack 2 leaves arm 0's area at 8 s: skipped. Arm 1 takes stack 1 when
  // it enters at 17 s (free at 27 s), when stack 2 is at 2.9 m, still in arm 1's area,
  // but round-robin does not reassign it.
  auto run = [&](std::unique_ptr<DispatchPolicy> p) {
    auto line = make_line({area(0, 0, 1, v), area(2, 0, 1, v)}, bare_timing(10), std::move(p));
    for (double s : {0.5, 0.3, 0.2}) line.detect(s, 0.0, belt(v));
    line.finish();
    check_invariants(line);
    return line;
  };
  const auto rr = run(std::make_unique<RoundRobinDispatch>());
  const auto& s = rr.queue().stacks();
  CHECK(s[0].arm == 0);
  CHECK(s[1].arm == 1);
  CHECK_THAT(s[1].touchdown_time, WithinAbs(17.0, 1e-9));
  CHECK(s[2].fate == StackFate::Skipped);
  CHECK(s[2].skip_reason == SkipReason::AssignedArmBusy);
  CHECK(rr.counts().packed == 2);
  // First-reachable: arm 1 takes stack 2 at 27 s, at 2.9 m.
  const auto fr = run(std::make_unique<FirstReachableDispatch>());
  CHECK(fr.counts().packed == 3);
  CHECK(fr.queue()[2].arm == 1);
  CHECK_THAT(fr.queue()[2].touchdown_position, WithinAbs(2.9, 1e-9));
}

TEST_CASE("dispatch: the rollout leaves an expensive stack when taking it costs two later ones", "[line]") {
  // One arm, area [0, 1] m at 0.1 m/s, cycle 10 s, but a touchdown near the exit costs up
  // to 8 s more (transfer_extra 0 at u ≤ 0.5 m, +8 s at 1.0 m). Stacks at t = 0: A at
  // 0.9 m, B at 0.3 m, C at −1.0 m (enters at 10 s), D at −1.8 m (enters at 18 s).
  // Earliest deadline first: A (cycle 16.4 s) → B has left at 7 s; C at 0.64 m at 16.4 s
  // (free at 28.64 s) → D is at 1.064 m then, out: B and D lost.
  // Taking B first: free at 10 s, C at 0 m (free at 20 s), D at 0.2 m: only A lost.
  CycleTiming t = bare_timing(10);
  t.move_extra = {{0.5, 0.0, 0.0}, {1.0, 0.0, 8.0}};
  const double v = 0.1;
  auto run = [&](std::unique_ptr<DispatchPolicy> p) {
    auto line = make_line({area(0, 0, 1, v)}, t, std::move(p));
    for (double s : {0.9, 0.3, -1.0, -1.8}) line.detect(s, 0.0, belt(v));
    line.finish();
    check_invariants(line);
    return line;
  };
  const auto edf = run(std::make_unique<FirstReachableDispatch>());
  CHECK(edf.counts().packed == 2);
  CHECK(edf.queue()[1].fate == StackFate::PassedOut);
  CHECK(edf.queue()[3].fate == StackFate::PassedOut);
  const auto la = run(std::make_unique<LookaheadDispatch>());
  CHECK(la.counts().packed == 3);
  CHECK(la.queue()[0].fate == StackFate::PassedOut);
  CHECK(la.queue()[1].arm == 0);
  CHECK_THROWS_AS(LookaheadDispatch(LookaheadParams{0.0, 4}), InvalidArgument);
}

TEST_CASE("dispatch: among equal predicted losses the rollout takes the cheaper pick", "[line]") {
  // One arm, area [0, 1] m at 0.1 m/s, cycle 10 s, +5 s for a touchdown at the exit.
  // Stacks at 0.9 m (A) and 0.3 m (B) at t = 0: whichever it takes, the other is lost.
  // Earliest deadline first takes A (15 s); the rollout takes B (10 s).
  CycleTiming t = bare_timing(10);
  t.move_extra = {{0.5, 0.0, 0.0}, {1.0, 0.0, 5.0}};
  const double v = 0.1;
  auto run = [&](std::unique_ptr<DispatchPolicy> p) {
    auto line = make_line({area(0, 0, 1, v)}, t, std::move(p));
    for (double s : {0.9, 0.3}) line.detect(s, 0.0, belt(v));
    line.finish();
    check_invariants(line);
    REQUIRE(line.cycles().size() == 1);
    return line.cycles().front();
  };
  const ArmCycle edf = run(std::make_unique<FirstReachableDispatch>());
  CHECK(edf.stack == 0);
  CHECK_THAT(edf.free_time, WithinAbs(10 + 4, 1e-9));  // +5 s · (0.9 − 0.5) / 0.5
  const ArmCycle la = run(std::make_unique<LookaheadDispatch>());
  CHECK(la.stack == 1);
  CHECK_THAT(la.free_time, WithinAbs(10, 1e-9));
}

TEST_CASE("bound: ceil(cycle / period), and a cycle of exactly k periods needs k arms", "[line]") {
  CHECK_THAT(stack_period(0.155, 0.014), WithinAbs(11.071, 1e-3));
  CHECK_THAT(stack_period(0.155, 0.024), WithinAbs(6.458, 1e-3));
  CHECK(arms_bound(21.07, stack_period(0.155, 0.024)) == 4);
  CHECK(arms_bound(21.07, stack_period(0.155, 0.014)) == 2);
  CHECK(arms_bound(3 * 7.0, 7.0) == 3);
  CHECK(arms_bound(3 * 7.0 + 1e-6, 7.0) == 4);
  CHECK_THAT(max_speed_bound(3, 21.07), WithinAbs(3 * 0.155 / 21.07, 1e-12));
  // Simulated: continuous line, stack every 7 s, cycle exactly 21 s: 3 arms pack every
  // stack for an hour, 2 arms cannot (they pack at most 2/3 plus what the areas buffer).
  const double v = 0.155 / 7.0;
  for (int n : {2, 3}) {
    std::vector<WorkArea> areas;
    for (int k = 0; k < n; ++k) areas.push_back(area(4.0 * k, -1.0, 0.7, v));
    for (int policy = 0; policy < 3; ++policy) {
      std::unique_ptr<DispatchPolicy> p;
      if (policy == 0) p = std::make_unique<RoundRobinDispatch>();
      if (policy == 1) p = std::make_unique<FirstReachableDispatch>();
      if (policy == 2) p = std::make_unique<LookaheadDispatch>();
      auto line = make_line(areas, bare_timing(21.0), std::move(p));
      for (int k = 0; k * 7.0 <= 3600; ++k) line.detect(-1.5, k * 7.0, belt(v));
      line.finish();
      check_invariants(line);
      const StackCounts c = line.counts();
      if (n == 3) {
        CHECK(c.missed() == 0);
      } else {
        CHECK(c.missed() > 0);
        CHECK(c.packed <= static_cast<int>((3600 + 2 * 21.0 + 1.7 / v) / 21.0) * 2);
      }
    }
  }
}

TEST_CASE("property: random gaps, arms and policies, every stack resolved exactly once", "[line]") {
  detail::SplitMix64 rng{2026};
  for (int trial = 0; trial < 60; ++trial) {
    const int n = 1 + static_cast<int>(rng.next() % 5);
    const double v = 0.01 + 0.02 * rng.uniform();
    CycleTiming t = joint_limit_cycle_timing();
    if (rng.next() % 2) t.grasp_timing = GraspTiming::OnEvent;
    if (rng.next() % 2) t.box_swap_time = 30 * rng.uniform();
    std::vector<WorkArea> areas;
    for (int k = 0; k < n; ++k) areas.push_back(area(4.1 * k, -1.0, 0.7, v, t.lead_time));
    std::unique_ptr<DispatchPolicy> p;
    const int which = static_cast<int>(rng.next() % 3);
    if (which == 0) p = std::make_unique<RoundRobinDispatch>();
    if (which == 1) p = std::make_unique<FirstReachableDispatch>();
    if (which == 2) p = std::make_unique<LookaheadDispatch>();
    auto line = make_line(areas, t, std::move(p));
    double s = 0;
    const double mean_gap = rng.uniform() < 0.3 ? 0.0 : 0.3 * rng.uniform();
    while (s / v < 900) {
      line.detect(-1.5, s / v, belt(v));
      s += 0.155 + 2 * mean_gap * rng.uniform();
    }
    line.advance(900);
    line.finish();
    INFO("trial " << trial << ": " << n << " arms, " << v << " m/s, policy " << line.policy().name());
    check_invariants(line);
    // No arm packs more than its cycles allow.
    const double span = line.now() + 30;
    CHECK(line.counts().packed <= n * static_cast<int>(span / t.cycle_time_max() * 1.0 + 1) +
                                      n * static_cast<int>(span / (t.cycle_time() - 0.5)));
  }
}

namespace {
// A timed arm whose every other pick fails (an arm that reports its cycles' outcome, as
// the full-fidelity arm of stackpick-line-sim does).
class FlakyArm : public TimedArm {
 public:
  using TimedArm::TimedArm;
  ArmCycle start_cycle(const BeltStack& s, const LineIntercept& plan) override {
    ArmCycle c = TimedArm::start_cycle(s, plan);
    c.packed = (n_++ % 2) == 0;
    return c;
  }

 private:
  int n_ = 0;
};
}  // namespace

TEST_CASE("a failed pick is booked once, as skipped (pick_failed), at its placed time", "[line]") {
  const double v = 0.1;
  std::vector<std::unique_ptr<LineArm>> arms;
  arms.push_back(std::make_unique<FlakyArm>(area(0, 0, 1, v), bare_timing(3)));
  PackingLine line(std::move(arms), std::make_unique<FirstReachableDispatch>());
  for (int k = 0; k < 4; ++k) line.detect(-0.4 * k, 0.0, belt(v));
  line.finish();
  const StackCounts c = line.counts();
  CHECK(c.supplied == 4);
  CHECK(c.packed == 2);
  CHECK(c.failed == 2);
  CHECK(c.skipped == 2);
  CHECK(c.packed + c.missed() == c.supplied);
  for (const auto& s : line.queue().stacks()) {
    if (s.fate != StackFate::Skipped) continue;
    CHECK(s.skip_reason == SkipReason::PickFailed);
    CHECK(std::string(to_string(s.skip_reason)) == "pick_failed");
    CHECK(s.arm == 0);
  }
  BeltQueue q;
  q.add(0.0, 0.0, belt(v));
  CHECK_THROWS_AS(q.fail(0, 1.0), InvalidArgument);  // only an assigned stack can fail its pick
}
