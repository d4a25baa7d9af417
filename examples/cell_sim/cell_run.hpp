// One run of the simulated cell: one belt speed, one timing mode, until the box holds
// Config::stacks_per_box stacks. The data path of one pick (architecture.md):
//   frames → HardwareNotchDetector → ConveyorEstimator → PickCycle (plan_intercept)
//   → LinearSegment + TrapezoidalProfile sampled through UR IK (nearest seed)
//   → servo phases in frame A → base twist (adjoint) → Servo (DLS) at 500 Hz
//   → place poses for the filled length → zig-zag legs → back to P_start.
// The world (belt, notch truth) is a function of simulated time; each pick is judged
// from the geometry of the jaw against the true notch.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <stackpick/kinematics/ur.hpp>
#include <stackpick/kinematics/ur_ik.hpp>
#include <stackpick/pick/cycle.hpp>
#include <stackpick/planning/blended_transfer.hpp>
#include <stackpick/planning/transfer.hpp>
#include <stackpick/servo/servo.hpp>
#include <stackpick/sim/renderer.hpp>
#include <stackpick/tracking/conveyor_estimator.hpp>
#include <stackpick/pick/from_tracking.hpp>
#include <stackpick/vision/notch_detector_hw.hpp>

#include "cell_config.hpp"

namespace cellsim {

using namespace stackpick;
using JointVector = Eigen::Matrix<double, 6, 1>;

/// The two ways moves are timed.
enum class Timing {
  Thesis,  ///< the cycle's move durations (distance / 0.25 m/s), joint limits enforced
  Fast,    ///< free-space moves as fast as the UR10's joint velocity and acceleration limits allow
};
inline const char* to_string(Timing t) {
  return t == Timing::Thesis ? "thesis timing" : "joint-limit timing";
}

/// One pick attempt (a cycle of Algorithm 1, or a failed one that is re-run).
struct Attempt {
  int index = 0;
  bool success = false;
  std::string failure;  ///< empty on success: "notch probing: ...", "stack slicing: ..."
  double t_plan = 0, t_pick_end = 0, t_place_end = 0;
  double wait_for_stack = 0;  ///< s from arriving at P_start to the plan (perception)
  double pick_time = 0, place_time = 0;
  double notch_error_along = 0, notch_error_across = 0, notch_error = 0;  ///< m, estimate − truth
  double speed_est = 0, speed_true = 0;
  double thickness_measured = 0, thickness_true = 0;
  double touchdown_gap = 0;   ///< m, notch rear face − gripping face at touchdown (> 0: behind)
  double edge_into_line = 0;  ///< m, jaw leading edge − line near face at touchdown (< 0: on the notch)
  double deformation = 0;     ///< m, face ahead of the undeformed rear face at the end of probing
  double drift = 0;           ///< m, largest relative jaw–belt drift while in the gap
  double box_error = 0;       ///< m, booked − true filled length after placing (cumulative)
  double gap_error = 0;       ///< m, this stack's booked − true packed length (the gap to the previous one)
  std::array<double, 21> state_time{};  ///< s spent executing each CycleState's commands
  /// s, per CycleState: the moves' velocity-only bound max_i |Δq_i| / v_max,i (what they
  /// would take at infinite joint acceleration along the best path)
  std::array<double, 21> state_bound{};
  double max_joint_speed_ratio = 0;  ///< largest |q̇_i| / limit_i during the attempt
};

struct Sample {
  double t;
  Eigen::Vector3d tcp;
  JointVector qdot;
};
struct VelocitySample {
  double t, estimate, truth;
};

/// Everything a run produced.
struct RunResult {
  double speed = 0;
  Timing timing = Timing::Thesis;
  std::vector<Attempt> attempts;
  int placed = 0;
  bool finished = false;                 ///< the box holds stacks_per_box stacks
  std::string fault;                     ///< why the run stopped early (empty when finished)
  double sim_time = 0;                   ///< s of simulated time
  std::vector<Sample> trace;             ///< 50 Hz robot trace of the first attempt
  std::vector<VelocitySample> velocity;  ///< estimator output per frame, all attempts
  cv::Mat overlay;                       ///< the first perception frame, annotated
  int frames = 0;                        ///< rendered frames
  int placed_so_far = 0;
  int joint_moves =
      0;              ///< moves that fell back to joint space (the line met a singularity or left the limits)
  int via_moves = 0;  ///< transfers split at a via point beside the base column
  double max_joint_speed_ratio = 0;
  double max_joint_accel_ratio = 0;  ///< largest |q̈_i| / joint_acceleration of the moves
  double joint_sweep_dip = 0;        ///< m, deepest dip of the tool below the lower end of a joint-space move
  int blends = 0;                    ///< blended sequences executed (Config::fast_blend)
  int blended_waypoints = 0;         ///< waypoints passed without stopping
  double blend_saved = 0;            ///< s, total time the blends saved against stopping at their waypoints
  double max_blend_distance = 0;     ///< m, farthest the tool came from a waypoint while blending
};

/// The simulated cell for one run.
class CellRun {
 public:
  CellRun(const Config& cfg, double speed, Timing timing, std::uint64_t seed,
          std::function<void(const RunResult&, const Attempt&)> progress)
      : cfg_(cfg),
        timing_(timing),
        rng_(seed),
        seed_(seed),
        chain_(ur10<double>()),
        ik_(chain_),
        renderer_(),
        cam_(renderer_.camera_file()),
        detector_(CameraModeld(cam_.intrinsics), cam_.world_T_camera, cam_.depth_scale),
        progress_(std::move(progress)) {
    Posed flange_T_tool = Posed::Identity();
    flange_T_tool.translation() = Eigen::Vector3d(0, 0, cfg.tool_length);
    chain_.set_tool(flange_T_tool);
    ik_.set_tool(flange_T_tool);
    servo_.emplace(chain_);
    transfer_.sample_period = 1.0 / cfg.servo_rate;
    transfer_.joint_acceleration =
        timing == Timing::Fast ? cfg.fast_joint_acceleration : cfg.joint_acceleration;
    transfer_.via_radius = cfg.via_radius;
    scene_.belt.speed = speed;
    result_.speed = speed;
    result_.timing = timing;
    dt_ = 1.0 / cfg.servo_rate;
    params_ = CycleParamsd();
    params_.box.fit_tolerance = cfg.box_fit_tolerance;
    if (timing == Timing::Fast) {
      params_.intercept.lead_time = cfg.fast_lead_time;
      params_.intercept.hover_speed = cfg.fast_hover_speed;
      params_.intercept.min_move_time = cfg.fast_hover_min_time;
      params_.intercept.down_time = cfg.fast_down_time;
      params_.place_speed = cfg.fast_place_speed;
      // the zig-zag only while the jaw overlaps the placed stack (zigzag_clear_distance)
      params_.zigzag.distance = zigzag_clear_distance(params_.place.grasp_depth, cfg.fast_zigzag_margin);
      // the descent must still arrive at t1 exactly (Duration timing): allow the tool a
      // faster Cartesian ramp than the thesis-timed moves' 0.5 m/s²
      transfer_.cartesian.linear_acceleration = cfg.fast_linear_acceleration;
      if (cfg.fast_start_position.size() == 3)
        params_.start_pose.translation() = Eigen::Vector3d(
            cfg.fast_start_position[0], cfg.fast_start_position[1], cfg.fast_start_position[2]);
    }
    const JointVector nominal = (JointVector() << 0.0, -1.9, 1.9, -1.57, -1.57, 0.0).finished();
    const auto q0 = ik_.nearest(params_.start_pose, nominal);
    STACKPICK_CHECK(q0.has_value(), "start_pose", "not reachable by the UR10 with this tool");
    q_ = *q0;
  }

