// The hardware notch pipeline (thesis 4.2) on synthetic frames drawn with OpenCV:
// input checks, sub-pixel position against the drawn edge, world position against the
// closed-form ray–plane intersection, band filtering identical to whole-ROI filtering,
// empty scenes, stack dimensions.
#include <cmath>
#include <limits>

#include <stackpick/vision/camera_file.hpp>
#include <stackpick/vision/hardware_notch_detector.hpp>

#include "catch.hpp"
#include "synthetic.hpp"

using namespace stackpick;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
using Catch::Matchers::WithinAbs;

namespace {

const Posed kCam = CameraFile::default_world_T_camera();
constexpr double kE = 0.000775;              // envelope thickness
constexpr double kTopDepth = 0.895;          // 1.0 m camera − 0.105 m stack
const double kTpx = kE * 640.0 / kTopDepth;  // sliver width in pixels

/// Notches at the given columns, outer edge chosen by the side of the image centre.
std::vector<test::SyntheticNotch> notches_at(const std::vector<int>& us, int width = 8) {
  std::vector<test::SyntheticNotch> v;
  for (int u : us) v.push_back({u, width, u > 640 ? 1 : -1});
  return v;
}

/// The expected notch column: the drawn outer pixel boundary, half a sliver inward.
double expected_u(const test::SyntheticNotch& n) {
  const double edge = n.side > 0 ? n.outer_u - 0.5 : n.outer_u + 0.5;
  return edge - n.side * kTpx / 2;
}

}  // namespace

TEST_CASE("wrong kinds of input are refused with the argument's name", "[detect][errors]") {
  HardwareNotchDetectord det(CameraModeld(), kCam, 0.001);
  NotchDetectiond out;
  const auto f = test::draw_frame(notches_at({400}));
  CHECK_THROWS_WITH(det.detect(cv::Mat(), f.depth, out), StartsWith("color: image is empty"));
  CHECK_THROWS_WITH(det.detect(f.color, cv::Mat(), out), StartsWith("depth: image is empty"));
  cv::Mat d8;
  f.depth.convertTo(d8, CV_8UC1);
  CHECK_THROWS_WITH(det.detect(f.color, d8, out), StartsWith("depth: must be 16-bit"));
  cv::Mat grey;
  cv::cvtColor(f.color, grey, cv::COLOR_BGR2GRAY);
  CHECK_THROWS_WITH(det.detect(grey, f.depth, out), StartsWith("color: must be 8-bit 3-channel"));
  CHECK_THROWS_WITH(det.detect(f.color, f.depth(cv::Rect(0, 0, 640, 360)).clone(), out),
                    StartsWith("depth: size differs"));
  cv::Mat small_c, small_d;
  cv::resize(f.color, small_c, cv::Size(640, 360));
  cv::resize(f.depth, small_d, cv::Size(640, 360), 0, 0, cv::INTER_NEAREST);
  CHECK_THROWS_WITH(det.detect(small_c, small_d, out), StartsWith("color: size differs from the camera"));
  CHECK_THROWS_WITH(det.detect(f.color, cv::Mat::zeros(720, 1280, CV_16UC1), out), Contains("no valid"));

  HardwareNotchParams p;
  p.roi = cv::Rect(1000, 0, 400, 100);
  CHECK_THROWS_WITH(HardwareNotchDetectord(CameraModeld(), kCam, 0.001, p), StartsWith("roi: lies"));
  p = {};
  p.gaussian_ksize = 4;
  CHECK_THROWS_WITH(HardwareNotchDetectord(CameraModeld(), kCam, 0.001, p),
                    StartsWith("params.gaussian_ksize"));
  Posed bad = kCam;
  bad.translation().x() = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(HardwareNotchDetectord(CameraModeld(), bad, 0.001), StartsWith("world_T_camera"));
  CHECK_THROWS_WITH(HardwareNotchDetectord(CameraModeld(), kCam, std::numeric_limits<double>::infinity()),
                    StartsWith("depth_scale"));
  CameraIntrinsicsd k;
  k.fx = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(HardwareNotchDetectord(CameraModeld(k), kCam, 0.001), InvalidArgument);
  // A camera looking along the belt's rows the wrong way round (belt along image v).
  Posed turned = kCam;
  turned.linear() << 1, 0, 0, 0, 1, 0, 0, 0, 1;
  turned.linear() = Eigen::AngleAxisd(pi<double>, Eigen::Vector3d::UnitX()).toRotationMatrix();
  CHECK_THROWS_WITH(HardwareNotchDetectord(CameraModeld(), turned, 0.001), Contains("image rows"));
}

