// Whole 1280×720 depth image → world point cloud (thesis 4.3 on every pixel), three ways
// in the same run on the same D455-calibrated camera and image:
//   ours:      Deprojector::world_cloud (precomputed undistorted, world-rotated ray table)
//   per-pixel: a straightforward loop calling CameraModel::deproject and the pose per pixel
//   OpenCV:    cv::undistortPoints on all pixels, then scale by depth and transform
// and registration of a 848×480 depth image onto the 1280×720 colour grid.
// Counters report ns per pixel.
#include <cstdint>
#include <random>
#include <vector>

#include <opencv2/calib3d.hpp>

#include <stackpick/vision/deprojection.hpp>
#include <stackpick/vision/registration.hpp>

#include "bench_main.hpp"
#include "../tests/vision/cameras.hpp"  // the reference calibrations the tests use

namespace {
using namespace stackpick;

// OpenCV's undistortPoints implements the standard Brown–Conrady inverse; a plumb_bob
// camera with the same coefficients gives it identical work to ours.
CameraIntrinsicsd d455_plumb_bob() {
  CameraIntrinsicsd k = test::d455_color();
  k.model = DistortionModel::PlumbBob;
  return k;
}

cv::Mat depth_image(int w, int h) {
  cv::Mat d(h, w, CV_16UC1);
  std::mt19937 g(7);
  std::uniform_int_distribution<int> z(850, 1000);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
      d.at<std::uint16_t>(v, u) = static_cast<std::uint16_t>((u + v) % 23 == 0 ? 0 : z(g));
  return d;
}

const double kPixels = 1280.0 * 720.0;

void BM_Stackpick_WorldCloud(benchmark::State& state) {
  const Deprojectord dp(CameraModeld(test::d455_color()), CameraFile::default_world_T_camera(), 0.001);
  const cv::Mat depth = depth_image(1280, 720);
  cv::Mat pts, valid;
  dp.make_cloud_buffers(pts, valid);
  for (auto _ : state) {
    int n = 0;
    dp.world_cloud(depth, pts, valid, &n);
    benchmark::DoNotOptimize(n);
    benchmark::ClobberMemory();
  }
  state.counters["ns_per_pixel"] = benchmark::Counter(
      kPixels, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(kPixels) *
                          (2 + 12 + 1 + 12));
}
BENCHMARK(BM_Stackpick_WorldCloud)->Unit(benchmark::kMillisecond);

void BM_PerPixel_Deproject(benchmark::State& state) {
  const CameraModeld cam(test::d455_color());
  const Posed T = CameraFile::default_world_T_camera();
  const cv::Mat depth = depth_image(1280, 720);
  cv::Mat pts(720, 1280, CV_32FC3), valid(720, 1280, CV_8UC1);
  for (auto _ : state) {
    for (int v = 0; v < 720; ++v) {
      const std::uint16_t* d = depth.ptr<std::uint16_t>(v);
      cv::Vec3f* out = pts.ptr<cv::Vec3f>(v);
      std::uint8_t* ok = valid.ptr<std::uint8_t>(v);
      for (int u = 0; u < 1280; ++u) {
        const auto P = cam.deproject(Eigen::Vector2d(u, v), 0.001 * d[u]);
        ok[u] = P ? 1 : 0;
        if (!P) continue;
        const Eigen::Vector3d W = T * *P;
        out[u] = cv::Vec3f(static_cast<float>(W.x()), static_cast<float>(W.y()), static_cast<float>(W.z()));
      }
    }
    benchmark::ClobberMemory();
  }
  state.counters["ns_per_pixel"] = benchmark::Counter(
      kPixels, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_PerPixel_Deproject)->Unit(benchmark::kMillisecond);

void BM_OpenCV_UndistortPoints(benchmark::State& state) {
  const CameraIntrinsicsd k = d455_plumb_bob();
  const cv::Mat K = (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  const cv::Mat D =
      (cv::Mat_<double>(1, 5) << k.coeffs[0], k.coeffs[1], k.coeffs[2], k.coeffs[3], k.coeffs[4]);
  const Posed T = CameraFile::default_world_T_camera();
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  const cv::Mat depth = depth_image(1280, 720);
  std::vector<cv::Point2f> px;
  for (int v = 0; v < 720; ++v)
    for (int u = 0; u < 1280; ++u) px.emplace_back(static_cast<float>(u), static_cast<float>(v));
  std::vector<cv::Point2f> rays(px.size());
  cv::Mat pts(720, 1280, CV_32FC3), valid(720, 1280, CV_8UC1);
  for (auto _ : state) {
    cv::undistortPoints(px, rays, K, D);  // OpenCV's default: 5 fixed-point iterations
    for (int v = 0; v < 720; ++v) {
      const std::uint16_t* d = depth.ptr<std::uint16_t>(v);
      cv::Vec3f* out = pts.ptr<cv::Vec3f>(v);
      std::uint8_t* ok = valid.ptr<std::uint8_t>(v);
      for (int u = 0; u < 1280; ++u) {
        const float z = 0.001f * static_cast<float>(d[u]);
        const cv::Point2f& r = rays[static_cast<std::size_t>(v) * 1280 + static_cast<std::size_t>(u)];
        const Eigen::Vector3f W = R * Eigen::Vector3f(r.x * z, r.y * z, z) + t;
        out[u] = cv::Vec3f(W.x(), W.y(), W.z());
        ok[u] = z > 0 ? 1 : 0;
      }
    }
    benchmark::ClobberMemory();
  }
  state.counters["ns_per_pixel"] = benchmark::Counter(
      kPixels, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_OpenCV_UndistortPoints)->Unit(benchmark::kMillisecond);

// Memory speed reference: a plain copy of the bytes world_cloud reads and writes.
void BM_Memcpy_SameBytes(benchmark::State& state) {
  const std::size_t bytes = static_cast<std::size_t>(kPixels) * (2 + 12 + 1 + 12);
  std::vector<char> a(bytes / 2, 1), b(bytes / 2, 0);
  for (auto _ : state) {
    std::copy(a.begin(), a.end(), b.begin());
    benchmark::ClobberMemory();
  }
  state.counters["ns_per_pixel"] = benchmark::Counter(
      kPixels, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_Memcpy_SameBytes)->Unit(benchmark::kMillisecond);

void BM_Stackpick_Registration(benchmark::State& state) {
  CameraIntrinsicsd dk;
  dk.width = 848;
  dk.height = 480;
  dk.fx = dk.fy = 426.0;
  dk.cx = 423.7;
  dk.cy = 239.4;
  Registrationd reg(CameraModeld(dk), CameraModeld(test::d455_color()),
                    make_pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.059, 0, 0)), 0.001);
  const cv::Mat depth = depth_image(848, 480);
  for (auto _ : state) {
    reg.align(depth);
    benchmark::ClobberMemory();
  }
  state.counters["ns_per_depth_pixel"] = benchmark::Counter(
      848.0 * 480.0, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_Stackpick_Registration)->Unit(benchmark::kMillisecond);

}  // namespace

STACKPICK_BENCH_RATIO("depth image -> world cloud vs per-pixel deproject", "BM_PerPixel_Deproject",
                      "BM_Stackpick_WorldCloud");
STACKPICK_BENCH_RATIO("depth image -> world cloud vs cv::undistortPoints + transform",
                      "BM_OpenCV_UndistortPoints", "BM_Stackpick_WorldCloud");
STACKPICK_BENCH_RATIO("memcpy of the same bytes vs world cloud (1 = memory speed)", "BM_Memcpy_SameBytes",
                      "BM_Stackpick_WorldCloud");
STACKPICK_BENCH_MAIN()