  RunResult run() {
    PickCycled cycle(params_);
    RobotStated robot;
    robot.tool = chain_.forward(q_);
    PerceptionInputd perception;
    std::uint32_t executed = 0;
    Attempt cur;
    bool have_attempt = false, perceived = false;
    double t_at_start = 0, t_pick_end = 0;
    int refusals = 0, late_in_row = 0;
    t_ = 0;
    for (int guard = 0; guard < 200000; ++guard) {
      // a blended hover leg is acknowledged at the time its descent starts (t_ is already
      // at the touchdown): the cycle then waits until then and issues the descent
      const double t_in = t_report_ >= 0 ? t_report_ : t_;
      t_report_ = -1;
      const CycleOutputd out = cycle.step(CycleInputd{t_in, perception, robot});
      const CycleCommandd& cmd = out.command;
      if (verbose_)
        std::fprintf(
            stderr, "  wall=%8.3f t=%8.3f state=%d event=%d cmd=%u type=%d intercept=%s\n",
            std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(), t_,
            int(out.state), int(out.event), cmd.id, int(cmd.type), to_string(out.intercept));
      if (out.event == CycleEvent::Planned) {
        cur = Attempt();
        cur.index = static_cast<int>(result_.attempts.size());
        cur.t_plan = t_;
        cur.wait_for_stack =
            std::max(0.0, t_ - t_at_start);  // a blended arrival: t_at_start is a sum of times
        fill_perception_errors(cur, cycle.intercept_plan());
        have_attempt = true;
        refusals = 0;
        track_ = cur.index == 0;
      } else if (out.event == CycleEvent::Late) {
        have_attempt = false;     // abandoned before touching anything: re-planned, not a failed pick
        if (++late_in_row > 3) {  // t_d too short for this P_start: every plan would be late
          result_.fault =
              "the hover move cannot reach the touchdown by t1 (four late hover moves in a row): raise "
              "fast_lead_time";
          break;
        }
      } else if (out.event == CycleEvent::InterceptRefused || out.event == CycleEvent::NoStack) {
        // Refused: wait a little with the same estimate; look at a new line after a few tries.
        if (++refusals % 4 == 0) {
          perceived = false;
          line_valid_ = false;
        }
        if (refusals > 40) {
          result_.fault = std::string("no plan possible: ") + to_string(out.intercept);
          break;
        }
      } else if (out.event == CycleEvent::StackTooThick) {
        // Every line on the belt has the same stacks: the next one will not fit either.
        char buf[200];
        const auto& fill = cycle.box_fill();
        std::snprintf(
            buf, sizeof buf,
            "box: the next stack (measured %.1f mm, packed %.1f mm) does not fit the %.1f mm left; the "
            "booked fill is %.1f mm over the truth",
            1e3 * *perception.stack_thickness, 1e3 * fill.packed_length(*perception.stack_thickness),
            1e3 * fill.room_left(), 1e3 * (booked_ - true_filled_));
        result_.fault = buf;
        break;
      } else if (out.event == CycleEvent::StackPlaced) {
        cur.thickness_true = truth_thickness_;
        booked_ = cycle.filled_length();
        true_filled_ += cycle.box_fill().packed_length(truth_thickness_);
        cur.box_error = booked_ - true_filled_;
        // the gap this stack leaves to the next one: its booked minus its true packed length
        // (not the change of the booked fill, which BoxFill clamps at the box length)
        cur.gap_error = cycle.box_fill().packed_length(cur.thickness_measured) -
                        cycle.box_fill().packed_length(truth_thickness_);
      } else if (out.event == CycleEvent::PickFailed || out.event == CycleEvent::RetriesExhausted) {
        // the failure is recorded where it was judged
      }
      if (out.state == CycleState::Finished || out.state == CycleState::Fault) {
        if (out.state == CycleState::Fault && result_.fault.empty())
          result_.fault = "three failed picks in a row";
        if (have_attempt && !cur.success) finish_attempt(cur);  // the failure that exhausted the retries
        break;
      }
      if (cmd.id == executed && cmd.type != CommandType::None && cmd.type != CommandType::Wait) continue;

      // WaitingForStack: perception (the camera streams; we render the window we use).
      if (cmd.type == CommandType::None) {
        if (!perceived) {
          if (!line_valid_) spawn_line();
          perception = perceive();
          perceived = true;
        } else {
          t_ += 0.2;
          perception = extrapolate();
        }
        continue;
      }
      if (cmd.type == CommandType::Wait) {
        if (have_attempt)
          cur.state_time[static_cast<std::size_t>(out.state)] += std::max(0.0, cmd.wait_until - t_);
        t_ = std::max(t_, cmd.wait_until);
        executed = cmd.id;
        continue;
      }
      executed = cmd.id;
      const CycleState st = out.state;
      const double t_before = t_;
      double charged = -1;  // s charged to this command when it is not t_ − t_before (blended legs)
      std::string failure;
      if (cmd.type == CommandType::MoveLinear) {
        last_move_bound_ = 0;
        double t_leg_end = -1;  // a blended leg: when it hands over to the next one
        double t_leg_begin = t_before;
        bool moved = false;
        if (!pending_.empty()) {
          // already executed as part of a blended sequence: check the lookahead was right
          const PendingLeg leg = pending_.front();
          pending_.erase(pending_.begin());
          if (leg.state != st || !leg.goal.isApprox(cmd.move.end, 1e-9)) {
            result_.fault =
                std::string("motion: the blended move's lookahead does not match the command in state ") +
                to_string(st);
            break;
          }
          moved = true;
          t_leg_begin = leg.t_begin;
          t_leg_end = leg.t_end;
          last_move_bound_ = leg.bound;
        } else {
          // Lookahead for blending: the cycle's next moves follow from its public state
          // (the place poses for the current fill, P_start), so the free-space moves after
          // the lift and out of the box run as one blended sequence.
          std::vector<TransferStepd> seq;
          std::vector<CycleState> states;
          double t_end = -1;  // s, when the sequence must end (the hover sequence: t1)
          if (timing_ == Timing::Fast && cfg_.fast_blend && st == CycleState::Lifting) {
            const PlacePosesd next =
                cycle.box_fill().next_place(cycle.params().envelope, cycle.params().place);
            const double place_time = std::max(
                params_.min_move_time,
                (next.place.translation() - next.pre_place.translation()).norm() / params_.place_speed);
            seq = {make_step(st, cmd.move.end, cmd.move.duration, cfg_.fast_blend_lift_radius),
                   make_step(CycleState::MovingToPrePlace, next.pre_place, 0.0, cfg_.fast_blend_box_radius),
                   make_step(CycleState::MovingToPlace, next.place, place_time, 0.0)};
            states = {st, CycleState::MovingToPrePlace, CycleState::MovingToPlace};
          } else if (timing_ == Timing::Fast && cfg_.fast_blend && st == CycleState::LeavingBox) {
            seq = {make_step(st, cmd.move.end, cmd.move.duration, cfg_.fast_blend_box_radius),
                   make_step(CycleState::MovingToStart, params_.start_pose, 0.0, 0.0)};
            states = {st, CycleState::MovingToStart};
          } else if (timing_ == Timing::Fast && cfg_.fast_blend && cfg_.fast_blend_hover_radius > 0 &&
                     st == CycleState::MovingToHover) {
            // the movej to the hover pose blended into the descent; the sequence starts
            // when its end is the touchdown time t1 (the slack is the wait, at P_start)
            const InterceptPland& ip = cycle.intercept_plan();
            seq = {make_step(st, cmd.move.end, cmd.move.duration, cfg_.fast_blend_hover_radius),
                   make_step(CycleState::Descending, ip.down_move.end, ip.down_move.duration, 0.0)};
            states = {st, CycleState::Descending};
            t_end = ip.t1;
          }
          if (!seq.empty()) {
            const BlendedLeg leg = execute_blended(seq, states, t_end);
            t_leg_end = leg.handover;
            if (leg.handover >= 0 && t_end >= 0) {  // the hover sequence: it held at P_start until leg.start
              const double slack = std::max(leg.start - t_before, 0.0);
              t_leg_begin = t_before + slack;
              if (have_attempt)
                cur.state_time[static_cast<std::size_t>(CycleState::WaitingToDescend)] += slack;
              t_report_ = cycle.intercept_plan().down_start;
            }
          }
          moved = t_leg_end >= 0 || execute_move(make_step(st, cmd.move.end, cmd.move.duration, 0.0));
        }
        if (have_attempt) cur.state_bound[static_cast<std::size_t>(st)] += last_move_bound_;
        if (!moved) {
          if (st >= CycleState::MovingToHover && st <= CycleState::MovingToPlace) {
            failure = "motion: the line cannot be followed";
          } else {
            result_.fault = std::string("motion: the line cannot be followed in state ") + to_string(st);
            break;
          }
        }
        // a blended leg is charged up to its handover time (t_ is already at the sequence's end)
        const double t_done = t_leg_end >= 0 ? t_leg_end : t_;
        if (t_leg_end >= 0) charged = t_leg_end - t_leg_begin;
        if (st == CycleState::Descending) late_in_row = 0;
        if (st == CycleState::Descending && failure.empty()) failure = judge_touchdown(cur);
        if (st == CycleState::Lifting) t_pick_end = t_done;
        if (st == CycleState::MovingToStart && have_attempt)
          cur.state_time[static_cast<std::size_t>(st)] += charged >= 0 ? charged : t_ - t_before;
        if (st == CycleState::MovingToStart && have_attempt && cur.success) {
          // back at P_start after a placed stack: the cycle is complete
          cur.t_pick_end = t_pick_end;
          cur.t_place_end = t_done;
          cur.pick_time = t_pick_end - cur.t_plan;
          cur.place_time = t_done - t_pick_end;
          finish_attempt(cur);
          have_attempt = false;
          if (result_.placed_so_far >= cfg_.stacks_per_box) break;
        } else if (st == CycleState::MovingToStart && have_attempt && !cur.success) {
          finish_attempt(cur);
          have_attempt = false;
        }
        if (st == CycleState::MovingToStart) {
          t_at_start = t_done;
          perceived = false;
          line_valid_ = false;
        }
      } else if (cmd.type == CommandType::ServoTwist) {
        if (cmd.gripper == GripperAction::Close) draw_close_time();
        failure = execute_servo(cmd.servo, st, cur);
      } else if (cmd.type == CommandType::Gripper) {
        t_ += cfg_.gripper_open_time;
        if (st == CycleState::Releasing) cur.success = true;
      }
      if (have_attempt && st != CycleState::MovingToStart)
        cur.state_time[static_cast<std::size_t>(st)] += charged >= 0 ? charged : t_ - t_before;
      robot.tool = chain_.forward(q_);
      robot.completed_command = cmd.id;
      if (!failure.empty()) {
        robot.failed_command = cmd.id;
        cur.failure = failure;
        cur.success = false;
      }
    }
    result_.placed = static_cast<int>(std::count_if(result_.attempts.begin(), result_.attempts.end(),
                                                    [](const Attempt& a) { return a.success; }));
    result_.finished = result_.placed >= cfg_.stacks_per_box && result_.fault.empty();
    result_.sim_time = t_;
    return std::move(result_);
  }

