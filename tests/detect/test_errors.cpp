// The per-frame statuses of both notch pipelines that no other test reaches
// (docs/errors.md): more notch candidates than the result's capacity is
// TooManyNotches (the frame refused, not truncated), and a line whose notch-side edge
// lies above the image is NotchSideOutOfView; both leave the result empty.
#include <vector>

#include <stackpick/vision/camera_file.hpp>
#include <stackpick/vision/hardware_notch_detector.hpp>
#include <stackpick/vision/edges_notch_detector.hpp>

#include "catch.hpp"
#include "synthetic.hpp"

using namespace stackpick;

namespace {

std::vector<test::SyntheticNotch> five_notches() {
  std::vector<test::SyntheticNotch> n;
  for (int u : {300, 480, 650, 830, 1000}) n.push_back({u, 8, u > 640 ? -1 : 1});
  return n;
}

template <typename Detector, typename Params>
void check_statuses() {
  const CameraModeld cam;
  const Posed T = CameraFile::default_world_T_camera();
  NotchDetectiond out;
  {
    Detector ok(cam, T, 0.001, Params{});
    const auto f = test::draw_frame(five_notches());
    REQUIRE(ok.detect(f.color, f.depth, out) == DetectionStatus::Ok);
    REQUIRE(out.notches.size() >= 3);
  }
  NotchCellGeometry cell;
  cell.max_notches = 2;
  Detector small(cam, T, 0.001, Params{}, cell);
  const auto f = test::draw_frame(five_notches());
  const DetectionStatus st = small.detect(f.color, f.depth, out);
  INFO("status " << to_string(st) << ", " << out.notches.size() << " notches");
  CHECK(st == DetectionStatus::TooManyNotches);
  CHECK(out.notches.empty());
  CHECK(out.stacks.empty());

  // The line from above the image's top row down: its notch side is out of view.
  cv::Mat color(720, 1280, CV_8UC3, cv::Scalar(40, 40, 42)), depth(720, 1280, CV_16UC1, cv::Scalar(1000));
  cv::rectangle(color, cv::Rect(150, 0, 980, 300), cv::Scalar(215, 220, 222), cv::FILLED);
  cv::rectangle(depth, cv::Rect(150, 0, 980, 300), cv::Scalar(895), cv::FILLED);
  Detector det(cam, T, 0.001, Params{});
  CHECK(det.detect(color, depth, out) == DetectionStatus::NotchSideOutOfView);
  CHECK(out.notches.empty());
}

}  // namespace

TEST_CASE("hardware pipeline: too many notches and an out-of-view notch side are statuses, not results",
          "[detect][errors]") {
  check_statuses<HardwareNotchDetectord, HardwareNotchParams>();
}

TEST_CASE("edge pipeline: too many notches and an out-of-view notch side are statuses, not results",
          "[detect][errors]") {
  check_statuses<EdgeNotchDetectord, EdgeNotchParams>();
}
