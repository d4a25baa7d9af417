// One run of the simulated cell: one belt speed, one timing mode, until the box holds
// Config::stacks_per_box stacks. The cell is the integrator's loop of docs/execution.md:
//   SimulatedCamera (FrameSource) → FramePerception → PickCycle → MotionExecutor
//   → SimulatedRobot (RobotInterface), SimulatedGripper (GripperInterface);
// this file adds the world (the belt and the line of stacks, a function of simulated
// time), the judging of each pick from the jaw's geometry against the true notch, and
// the bookkeeping of the report.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <stackpick/kinematics/ur.hpp>
#include <stackpick/kinematics/ur_ik.hpp>
#include <functional>

#include <stackpick/execution/motion_executor.hpp>
#include <stackpick/execution/simulated.hpp>
#include <stackpick/pick/cycle.hpp>
#include <stackpick/pick/synchronised_approach.hpp>

#include "cell_config.hpp"
#include "cell_setup.hpp"
#include "pick_judging.hpp"
#include "frame_perception.hpp"
#include "physics_judge.hpp"
#include "sim_camera.hpp"

namespace cellsim {

using namespace stackpick;
using JointVector = Eigen::Matrix<double, 6, 1>;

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
  std::array<double, kCycleStateCount> state_time{};  ///< s spent executing each CycleState's commands
  /// s, per CycleState: the moves' velocity-only bound max_i |Δq_i| / v_max,i (what they
  /// would take at infinite joint acceleration along the best path)
  std::array<double, kCycleStateCount> state_bound{};
  double max_joint_speed_ratio = 0;  ///< largest |q̇_i| / limit_i during the attempt
  /// the physics judge's first finding during the attempt (physics_judge.hpp), empty: none
  std::string judge_failure;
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
  DescentMode descent = DescentMode::BeltSynchronised;  ///< how the final descent was flown
  JudgeStats judge;                   ///< the physics judge's measurements (physics_judge.hpp)
  std::vector<std::string> findings;  ///< every collision and grip finding, with the state it was in
  /// largest |q̇_i| / limit_i and |q̈_i| / joint acceleration limit over every sample of the
  /// moves (the executor's trajectories; the servo phases' velocity steps are reported apart)
  double sampled_joint_speed_ratio = 0;
  double sampled_joint_accel_ratio = 0;
  std::string sampled_joint_accel_where;  ///< when and in which state the largest one was sampled
  double servo_joint_accel_ratio = 0;     ///< the same over the servo phases' samples (velocity steps)
};

/// The simulated cell for one run: the world, the judge and the bookkeeping around the
/// integrator's loop (PickCycle + MotionExecutor + the simulated interfaces).
class CellRun {
 public:
  CellRun(const Config& cfg, double speed, Timing timing, std::uint64_t seed,
          std::function<void(const RunResult&, const Attempt&)> progress)
      : cfg_(cfg),
        timing_(timing),
        rng_(seed),
        seed_(seed),
        ik_(ur10_with_tool(cfg)),
        params_(cycle_params(cfg, timing)),
        exec_(ik_, executor_params(cfg, timing)),
        camera_(scene_, cfg.fps, 0.0, seed),
        perception_(camera_.renderer().camera_file()),
        progress_(std::move(progress)),
        judge_(ik_.chain(), gripper_geometry(cfg), params_.box) {
    scene_.belt.speed = speed;
    result_.speed = speed;
    result_.timing = timing;
    robot_.emplace(start_joints(ik_, params_));
    gripper_.open_time = cfg.gripper_open_time;
    result_.descent = cfg.descent;
    judge_.set_world(scene_, camera_.renderer().camera_file().world_T_camera, 0.0, -1, 0.0);
  }