 private:
  // ---------------------------------------------------------------------------
  // World
  void spawn_line() {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const double y_lead = cfg_.spawn_y + cfg_.spawn_jitter * u(rng_);
    t_view_end_ = t_ + (timing_ == Timing::Thesis ? cfg_.perception_window : 0.0);
    scene_.line.stacks = cfg_.line_stacks;
    scene_.line.leading_y = y_lead - scene_.belt.speed * t_view_end_;
    scene_.line.variation_seed = seed_ * 7919u + static_cast<std::uint64_t>(result_.attempts.size()) + 1u;
    line_valid_ = true;
  }

  /// m, y_W of notch 0's mid-plane at time t (exact, from the scene's definition).
  double notch_y(double t) const {
    const auto& L = scene_.line;
    const double y_lead = leading_face_y(scene_, t);
    return y_lead - L.envelopes_per_stack * L.envelope_thickness + L.envelope_thickness / 2;
  }
  double notch_x() const {
    return scene_.line.center_x - scene_.line.envelope_width / 2 - scene_.line.l_notch / 2;
  }
  double line_near_x() const { return scene_.line.center_x - scene_.line.envelope_width / 2; }

  // ---------------------------------------------------------------------------
  // Perception: render → detect → track → velocity (thesis chapter 4, steps 3–4)
  PerceptionInputd perceive() {
    estimator_.reset();
    const int n = static_cast<int>(std::lround(cfg_.perception_window * cfg_.fps));
    const double t0 = t_view_end_ - (n - 1) / cfg_.fps;
    std::vector<NotchMeasurementd> meas;
    std::vector<double> thickness;
    std::uint32_t track0 = 0;  // 0: no track for notch 0
    for (int k = 0; k < n; ++k) {
      const double tk = t0 + k / cfg_.fps;
      renderer_.render(scene_, tk, seed_ * 1000003u + static_cast<std::uint64_t>(result_.frames) + 1u,
                       frame_);
      ++result_.frames;
      detector_.detect(frame_.color, frame_.depth, det_);
      meas.clear();
      for (const auto& d : det_.notches) {
        NotchMeasurementd m;
        m.world = d.world;
        meas.push_back(m);
      }
      estimator_.update(NotchFramed{tk, meas.empty() ? nullptr : meas.data(), meas.size()});
      if (!det_.stacks.empty() && !det_.stacks[0].truncated && det_.leading_end_visible)
        thickness.push_back(det_.stacks[0].thickness);
      if (verbose_ && !det_.stacks.empty())
        std::fprintf(stderr,
                     "    frame %.3f: %zu notches, stack0 %.4f m%s, leading end %.4f (truth %.4f), notch0 y "
                     "%.4f (truth %.4f)\n",
                     tk, det_.notches.size(), det_.stacks[0].thickness,
                     det_.stacks[0].truncated ? " truncated" : "", det_.leading_end_y,
                     leading_face_y(scene_, tk), det_.notches.empty() ? 0.0 : det_.notches[0].world.y(),
                     notch_y(tk));
      track0 = 0;
      if (!det_.notches.empty()) {
        const auto& tr = estimator_.tracker();
        for (std::size_t i = 0; i < tr.association_count(); ++i)
          if (tr.associations()[i].measurement.world.isApprox(det_.notches[0].world, 1e-12))
            track0 = tr.associations()[i].track_id;
      }
      if (const auto& e = estimator_.estimate())
        result_.velocity.push_back({tk, e->velocity.speed, scene_.belt.speed});
      if (result_.overlay.empty()) draw_overlay();
    }
    t_ = std::max(t_, t_view_end_);
    truth_thickness_ = scene_.line.envelopes_per_stack * scene_.line.envelope_thickness;
    PerceptionInputd p;
    const auto& e = estimator_.estimate();
    if (!e || track0 == 0 || thickness.empty()) return p;
    const auto pred = estimator_.predict(track0, t_view_end_);
    if (!pred) return p;
    p.notch = to_notch_observation(*pred);
    p.conveyor = to_conveyor_estimate(e->velocity);
    std::sort(thickness.begin(), thickness.end());
    p.stack_thickness = thickness[thickness.size() / 2];
    last_perception_ = p;
    return p;
  }

