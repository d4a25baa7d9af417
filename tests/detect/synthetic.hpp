// Small synthetic RGB-D frames drawn with OpenCV for the detector's unit tests: the
// reference camera (docs/cell-model.md) straight above a dark belt, a white envelope line
// whose top is a flat plane, and notches drawn as bright strips above the line edge with
// pixel-aligned outer edges (so the expected sub-pixel answer is exact), at the stack-top
// depth like the line.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdint>
#include <random>
#include <vector>

namespace stackpick::test {

struct SyntheticNotch {
  int outer_u;  ///< first belt column beyond the outer edge (outer edge at outer_u − 0.5 for side +1)
  int width;    ///< strip width in whole pixels
  int side;     ///< +1: outer edge on the larger-u side
};

struct SyntheticFrame {
  cv::Mat color, depth;
};

/// Line top rows [274, 446), columns [u0, u1); notches from row 263 to 273.
inline SyntheticFrame draw_frame(const std::vector<SyntheticNotch>& notches, int u0 = 150, int u1 = 1130,
                                 double noise = 2.0, unsigned seed = 7, cv::Scalar belt = {40, 40, 42},
                                 cv::Scalar paper = {215, 220, 222}) {
  SyntheticFrame f;
  f.color = cv::Mat(720, 1280, CV_8UC3, belt);
  f.depth = cv::Mat(720, 1280, CV_16UC1, cv::Scalar(1000));
  cv::rectangle(f.color, cv::Rect(u0, 274, u1 - u0, 172), paper, cv::FILLED);
  cv::rectangle(f.depth, cv::Rect(u0, 274, u1 - u0, 172), cv::Scalar(895), cv::FILLED);
  for (const auto& n : notches) {
    const int a = n.side > 0 ? n.outer_u - n.width : n.outer_u + 1;
    cv::rectangle(f.color, cv::Rect(a, 263, n.width, 11), paper, cv::FILLED);
    cv::rectangle(f.depth, cv::Rect(a, 263, n.width, 11), cv::Scalar(895),
                  cv::FILLED);  // the notch is stack top
  }
  if (noise > 0) {
    cv::Mat nz(f.color.size(), CV_16SC3);
    cv::theRNG().state = seed;
    cv::randn(nz, 0, noise);
    cv::Mat c16;
    f.color.convertTo(c16, CV_16SC3);
    c16 += nz;
    c16.convertTo(f.color, CV_8UC3);
  }
  return f;
}

}  // namespace stackpick::test
