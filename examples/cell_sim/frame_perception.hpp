// Frames -> the cycle's perception input (thesis chapter 4): HardwareNotchDetector per
// frame, ConveyorEstimator over a window of frames stamped with their capture times, the
// track of the most downstream notch (notch 0) found by its measurement index, the stack
// thickness as the window's median.
#pragma once

#include <opencv2/core.hpp>

#include <algorithm>
#include <vector>

#include <stackpick/execution/interfaces.hpp>
#include <stackpick/pick/cycle.hpp>
#include <stackpick/pick/from_tracking.hpp>
#include <stackpick/tracking/conveyor_estimator.hpp>
#include <stackpick/vision/camera_file.hpp>
#include <stackpick/vision/hardware_notch_detector.hpp>

namespace cellsim {

class FramePerception {
 public:
  explicit FramePerception(const stackpick::CameraFile& cam)
      : detector_(stackpick::CameraModeld(cam.intrinsics), cam.world_T_camera, cam.depth_scale) {}

  /// Starts a new window (a new line on the belt).
  void reset() {
    estimator_.reset();
    thickness_.clear();
    track0_ = 0;
    last_time_ = 0;
  }

  /// One frame: detection, tracking with the frame's capture timestamp.
  void add(const stackpick::Frame<double>& f) {
    const cv::Mat color(f.color.height, f.color.width, CV_8UC3, const_cast<std::uint8_t*>(f.color.data),
                        f.color.stride);
    const cv::Mat depth(f.depth.height, f.depth.width, CV_16UC1, const_cast<std::uint8_t*>(f.depth.data),
                        f.depth.stride);
    detector_.detect(color, depth, det_);
    meas_.clear();
    for (const auto& d : det_.notches) {
      stackpick::NotchMeasurementd m;
      m.world = d.world;
      meas_.push_back(m);
    }
    estimator_.update(
        stackpick::NotchFramed{f.timestamp, meas_.empty() ? nullptr : meas_.data(), meas_.size()});
    if (!det_.stacks.empty() && !det_.stacks[0].truncated && det_.leading_end_visible)
      thickness_.push_back(det_.stacks[0].thickness);
    track0_ = 0;
    const auto& tr = estimator_.tracker();
    for (std::size_t i = 0; i < tr.association_count(); ++i)
      if (!det_.notches.empty() && tr.associations()[i].measurement_index == 0)
        track0_ = tr.associations()[i].track_id;
    last_time_ = f.timestamp;
  }

  /// The perception input at @p time (default: the last frame's capture time; empty fields: not available).
  stackpick::PerceptionInputd result(double time = -1) const {
    stackpick::PerceptionInputd p;
    const auto& e = estimator_.estimate();
    if (!e || track0_ == 0 || thickness_.empty()) return p;
    const auto pred = estimator_.predict(track0_, time >= 0 ? time : last_time_);
    if (!pred) return p;
    p.notch = stackpick::to_notch_observation(*pred);
    p.conveyor = stackpick::to_conveyor_estimate(e->velocity);
    std::vector<double> t = thickness_;
    std::sort(t.begin(), t.end());
    p.stack_thickness = t[t.size() / 2];
    return p;
  }

  const stackpick::NotchDetectiond& detection() const { return det_; }           ///< the last frame's
  const stackpick::ConveyorEstimatord& estimator() const { return estimator_; }  ///< the tracks

 private:
  stackpick::HardwareNotchDetectord detector_;
  stackpick::ConveyorEstimatord estimator_;
  stackpick::NotchDetectiond det_;
  std::vector<stackpick::NotchMeasurementd> meas_;
  std::vector<double> thickness_;
  std::uint32_t track0_ = 0;
  double last_time_ = 0;
};

}  // namespace cellsim