  /// The same estimate, its notch carried forward to now (the tracker keeps predicting).
  PerceptionInputd extrapolate() const { return last_perception_; }

  void fill_perception_errors(Attempt& a, const InterceptPland& plan) const {
    if (!last_perception_.notch) return;
    const auto& n = *last_perception_.notch;
    const double tn = static_cast<double>(n.time);
    a.notch_error_along = n.position.y() - notch_y(tn);
    a.notch_error_across = n.position.x() - notch_x();
    a.notch_error = std::hypot(a.notch_error_along, a.notch_error_across);
    a.speed_est = last_perception_.conveyor->velocity.norm();
    a.speed_true = scene_.belt.speed;
    a.thickness_measured = *last_perception_.stack_thickness;
    a.thickness_true = truth_thickness_;
    (void)plan;
  }

  void draw_overlay() {
    cv::Mat img = frame_.color.clone();
    for (const auto& r : det_.stack_pixel_boxes)
      cv::rectangle(img, cv::Rect(r[0], r[1], r[2], r[3]), cv::Scalar(0, 255, 0), 2);
    for (const auto& n : frame_.truth.notches) {
      const cv::Point p(int(std::lround(n.pixel.x())), int(std::lround(n.pixel.y())));
      cv::drawMarker(img, p, cv::Scalar(0, 0, 255), cv::MARKER_CROSS, 14, 2);
    }
    for (const auto& n : det_.notches) {
      const cv::Point p(int(std::lround(n.pixel.x())), int(std::lround(n.pixel.y())));
      cv::circle(img, p, 12, cv::Scalar(0, 255, 255), 2);
    }
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "belt %.3f m/s  t = %.3f s  detected (yellow circles): %zu  truth (red crosses): %zu",
                  scene_.belt.speed, frame_.timestamp, det_.notches.size(), frame_.truth.notches.size());
    cv::putText(img, buf, {20, 40}, cv::FONT_HERSHEY_SIMPLEX, 0.8, cv::Scalar(255, 255, 255), 2);
    result_.overlay = img;
  }

