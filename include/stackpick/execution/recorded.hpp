/**
 * @file
 * @brief A recorded run: wrappers that log what the robot, the gripper and the camera
 * reported and what was sent to them, and implementations of the three interfaces that
 * replay such a log (execution/interfaces.hpp). Replaying a run through a fresh cycle and
 * executor reproduces its commands, so a run on the real cell can be examined offline.
 * Recording allocates (it is for tests, debugging and offline analysis, not the real-time loop).
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "stackpick/execution/interfaces.hpp"

namespace stackpick {

/// One control period of a run: what was read and what was sent.
template <typename Scalar_>
struct RecordedPeriod {
  using Scalar = Scalar_;
  JointState<Scalar> joints;                            ///< RobotInterface::read()
  GripperState<Scalar> gripper;                         ///< GripperInterface::read()
  JointCommand<Scalar> command;                         ///< RobotInterface::send()
  GripperAction gripper_command = GripperAction::None;  ///< GripperInterface::command()
};

/// One frame of a run, with its own copy of the images.
template <typename Scalar_>
struct RecordedFrame {
  using Scalar = Scalar_;
  Frame<Scalar> frame;              ///< metadata; its views point into the buffers below
  std::vector<std::uint8_t> color;  ///< the colour image's bytes
  std::vector<std::uint8_t> depth;  ///< the depth image's bytes
};

/// A run: one entry per control period (a period starts with RobotInterface::read()) and the frames.
template <typename Scalar_>
struct RunLog {
  using Scalar = Scalar_;
  std::vector<RecordedPeriod<Scalar>> periods;  ///< in order
  std::vector<RecordedFrame<Scalar>> frames;    ///< in order of arrival
};

/// Records a robot's reads and commands into a RunLog (wraps the real or simulated robot).
template <typename Scalar_>
class RecordingRobot : public RobotInterface<Scalar_> {
 public:
  using Scalar = Scalar_;  ///< float or double
  /// @param[in] inner the robot; @param[in] log where the periods go (both outlive this)
  RecordingRobot(RobotInterface<Scalar>& inner, RunLog<Scalar>& log) : inner_(inner), log_(log) {}
  /// Reads the robot and starts a new period of the log.
  JointState<Scalar> read() override {
    RecordedPeriod<Scalar> p;
    p.joints = inner_.read();
    log_.periods.push_back(p);
    return p.joints;
  }
  /// Sends and logs the command.
  void send(const JointCommand<Scalar>& c) override {
    if (!log_.periods.empty()) log_.periods.back().command = c;
    inner_.send(c);
  }

 private:
  RobotInterface<Scalar>& inner_;
  RunLog<Scalar>& log_;
};

/// Records a gripper's state and commands into the current period of a RunLog.
template <typename Scalar_>
class RecordingGripper : public GripperInterface<Scalar_> {
 public:
  using Scalar = Scalar_;  ///< float or double
  /// @param[in] inner the gripper; @param[in] log the robot's log (read the robot first in each period)
  RecordingGripper(GripperInterface<Scalar>& inner, RunLog<Scalar>& log) : inner_(inner), log_(log) {}
  /// Commands and logs.
  void command(GripperAction a) override {
    if (!log_.periods.empty()) log_.periods.back().gripper_command = a;
    inner_.command(a);
  }
  /// Reads and logs.
  GripperState<Scalar> read() override {
    const GripperState<Scalar> s = inner_.read();
    if (!log_.periods.empty()) log_.periods.back().gripper = s;
    return s;
  }

 private:
  GripperInterface<Scalar>& inner_;
  RunLog<Scalar>& log_;
};

/// Copies @p f (its images included) into @p log.
template <typename Scalar>
void record_frame(const Frame<Scalar>& f, RunLog<Scalar>& log) {
  RecordedFrame<Scalar> r;
  r.frame = f;
  auto copy = [](const ImageView& v, std::vector<std::uint8_t>& out) {
    if (v.empty()) return;
    out.assign(v.data, v.data + v.stride * static_cast<std::size_t>(v.height));
  };
  copy(f.color, r.color);
  copy(f.depth, r.depth);
  log.frames.push_back(std::move(r));
}

/// Replays a RunLog's robot: read() returns the recorded states period by period; what
/// the replayed loop sends is kept for comparison (sent()).
template <typename Scalar_>
class ReplayRobot : public RobotInterface<Scalar_> {
 public:
  using Scalar = Scalar_;  ///< float or double
  /// @param[in] log the recorded run (outlives this)
  explicit ReplayRobot(const RunLog<Scalar>& log) : log_(log) {}
  /// The next period's joint state (the last one again after the end).
  JointState<Scalar> read() override {
    if (log_.periods.empty()) return {};
    k_ = next_ < log_.periods.size() ? next_++ : log_.periods.size() - 1;
    return log_.periods[k_].joints;
  }
  /// Keeps the command for comparison.
  void send(const JointCommand<Scalar>& c) override { sent_.push_back(c); }
  std::size_t period() const noexcept { return k_; }                   ///< index of the current period
  bool done() const noexcept { return next_ >= log_.periods.size(); }  ///< every period has been read
  const std::vector<JointCommand<Scalar>>& sent() const noexcept {
    return sent_;
  }  ///< commands sent during the replay

 private:
  const RunLog<Scalar>& log_;
  std::size_t next_ = 0, k_ = 0;
  std::vector<JointCommand<Scalar>> sent_;
};

/// Replays a RunLog's gripper, in step with a ReplayRobot.
template <typename Scalar_>
class ReplayGripper : public GripperInterface<Scalar_> {
 public:
  using Scalar = Scalar_;  ///< float or double
  /// @param[in] log the recorded run; @param[in] robot its replayed robot (both outlive this)
  ReplayGripper(const RunLog<Scalar>& log, const ReplayRobot<Scalar>& robot) : log_(log), robot_(robot) {}
  /// Keeps the action for comparison.
  void command(GripperAction a) override { sent_.push_back(a); }
  /// The current period's recorded gripper state.
  GripperState<Scalar> read() override {
    return log_.periods.empty() ? GripperState<Scalar>{} : log_.periods[robot_.period()].gripper;
  }
  const std::vector<GripperAction>& sent() const noexcept {
    return sent_;
  }  ///< actions sent during the replay

 private:
  const RunLog<Scalar>& log_;
  const ReplayRobot<Scalar>& robot_;
  std::vector<GripperAction> sent_;
};

/// Replays a RunLog's frames at their arrival times (timestamp + latency).
template <typename Scalar_>
class ReplayFrames : public FrameSource<Scalar_> {
 public:
  using Scalar = Scalar_;  ///< float or double
  /// @param[in] log the recorded run (outlives this)
  explicit ReplayFrames(const RunLog<Scalar>& log) : log_(log) {}
  /// The next recorded frame if it has arrived by @p now.
  bool poll(Scalar now, Frame<Scalar>& f) override {
    if (next_ >= log_.frames.size()) return false;
    const RecordedFrame<Scalar>& r = log_.frames[next_];
    if (r.frame.timestamp + r.frame.latency > now) return false;
    f = r.frame;
    f.color.data = r.color.empty() ? nullptr : r.color.data();
    f.depth.data = r.depth.empty() ? nullptr : r.depth.data();
    ++next_;
    return true;
  }

 private:
  const RunLog<Scalar>& log_;
  std::size_t next_ = 0;
};

STACKPICK_DOUBLE_ALIAS(RecordedPeriod);
STACKPICK_DOUBLE_ALIAS(RecordedFrame);
STACKPICK_DOUBLE_ALIAS(RunLog);
STACKPICK_DOUBLE_ALIAS(RecordingRobot);
STACKPICK_DOUBLE_ALIAS(RecordingGripper);
STACKPICK_DOUBLE_ALIAS(ReplayRobot);
STACKPICK_DOUBLE_ALIAS(ReplayGripper);
STACKPICK_DOUBLE_ALIAS(ReplayFrames);

}  // namespace stackpick
