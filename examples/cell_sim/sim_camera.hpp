// The cell's camera as a stackpick::FrameSource: sim::RgbdRenderer renders the scene at
// the frame's capture time; the frame arrives `latency` seconds later (a RealSense D4xx
// colour stream: ≈ 66 ms at 30 fps, docs/execution.md), stamped with its capture time.
#pragma once

#include <cstdint>

#include <stackpick/execution/interfaces.hpp>
#include <stackpick/sim/renderer.hpp>

namespace cellsim {

class SimulatedCamera : public stackpick::FrameSource<double> {
 public:
  /// @param scene the world, read at each capture time; @param seed the sensor noise's
  SimulatedCamera(const stackpick::CellScene& scene, double fps, double latency, std::uint64_t seed)
      : scene_(scene), fps_(fps), latency_(latency), seed_(seed) {}

  /// Frames are captured every 1/fps from @p t_first on (earlier ones are not rendered).
  void start(double t_first) {
    first_ = next_ = t_first;
    k_ = 0;
    started_ = true;
  }

  bool poll(double now, stackpick::Frame<double>& f) override {
    if (!started_ || now + 1e-9 < next_ + latency_) return false;
    renderer_.render(scene_, next_, seed_ * 1000003u + index_ + 1u, frame_);
    f.timestamp = next_;
    f.latency = latency_;
    f.index = index_++;
    f.color = view(frame_.color, stackpick::PixelFormat::Bgr8);
    f.depth = view(frame_.depth, stackpick::PixelFormat::Depth16);
    f.depth_scale = renderer_.camera_file().depth_scale;
    next_ = first_ + static_cast<double>(++k_) / fps_;
    return true;
  }

  const stackpick::RgbdRenderer& renderer() const { return renderer_; }  ///< the rig
  const stackpick::RgbdFrame& last() const { return frame_; }  ///< the last rendered frame, with its truth
  std::uint64_t frames() const { return index_; }              ///< frames rendered

 private:
  static stackpick::ImageView view(const cv::Mat& m, stackpick::PixelFormat fmt) {
    stackpick::ImageView v;
    v.data = m.data;
    v.width = m.cols;
    v.height = m.rows;
    v.stride = m.step[0];
    v.format = fmt;
    return v;
  }
  const stackpick::CellScene& scene_;
  stackpick::RgbdRenderer renderer_;
  stackpick::RgbdFrame frame_;

 public:
  /// The next capture time (after start()).
  double next_capture() const { return next_; }
  /// The next arrival time (after start()).
  double next_arrival() const { return next_ + latency_; }

 private:
  double fps_, latency_, next_ = 0, first_ = 0;
  bool started_ = false;
  int k_ = 0;
  std::uint64_t seed_, index_ = 0;
};

}  // namespace cellsim