  // ---------------------------------------------------------------------------
  // Motion: pick::plan_transfer (lines with trapezoidal timing sampled through IK, via
  // points beside the base column, joint-space fallback), executed sample by sample.
  /// How a move of the cycle is planned (both timings); blend_radius for blended sequences.
  TransferStepd make_step(CycleState st, const Posed& goal, double duration, double blend_radius) const {
    const bool free_space = st == CycleState::MovingToStart || st == CycleState::MovingToHover ||
                            st == CycleState::Lifting || st == CycleState::MovingToPrePlace ||
                            st == CycleState::LeavingBox || st == CycleState::RecoveringLift;
    const bool fast = timing_ == Timing::Fast;
    // the move into the box stays a line (between the walls and the last stack), only timed faster
    const bool at_limits =
        fast && (free_space || (st == CycleState::MovingToPlace && cfg_.fast_place_at_limits));
    // moves between the stacks, out of the belt and in the box must stay straight
    const bool straight = st == CycleState::Descending || st == CycleState::Lifting ||
                          st == CycleState::MovingToPlace || st == CycleState::LeavingBox ||
                          st == CycleState::RecoveringLift;
    TransferStepd step;
    step.goal = goal;
    step.duration = duration;
    step.timing = at_limits ? TransferTiming::JointLimits : TransferTiming::Duration;
    // the long transfers between the belt and the box as joint-space moves (movej); they go
    // to the nearest IK solution: the hover, the descent and the servo phases that follow
    // need the arm's usual branch (fastest_solution gains nothing on this cell: the nearest
    // solution is already the fastest)
    step.joint_space_first = fast && cfg_.fast_joint_space &&
                             (st == CycleState::MovingToStart || st == CycleState::MovingToHover ||
                              st == CycleState::MovingToPrePlace);
    step.allow_joint_fallback = !straight;
    step.blend_radius = blend_radius;
    return step;
  }