  RunResult run() {
    PickCycled cycle(params_);
    ExecutorOutputd ex;
    ex.robot.tool = ik_.chain().forward(robot_->read().q);
    CycleState state = CycleState::Idle;
    std::uint32_t started = 0, judged = 0;
    double t = 0, t_state = 0, t_at_start = 0, t_pick_end = 0, retry_at = 0;
    int refusals = 0, late_in_row = 0, frames_in_window = 0;
    int window = 0;    // 0: no line yet, 1: frames arriving, 2: perception done
    long stalled = 0;  // iterations without time advancing
    bool have_attempt = false;
    PerceptionInputd seen;
    const int n_frames = static_cast<int>(std::lround(cfg_.perception_window * cfg_.fps));
    for (long guard = 0; guard < 20000000; ++guard) {
      robot_->advance(t);
      gripper_.advance(t);
      const JointStated js = robot_->read();
      const Eigen::Vector3d tcp = ik_.chain().forward(js.q).translation();
      if (track_) record(t, tcp, js.qdot);
      note(judge_.sample(t, js.q, state), state, t);
      sample_limits(t, js, state);
      // world: a new line on the belt for each wait at P_start (start_window), its frames
      auto start_window = [&] {
        note(judge_.flush(), state, t);
        spawn_line(t);
        judge_.set_world(scene_, camera_.renderer().camera_file().world_T_camera, true_filled_, 0,
                         scene_.line.envelopes_per_stack * scene_.line.envelope_thickness);
        seen = PerceptionInputd{};  // a new line: nothing seen of it yet
        perception_.reset();
        camera_.start(t_view_end_ - (n_frames - 1) / cfg_.fps);
        window = 1;
        frames_in_window = 0;
      };
      Framed frame;
      if (window == 1 && camera_.poll(t, frame)) {
        perception_.add(frame);
        ++result_.frames;
        if (const auto& e = perception_.estimator().estimate())
          result_.velocity.push_back({frame.timestamp, e->velocity.speed, scene_.belt.speed});
        if (result_.overlay.empty()) draw_overlay();
        if (++frames_in_window == n_frames) {
          seen = perception_.result(t_view_end_);
          if (seen.notch) last_perception_ = seen;
          truth_thickness_ = scene_.line.envelopes_per_stack * scene_.line.envelope_thickness;
          window = 2;
          retry_at = t;
        }
      }
      // judge the command that just completed (from the true geometry)
      RobotStated robot = ex.robot;
      if (robot.completed_command != 0 && robot.completed_command == started && judged != started) {
        judged = started;
        note(judge_.flush(), state, t);
        std::string failure = judge(state, tcp, t, cur_);
        if (failure.empty() && cfg_.physics_verdict && have_attempt && traits(state).in_pick &&
            !book_.pending.empty())
          failure = book_.pending;
        book_.pending.clear();
        if (!failure.empty() && traits(state).in_pick) {
          robot.failed_command = started;
          cur_.failure = failure;
          cur_.success = false;
        }
      }
      if (ex.failure != ExecutionFailure::None && ex.robot.failed_command == started && judged != started) {
        judged = started;
        if (!traits(state).in_pick) {
          result_.fault = std::string("motion: ") + to_string(ex.failure) + " in state " + to_string(state);
          break;
        }
        cur_.failure = std::string("motion: ") + to_string(ex.failure) + " in state " + to_string(state);
        if (ex.failure == ExecutionFailure::Collision && !exec_.leg_plans().empty())
          cur_.failure += " (" + exec_.leg_plans().back().clearance.closest_pair + ", no repair clears it)";
        cur_.success = false;
      }
      const bool offer = window == 2 && t >= retry_at - 1e-12;
      robot.gripper_closed = gripper_.read().closed;
      CycleInputd in{t, offer ? seen : PerceptionInputd{}, robot};
      in.descent_time = sync_.duration;  // the executor's descent (prepare_command())
      CycleOutputd out = cycle.step(in);
      // bookkeeping of the state that ended
      if (out.state != state) {
        if (have_attempt && state != CycleState::WaitingForStack)
          cur_.state_time[static_cast<std::size_t>(state)] += t - t_state;
        if (state == CycleState::Lifting) t_pick_end = t;
        if (out.state == CycleState::Lifting) closed_at_lift_ = gripper_.read().closed;
        if (state == CycleState::Descending) late_in_row = 0;
        if (state == CycleState::Releasing && out.event == CycleEvent::StackPlaced) cur_.success = true;
        if (state == CycleState::MovingToStart &&
            (out.state == CycleState::WaitingForStack || out.state == CycleState::Finished)) {
          t_at_start = t;
          if (have_attempt) {
            if (cur_.success) {
              cur_.t_pick_end = t_pick_end;
              cur_.t_place_end = t;
              cur_.pick_time = t_pick_end - cur_.t_plan;
              cur_.place_time = t - t_pick_end;
            }
            finish_attempt(cur_);
            have_attempt = false;
            book_.open = false;
            if (result_.placed_so_far >= cfg_.stacks_per_box) break;
          }
        }
        if (out.state == CycleState::WaitingForStack) start_window();
        state = out.state;
        t_state = t;
      }
      if (out.event == CycleEvent::Planned) {
        cur_ = Attempt();
        cur_.index = static_cast<int>(result_.attempts.size());
        cur_.t_plan = t;
        cur_.wait_for_stack = std::max(0.0, t - t_at_start);
        fill_perception_errors(cur_);
        judge_.new_attempt();
        book_.pending.clear();
        book_.open_pick();
        have_attempt = true;
        refusals = 0;
        no_stack_ = 0;
        track_ = cur_.index == 0;
      } else if (out.event == CycleEvent::Late) {
        have_attempt = false;  // abandoned before touching anything: re-planned, not a failed pick
        book_.open = false;
        if (++late_in_row > 3) {
          result_.fault =
              "the hover move cannot reach the touchdown by t1 (four late hover moves in a row): raise "
              "fast_lead_time";
          break;
        }
      } else if (offer && (out.event == CycleEvent::InterceptRefused || out.event == CycleEvent::NoStack)) {
        // refused: wait a little with the same estimate; look at a new line after a few tries
        retry_at = t + 0.2;
        if (out.event == CycleEvent::NoStack) ++no_stack_;
        if (++refusals % 4 == 0) start_window();
        if (refusals > 40) {
          // an empty window is "no stack seen", never the last planning result of an earlier line
          result_.fault = no_stack_ == refusals
                              ? std::string("no stack seen in ") + std::to_string(refusals / 4) +
                                    " perception windows (no notch, belt estimate or stack thickness)"
                              : std::string("no plan possible: ") + to_string(out.intercept);
          break;
        }
      } else if (out.event == CycleEvent::StackTooThick) {
        char buf[200];
        const auto& fill = cycle.box_fill();
        std::snprintf(
            buf, sizeof buf,
            "box: the next stack (measured %.1f mm, packed %.1f mm) does not fit the %.1f mm left; the "
            "booked fill is %.1f mm over the truth",
            1e3 * *seen.stack_thickness, 1e3 * fill.packed_length(*seen.stack_thickness),
            1e3 * fill.room_left(), 1e3 * (booked_ - true_filled_));
        result_.fault = buf;
        break;
      } else if (out.event == CycleEvent::StackPlaced) {
        cur_.thickness_true = truth_thickness_;
        booked_ = cycle.filled_length();
        true_filled_ += cycle.box_fill().packed_length(truth_thickness_);
        note(judge_.flush(), state, t);  // the box holds one more stack from now on
        judge_.set_world(scene_, camera_.renderer().camera_file().world_T_camera, true_filled_, 0,
                         truth_thickness_);
        cur_.box_error = booked_ - true_filled_;
        cur_.gap_error = cycle.box_fill().packed_length(cur_.thickness_measured) -
                         cycle.box_fill().packed_length(truth_thickness_);
      }
      if (out.state == CycleState::Finished || out.state == CycleState::Fault) {
        if (out.state == CycleState::Fault && result_.fault.empty())
          result_.fault = "three failed picks in a row";
        if (have_attempt && !cur_.success) finish_attempt(cur_);
        break;
      }
      if (out.command.id != started && out.command.gripper == GripperAction::Close) {
        std::uniform_real_distribution<double> u(cfg_.gripper_close_min, cfg_.gripper_close_max);
        gripper_.close_time = u(rng_);
      }
      if (out.command.id != started &&
          state == CycleState::Slicing) {  // the jaw enters the gap the probe opened
        gap_t0_ = t;
        gap_y0_ = tcp.y();
        gap_nominal_ = 0;
        drift_state_ = CycleState::Idle;
      }
      const bool new_command = out.command.id != started;
      prepare_command(cfg_, out, cycle.intercept_plan(), judge_, exec_, new_command, ik_, js.q, sync_);
      ex = exec_.step(ExecutorInputd{t, js, gripper_.read()}, out);
      robot_->send(ex.command);
      gripper_.command(ex.gripper);
      if (new_command) {
        started = out.command.id;
        if (out.command.type == CommandType::MoveLinear && ex.failure == ExecutionFailure::None)
          count_move(state);
        if (state == CycleState::MovingToHover && have_attempt && ex.motion_start > t) {
          // a hover sequence timed to end at t1 holds at P_start first: that is the wait
          cur_.state_time[static_cast<std::size_t>(CycleState::WaitingToDescend)] += ex.motion_start - t;
          t_state = ex.motion_start;
        }
      }
      if (in_gap(state)) track_drift(state, out.command.servo, t, tcp);
      double t_next = ex.next_time;
      if (window == 1) t_next = std::min(t_next, std::max(t, camera_.next_arrival()));
      if (!(t_next > t) && !new_command && ex.robot.completed_command == robot.completed_command &&
          ex.robot.failed_command == robot.failed_command && window != 1)
        t_next = t + exec_.params().control_period;  // nothing new at this time: move on
      if (t_next > t) {
        stalled = 0;
      } else if (++stalled > 100000) {
        result_.fault =
            std::string("simulation stalled at t = ") + std::to_string(t) + " s in state " + to_string(state);
        break;
      }
      t = std::max(t, t_next);
    }
    const ExecutionStatsd& st = exec_.stats();
    result_.joint_moves = st.joint_space_fallbacks;
    result_.via_moves = st.via_point_moves;
    result_.max_joint_speed_ratio = st.max_speed_ratio;
    result_.max_joint_accel_ratio = st.max_acceleration_ratio;
    result_.blends = st.blended_sequences;
    result_.blended_waypoints = st.blended_waypoints;
    result_.blend_saved = st.blend_saved;
    result_.max_blend_distance = st.max_blend_distance;
    note(judge_.flush(), state, t);
    result_.judge = judge_.stats();
    result_.placed = static_cast<int>(std::count_if(result_.attempts.begin(), result_.attempts.end(),
                                                    [](const Attempt& a) { return a.success; }));
    result_.finished = result_.placed >= cfg_.stacks_per_box && result_.fault.empty();
    result_.sim_time = t;
    result_.findings = std::move(book_.findings);
    return std::move(result_);
  }

