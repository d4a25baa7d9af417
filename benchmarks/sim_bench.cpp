// RGB-D simulator speed (docs/sim.md): one 1280×720 colour + aligned depth frame of the
// reference cell on one core, with adaptive supersampling (ours) and with the naive
// full supersampling (every pixel n×n samples) in the same run; plus the parts
// (ray casting alone, the sensor models) and a separate 848×480 depth camera.
// Budget: ≤ 50 ms per colour + depth pair (the cell simulation runs at camera rate).
#include <stackpick/sim/renderer.hpp>

#include "bench_main.hpp"

namespace {
using namespace stackpick;

CellScene bench_scene() {
  CellScene s;
  s.glare.enabled = true;
  s.clutter.push_back(ClutterBox{});
  return s;
}

void render_loop(benchmark::State& state, const RgbdRenderer& r) {
  const CellScene scene = bench_scene();
  double t = 0;
  std::uint64_t seed = 1;
  RgbdFrame f;  // reused, as a simulation loop would
  for (auto _ : state) {
    r.render(scene, t, seed++, f);
    benchmark::DoNotOptimize(f.color.data);
    t += 1.0 / 30;
  }
}

void BM_Sim_RenderAdaptive(benchmark::State& state) {
  static const RgbdRenderer r;
  render_loop(state, r);
}
BENCHMARK(BM_Sim_RenderAdaptive)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_Sim_RenderFullSupersampling(benchmark::State& state) {
  static const RgbdRenderer r = [] {
    ColorSensorParams c;
    c.supersample_all = true;
    return RgbdRenderer(CameraIntrinsicsd{}, CameraFile::default_world_T_camera(), c);
  }();
  render_loop(state, r);
}
BENCHMARK(BM_Sim_RenderFullSupersampling)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_Sim_RenderPlumbBobWithSeparateDepth(benchmark::State& state) {
  static const RgbdRenderer r = [] {
    CameraIntrinsicsd k;
    k.model = DistortionModel::PlumbBob;
    k.coeffs = {-0.055, 0.065, 0.0004, -0.0006, -0.021};
    return RgbdRenderer(k, CameraFile::default_world_T_camera(), ColorSensorParams{}, DepthSensorParams{},
                        DepthCameraSetup{});
  }();
  render_loop(state, r);
}
BENCHMARK(BM_Sim_RenderPlumbBobWithSeparateDepth)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_Sim_ColorSensorModel(benchmark::State& state) {
  static const RgbdRenderer r;
  const RgbdFrame f = r.render(bench_scene(), 0.0, 1);
  std::uint64_t seed = 1;
  cv::Mat c;
  for (auto _ : state) {
    detail::expose_color(f.radiance, ColorSensorParams{}, 200.0, seed++, c);
    benchmark::DoNotOptimize(c.data);
  }
}
BENCHMARK(BM_Sim_ColorSensorModel)->Unit(benchmark::kMillisecond);

void BM_Sim_DepthSensorModel(benchmark::State& state) {
  static const RgbdRenderer r;
  const RgbdFrame f = r.render(bench_scene(), 0.0, 1);
  std::uint64_t seed = 1;
  cv::Mat d;
  for (auto _ : state) {
    detail::sense_depth(f.depth_ideal, DepthSensorParams{}, 640.0, seed++, d);
    benchmark::DoNotOptimize(d.data);
  }
}
BENCHMARK(BM_Sim_DepthSensorModel)->Unit(benchmark::kMillisecond);

}  // namespace

STACKPICK_BENCH_RATIO("sim frame: naive full supersampling / adaptive", "BM_Sim_RenderFullSupersampling",
                      "BM_Sim_RenderAdaptive");
STACKPICK_BENCH_RATIO("sim frame: distorted + separate depth / aligned default",
                      "BM_Sim_RenderPlumbBobWithSeparateDepth", "BM_Sim_RenderAdaptive");
// One core: OpenCV's own thread pool (median, blur) would otherwise take the second one.
static const int kOneThread = (cv::setNumThreads(1), 0);

STACKPICK_BENCH_MAIN()
