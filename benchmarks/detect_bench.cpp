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
#include "harder_scenes.hpp"

// Heap allocations per frame: with glibc every malloc of the process (OpenCV's
// fastMalloc and operator new included) passes through this counter. Elsewhere (and under
// the sanitizers, which own malloc) the counter reads 0 and the benchmarks say so.
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define STACKPICK_BENCH_NO_MALLOC_COUNT 1
#endif
#endif
#else
#define STACKPICK_BENCH_NO_MALLOC_COUNT 1
#endif
#ifndef STACKPICK_BENCH_NO_MALLOC_COUNT
#include <atomic>
#include <cerrno>
extern "C" {
void* __libc_malloc(std::size_t) noexcept;                 // NOLINT(bugprone-reserved-identifier)
void* __libc_calloc(std::size_t, std::size_t) noexcept;    // NOLINT(bugprone-reserved-identifier)
void* __libc_realloc(void*, std::size_t) noexcept;         // NOLINT(bugprone-reserved-identifier)
void* __libc_memalign(std::size_t, std::size_t) noexcept;  // NOLINT(bugprone-reserved-identifier)
}
namespace {
std::atomic<long> g_mallocs{0};
}
extern "C" {
void* malloc(std::size_t n) noexcept {
  g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
void* calloc(std::size_t k, std::size_t n) noexcept {
  g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(k, n);
}
void* realloc(void* p, std::size_t n) noexcept {
  g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, n);
}
int posix_memalign(void** out, std::size_t align, std::size_t n) noexcept {
  g_mallocs.fetch_add(1, std::memory_order_relaxed);
  void* p = __libc_memalign(align, n);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
void* aligned_alloc(std::size_t align, std::size_t n) noexcept {
  g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(align, n);
}
void* memalign(std::size_t align, std::size_t n) noexcept {
  g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(align, n);
}
}
namespace {
long malloc_count() { return g_mallocs.load(std::memory_order_relaxed); }
}  // namespace
#else
namespace {
long malloc_count() { return 0; }
}  // namespace
#endif

namespace {

using namespace stackpick;

/// Heap allocations per iteration of a benchmark loop, as a counter.
struct AllocationCounter {
  long start = malloc_count();
  void report(benchmark::State& state) const {
    state.counters["allocs/frame"] =
        double(malloc_count() - start) / double(std::max<benchmark::IterationCount>(1, state.iterations()));
  }
};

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
  const AllocationCounter allocs;
  for (auto _ : state) {
    det.detect(f.frame.color, f.frame.depth, out);
    benchmark::DoNotOptimize(out.notches.data());
  }
  allocs.report(state);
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

// The depth front end's stages on the reference frame, each alone (the profile per stage
// the whole pipeline's time is split into; detail::DetectionCore as the detector holds it).
struct CoreFixture {
  detail::DetectionCore<double> core{CameraModeld(), CameraFile::default_world_T_camera(), 0.001, cv::Rect{},
                                     NotchCellGeometry{}};
  EnvelopeBox<double> box{};
  CoreFixture() {
    const Fixture& f = fixture();
    core.segment(f.frame.depth, box);
    core.fit_notch_edge(f.frame.color, box, HardwareNotchParams{}.side_clip_px);
  }
};

CoreFixture& core_fixture() {
  static CoreFixture c;
  return c;
}

void BM_Stage_Segment(benchmark::State& state) {
  CoreFixture& c = core_fixture();
  const Fixture& f = fixture();
  EnvelopeBox<double> box{};
  const AllocationCounter allocs;
  for (auto _ : state) {
    c.core.segment(f.frame.depth, box);
    benchmark::DoNotOptimize(box.top_height);
  }
  allocs.report(state);
}
BENCHMARK(BM_Stage_Segment)->Unit(benchmark::kMicrosecond);

void BM_Stage_TopPlaneFit(benchmark::State& state) {
  const Fixture& f = fixture();
  const CoreFixture& c = core_fixture();
  Deprojectord deproj(CameraModeld(), CameraFile::default_world_T_camera(), 0.001,
                      detail::DetectionCore<double>::plane_params());
  const auto& r = c.box.pixel_bbox;
  const cv::Rect inner(r[0] + r[2] / 8, r[1] + r[3] / 4, r[2] * 3 / 4, r[3] / 2);
  PlaneFitResult<double> res;
  const AllocationCounter allocs;
  for (auto _ : state) {
    deproj.fit_region_plane(f.frame.depth, inner, res);
    benchmark::DoNotOptimize(res.plane.offset);
  }
  allocs.report(state);
}
BENCHMARK(BM_Stage_TopPlaneFit)->Unit(benchmark::kMicrosecond);

void BM_Stage_NotchEdge(benchmark::State& state) {
  const Fixture& f = fixture();
  CoreFixture& c = core_fixture();
  EnvelopeBox<double> box = c.box;
  const AllocationCounter allocs;
  for (auto _ : state) {
    c.core.fit_notch_edge(f.frame.color, box, HardwareNotchParams{}.side_clip_px);
    benchmark::DoNotOptimize(box.edge_v0);
  }
  allocs.report(state);
}
BENCHMARK(BM_Stage_NotchEdge)->Unit(benchmark::kMicrosecond);

void BM_Stage_Dimensions(benchmark::State& state) {
  const Fixture& f = fixture();
  CoreFixture& c = core_fixture();
  for (auto _ : state) {
    const auto lead = c.core.leading_end(f.frame.depth, c.box);
    const double len = c.core.line_length(f.frame.depth, c.box);
    benchmark::DoNotOptimize(lead);
    benchmark::DoNotOptimize(len);
  }
}
BENCHMARK(BM_Stage_Dimensions)->Unit(benchmark::kMicrosecond);

// The frames that cost the pipeline most (more candidates, glare runs, a steep scan
// band, a wide or a small line), each against the thesis chain on its own isolation.
// The harder scenes' frames as tests/detect/test_sim_harder.cpp scores them (their shared
// set-up: harder_scenes.hpp), and the gripper over a 10-stack line of test_sim_realistic.cpp.
struct Scene : test::HarderScene {
  RgbdFrame frame;
  cv::Rect iso;
};

std::vector<Scene>& scenes() {
  static std::vector<Scene> v = [] {
    std::vector<Scene> out;
    for (const char* key : {"glare", "bright_belt", "tilt_roll"})
      out.push_back({test::harder_scene(key), {}, {}});
    {
      Scene s{{"gripper over the line, blur", "gripper_10_stacks_blur", CellScene{}, CameraIntrinsicsd{},
               CameraFile::default_world_T_camera(), ColorSensorParams{}},
              {},
              {}};
      s.scene.line.stacks = 10;
      s.scene.clutter.push_back(gripper_occluder(s.scene.line, -0.12, 0.04));
      s.color.motion_blur = true;
      out.push_back(s);
    }
    for (const char* key : {"camera_0.85m", "camera_1.30m"}) out.push_back({test::harder_scene(key), {}, {}});
    for (Scene& s : out) {
      const RgbdRenderer r(s.k, s.pose, s.color, DepthSensorParams{});
      s.frame = r.render(s.scene, 0.0, 3);
      HardwareNotchDetectord det(CameraModeld(s.k), s.pose, 0.001);
      NotchDetectiond o;
      det.detect(s.frame.color, s.frame.depth, o);
      s.iso = det.isolation();
    }
    return out;
  }();
  return v;
}

void thesis_chain(benchmark::State& state, const RgbdFrame& frame, const cv::Rect& iso) {
  cv::Mat g, b, x, hsv, mask;
  std::vector<int> transitions;
  transitions.reserve(256);
  for (auto _ : state) {
    const cv::Mat roi = frame.color(iso);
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

void hardware(benchmark::State& state, const Scene& s) {
  HardwareNotchDetectord det(CameraModeld(s.k), s.pose, 0.001);
  NotchDetectiond out;
  det.detect(s.frame.color, s.frame.depth, out);
  const AllocationCounter allocs;
  for (auto _ : state) {
    det.detect(s.frame.color, s.frame.depth, out);
    benchmark::DoNotOptimize(out.notches.data());
  }
  allocs.report(state);
  state.counters["notches"] = double(out.notches.size());
}

const bool registered = [] {
  cv::setNumThreads(1);
  for (const Scene& s : scenes()) {
    benchmark::RegisterBenchmark(("BM_Thesis_FullRoiChain_" + s.key).c_str(), [&s](benchmark::State& st) {
      thesis_chain(st, s.frame, s.iso);
    })->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("BM_Stackpick_HardwareDetect_" + s.key).c_str(), [&s](
                                                                                       benchmark::State& st) {
      hardware(st, s);
    })->Unit(benchmark::kMicrosecond);
  }
  return true;
}();

}  // namespace

STACKPICK_BENCH_RATIO("hardware pipeline vs thesis full-ROI filter chain", "BM_Thesis_FullRoiChain",
                      "BM_Stackpick_HardwareDetect");
STACKPICK_BENCH_RATIO("hardware vs thesis chain: glare", "BM_Thesis_FullRoiChain_glare",
                      "BM_Stackpick_HardwareDetect_glare");
STACKPICK_BENCH_RATIO("hardware vs thesis chain: bright belt", "BM_Thesis_FullRoiChain_bright_belt",
                      "BM_Stackpick_HardwareDetect_bright_belt");
STACKPICK_BENCH_RATIO("hardware vs thesis chain: tilt 3 deg, roll 2 deg", "BM_Thesis_FullRoiChain_tilt_roll",
                      "BM_Stackpick_HardwareDetect_tilt_roll");
STACKPICK_BENCH_RATIO("hardware vs thesis chain: gripper, 10 stacks, blur",
                      "BM_Thesis_FullRoiChain_gripper_10_stacks_blur",
                      "BM_Stackpick_HardwareDetect_gripper_10_stacks_blur");
STACKPICK_BENCH_RATIO("hardware vs thesis chain: camera at 0.85 m", "BM_Thesis_FullRoiChain_camera_0.85m",
                      "BM_Stackpick_HardwareDetect_camera_0.85m");
STACKPICK_BENCH_RATIO("hardware vs thesis chain: camera at 1.30 m", "BM_Thesis_FullRoiChain_camera_1.30m",
                      "BM_Stackpick_HardwareDetect_camera_1.30m");
STACKPICK_BENCH_HEADLINE("hardware vs thesis chain, worst of the scenes", "hardware vs thesis chain: ");
STACKPICK_BENCH_RATIO("band filtering vs filtering the whole ROI (same output)",
                      "BM_Stackpick_HardwareDetectWholeRoi", "BM_Stackpick_HardwareDetect");
STACKPICK_BENCH_MAIN()
