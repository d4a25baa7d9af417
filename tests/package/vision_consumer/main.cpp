// Uses the installed vision and sim umbrella headers together with OpenCV.
#include <cstdio>

#include <opencv2/core.hpp>
#include <stackpick/sim.hpp>
#include <stackpick/vision.hpp>

int main() {
  const cv::Mat depth(4, 4, CV_16UC1, cv::Scalar(1000));
  std::printf("stackpick %s with OpenCV %s: %d depth pixels\n", stackpick::version_string, CV_VERSION,
              depth.rows * depth.cols);
  return depth.total() == 16 ? 0 : 1;
}
