// stackpick-cell-sim: the whole envelope-packing cell in simulation (thesis chapters 4–6),
// reported like the thesis's Table 6.2.
//
//   stackpick-cell-sim [--out DIR] [--speed V] [--seed N] [--config FILE.yaml]
//                      [--stacks N] [--no-fast]
//
// For each belt speed (default: the thesis's five, 0.014–0.024 m/s) the simulated cell
// fills one inclined box with 5 stacks of 200 envelopes: the RGB-D simulator renders the
// camera at 30 fps before each pick, the hardware notch detector and the conveyor
// estimator find the notch and the belt velocity, the pick::PickCycle state machine plans
// the intercept and the servo phases, linear moves are timed trapezoidally and sampled
// through the UR10's closed-form IK, the servo phases run through the DLS servo at
// 500 Hz, and each pick is judged from the geometry of the jaw against the true notch.
// A second run per speed times the free-space moves at the UR10's joint limits.
//
// Output in DIR: report.md, report.json, overlay_<speed>.png (detections vs truth),
// tcp_top.svg, tcp_side.svg, joint_velocities.svg, velocity_estimate.svg.
// Progress (one line per cycle, with an ETA) goes to stderr. Exit code 0 when every run
// filled its box, 1 when a run stopped early (each such run's reason on stderr), 2 for
// bad arguments or configuration, or an output that cannot be written (naming the file).
// DIR is written as a whole (examples/support/atomic_output.hpp): the files go to a
// staging folder beside it that replaces DIR once all are written, so DIR holds only
// this run's files and a failed run leaves it as it was.
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

#include "../support/atomic_output.hpp"
#include "../support/cli_checks.hpp"
#include "cell_config.hpp"
#include "cell_run.hpp"
#include "svg_plot.hpp"

using namespace cellsim;
using nlohmann::json;