  /// Statistics of one planned move (kind, ratios, the joint-space sweep's dip below its ends).
  void count_move(const TransferPland& plan, const Posed& from, const Posed& to, const JointVector& q_from) {
    if (plan.kind == TransferKind::JointSpace && plan.reason != TransferReason::Preferred)
      ++result_.joint_moves;
    if (plan.kind == TransferKind::ViaPoint) ++result_.via_moves;
    const JointVector dq = (plan.q.back() - q_from).cwiseAbs();
    last_move_bound_ = (dq.array() / chain_.limits().max_velocity.array()).maxCoeff();
    if (plan.kind == TransferKind::JointSpace) {
      // a joint-space sweep is not a line: how far does the tool dip below the lower end?
      const double z_low = std::min(from.translation().z(), to.translation().z());
      for (std::size_t k = 0; k < plan.q.size(); k += 10)
        result_.joint_sweep_dip =
            std::max(result_.joint_sweep_dip, z_low - chain_.forward(plan.q[k]).translation().z());
    }
  }

  /// A blended sequence as executed: absolute times (s), −1 when it was not executed.
  struct BlendedLeg {
    double start = -1;     ///< the sequence's first sample
    double handover = -1;  ///< the first leg's end (the next leg's start)
  };

  /// Executes the moves of @p seq as one blended sequence (plan_blended_transfer); the
  /// legs after the first are queued for the commands the cycle will issue for them.
  /// With @p t_end ≥ 0 the sequence starts at t_end − its duration (the arm holds until
  /// then), and is not executed when it is too long to end by t_end.
  /// @return when the sequence started and the first leg hands over (absolute, s); both
  /// −1 when nothing was executed (the caller then executes the command alone).
  BlendedLeg execute_blended(const std::vector<TransferStepd>& seq, const std::vector<CycleState>& states,
                             double t_end = -1) {
    const BlendedTransferPland plan = plan_blended_transfer(ik_, q_, seq, transfer_);
    if (!plan.ok()) return {};
    if (t_end >= 0) {
      if (t_end - plan.duration - t_ < -1e-9) return {};
      t_ = t_end - plan.duration;  // the sequence's last sample is at t_end
    }
    const double t0 = t_;
    JointVector q_from = q_;
    Posed from = chain_.forward(q_);
    std::vector<double> bounds;
    for (std::size_t k = 0; k < plan.steps.size(); ++k) {
      count_move(plan.steps[k], from, seq[k].goal, q_from);
      bounds.push_back(last_move_bound_);
      q_from = plan.steps[k].q.back();
      from = seq[k].goal;
    }
    result_.max_joint_speed_ratio = std::max(result_.max_joint_speed_ratio, plan.max_speed_ratio);
    result_.max_joint_accel_ratio = std::max(result_.max_joint_accel_ratio, plan.max_acceleration_ratio);
    ++result_.blends;
    for (double o : plan.overlap) result_.blended_waypoints += o > 0 ? 1 : 0;
    result_.blend_saved += plan.stopped_duration - plan.duration;
    result_.max_blend_distance = std::max(result_.max_blend_distance, plan.max_blend_distance);
    if (verbose_)
      std::fprintf(stderr,
                   "    blended %zu moves: T %.3f s (stopping: %.3f s, legs %.3f %.3f %.3f), overlaps %.3f "
                   "%.3f s (allowed %.3f %.3f), speed ratio %.3f, accel ratio %.3f\n",
                   seq.size(), plan.duration, plan.stopped_duration, plan.steps[0].duration,
                   plan.steps[1].duration, plan.steps.size() > 2 ? plan.steps[2].duration : 0.0,
                   plan.overlap[0], plan.overlap.size() > 1 ? plan.overlap[1] : 0.0, plan.allowed_overlap[0],
                   plan.allowed_overlap.size() > 1 ? plan.allowed_overlap[1] : 0.0, plan.max_speed_ratio,
                   plan.max_acceleration_ratio);
    execute_samples(plan.time, plan.q);
    for (std::size_t k = 1; k < seq.size(); ++k)
      pending_.push_back(
          {states[k], seq[k].goal, t0 + plan.step_end[k - 1], t0 + plan.step_end[k], bounds[k]});
    last_move_bound_ = bounds[0];
    return {t0, t0 + plan.step_end[0]};
  }

