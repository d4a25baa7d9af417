// Hardware notch pipeline (thesis 4.2) on a 1280×720 simulated frame, single-threaded,
// against the thesis-faithful chain: Gaussian → bilateral → box over the whole isolated
// ROI, a fixed HSV threshold and one scan row (what the thesis's Python did through
// OpenCV). Ours filters only the scan band and adds the depth segmentation, the edge
// fit, sub-pixel localisation and stack dimensions.
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <stackpick/sim/renderer.hpp>
#include <stackpick/vision/hardware_notch_detector.hpp>
#include <stackpick/vision/edges_notch_detector.hpp>

#include "bench_main.hpp"

namespace {

using namespace stackpick;

struct Fixture {
  RgbdFrame frame;
  cv::Rect iso;
  Fixture() {
    cv::setNumThreads(1);
    const RgbdRenderer renderer;
    frame = renderer.render(CellScene{}, 0.0, 1);
    HardwareNotchDetectord det(renderer.color_camera(), renderer.world_T_camera(), 0.001);
    NotchDetectiond out;
    det.detect(frame.color, frame.depth, out);
    iso = det.isolation();
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

void BM_Thesis_FullRoiChain(benchmark::State& state) {
  const Fixture& f = fixture();
  cv::Mat g, b, x, hsv, mask;
  std::vector<int> transitions;
  transitions.reserve(256);
  for (auto _ : state) {
    const cv::Mat roi = f.frame.color(f.iso);
    const int border = cv::BORDER_REFLECT_101 | cv::BORDER_ISOLATED;
    cv::GaussianBlur(roi, g, cv::Size(3, 3), 0, 0, border);
    cv::bilateralFilter(g, b, 9, 75, 75, border);
    cv::blur(b, x, cv::Size(3, 3), cv::Point(-1, -1), border);
    cv::cvtColor(x, hsv, cv::COLOR_BGR2HSV);
    cv::inRange(hsv, cv::Scalar(0, 0, 150), cv::Scalar(180, 60, 255), mask);
    transitions.clear();
    const std::uint8_t* row = mask.ptr<std::uint8_t>(mask.rows / 10);
    for (int u = 1; u < mask.cols; ++u)
      if (row[u] != row[u - 1]) transitions.push_back(u);
    benchmark::DoNotOptimize(transitions.data());
  }
}
BENCHMARK(BM_Thesis_FullRoiChain)->Unit(benchmark::kMicrosecond);

void BM_Stackpick_HardwareDetect(benchmark::State& state) {
  const Fixture& f = fixture();
  HardwareNotchDetectord det(CameraModeld(), CameraFile::default_world_T_camera(), 0.001);
  NotchDetectiond out;
  det.detect(f.frame.color, f.frame.depth, out);
  for (auto _ : state) {
    det.detect(f.frame.color, f.frame.depth, out);
    benchmark::DoNotOptimize(out.notches.data());
  }
  state.counters["notches"] = double(out.notches.size());
}
BENCHMARK(BM_Stackpick_HardwareDetect)->Unit(benchmark::kMicrosecond);

void BM_Stackpick_HardwareDetectWholeRoi(benchmark::State& state) {
  const Fixture& f = fixture();
  HardwareNotchParams p;
  p.filter_whole_roi = true;
  HardwareNotchDetectord det(CameraModeld(), CameraFile::default_world_T_camera(), 0.001, p);
  NotchDetectiond out;
  for (auto _ : state) {
    det.detect(f.frame.color, f.frame.depth, out);
    benchmark::DoNotOptimize(out.notches.data());
  }
}
BENCHMARK(BM_Stackpick_HardwareDetectWholeRoi)->Unit(benchmark::kMicrosecond);

void BM_Stackpick_EdgesDetect(benchmark::State& state) {
  const Fixture& f = fixture();
  EdgeNotchDetectord det(CameraModeld(), CameraFile::default_world_T_camera(), 0.001);
  NotchDetectiond out;
  for (auto _ : state) {
    det.detect(f.frame.color, f.frame.depth, out);
    benchmark::DoNotOptimize(out.notches.data());
  }
}
BENCHMARK(BM_Stackpick_EdgesDetect)->Unit(benchmark::kMicrosecond);

}  // namespace

STACKPICK_BENCH_RATIO("hardware pipeline vs thesis full-ROI filter chain", "BM_Thesis_FullRoiChain",
                      "BM_Stackpick_HardwareDetect");
STACKPICK_BENCH_RATIO("band filtering vs filtering the whole ROI (same output)",
                      "BM_Stackpick_HardwareDetectWholeRoi", "BM_Stackpick_HardwareDetect");
STACKPICK_BENCH_MAIN()
