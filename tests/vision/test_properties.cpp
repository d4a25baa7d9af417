// Property tests of the camera model on seeded random cameras: for every
// lens model, random intrinsics and moderate random coefficients, deprojection followed
// by projection returns the pixel, and projection followed by deprojection at the
// point's depth returns the point, wherever the lens model accepts the input; the
// accepted share of the image is also checked, so "always refuse" cannot pass. Every
// pixel whose deprojection is accepted projects back to itself within 1e-6 px.
// 10^6 cases (~1 µs each); under AddressSanitizer (CI) a tenth.
#include <cmath>

#include <stackpick/vision/camera_model.hpp>

#include "catch.hpp"
#include "random.hpp"
#include "sanitized.hpp"

using namespace stackpick;

namespace {

constexpr int kScale = test::kSanitizedScale;

CameraIntrinsicsd random_camera(test::Random& rng, DistortionModel model) {
  CameraIntrinsicsd k;
  k.width = rng.integer(64, 1920);
  k.height = rng.integer(48, 1200);
  k.fx = rng.uniform(0.4, 1.5) * k.width;
  k.fy = k.fx * rng.uniform(0.98, 1.02);
  k.cx = k.width * rng.uniform(0.45, 0.55);
  k.cy = k.height * rng.uniform(0.45, 0.55);
  k.model = model;
  switch (model) {
    case DistortionModel::None: break;
    case DistortionModel::PlumbBob:
    case DistortionModel::InverseBrownConrady:
      k.coeffs = {rng.uniform(-0.3, 0.3), rng.uniform(-0.1, 0.1), rng.uniform(-2e-3, 2e-3),
                  rng.uniform(-2e-3, 2e-3), rng.uniform(-0.05, 0.05)};
      break;
    case DistortionModel::KannalaBrandt:
      k.coeffs = {rng.uniform(-0.05, 0.05), rng.uniform(-0.02, 0.02), rng.uniform(-0.01, 0.01),
                  rng.uniform(-0.005, 0.005), 0.0};
      break;
  }
  return k;
}

}  // namespace

TEST_CASE("project(deproject(pixel, depth)) is the pixel on random cameras of every lens model",
          "[vision][camera_model][property]") {
  test::Random rng(1301);
  const DistortionModel models[] = {DistortionModel::None, DistortionModel::PlumbBob,
                                    DistortionModel::InverseBrownConrady, DistortionModel::KannalaBrandt};
  const int cameras = 2000 / kScale, per_camera = 500;
  for (const DistortionModel model : models) {
    double worst_px = 0, worst_point = 0;
    long accepted = 0, total = 0, boundary = 0;
    for (int c = 0; c < cameras; ++c) {
      const CameraModeld cam(random_camera(rng, model));
      for (int i = 0; i < per_camera; ++i) {
        const Eigen::Vector2d px(rng.uniform(-0.5, cam.width() - 0.5), rng.uniform(-0.5, cam.height() - 0.5));
        const double z = std::pow(10.0, rng.uniform(-2, 1.5));  // 1 cm .. 30 m
        ++total;
        const auto p = cam.deproject(px, z);
        if (!p) continue;  // past the lens fold: refused, never NaN
        ++accepted;
        REQUIRE(p->allFinite());
        CHECK_THAT(p->z(), Catch::Matchers::WithinRel(z, 1e-15));
        const auto back = cam.project(*p);
        REQUIRE(back.has_value());
        worst_px = std::max(worst_px, (*back - px).norm());
        // And the other way round: the projected point deprojects to itself. At the very
        // edge of a lens's invertible region the pixel projected back can fall a rounding
        // error outside it; that must stay a rare boundary case.
        const auto again = cam.deproject(*back, p->z());
        if (!again) {
          ++boundary;
          continue;
        }
        worst_point = std::max(worst_point, (*again - *p).norm() / z);
      }
    }
    INFO("model " << to_string(model) << ": " << accepted << " of " << total << " pixels accepted, "
                  << boundary << " not re-invertible after projection");
    // Measured: plumb_bob 3, inverse_brown_conrady 157, kannala_brandt 1 per 10^6
    // (docs/reliability.md: the Newton inverse refuses a pixel a rounding error away
    // from one it accepted; reported). Bounded so a regression shows.
    CHECK(boundary <= total / 2000);
    CHECK(worst_px < 1e-6);
    CHECK(worst_point < 1e-5);  // ill-conditioned next to the Kannala-Brandt fold (4e-6 seen)
    CHECK(double(accepted) > 0.9 * double(total));  // strong random lenses fold in the corners
  }
}

TEST_CASE("deproject(project(point)) is the point for random points in view",
          "[vision][camera_model][property]") {
  test::Random rng(1302);
  const int cameras = 500 / kScale, per_camera = 400;
  double worst = 0;
  long projected = 0;
  for (int c = 0; c < cameras; ++c) {
    const CameraModeld cam(random_camera(rng, DistortionModel(rng.integer(0, 3))));
    for (int i = 0; i < per_camera; ++i) {
      const double z = rng.uniform(0.05, 10.0);
      const Eigen::Vector3d p(rng.uniform(-0.6, 0.6) * z, rng.uniform(-0.4, 0.4) * z, z);
      const auto px = cam.project(p);
      if (!px) continue;
      ++projected;
      REQUIRE(px->allFinite());
      const auto back = cam.deproject(*px, z);
      REQUIRE(back.has_value());
      worst = std::max(worst, (*back - p).norm() / z);
    }
  }
  CHECK(projected > long(0.9 * cameras * per_camera));
  CHECK(worst < 1e-9);
}