TEMPLATE_TEST_CASE("drawn notches are found at their sub-pixel outer edge and deprojected on the stack top",
                   "[detect][hw]", double, float) {
  using S = TestType;
  const auto drawn = notches_at({230, 420, 560, 700, 910, 1060});
  const auto f = test::draw_frame(drawn);
  HardwareNotchDetector<S> det(CameraModel<S>(), Pose<S>(kCam.template cast<S>()), S(0.001));
  NotchDetection<S> out;
  REQUIRE(det.detect(f.color, f.depth, out) == DetectionStatus::Ok);
  REQUIRE(out.notches.size() == drawn.size());
  CHECK_THAT(double(out.envelope_box.top_height), WithinAbs(0.105, 2e-4));
  CHECK_THAT(double(out.envelope_box.support_height), WithinAbs(0.0, 2e-4));
  for (std::size_t i = 0; i < drawn.size(); ++i) {
    // notches are reported most downstream (largest u here) first
    const auto& d = drawn[drawn.size() - 1 - i];
    const auto& n = out.notches[i];
    CHECK(n.outer_side == d.side);
    CHECK_THAT(double(n.pixel.x()), WithinAbs(expected_u(d), 0.08));
    // Closed form for the straight-down camera: y_W = (u − cx)·Z/fx on the top plane.
    const double y = (expected_u(d) - 640.0) * kTopDepth / 640.0;
    CHECK_THAT(double(n.world.y()), WithinAbs(y, 1e-4));
    CHECK_THAT(double(n.world.z()), WithinAbs(0.105, 2e-4));
    // Across: middle of the protrusion, half of l_notch outside the line edge (row 273.5 →
    // x_W = 0.8 + (273.5 − 360)·Z/f).
    CHECK_THAT(double(n.world.x()), WithinAbs(0.8 + (273.5 - 360.0) * kTopDepth / 640.0 - 0.0075, 1.5e-3));
    CHECK(n.edge_rows >= 3);
  }
  // Thesis 4.3 dimensions: notch-to-notch thickness, length across, height.
  REQUIRE(out.stacks.size() == drawn.size());
  for (std::size_t i = 1; i < out.stacks.size(); ++i)
    CHECK_THAT(double(out.stacks[i].thickness),
               WithinAbs(double(out.notches[i - 1].world.y() - out.notches[i].world.y()), 1e-9));
  CHECK_THAT(double(out.stacks[1].thickness),
             WithinAbs((expected_u(drawn[5]) - expected_u(drawn[4])) * kTopDepth / 640.0, 2e-4));
  CHECK_THAT(double(out.stacks[0].height), WithinAbs(0.105, 3e-4));
  CHECK_THAT(double(out.stacks[0].length), WithinAbs(172 * kTopDepth / 640.0, 2e-3));
  // Stack 0 from the line's leading end (column 1129.5 → y = 489.5·Z/f) to notch 0's upstream face.
  REQUIRE(out.leading_end_visible);
  CHECK_THAT(double(out.stacks[0].thickness),
             WithinAbs(489.5 * kTopDepth / 640.0 - (double(out.notches[0].world.y()) - kE / 2), 1e-3));
  CHECK_FALSE(out.stacks[0].truncated);
}

TEST_CASE("filtering only the scan band gives exactly the whole-ROI result", "[detect][hw][filter]") {
  const auto f = test::draw_frame(notches_at({300, 480, 650, 830, 1000}), 150, 1130, 6.0, 11);
  HardwareNotchParams band_p, whole_p;
  whole_p.filter_whole_roi = true;
  HardwareNotchDetectord band(CameraModeld(), kCam, 0.001, band_p),
      whole(CameraModeld(), kCam, 0.001, whole_p);
  NotchDetectiond a, b;
  REQUIRE(band.detect(f.color, f.depth, a) == DetectionStatus::Ok);
  REQUIRE(whole.detect(f.color, f.depth, b) == DetectionStatus::Ok);
  REQUIRE(a.notches.size() == 5);
  REQUIRE(a.notches.size() == b.notches.size());
  for (std::size_t i = 0; i < a.notches.size(); ++i) {
    CHECK(a.notches[i].world == b.notches[i].world);
    CHECK(a.notches[i].pixel == b.notches[i].pixel);
  }
  // And the filtered pixels the scan read are bit-identical.
  REQUIRE(band.isolation() == whole.isolation());
  int compared = 0;
  for (const auto& seg : a.scan_segments) {
    const int u0 = std::max(seg[0], band.isolation().x), u1 = std::min(seg[2], band.isolation().br().x - 1);
    for (int u = u0; u <= u1; ++u) {
      const double t = seg[2] == seg[0] ? 0.0 : double(u - seg[0]) / double(seg[2] - seg[0]);
      const int v = int(std::lround(seg[1] + t * (seg[3] - seg[1])));
      if (v != seg[1] || v != seg[3]) continue;  // rows are exact only on flat segments
      CHECK(band.filtered().at<cv::Vec3b>(v, u) == whole.filtered().at<cv::Vec3b>(v, u));
      ++compared;
    }
  }
  // Three scan rows over the colour columns (faces too narrow for depth, here about
  // 160 px around the image centre; docs/detection.md).
  CHECK(compared > 400);
}

