// Reference camera calibrations for the vision tests and benchmarks: real units' numbers
// (a D455's colour and depth streams), a strongly distorted OpenCV webcam calibration and
// a T265 fisheye, one definition for every file that needs them.
#pragma once

#include <stackpick/vision/camera_model.hpp>

namespace stackpick::test {

/// A real D455 colour calibration at 1280×720 (inverse Brown–Conrady, as librealsense reports it).
inline CameraIntrinsicsd d455_color() {
  CameraIntrinsicsd k;
  k.width = 1280;
  k.height = 720;
  k.fx = 641.38;
  k.fy = 640.52;
  k.cx = 635.13;
  k.cy = 356.31;
  k.model = DistortionModel::InverseBrownConrady;
  k.coeffs = {-0.0539, 0.0600, -1.5e-5, 6.3e-4, -0.0189};
  return k;
}

/// A D455 depth stream at 848×480 (no distortion).
inline CameraIntrinsicsd d455_depth() {
  CameraIntrinsicsd k;
  k.width = 848;
  k.height = 480;
  k.fx = 426.0;
  k.fy = 426.0;
  k.cx = 423.7;
  k.cy = 239.4;
  return k;
}

/// A strongly distorted OpenCV (plumb_bob) webcam calibration at 1280×720.
inline CameraIntrinsicsd webcam_plumb_bob() {
  CameraIntrinsicsd k;
  k.width = 1280;
  k.height = 720;
  k.fx = 905.0;
  k.fy = 903.5;
  k.cx = 652.3;
  k.cy = 351.8;
  k.model = DistortionModel::PlumbBob;
  k.coeffs = {-0.21, 0.09, 0.0012, -0.0008, -0.018};
  return k;
}

/// Kannala–Brandt, as a RealSense T265 reports it (848×800).
inline CameraIntrinsicsd t265_fisheye() {
  CameraIntrinsicsd k;
  k.width = 848;
  k.height = 800;
  k.fx = 286.0;
  k.fy = 286.5;
  k.cx = 424.0;
  k.cy = 400.0;
  k.model = DistortionModel::KannalaBrandt;
  k.coeffs = {-0.0073, 0.0436, -0.0418, 0.0081, 0.0};
  return k;
}

}  // namespace stackpick::test