  void execute_samples(const std::vector<double>& time, const std::vector<JointVector>& q) {
    JointVector prev = q_;
    double prev_t = 0;
    for (std::size_t k = 0; k < q.size(); ++k) {
      const double step = time[k] - prev_t;
      t_ += step;
      record((q[k] - prev) / std::max(step, 1e-9), q[k]);
      prev = q[k];
      prev_t = time[k];
    }
    q_ = q.back();
  }

  bool execute_move(const TransferStepd& s) {
    TransferParamsd tp = transfer_;
    tp.joint_space_first = s.joint_space_first;
    tp.fastest_solution = false;
    tp.allow_joint_fallback = s.allow_joint_fallback;
    const TransferPland plan = plan_transfer(ik_, q_, s.goal, s.duration, s.timing, tp);
    if (!plan.ok()) return false;
    result_.max_joint_speed_ratio = std::max(result_.max_joint_speed_ratio, plan.max_speed_ratio);
    result_.max_joint_accel_ratio = std::max(result_.max_joint_accel_ratio, plan.max_acceleration_ratio);
    if (verbose_)
      std::fprintf(stderr,
                   "    move: %s (%s), %d legs, T %.3f s, speed ratio %.3f, accel ratio %.3f, %zu samples\n",
                   to_string(plan.kind), to_string(plan.reason), plan.legs, plan.duration,
                   plan.max_speed_ratio, plan.max_acceleration_ratio, plan.q.size());
    count_move(plan, chain_.forward(q_), s.goal, q_);
    execute_samples(plan.time, plan.q);
    return true;
  }