 private:
  // ---------------------------------------------------------------------------
  // World
  void spawn_line(double t) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const double y_lead = cfg_.spawn_y + cfg_.spawn_jitter * u(rng_);
    // thesis timing: the arm waits at P_start for the frames; joint-limit timing: the
    // frames are the 1 s before it arrived (the camera streams, the arm is out of view)
    t_view_end_ = t + (timing_ == Timing::Thesis ? cfg_.perception_window : 0.0);
    scene_.line.stacks = cfg_.line_stacks;
    scene_.line.leading_y = y_lead - scene_.belt.speed * t_view_end_;
    scene_.line.variation_seed = seed_ * 7919u + static_cast<std::uint64_t>(result_.attempts.size()) + 1u;
  }

  /// m, y_W of notch 0's mid-plane at time t (exact, from the scene's definition).
  double notch_y(double t) const {
    const auto& L = scene_.line;
    return leading_face_y(scene_, t) - L.envelopes_per_stack * L.envelope_thickness +
           L.envelope_thickness / 2;
  }
  double notch_x() const {
    return scene_.line.center_x - scene_.line.envelope_width / 2 - scene_.line.l_notch / 2;
  }
  double line_near_x() const { return scene_.line.center_x - scene_.line.envelope_width / 2; }

  // ---------------------------------------------------------------------------
  // Judge (docs/cell-sim.md "Judging a pick"): the completed command's state, from the truth
  static bool in_gap(CycleState st) {
    return st == CycleState::Slicing || st == CycleState::MovingDown || st == CycleState::SlidingNotch ||
           st == CycleState::Grasping;
  }

  /// The relative jaw–belt drift along the belt while in the gap, per servo sample.
  void track_drift(CycleState st, const TwistSegmentd& s, double t, const Eigen::Vector3d& tcp) {
    const double plan_rel =
        (s.base_T_frame.linear() * s.twist.linear()).y() - last_perception_.conveyor->velocity.y();
    if (st != drift_state_) {  // a new phase: book the previous one's nominal travel
      if (in_gap(drift_state_)) gap_nominal_ += drift_rel_ * (t - drift_t0_);
      drift_state_ = st;
      drift_t0_ = t;
      drift_rel_ = plan_rel;
    }
    const double rel =
        (tcp.y() - gap_y0_) - scene_.belt.speed * (t - gap_t0_) - gap_nominal_ - plan_rel * (t - drift_t0_);
    cur_.drift = std::abs(rel) > std::abs(cur_.drift) ? rel : cur_.drift;
  }

  std::string judge(CycleState st, const Eigen::Vector3d& tcp, double t, Attempt& a) {
    PickMeasures m{a.touchdown_gap, a.edge_into_line, a.deformation};
    const std::string geometry =
        judge_pick_geometry(cfg_, scene_.line, st, tcp, notch_y(t), closed_at_lift_, m);
    a.touchdown_gap = m.touchdown_gap;
    a.edge_into_line = m.edge_into_line;
    a.deformation = m.deformation;
    if (!geometry.empty()) return geometry;
    char buf[160];
    if (in_gap(st) && std::abs(a.drift) > cfg_.max_drift) {
      std::snprintf(buf, sizeof buf, "stack slicing: jaw drifted %.2f mm against the belt (> %.2f mm) in %s",
                    1e3 * a.drift, 1e3 * cfg_.max_drift, st == CycleState::Slicing ? "the slice" : "the gap");
      return buf;
    }
    return {};
  }

  // ---------------------------------------------------------------------------
  // Physics judge (physics_judge.hpp)

  /// Books a judge finding made while @p st ran.
  void note(const std::string& finding, CycleState st, double t) {
    book_.note(finding, st, t, cfg_.physics_verdict);
    if (book_.open && cur_.judge_failure.empty()) cur_.judge_failure = book_.verdict;
  }

  /// Joint speed and acceleration against the limits on every sample.
  // The sampled joint limits. The robot moves linearly between its setpoints, one per
  // control period, so its acceleration is the change of slope at each setpoint spread
  // over a period: the second divided difference of q over samples at least one period
  // apart. The simulation also stops at events between setpoints (perception, gripper);
  // a difference over such a sample would spread one slope change over less than a
  // period and over-read it (by 4/3 for a 1 ms event inside a 2 ms period).
  void sample_limits(double t, const JointStated& js, CycleState st) {
    const auto& vmax = ik_.chain().limits().max_velocity;
    const double acc = timing_ == Timing::Fast ? cfg_.fast_joint_acceleration : cfg_.joint_acceleration;
    const bool servo = traits(st).motion == MotionKind::Servo;
    // the speed over the same samples: an event a fraction of a microsecond after the last
    // one is no control period, its q̇ a setpoint segment's slope over that sliver
    if (!servo && (grid_n_ == 0 || t > grid_t_[0] + 1e-6))
      for (int i = 0; i < 6; ++i)
        result_.sampled_joint_speed_ratio =
            std::max(result_.sampled_joint_speed_ratio, std::abs(js.qdot(i)) / vmax(i));
    const double period = exec_.params().control_period;
    if (grid_n_ > 0 && t < grid_t_[0] + period * (1 - 1e-6)) return;
    // shift in: grid_[0] is the newest sample
    grid_t_[2] = grid_t_[1], grid_q_[2] = grid_q_[1], grid_servo_[2] = grid_servo_[1];
    grid_t_[1] = grid_t_[0], grid_q_[1] = grid_q_[0], grid_servo_[1] = grid_servo_[0];
    grid_t_[0] = t, grid_q_[0] = js.q, grid_servo_[0] = servo;
    grid_n_ = std::min(grid_n_ + 1, 3);
    if (grid_n_ < 3) return;
    const double d1 = grid_t_[1] - grid_t_[2], d2 = grid_t_[0] - grid_t_[1];
    const JointVector slope1 = (grid_q_[1] - grid_q_[2]) / d1, slope2 = (grid_q_[0] - grid_q_[1]) / d2;
    const double a = (2.0 * (slope2 - slope1) / (d1 + d2)).cwiseAbs().maxCoeff() / acc;
    const bool in_servo = grid_servo_[0] || grid_servo_[1] || grid_servo_[2];
    double& r = in_servo ? result_.servo_joint_accel_ratio : result_.sampled_joint_accel_ratio;
    if (a > r && !in_servo) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "t = %.3f s, %s", grid_t_[1], to_string(st));
      result_.sampled_joint_accel_where = buf;
    }
    r = std::max(r, a);
  }

  // ---------------------------------------------------------------------------
  // Bookkeeping
  void fill_perception_errors(Attempt& a) const {
    if (!last_perception_.notch) return;
    const auto& n = *last_perception_.notch;
    a.notch_error_along = n.position.y() - notch_y(n.time);
    a.notch_error_across = n.position.x() - notch_x();
    a.notch_error = std::hypot(a.notch_error_along, a.notch_error_across);
    a.speed_est = last_perception_.conveyor->velocity.norm();
    a.speed_true = scene_.belt.speed;
    a.thickness_measured = *last_perception_.stack_thickness;
    a.thickness_true = truth_thickness_;
  }

  /// The started move's velocity-only bound per state and the joint-space sweep's dip below its ends.
  void count_move(CycleState st) {
    const auto& legs = exec_.leg_plans();
    const std::size_t k = static_cast<std::size_t>(exec_.active_leg());
    if (k >= legs.size() || legs[k].q.empty()) return;
    const TransferPland& plan = legs[k];
    const JointVector q_from = k == 0 ? exec_.trajectory_start() : legs[k - 1].q.back();
    const JointVector dq = (plan.q.back() - q_from).cwiseAbs();
    cur_.state_bound[static_cast<std::size_t>(st)] +=
        (dq.array() / ik_.chain().limits().max_velocity.array()).maxCoeff();
    if (plan.kind != TransferKind::JointSpace) return;
    const double z_low = std::min(ik_.chain().forward(q_from).translation().z(),
                                  ik_.chain().forward(plan.q.back()).translation().z());
    for (std::size_t i = 0; i < plan.q.size(); i += 10)
      result_.joint_sweep_dip =
          std::max(result_.joint_sweep_dip, z_low - ik_.chain().forward(plan.q[i]).translation().z());
  }

  void draw_overlay() {
    const RgbdFrame& fr = camera_.last();
    const NotchDetectiond& det = perception_.detection();
    cv::Mat img = fr.color.clone();
    for (const auto& r : det.stack_pixel_boxes)
      cv::rectangle(img, cv::Rect(r[0], r[1], r[2], r[3]), cv::Scalar(0, 255, 0), 2);
    for (const auto& n : fr.truth.notches)
      cv::drawMarker(img, cv::Point(int(std::lround(n.pixel.x())), int(std::lround(n.pixel.y()))),
                     cv::Scalar(0, 0, 255), cv::MARKER_CROSS, 14, 2);
    for (const auto& n : det.notches)
      cv::circle(img, cv::Point(int(std::lround(n.pixel.x())), int(std::lround(n.pixel.y()))), 12,
                 cv::Scalar(0, 255, 255), 2);
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "belt %.3f m/s  t = %.3f s  detected (yellow circles): %zu  truth (red crosses): %zu",
                  scene_.belt.speed, fr.timestamp, det.notches.size(), fr.truth.notches.size());
    cv::putText(img, buf, {20, 40}, cv::FONT_HERSHEY_SIMPLEX, 0.8, cv::Scalar(255, 255, 255), 2);
    result_.overlay = img;
  }

  void record(double t, const Eigen::Vector3d& tcp, const JointVector& qdot) {
    if (!result_.trace.empty() && t - result_.trace.back().t < 0.02 - 1e-9) {
      Sample& s = result_.trace.back();
      for (int i = 0; i < 6; ++i)
        if (std::abs(qdot(i)) > std::abs(s.qdot(i))) s.qdot(i) = qdot(i);
      return;
    }
    result_.trace.push_back({t, tcp, qdot});
  }

  void finish_attempt(Attempt& a) {
    if (!a.judge_failure.empty()) {  // a collision or a slip fails the pick even after the release
      a.success = false;
      if (a.failure.empty()) a.failure = a.judge_failure;
    }
    if (a.success) ++result_.placed_so_far;
    result_.attempts.push_back(a);
    track_ = false;
    if (progress_) progress_(result_, a);
  }

  Config cfg_;
  Timing timing_;
  std::mt19937_64 rng_;
  std::uint64_t seed_;
  UrInverseKinematics<double> ik_;
  CycleParamsd params_;
  MotionExecutord exec_;
  CellScene scene_;
  std::optional<SimulatedRobotd> robot_;
  SimulatedGripperd gripper_;
  SimulatedCamera camera_;
  FramePerception perception_;
  std::function<void(const RunResult&, const Attempt&)> progress_;
  RunResult result_;
  Attempt cur_;
  PerceptionInputd last_perception_;
  double t_view_end_ = 0, truth_thickness_ = 0, booked_ = 0, true_filled_ = 0;
  double gap_t0_ = 0, gap_y0_ = 0, gap_nominal_ = 0, drift_t0_ = 0, drift_rel_ = 0;
  CycleState drift_state_ = CycleState::Idle;
  bool track_ = true;
  PhysicsJudge judge_;
  DescentSync sync_;  // the descent timing of the current hover chain (prepare_command())
  FindingBook book_;  // the judge's findings, the running command's first, the open pick's verdict
  bool closed_at_lift_ = false;
  int no_stack_ = 0;
  // the last three samples at least a control period apart, newest first (sample_limits)
  std::array<double, 3> grid_t_{};
  std::array<JointVector, 3> grid_q_{JointVector::Zero(), JointVector::Zero(), JointVector::Zero()};
  std::array<bool, 3> grid_servo_{};
  int grid_n_ = 0;
};

}  // namespace cellsim
