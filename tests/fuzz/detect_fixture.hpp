// A small synthetic frame of the reference cell for the fuzz seeds and the
// stackpick-detect argument fuzzer: W x H pixels (96 x 64), focal length 6 W (the reference
// camera's 640 px at 1280 scaled so a notch still spans several pixels), dark belt 1 m
// from the camera, a white envelope line 0.895 m away with three notches on its
// upper (notch-side) edge. Same drawing as examples/detect/fixtures.cpp, scaled down.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <stackpick/vision/camera_file.hpp>

namespace stackpick_fuzz {

constexpr int kFixtureWidth = 96, kFixtureHeight = 64;

inline stackpick::CameraFile fixture_camera(int w = kFixtureWidth, int h = kFixtureHeight) {
  stackpick::CameraFile cam;
  cam.intrinsics.width = w;
  cam.intrinsics.height = h;
  cam.intrinsics.fx = cam.intrinsics.fy = 6.0 * w;
  cam.intrinsics.cx = 0.5 * w;
  cam.intrinsics.cy = 0.5 * h;
  return cam;
}

/// The frame; @p shift moves the notches downstream (+u) by whole pixels.
inline void fixture_frame(int shift, cv::Mat& color, cv::Mat& depth, int w = kFixtureWidth,
                          int h = kFixtureHeight) {
  color = cv::Mat(h, w, CV_8UC3, cv::Scalar(40, 40, 42));
  depth = cv::Mat(h, w, CV_16UC1, cv::Scalar(1000));
  const int top = h / 2 + 4, notch_h = std::max(3, (6 * w) / 64 + 1);
  const cv::Rect line(2, top, w - 4, h - top - 2);
  cv::rectangle(color, line, cv::Scalar(215, 220, 222), cv::FILLED);
  cv::rectangle(depth, line, cv::Scalar(895), cv::FILLED);
  for (int k = 1; k <= 3; ++k) {
    const int u = (k * w) / 4 - 8 + shift;
    cv::rectangle(color, cv::Rect(u, top - notch_h, std::max(2, w / 13), notch_h), cv::Scalar(215, 220, 222),
                  cv::FILLED);
  }
  cv::Mat noise(color.size(), CV_8UC3);
  cv::theRNG().state = 1234u + unsigned(shift);
  cv::randu(noise, 0, 4);
  color += noise;
}

}  // namespace stackpick_fuzz
