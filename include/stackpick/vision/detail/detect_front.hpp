/**
 * @file
 * @brief The front of both notch detectors' detect() (namespace stackpick::detail): the
 * image checks, the result's one-time reservation, the pipeline run, and an empty
 * result on a failed status.
 */
#pragma once

#include <cstddef>

#include <opencv2/core.hpp>

#include "stackpick/vision/detail/detection_core.hpp"
#include "stackpick/vision/detection_types.hpp"

namespace stackpick {
namespace detail {

/**
 * @brief Checks the images (DetectionCore::check_images(): throws InvalidArgument for
 * images of the wrong kind), reserves @p out on its first use (a reused result then never
 * allocates), clears it, runs @p run(color, depth, out) → DetectionStatus, and leaves no
 * notches or stacks behind a status other than Ok.
 * @return out.status
 */
template <typename Scalar, typename RunFn>
DetectionStatus detect_front(const DetectionCore<Scalar>& core, const cv::Mat& color, const cv::Mat& depth,
                             NotchDetection<Scalar>& out, RunFn&& run) {
  core.check_images(color, depth);
  if (out.notches.capacity() < std::size_t(core.cell().max_notches))
    reserve_detection(out, std::size_t(core.cell().max_notches));  // first frame only
  out.clear();
  out.status = run(color, depth, out);
  if (out.status != DetectionStatus::Ok) {
    out.notches.clear();
    out.stacks.clear();
    out.stack_pixel_boxes.clear();
  }
  return out.status;
}

}  // namespace detail
}  // namespace stackpick