namespace {

constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;

const RunResult* show_run(const std::vector<RunResult>& results) {
  const RunResult* show = &results.front();
  for (const auto& r : results)
    if (r.timing == Timing::Thesis && std::abs(r.speed - 0.019) < 1e-6) show = &r;
  return show;
}

/// Thesis Table 6.2 (section 6.3.1), one row per belt speed.
struct ThesisRow {
  double speed, success, pick, place, cycle, box_error_cm;
};
const ThesisRow kThesis[] = {{0.014, 100, 17.83, 26.86, 44.69, 2.6},
                             {0.017, 80, 17.87, 26.88, 44.75, 2.2},
                             {0.019, 80, 17.9, 26.73, 44.63, 1.1},
                             {0.022, 100, 17.98, 27.01, 44.99, 2.5},
                             {0.024, 80, 17.84, 27.3, 45.14, 3.6}};
const ThesisRow* thesis_row(double v) {
  for (const auto& r : kThesis)
    if (std::abs(r.speed - v) < 1e-6) return &r;
  return nullptr;
}

struct Summary {
  int attempts = 0, placed = 0;
  double success = 0, pick = 0, place = 0, cycle = 0, wait = 0;
  double box_error_mm = 0, notch_error_mm = 0, notch_along_mm = 0, notch_max_mm = 0, velocity_error_pct = 0;
  double thickness_error_mm = 0;
  double final_box_error_mm = 0;
  std::array<double, kCycleStateCount> state_time{};
  std::array<double, kCycleStateCount> state_bound{};
};

/// The report's name of a state's step (thesis chapter 5 step numbers from traits()).
std::string step_name(CycleState st) {
  const char* name = to_string(st);
  switch (st) {
    case CycleState::MovingToStart: name = "to P_start"; break;
    case CycleState::WaitingForStack: name = "waiting for a stack"; break;
    case CycleState::MovingToHover: name = "to hover"; break;
    case CycleState::WaitingToDescend: name = "wait to descend"; break;
    case CycleState::Descending: name = "descend"; break;
    case CycleState::Probing: name = "probe"; break;
    case CycleState::Slicing: name = "slice"; break;
    case CycleState::MovingDown: name = "move down"; break;
    case CycleState::SlidingNotch: name = "slide notch"; break;
    case CycleState::Grasping: name = "grasp"; break;
    case CycleState::Lifting: name = "lift"; break;
    case CycleState::MovingToPrePlace: name = "to pre-place"; break;
    case CycleState::MovingToPlace: name = "into the box"; break;
    case CycleState::Releasing: name = "release"; break;
    case CycleState::ZigzagRetract: name = "zig-zag retract"; break;
    case CycleState::LeavingBox: name = "out of the box"; break;
    case CycleState::RecoveringOpen: name = "recover: open"; break;
    case CycleState::RecoveringLift: name = "recover: lift"; break;
    default: break;
  }
  const std::string step = traits(st).step;
  return step.empty() ? std::string(name) : std::string(name) + " (" + step + ")";
}

Summary summarise(const RunResult& r) {
  Summary s;
  s.attempts = static_cast<int>(r.attempts.size());
  int n = 0;
  for (const auto& a : r.attempts) {
    s.notch_error_mm += 1e3 * a.notch_error;
    s.notch_along_mm += 1e3 * a.notch_error_along;
    s.notch_max_mm = std::max(s.notch_max_mm, 1e3 * a.notch_error);
    s.velocity_error_pct += 100 * std::abs(a.speed_est - a.speed_true) / a.speed_true;
    s.thickness_error_mm += 1e3 * std::abs(a.thickness_measured - a.thickness_true);
    if (!a.success) continue;
    ++n;
    s.pick += a.pick_time;
    s.place += a.place_time;
    s.wait += a.wait_for_stack;
    s.box_error_mm += 1e3 * std::abs(a.gap_error);
    s.final_box_error_mm = 1e3 * a.box_error;
    for (std::size_t k = 0; k < kCycleStateCount; ++k)
      s.state_time[k] += a.state_time[k], s.state_bound[k] += a.state_bound[k];
  }
  s.placed = n;
  if (s.attempts) {
    s.success = 100.0 * n / s.attempts;
    s.notch_error_mm /= s.attempts;
    s.notch_along_mm /= s.attempts;
    s.velocity_error_pct /= s.attempts;
    s.thickness_error_mm /= s.attempts;
  }
  if (n) {
    s.pick /= n;
    s.place /= n;
    s.wait /= n;
    s.box_error_mm /= n;
    for (auto& v : s.state_time) v /= n;
    for (auto& v : s.state_bound) v /= n;
  }
  s.cycle = s.pick + s.place;
  return s;
}

/// A JSON number, or null for ±∞ (nothing measured: no approach, nothing held).
json finite_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

std::string f(double v, int prec = 2) {
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", prec, v);
  return b;
}

json attempt_json(const Attempt& a) {
  return {{"index", a.index},
          {"success", a.success},
          {"failure", a.failure},
          {"t_plan", a.t_plan},
          {"pick_time", a.pick_time},
          {"place_time", a.place_time},
          {"wait_for_stack", a.wait_for_stack},
          {"notch_error_along_mm", 1e3 * a.notch_error_along},
          {"notch_error_across_mm", 1e3 * a.notch_error_across},
          {"speed_estimate", a.speed_est},
          {"speed_true", a.speed_true},
          {"thickness_measured", a.thickness_measured},
          {"thickness_true", a.thickness_true},
          {"touchdown_gap_mm", 1e3 * a.touchdown_gap},
          {"edge_into_line_mm", 1e3 * a.edge_into_line},
          {"deformation_mm", 1e3 * a.deformation},
          {"drift_mm", 1e3 * a.drift},
          {"box_error_mm", 1e3 * a.box_error},
          {"gap_error_mm", 1e3 * a.gap_error}};
}

const char* kColors[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"};

/// Writes one plot into the staged output folder. @throws stackpick_tools::OutputError
void write_plot(const Plot& p, const stackpick_tools::OutputDir& out, const std::string& name) {
  if (!write_svg(p, out.staging_path(name)))
    throw stackpick_tools::OutputError(out.shown(name) + ": cannot be written");
}

void write_plots(const stackpick_tools::OutputDir& out, const std::vector<RunResult>& runs,
                 const RunResult& show, double fps) {
  // TCP path, top and side views
  Plot top{"TCP path, top view (first cycle, " + f(show.speed, 3) + " m/s)", "x_W (m)", "y_W (m)", {}, true};
  Plot side{
      "TCP path, side view (first cycle, " + f(show.speed, 3) + " m/s)", "x_W (m)", "z_W (m)", {}, true};
  for (const RunResult* r : {&show}) {
    Series st{to_string(r->timing), kColors[0], {}, {}}, ss = st;
    for (const auto& s : r->trace) {
      st.x.push_back(s.tcp.x());
      st.y.push_back(s.tcp.y());
      ss.x.push_back(s.tcp.x());
      ss.y.push_back(s.tcp.z());
    }
    top.series.push_back(st);
    side.series.push_back(ss);
  }
  Series belt{"belt centre line", "#999999", {0.8, 0.8}, {-0.6, 0.6}, true};
  top.series.push_back(belt);
  Series box{"box floor centre", "#8c564b", {-0.75, -0.75}, {-0.127, 0.127}, true};
  top.series.push_back(box);
  write_plot(top, out, "tcp_top.svg");
  write_plot(side, out, "tcp_side.svg");

  // joint velocities against their limits
  Plot jv{
      "Joint speeds |q̇| in the first cycle (" + f(show.speed, 3) + " m/s, " + to_string(show.timing) + ")",
      "time (s)",
      "|q̇| (rad/s)",
      {},
      false};
  for (int i = 0; i < 6; ++i) {
    Series s{"joint " + std::to_string(i + 1), kColors[i], {}, {}};
    for (const auto& p : show.trace) {
      s.x.push_back(p.t);
      s.y.push_back(std::abs(p.qdot(i)));
    }
    jv.series.push_back(s);
  }
  if (!show.trace.empty()) {
    const double t0 = show.trace.front().t, t1 = show.trace.back().t;
    const auto vmax = stackpick::ur10<double>().limits().max_velocity;
    const char* dash[] = {"#000000", "#555555", "#999999"};
    std::vector<double> seen;
    for (int i = 0; i < 6; ++i) {  // one dashed line per distinct limit
      bool dup = false;
      for (double v : seen) dup = dup || std::abs(v - vmax(i)) < 1e-9;
      if (dup) continue;
      seen.push_back(vmax(i));
      std::string joints;
      for (int j = 0; j < 6; ++j)
        if (std::abs(vmax(j) - vmax(i)) < 1e-9)
          joints += (joints.empty() ? "j" : ",") + std::to_string(j + 1);
      jv.series.push_back({"limit " + joints + " (" + f(vmax(i) * kDegPerRad, 0) + "°/s)",
                           dash[std::min<std::size_t>(seen.size() - 1, 2)],
                           {t0, t1},
                           {vmax(i), vmax(i)},
                           true});
    }
  }
  write_plot(jv, out, "joint_velocities.svg");

  // the velocity estimate against the truth, first perception window of each speed
  Plot vp{"Belt speed estimate vs truth (first perception window)",
          "time since the first frame (s)",
          "speed (m/s)",
          {},
          false};
  int c = 0;
  for (const auto& r : runs) {
    if (r.timing != Timing::Thesis || r.velocity.empty()) continue;
    Series e{f(r.speed, 3) + " m/s estimate", kColors[c % 6], {}, {}};
    Series t{f(r.speed, 3) + " m/s truth", kColors[c % 6], {}, {}, true};
    const double t0 = r.velocity.front().t;
    double last = t0;
    for (const auto& v : r.velocity) {
      if (v.t - last > 0.2) break;
      last = v.t;
      e.x.push_back(v.t - t0 + 1.0 / fps);
      e.y.push_back(v.estimate);
    }
    t.x = {0.0, last - t0 + 1.0 / fps};
    t.y = {r.speed, r.speed};
    vp.series.push_back(e);
    vp.series.push_back(t);
    ++c;
  }
  write_plot(vp, out, "velocity_estimate.svg");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "stackpick-cell-sim: the envelope-packing cell in simulation (thesis chapters 4-6). Fills one inclined "
      "box\n"
      "(5 stacks of 200 envelopes) per belt speed, judges every pick from geometry and writes a Table "
      "6.2-style\n"
      "report (report.md, report.json), detection overlays and SVG plots into --out. docs/cell-sim.md "
      "explains it."};
  std::string out = "cell-sim-output", config_path;
  double speed = 0;
  std::uint64_t seed = 0;
  int stacks = 0;
  bool no_fast = false, force = false;
  app.add_option("--out", out, "output folder (created; replaced as a whole when the report is written)")
      ->capture_default_str();
  app.add_flag("--force", force,
               "replace --out even when it is a non-empty folder not written by a stackpick tool");
  auto* speed_opt = app.add_option("--speed", speed, "one belt speed (m/s) instead of the thesis's five")
                        ->check(stackpick_tools::finite_range(0.003, 0.1));
  auto* seed_opt =
      app.add_option("--seed", seed, "master seed, 0 to 4294967295 (default: the configuration's, 1)")
          ->check(CLI::Range(std::uint64_t(0), std::uint64_t(4294967295ULL)));
  app.add_option("--config", config_path,
                 "YAML/JSON overriding the embedded configuration (docs/cell-sim.md)");
  auto* stacks_opt = app.add_option("--stacks", stacks, "stacks to place per speed (default 5: a full box)")
                         ->check(CLI::Range(1, 5));
  app.add_flag("--no-fast", no_fast, "skip the second table (free-space moves at the UR10's joint limits)");
  std::string descent;
  app.add_option("--descent", descent,
                 "the final descent: belt_synchronised (default) or fixed_point (the thesis's step 7)")
      ->check(CLI::IsMember({"belt_synchronised", "fixed_point"}));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);           // --help
    std::cerr << "stackpick-cell-sim: " << e.what() << "\n";  // one line, as every bad input
    return 2;
  }

  Config cfg;
  std::optional<stackpick_tools::OutputDir> out_dir;
  try {
    if (!config_path.empty()) load_config(config_path, cfg);
    if (speed_opt->count()) cfg.speeds = {speed};
    if (seed_opt->count()) cfg.seed = seed;
    if (stacks_opt->count()) cfg.stacks_per_box = stacks;
    if (no_fast) cfg.fast_table = false;
    if (!descent.empty())
      cfg.descent = descent == "fixed_point" ? DescentMode::FixedPoint : DescentMode::BeltSynchronised;
    validate(cfg);
    out_dir.emplace(out, "stackpick-cell-sim", force);  // an unusable --out fails now, not after the runs
  } catch (const std::exception& e) {
    std::cerr << "stackpick-cell-sim: " << e.what() << "\n";
    return 2;
  }
  cv::setNumThreads(1);  // two runs in parallel, one core each

  struct Job {
    double speed;
    Timing timing;
    std::uint64_t seed;
  };
  std::vector<Job> jobs;
  for (std::size_t i = 0; i < cfg.speeds.size(); ++i) {
    jobs.push_back({cfg.speeds[i], Timing::Thesis, cfg.seed * 1000 + i * 2 + 1});
    if (cfg.fast_table) jobs.push_back({cfg.speeds[i], Timing::Fast, cfg.seed * 1000 + i * 2 + 2});
  }
  std::vector<RunResult> results(jobs.size());
  std::vector<std::string> errors(jobs.size());
  std::mutex mu;
  std::atomic<std::size_t> next{0};
  int cycles_done = 0;
  const int cycles_expected = static_cast<int>(jobs.size()) * cfg.stacks_per_box;
  const auto t_start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  };
  auto progress = [&](const RunResult& r, const Attempt& a) {
    std::lock_guard<std::mutex> lock(mu);
    if (a.success) ++cycles_done;
    const double el = elapsed();
    const double eta = cycles_done > 0 ? el / cycles_done * std::max(0, cycles_expected - cycles_done) : 0.0;
    std::fprintf(stderr, "[%.3f m/s, %-18s] cycle %d: %s", r.speed, to_string(r.timing), a.index + 1,
                 a.success ? "placed" : ("FAILED (" + a.failure + ")").c_str());
    if (a.success) std::fprintf(stderr, ", pick %.1f s, place %.1f s", a.pick_time, a.place_time);
    std::fprintf(stderr, " | %d/%d cycles, %.0f s elapsed, ETA %.0f s\n", cycles_done, cycles_expected, el,
                 eta);
  };
  auto worker = [&] {
    for (std::size_t i; (i = next++) < jobs.size();) {
      try {
        CellRun run(cfg, jobs[i].speed, jobs[i].timing, jobs[i].seed, progress);
        results[i] = run.run();
      } catch (const std::exception& e) {
        errors[i] = e.what();
      }
    }
  };
  std::vector<std::thread> pool;
  const unsigned threads = std::min<unsigned>(2, static_cast<unsigned>(jobs.size()));
  for (unsigned k = 0; k < threads; ++k) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  for (std::size_t i = 0; i < jobs.size(); ++i)
    if (!errors[i].empty()) {
      std::cerr << "stackpick-cell-sim: run " << jobs[i].speed << " m/s failed: " << errors[i] << "\n";
      return 2;
    }

  // ---- report ------------------------------------------------------------------
  json doc;
  doc["seed"] = cfg.seed;
  doc["stacks_per_box"] = cfg.stacks_per_box;
  doc["wall_time_s"] = elapsed();
  doc["runs"] = json::array();
  std::ostringstream md, t1, t2;
  bool all_finished = true;
  // Report texts from the parameters the runs use (the cycle's defaults, the UR10 preset).
  const stackpick::CycleParamsd cycle{};
  const double probe_time =
      (cycle.envelope.thickness / 2 + cycle.intercept.behind_clearance + cycle.servo.deformation) /
      cycle.servo.probe_extra_speed;
  const std::string servo_text = "probe " + f(probe_time, 2) + " s, slice " + f(cycle.servo.slice_time, 1) +
                                 " s, move down " + f(cycle.servo.move_down_time, 1) + " s, slide " +
                                 f(cycle.servo.slide_time, 1) + " s, grasp " + f(cycle.servo.grasp_time, 1) +
                                 " s";
  std::string limits_text;
  {
    const auto vmax = stackpick::ur10<double>().limits().max_velocity;
    for (int i = 0; i < 6; ++i) limits_text += (i ? "/" : "") + f(vmax(i) * kDegPerRad, 0);
  }
  md << "# stackpick-cell-sim report\n\n"
     << "Seed " << cfg.seed << ", " << cfg.stacks_per_box << " stacks of 200 envelopes per box, "
     << "camera " << f(cfg.fps, 0) << " fps (" << f(cfg.perception_window, 1)
     << " s of frames before each pick), "
     << "servo " << f(cfg.servo_rate, 0) << " Hz. Wall time " << f(elapsed(), 1) << " s. "
     << "docs/cell-sim.md explains the judging rules and the metrics.\n\n";
  const std::string head =
      "| belt (m/s) | grasp success (%) | avg pick (s) | avg place (s) | avg cycle (s) | stack-length "
      "booking "
      "error (mm) | "
      "final fill error (mm) | notch error (mm) | velocity error (%) "
      "|\n|---|---|---|---|---|---|---|---|---|\n";
  t1 << head;
  t2 << "| belt (m/s) | grasp success (%) | avg pick (s) | avg place (s) | avg cycle (s) | thesis cycle (s) "
        "| "
        "faster by | stack-length booking error (mm) |\n|---|---|---|---|---|---|---|---|\n";
  std::ostringstream failures, phys, findings;
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    const RunResult& r = results[i];
    const Summary s = summarise(r);
    all_finished = all_finished && r.finished;
    const ThesisRow* th = thesis_row(r.speed);
    json jr = {{"speed", r.speed},
               {"timing", r.timing == Timing::Thesis ? "thesis" : "joint_limits"},
               {"finished", r.finished},
               {"fault", r.fault},
               {"attempts", s.attempts},
               {"placed", s.placed},
               {"grasp_success_pct", s.success},
               {"avg_pick_s", s.pick},
               {"avg_place_s", s.place},
               {"avg_cycle_s", s.cycle},
               {"avg_wait_for_stack_s", s.wait},
               {"stack_length_booking_error_mm", s.box_error_mm},
               {"notch_error_mm", s.notch_error_mm},
               {"notch_error_along_mean_mm", s.notch_along_mm},
               {"notch_error_max_mm", s.notch_max_mm},
               {"velocity_error_pct", s.velocity_error_pct},
               {"thickness_error_mm", s.thickness_error_mm},
               {"final_box_error_mm", s.final_box_error_mm},
               {"joint_space_moves", r.joint_moves},
               {"via_point_moves", r.via_moves},
               {"max_joint_speed_ratio", r.max_joint_speed_ratio},
               {"max_joint_acceleration_ratio", r.max_joint_accel_ratio},
               {"joint_sweep_dip_m", r.joint_sweep_dip},
               {"blended_sequences", r.blends},
               {"blended_waypoints", r.blended_waypoints},
               {"blend_saved_s", r.blend_saved},
               {"max_blend_distance_m", r.max_blend_distance},
               {"descent", to_string(r.descent)},
               {"collisions", r.judge.collisions},
               {"min_clearance_m", finite_or_null(r.judge.min_clearance)},
               {"min_clearance_pair", r.judge.min_clearance_pair},
               {"certified_clearance_m", finite_or_null(r.judge.certified_clearance)},
               {"min_notch_clearance_m", finite_or_null(r.judge.min_notch_clearance)},
               {"notch_contacts", r.judge.notch_contacts},
               {"grip_margin", finite_or_null(r.judge.grip_margin)},
               {"peak_stack_acceleration", r.judge.peak_stack_acceleration},
               {"sampled_joint_speed_ratio", r.sampled_joint_speed_ratio},
               {"sampled_joint_acceleration_ratio", r.sampled_joint_accel_ratio},
               {"sampled_joint_acceleration_where", r.sampled_joint_accel_where},
               {"servo_joint_acceleration_ratio", r.servo_joint_accel_ratio},
               {"judge_samples", r.judge.samples},
               {"judge_exact_queries", r.judge.exact_queries},
               {"judge_sphere_queries", r.judge.sphere_queries},
               {"judge_findings", r.findings},
               {"frames_rendered", r.frames},
               {"sim_time_s", r.sim_time}};
    if (th)
      jr["thesis"] = {{"grasp_success_pct", th->success},
                      {"avg_pick_s", th->pick},
                      {"avg_place_s", th->place},
                      {"avg_cycle_s", th->cycle},
                      {"box_filling_error_mm_measured_gaps", 10 * th->box_error_cm}};
    jr["cycles"] = json::array();
    for (const auto& a : r.attempts) jr["cycles"].push_back(attempt_json(a));
    doc["runs"].push_back(jr);
    auto pair = [&](double ours, double thesis, int prec) {
      return th ? f(ours, prec) + " (" + f(thesis, prec) + ")" : f(ours, prec);
    };
    if (r.timing == Timing::Thesis) {
      t1 << "| " << f(r.speed, 3) << " | " << pair(s.success, th ? th->success : 0, 0) << " | "
         << pair(s.pick, th ? th->pick : 0, 2) << " | " << pair(s.place, th ? th->place : 0, 2) << " | "
         << pair(s.cycle, th ? th->cycle : 0, 2) << " | " << f(s.box_error_mm, 1) << " | "
         << f(s.final_box_error_mm, 1) << " | " << f(s.notch_error_mm, 2) << " (max " << f(s.notch_max_mm, 2)
         << ") | " << f(s.velocity_error_pct, 3) << " |\n";
    } else {
      const double ref = th ? th->cycle : 45.0;
      t2 << "| " << f(r.speed, 3) << " | " << f(s.success, 0) << " | " << f(s.pick, 2) << " | "
         << f(s.place, 2) << " | " << f(s.cycle, 2) << " | " << f(ref, 2) << " | "
         << (s.cycle > 0 ? f(ref / s.cycle, 2) + "×" : "–") << " | " << f(s.box_error_mm, 1) << " |\n";
    }
    auto mm = [](double v) { return std::isfinite(v) ? f(1e3 * v, 1) : std::string("–"); };
    phys << "| " << f(r.speed, 3) << " | " << to_string(r.timing) << " | " << to_string(r.descent) << " | "
         << r.judge.collisions << " | " << mm(r.judge.min_clearance) << " ("
         << (r.judge.min_clearance_pair.empty() ? "–" : r.judge.min_clearance_pair) << ") | "
         << mm(r.judge.min_notch_clearance) << " | " << r.judge.notch_contacts << " | "
         << (std::isfinite(r.judge.grip_margin) ? f(r.judge.grip_margin, 2) : "–") << " | "
         << f(r.sampled_joint_speed_ratio, 2) << " | " << r.judge.samples << " |\n";
    for (std::size_t k = 0; k < std::min<std::size_t>(r.findings.size(), 8); ++k)
      findings << "- " << f(r.speed, 3) << " m/s, " << to_string(r.timing) << ", " << r.findings[k] << "\n";
    if (r.findings.size() > 8)
      findings << "- " << f(r.speed, 3) << " m/s, " << to_string(r.timing) << ": " << r.findings.size() - 8
               << " more (report.json judge_findings)\n";
    for (const auto& a : r.attempts)
      if (!a.success)
        failures << "- " << f(r.speed, 3) << " m/s, " << to_string(r.timing) << ", attempt " << a.index + 1
                 << ": " << a.failure << " (notch error along the belt " << f(1e3 * a.notch_error_along, 2)
                 << " mm, across " << f(1e3 * a.notch_error_across, 2) << " mm)\n";
    if (!r.fault.empty())
      failures << "- " << f(r.speed, 3) << " m/s, " << to_string(r.timing) << ": run stopped: " << r.fault
               << "\n";
    if (r.timing == Timing::Thesis && !r.overlay.empty()) {
      const std::string name = "overlay_" + f(r.speed, 3) + ".png";
      std::vector<uchar> png;
      if (!cv::imencode(".png", r.overlay, png)) {
        std::cerr << "stackpick-cell-sim: " << out_dir->shown(name) << ": cannot encode the image\n";
        return 2;
      }
      try {
        out_dir->write(name, png.data(), png.size());
      } catch (const stackpick_tools::OutputError& e) {
        std::cerr << "stackpick-cell-sim: " << e.what() << "\n";
        return 2;
      }
    }
  }
  md << "## Table 6.2, simulated (thesis values in parentheses)\n\n"
     << "Moves timed as the cycle plans them (distance / 0.25 m/s, trapezoidal), stretched where a joint "
        "would "
     << "exceed its speed limit or " << f(cfg.joint_acceleration, 1) << " rad/s² (pick::plan_transfer).\n\n"
     << t1.str() << "\n";
  if (cfg.fast_table)
    md << "## Free-space moves at the UR10's joint limits\n\n"
       << "Same servo phases (" << servo_text << ") and zig-zag speeds "
       << "(Table 6.3's X " << f(cycle.zigzag.x_speed, 2) << ", Z " << f(cycle.zigzag.z_speed, 2)
       << " m/s); the zig-zag runs only while the jaw overlaps the placed stack ("
       << f(1e3 * (0.07 + cfg.fast_zigzag_margin), 0)
       << " mm instead of 100 mm). Moves at the UR10's joint speed "
       << "limits (" << limits_text << " °/s) and " << f(cfg.fast_joint_acceleration, 1)
       << " rad/s² (UR's ur_moveit_config): "
       << (cfg.fast_joint_space ? "to P_start, to hover and to the box as joint-space moves (movej); " : "")
       << "lift, " << (cfg.fast_place_at_limits ? "into the box, " : "") << "out of the box as lines; "
       << (cfg.fast_blend ? "lift → to the box → into it and out of the box → to P_start blended (radius " +
                                f(1e3 * cfg.fast_blend_lift_radius, 0) + " mm at the top of the lift, " +
                                f(1e3 * cfg.fast_blend_box_radius, 0) +
                                " mm above the box, pick::plan_blended_transfer); "
                          : "")
       << (cfg.fast_blend && cfg.fast_blend_hover_radius > 0
               ? "to hover → descent blended (radius " + f(1e3 * cfg.fast_blend_hover_radius, 0) +
                     " mm at the hover pose, the sequence timed to touch down at t1); "
               : "")
       << (cfg.fast_start_position.size() == 3
               ? "P_start (" + f(cfg.fast_start_position[0], 2) + ", " + f(cfg.fast_start_position[1], 2) +
                     ", " + f(cfg.fast_start_position[2], 2) + ") m (thesis timing: (0.45, 0, 0.5) m); "
               : "")
       << "t_d = " << f(cfg.fast_lead_time, 2) << " s, t_down = " << f(cfg.fast_down_time, 2)
       << " s; perception overlaps the return to P_start.\n\n"
       << t2.str() << "\n";
  {  // where the time goes, for the plotted speed
    const Summary a = summarise(*show_run(results));
    const RunResult* fast = nullptr;
    for (const auto& r : results)
      if (r.timing == Timing::Fast && std::abs(r.speed - show_run(results)->speed) < 1e-9) fast = &r;
    const Summary b = fast ? summarise(*fast) : Summary();
    md << "## Where the cycle time goes (" << f(show_run(results)->speed, 3)
       << " m/s, average per placed stack, s)\n\n"
       << "Bound: a move at infinite joint acceleration, max_i |Δq_i| / v_max,i (no path is faster); servo, "
       << "gripper and zig-zag steps at their fixed durations; waits 0.\n\n"
       << "| step (thesis ch. 5) | thesis timing | joint-limit timing | bound |\n|---|---|---|---|\n";
    double ta = 0, tb = 0, tc = 0;
    for (std::size_t k = 0; k < kCycleStateCount; ++k) {
      const CycleState st = static_cast<CycleState>(k);
      // the cycle's steps: every state but the bookkeeping ones and the perception wait (reported below)
      if (st == CycleState::Idle || st == CycleState::WaitingForStack || st == CycleState::Finished ||
          st == CycleState::Fault)
        continue;
      const MotionKind kind = traits(st).motion;
      const bool move_state = kind == MotionKind::Transfer || kind == MotionKind::Line;
      const double bound =
          move_state ? b.state_bound[k] : (st == CycleState::WaitingToDescend ? 0.0 : b.state_time[k]);
      ta += a.state_time[k];
      tb += b.state_time[k];
      tc += bound;
      md << "| " << step_name(st) << " | " << f(a.state_time[k], 2) << " | "
         << (fast ? f(b.state_time[k], 2) : "–") << " | " << (fast ? f(bound, 2) : "–") << " |\n";
    }
    md << "| **cycle** (pick + place) | " << f(ta, 2) << " | " << (fast ? f(tb, 2) : "–") << " | "
       << (fast ? f(tc, 2) : "–") << " |\n";
    md << "| waiting for a stack (perception, not in the cycle) | " << f(a.wait, 2) << " | "
       << (fast ? f(b.wait, 2) : "–") << " | 0 |\n\n";
  }
  md << "## Judged by physics\n\n"
     << "Every sample of every move and servo phase against the cell at that sample's time "
        "(physics_judge.hpp, docs/cell-sim.md \"Judging by physics\"): the arm's link capsules, the "
        "gripper and the held stack against belt, rails, line and notch plates riding the belt, box, "
        "placed stacks and camera; the jaws against the notch plates before the probe; the grip "
        "(thesis 3.1: 65.4 N, μ = 0.6) against the held stack's inertial load. Findings "
     << (cfg.physics_verdict ? "fail the pick" : "are listed, not judged (physics_verdict: false)")
     << ". Clearances in mm; the grip margin is the friction capacity over the needed force (≥ 1 holds; "
        "holding still 2.00, the thesis's S).\n\n"
     << "| belt (m/s) | timing | descent | collisions | min clearance (mm, pair) | min notch clearance "
        "(mm) | notch contacts | grip margin | max joint speed / limit | samples |\n"
        "|---|---|---|---|---|---|---|---|---|---|\n"
     << phys.str() << "\n"
     << (findings.str().empty() ? std::string() : "Findings:\n\n" + findings.str() + "\n")
     << "The stack-length booking error is the booked minus the true packed length of each stack "
        "(perception's thickness error), not the thesis's box-filling error, which measured the gaps "
        "between placed stacks in the real box (Table 6.2: 11–36 mm); the simulation has no physics of "
        "stacks settling in the box to measure such gaps.\n\n";
  md << "## Failed picks (each re-run, as in the thesis)\n\n"
     << (failures.str().empty() ? "none\n" : failures.str());
  md << "\n## Files\n\n- `overlay_<speed>.png`: first perception frame per speed, detected notches (yellow "
        "circles), "
        "ground truth (red crosses), stack boxes (green)\n- `tcp_top.svg`, `tcp_side.svg`: TCP path of the "
        "first cycle\n"
        "- `joint_velocities.svg`: joint speeds of the first cycle against the limits\n"
        "- `velocity_estimate.svg`: the conveyor estimator's speed against the truth\n";
  try {
    out_dir->write("report.md", md.str());
    out_dir->write("report.json", doc.dump(2) + "\n");
    write_plots(*out_dir, results, *show_run(results), cfg.fps);
    out_dir->commit();
  } catch (const stackpick_tools::OutputError& e) {
    std::cerr << "stackpick-cell-sim: " << e.what() << "\n";
    return 2;
  }
  std::cout << md.str();
  std::cerr << "stackpick-cell-sim: wrote " << out << "/report.md, report.json, overlays and plots in "
            << f(elapsed(), 1) << " s\n";
  if (!all_finished) {
    // Exit 1 always says why, run by run.
    for (const auto& r : results) {
      if (r.finished) continue;
      const Summary sm = summarise(r);
      std::string why = r.fault;
      if (why.empty())
        why = "the box holds " + std::to_string(sm.placed) + " of " + std::to_string(cfg.stacks_per_box) +
              " stacks after " + std::to_string(sm.attempts) + " attempts (max_attempts " +
              std::to_string(cfg.max_attempts) + ")";
      std::cerr << "stackpick-cell-sim: run " << f(r.speed, 3) << " m/s, " << to_string(r.timing)
                << " stopped early: " << why << "\n";
    }
  }
  return all_finished ? 0 : 1;
}
