// Twist frame change (thesis ch. 5 step 1): ours without forming Ad, Ad as a 6x6
// product, and KDL's Frame * Twist, on the same poses.
#include <random>
#include <vector>

#include <stackpick/geometry/adjoint.hpp>
#include <stackpick/geometry/se3.hpp>

#include "bench_main.hpp"

#if defined(STACKPICK_HAVE_KDL)
#include <kdl/frames.hpp>
#endif

namespace {
using namespace stackpick;

struct Data {
  std::vector<Posed> poses;
  std::vector<Twistd> twists;
  Data() {
    std::mt19937_64 g(1);
    std::uniform_real_distribution<double> u(-1, 1);
    for (int i = 0; i < 1024; ++i) {
      poses.push_back(exp_se3(Twistd(Eigen::Vector3d(u(g), u(g), u(g)), Eigen::Vector3d(u(g), u(g), u(g)))));
      twists.emplace_back(Eigen::Vector3d(u(g), u(g), u(g)), Eigen::Vector3d(u(g), u(g), u(g)));
    }
  }
};
const Data& data() {
  static const Data d;
  return d;
}

void BM_Stackpick_TransformTwist(benchmark::State& state) {
  const Data& d = data();
  std::size_t i = 0;
  for (auto _ : state) {
    Twistd out = transform_twist(d.poses[i & 1023], d.twists[i & 1023]);
    benchmark::DoNotOptimize(out);
    ++i;
  }
}
BENCHMARK(BM_Stackpick_TransformTwist);

void BM_Stackpick_AdjointMatrixProduct(benchmark::State& state) {
  const Data& d = data();
  std::size_t i = 0;
  for (auto _ : state) {
    Vector6<double> out = adjoint(d.poses[i & 1023]) * d.twists[i & 1023].coeffs();
    benchmark::DoNotOptimize(out);
    ++i;
  }
}
BENCHMARK(BM_Stackpick_AdjointMatrixProduct);

void BM_Stackpick_ExpLogSE3(benchmark::State& state) {
  const Data& d = data();
  std::size_t i = 0;
  for (auto _ : state) {
    Posed T = exp_se3(log_se3(d.poses[i & 1023]));
    benchmark::DoNotOptimize(T);
    ++i;
  }
}
BENCHMARK(BM_Stackpick_ExpLogSE3);

#if defined(STACKPICK_HAVE_KDL)
void BM_Kdl_FrameTimesTwist(benchmark::State& state) {
  const Data& d = data();
  std::vector<KDL::Frame> frames;
  std::vector<KDL::Twist> twists;
  for (int k = 0; k < 1024; ++k) {
    const Posed& T = d.poses[k];
    KDL::Rotation R(T(0, 0), T(0, 1), T(0, 2), T(1, 0), T(1, 1), T(1, 2), T(2, 0), T(2, 1), T(2, 2));
    frames.emplace_back(R, KDL::Vector(T(0, 3), T(1, 3), T(2, 3)));
    const Twistd& V = d.twists[k];
    twists.emplace_back(KDL::Vector(V.linear().x(), V.linear().y(), V.linear().z()),
                        KDL::Vector(V.angular().x(), V.angular().y(), V.angular().z()));
  }
  std::size_t i = 0;
  for (auto _ : state) {
    KDL::Twist out = frames[i & 1023] * twists[i & 1023];
    benchmark::DoNotOptimize(out);
    ++i;
  }
}
BENCHMARK(BM_Kdl_FrameTimesTwist);
#endif
}  // namespace

STACKPICK_BENCH_RATIO("twist frame change: Ad 6x6 product / transform_twist",
                      "BM_Stackpick_AdjointMatrixProduct", "BM_Stackpick_TransformTwist");
STACKPICK_BENCH_RATIO("twist frame change: KDL Frame*Twist / transform_twist", "BM_Kdl_FrameTimesTwist",
                      "BM_Stackpick_TransformTwist");
STACKPICK_BENCH_MAIN()