TEST_CASE("a frame without notches or without envelopes is a valid, empty result", "[detect][hw]") {
  HardwareNotchDetectord det(CameraModeld(), kCam, 0.001);
  NotchDetectiond out;
  const auto plain = test::draw_frame({});
  CHECK(det.detect(plain.color, plain.depth, out) == DetectionStatus::Ok);
  CHECK(out.notches.empty());
  CHECK(out.stacks.empty());
  test::SyntheticFrame belt;
  belt.color = cv::Mat(720, 1280, CV_8UC3, cv::Scalar(40, 40, 40));
  belt.depth = cv::Mat(720, 1280, CV_16UC1, cv::Scalar(1000));
  CHECK(det.detect(belt.color, belt.depth, out) == DetectionStatus::NoEnvelopes);
  CHECK(out.notches.empty());
  // Paper as dark as the belt: nothing to see in colour.
  const auto dark = test::draw_frame(notches_at({500}), 150, 1130, 1.0, 3, {40, 40, 40}, {42, 41, 40});
  CHECK(det.detect(dark.color, dark.depth, out) == DetectionStatus::LowContrast);
  CHECK(out.notches.empty());
}

TEST_CASE("contrast, not absolute brightness, decides: dim frames and blue envelopes", "[detect][hw]") {
  HardwareNotchDetectord det(CameraModeld(), kCam, 0.001);
  NotchDetectiond out;
  const auto drawn = notches_at({380, 900});
  // About a tenth of the light (42 vs 418 lux), same noise: the thesis's fixed HSV range fails here.
  const auto dim = test::draw_frame(drawn, 150, 1130, 2.0, 5, {4, 4, 5}, {30, 31, 32});
  REQUIRE(det.detect(dim.color, dim.depth, out) == DetectionStatus::Ok);
  REQUIRE(out.notches.size() == 2);
  CHECK_THAT(out.notches[0].pixel.x(), WithinAbs(expected_u(drawn[1]), 0.15));
  CHECK_THAT(out.notches[1].pixel.x(), WithinAbs(expected_u(drawn[0]), 0.15));
  const auto blue = test::draw_frame(drawn, 150, 1130, 2.0, 6, {40, 40, 42}, {190, 90, 30});
  REQUIRE(det.detect(blue.color, blue.depth, out) == DetectionStatus::Ok);
  REQUIRE(out.notches.size() == 2);
  CHECK_THAT(out.notches[1].pixel.x(), WithinAbs(expected_u(drawn[0]), 0.1));
}

TEST_CASE("a broad glare spot on the belt is not a notch", "[detect][hw]") {
  auto f = test::draw_frame(notches_at({450, 820}));
  cv::Mat glare(f.color.size(), CV_8UC3, cv::Scalar(0, 0, 0));
  cv::circle(glare, cv::Point(640, 250), 40, cv::Scalar(150, 150, 150), cv::FILLED);
  cv::GaussianBlur(glare, glare, cv::Size(0, 0), 15);
  f.color += glare;
  HardwareNotchDetectord det(CameraModeld(), kCam, 0.001);
  NotchDetectiond out;
  REQUIRE(det.detect(f.color, f.depth, out) == DetectionStatus::Ok);
  REQUIRE(out.notches.size() == 2);
  CHECK_THAT(out.notches[0].pixel.x(), WithinAbs(820 - 0.5 - kTpx / 2, 0.1));
  CHECK_THAT(out.notches[1].pixel.x(), WithinAbs(450 + 0.5 + kTpx / 2, 0.1));
}
