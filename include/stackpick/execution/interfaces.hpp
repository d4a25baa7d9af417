/**
 * @file
 * @brief The hardware an integrator connects: a robot arm, a gripper and an RGB-D frame
 * source, as abstract interfaces (docs/execution.md says what a UR RTDE and a RealSense
 * adapter must do). The frame source hands out plain image views, so this header needs
 * no OpenCV; stackpick::sim's cell and the recorded log (execution/recorded.hpp)
 * implement all three.
 *
 * Every call is made from the control loop once per period: an implementation must not
 * block longer than a fraction of the period (buffer in a thread of its own).
 */
#pragma once

#include <cstddef>
#include <cstdint>

#include "stackpick/execution/types.hpp"
#include "stackpick/pick/cycle.hpp"

namespace stackpick {

/// A robot arm with six joints (UR RTDE: getActualQ / servoJ / getSafetyMode).
template <typename Scalar_>
class RobotInterface {
 public:
  using Scalar = Scalar_;  ///< float or double
  virtual ~RobotInterface() = default;
  /// The latest measured joint state and safety status (never blocks).
  virtual JointState<Scalar> read() = 0;
  /// Sends the period's command (servoj to command.q, reached at command.time).
  virtual void send(const JointCommand<Scalar>& command) = 0;
};

/// A two-jaw gripper (open / close, a pneumatic valve or an electric gripper).
template <typename Scalar_>
class GripperInterface {
 public:
  using Scalar = Scalar_;  ///< float or double
  virtual ~GripperInterface() = default;
  /// Starts an action (GripperAction::None: nothing).
  virtual void command(GripperAction action) = 0;
  /// The latest state (never blocks).
  virtual GripperState<Scalar> read() = 0;
};

/// Pixel formats of an ImageView.
enum class PixelFormat {
  Bgr8,    ///< 3 × uint8 per pixel (colour)
  Depth16  ///< 1 × uint16 per pixel, depth in units of Frame::depth_scale metres
};

/// A borrowed image: valid until the next FrameSource::poll().
struct ImageView {
  const std::uint8_t* data = nullptr;      ///< first byte of row 0
  int width = 0;                           ///< pixels
  int height = 0;                          ///< pixels
  std::size_t stride = 0;                  ///< bytes from one row to the next
  PixelFormat format = PixelFormat::Bgr8;  ///< layout of a pixel
  bool empty() const noexcept { return data == nullptr || width <= 0 || height <= 0; }  ///< no image
};

/// One RGB-D frame, registered (depth aligned to colour).
template <typename Scalar_>
struct Frame {
  using Scalar = Scalar_;
  /// s, when the scene looked like this (mid-exposure), on the integrator's clock: the
  /// arrival time minus the sensor's latency (docs/execution.md). Perception must stamp
  /// its measurements with this, not with the arrival time.
  Scalar timestamp = Scalar(0);
  /// s, arrival time − timestamp (RealSense: the frame metadata's sensor timestamp
  /// against the host clock; ≈ 0.066 s for the D4xx colour stream at 30 fps)
  Scalar latency = Scalar(0);
  std::uint64_t index = 0;             ///< frame counter of the source
  ImageView color;                     ///< Bgr8
  ImageView depth;                     ///< Depth16
  Scalar depth_scale = Scalar(0.001);  ///< m per depth unit
};

STACKPICK_DOUBLE_ALIAS(Frame);

/// An RGB-D camera (RealSense: a frameset of the aligned colour and depth streams).
template <typename Scalar_>
class FrameSource {
 public:
  using Scalar = Scalar_;  ///< float or double
  virtual ~FrameSource() = default;
  /**
   * @brief The next frame that has arrived by @p now, if any (never blocks).
   * @param[in] now       s, the integrator's clock
   * @param[out] frame    filled when a frame is returned; its views stay valid until the next call
   * @return true when @p frame holds a new frame
   */
  virtual bool poll(Scalar now, Frame<Scalar>& frame) = 0;
};

}  // namespace stackpick
