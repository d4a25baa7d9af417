// An analytic scene for vision tests: axis-aligned boxes on the belt plane z_W = 0,
// rendered into a depth image by exact ray casting (independent of the library's
// registration and deprojection code; it only uses CameraModel::pixel_to_ray for rays).
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <stackpick/vision/camera_model.hpp>

namespace stackpick::test {

struct Box {
  Eigen::Vector3d lo, hi;  // world frame, metres
};

struct Scene {
  std::vector<Box> boxes;
  bool belt = true;  // the plane z = 0

  /// Camera-frame depth (z) of the first hit along the camera ray, or +inf.
  double depth_along(const Posed& world_T_cam, const Eigen::Vector3d& ray_cam) const {
    const Eigen::Vector3d o = world_T_cam.translation();
    const Eigen::Vector3d d = world_T_cam.linear() * ray_cam;  // P(z) = o + z d, z = camera depth
    double best = std::numeric_limits<double>::infinity();
    if (belt && d.z() < 0) best = -o.z() / d.z();
    for (const Box& b : boxes) {
      double t0 = 0.0, t1 = best;
      bool hit = true;
      for (int a = 0; a < 3 && hit; ++a) {
        if (std::abs(d[a]) < 1e-15) {
          hit = o[a] >= b.lo[a] && o[a] <= b.hi[a];
          continue;
        }
        double ta = (b.lo[a] - o[a]) / d[a], tb = (b.hi[a] - o[a]) / d[a];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
        hit = t0 <= t1;
      }
      if (hit && t0 > 0 && t0 < best) best = t0;
    }
    return best;
  }

  /// Exact depth image (metres, CV_64F; +inf where nothing is hit) of a camera.
  cv::Mat render_metres(const CameraModeld& cam, const Posed& world_T_cam) const {
    cv::Mat out(cam.height(), cam.width(), CV_64F);
    for (int v = 0; v < cam.height(); ++v)
      for (int u = 0; u < cam.width(); ++u) {
        const auto ray = cam.pixel_to_ray(Eigen::Vector2d(u, v));
        out.at<double>(v, u) = ray ? depth_along(world_T_cam, *ray) : std::numeric_limits<double>::infinity();
      }
    return out;
  }
};

/// The reference cell's stack line: envelopes 0.241 m across (x), 0.105 m high, along the
/// whole belt (y), centred on x = 0.80; notches 0.015 m out toward −x at the given y.
inline Scene envelope_line(const std::vector<double>& notch_y) {
  Scene s;
  s.boxes.push_back({Eigen::Vector3d(0.80 - 0.1205, -1.0, 0.0), Eigen::Vector3d(0.80 + 0.1205, 1.0, 0.105)});
  for (const double y : notch_y)
    s.boxes.push_back({Eigen::Vector3d(0.80 - 0.1205 - 0.015, y - 0.000775, 0.0),
                       Eigen::Vector3d(0.80 - 0.1205, y, 0.105)});
  return s;
}

/// A D455-like depth image from exact metres: noise σ = z²·s/(f·B), edge blur (pixels
/// whose 5×5 neighbourhood spans a depth step become its mean: flying pixels), random
/// holes and gross outliers, quantised to depth units.
inline cv::Mat sensor_depth(const cv::Mat& metres, double depth_scale, std::uint32_t seed,
                            double hole_fraction = 0.03, double outlier_fraction = 0.01) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  // 5×5 min, max and mean with replicated borders (the scenes have a belt: all finite).
  cv::Mat lo, hi, mean;
  const cv::Mat k5 = cv::Mat::ones(5, 5, CV_8U);
  cv::erode(metres, lo, k5, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  cv::dilate(metres, hi, k5, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  cv::blur(metres, mean, cv::Size(5, 5), cv::Point(-1, -1), cv::BORDER_REPLICATE);
  cv::Mat out(metres.size(), CV_16UC1, cv::Scalar(0));
  for (int v = 0; v < metres.rows; ++v)
    for (int u = 0; u < metres.cols; ++u) {
      double z = metres.at<double>(v, u);
      if (!std::isfinite(z)) continue;
      if (hi.at<double>(v, u) - lo.at<double>(v, u) > 0.02) z = mean.at<double>(v, u);  // blurred edge
      z += n01(gen) * z * z * 0.08 / (640.0 * 0.095);
      const double r = u01(gen);
      if (r < hole_fraction) continue;
      if (r < hole_fraction + outlier_fraction) z += (u01(gen) - 0.5) * 0.4;
      out.at<std::uint16_t>(v, u) = static_cast<std::uint16_t>(std::lround(z / depth_scale));
    }
  return out;
}

}  // namespace stackpick::test