  // ---------------------------------------------------------------------------
  // Servo: twist in frame A → base (adjoint) → DLS step at the servo rate
  std::string execute_servo(const TwistSegmentd& s, CycleState st, Attempt& a) {
    const Twistd V = s.base_twist();  // Ad(base_T_A)·V_A; pure translation
    const int n = std::max(1, static_cast<int>(std::ceil(s.duration / dt_ - 1e-9)));
    const double t_begin = t_;
    if (st == CycleState::Slicing) {  // the jaw enters the gap the probe opened
      gap_t0_ = t_;
      gap_y0_ = chain_.forward(q_).translation().y();
      gap_nominal_ = 0;
    }
    // the nominal along-belt motion relative to the belt, from the plan (slide: a little faster)
    const double plan_rel =
        (s.base_T_frame.linear() * s.twist.linear()).y() - last_perception_.conveyor->velocity.y();
    const bool in_gap = st == CycleState::Slicing || st == CycleState::MovingDown ||
                        st == CycleState::SlidingNotch || st == CycleState::Grasping;
    for (int k = 1; k <= n; ++k) {
      const double step = k == n ? s.duration - dt_ * (n - 1) : dt_;
      if (step <= 0) break;
      const auto r = servo_->step(q_, V, step);
      if (r.status == ServoStatus::HaltedAtJointLimit || r.status == ServoStatus::HaltedAtSingularity ||
          r.status == ServoStatus::RejectedInput)
        return std::string("servo halted: ") + to_string(r.status);
      q_ = r.next_position;
      t_ += step;
      record(r.joint_velocity, q_);
      result_.max_joint_speed_ratio =
          std::max(result_.max_joint_speed_ratio,
                   (r.joint_velocity.cwiseAbs().array() / chain_.limits().max_velocity.array()).maxCoeff());
      if (in_gap) {
        const double y = chain_.forward(q_).translation().y();
        const double rel =
            (y - gap_y0_) - scene_.belt.speed * (t_ - gap_t0_) - gap_nominal_ - plan_rel * (t_ - t_begin);
        a.drift = std::abs(rel) > std::abs(a.drift) ? rel : a.drift;
      }
    }
    if (in_gap) gap_nominal_ += plan_rel * (t_ - t_begin);
    if (in_gap && std::abs(a.drift) > cfg_.max_drift) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "stack slicing: jaw drifted %.2f mm against the belt (> %.2f mm) in %s",
                    1e3 * a.drift, 1e3 * cfg_.max_drift, st == CycleState::Slicing ? "the slice" : "the gap");
      return buf;
    }
    if (st == CycleState::Probing) {
      const double face = chain_.forward(q_).translation().y();
      a.deformation = face - (notch_y(t_) - scene_.line.envelope_thickness / 2);
      if (a.deformation < cfg_.min_deformation || a.deformation > cfg_.max_deformation) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "notch probing: deformation %.1f mm outside [%.1f, %.1f] mm",
                      1e3 * a.deformation, 1e3 * cfg_.min_deformation, 1e3 * cfg_.max_deformation);
        return buf;
      }
    }
    if (st == CycleState::Grasping && close_time_ > s.duration)
      return "stack pickup: the gripper had not reached full force when the lift began";
    return {};
  }

  /// Touchdown (end of the down move, t1): the jaw must come down behind the notch and
  /// touch only the part that sticks out.
  std::string judge_touchdown(Attempt& a) const {
    const Eigen::Vector3d tcp = chain_.forward(q_).translation();
    a.touchdown_gap = (notch_y(t_) - scene_.line.envelope_thickness / 2) - tcp.y();
    a.edge_into_line = tcp.x() - line_near_x();
    char buf[160];
    if (a.touchdown_gap < 0) {
      std::snprintf(buf, sizeof buf, "notch probing: jaw came down %.1f mm past the notch's rear face",
                    -1e3 * a.touchdown_gap);
      return buf;
    }
    if (a.edge_into_line > cfg_.max_into_line) {
      std::snprintf(buf, sizeof buf, "notch probing: jaw edge %.1f mm over the line (lands on envelopes)",
                    1e3 * a.edge_into_line);
      return buf;
    }
    if (a.edge_into_line < -(scene_.line.l_notch - cfg_.min_notch_overlap)) {
      std::snprintf(buf, sizeof buf, "notch probing: jaw edge only %.1f mm into the protrusion",
                    1e3 * (scene_.line.l_notch + a.edge_into_line));
      return buf;
    }
    return {};
  }

  /// The pneumatic gripper's closing time for this pick; it closes during the grasp
  /// servo (matched motion) and is judged there.
  void draw_close_time() {
    std::uniform_real_distribution<double> u(cfg_.gripper_close_min, cfg_.gripper_close_max);
    close_time_ = u(rng_);
  }

  void record(const JointVector& qdot, const JointVector& q) {
    if (!track_) return;
    if (!result_.trace.empty() && t_ - result_.trace.back().t < 0.02 - 1e-9) {
      Sample& s = result_.trace.back();
      for (int i = 0; i < 6; ++i)
        if (std::abs(qdot(i)) > std::abs(s.qdot(i))) s.qdot(i) = qdot(i);
      return;
    }
    result_.trace.push_back({t_, chain_.forward(q).translation(), qdot});
  }

  void finish_attempt(Attempt& a) {
    if (a.success) ++result_.placed_so_far;
    result_.attempts.push_back(a);
    track_ = false;
    if (progress_) progress_(result_, a);
  }

  Config cfg_;
  Timing timing_;
  std::mt19937_64 rng_;
  std::uint64_t seed_;
  SerialChain<6, double> chain_;
  UrInverseKinematics<double> ik_;
  std::optional<Servo<6, double>> servo_;
  RgbdRenderer renderer_;
  CameraFile cam_;
  HardwareNotchDetectord detector_;
  ConveyorEstimatord estimator_;
  NotchDetectiond det_;
  RgbdFrame frame_;
  CellScene scene_;
  CycleParamsd params_;
  TransferParamsd transfer_;
  PerceptionInputd last_perception_;
  std::function<void(const RunResult&, const Attempt&)> progress_;
  RunResult result_;
  JointVector q_ = JointVector::Zero();
  double t_ = 0, dt_ = 0.002, t_view_end_ = 0, last_move_bound_ = 0;
  double truth_thickness_ = 0, booked_ = 0, true_filled_ = 0;
  double close_time_ = 0, gap_t0_ = 0, gap_y0_ = 0, gap_nominal_ = 0;
  double t_report_ = -1;  ///< s, the time of the next cycle step when ≥ 0 (a blended hover leg)
  bool line_valid_ = false, track_ = true;
  /// Legs of a blended sequence already executed, waiting for the cycle's command.
  struct PendingLeg {
    CycleState state;
    Posed goal;
    double t_begin, t_end;  ///< s, absolute: from the previous leg's handover to this one's
    double bound;           ///< s, its velocity-only bound
  };
  std::vector<PendingLeg> pending_;
  bool verbose_ = std::getenv("CELLSIM_VERBOSE") != nullptr;
};

}  // namespace cellsim
