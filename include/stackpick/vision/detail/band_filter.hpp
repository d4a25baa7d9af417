/**
 * @file
 * @brief The hardware pipeline's filter stage (thesis 4.2 step 3: Gaussian → bilateral
 * → box) computed only on a band of rows, bit-identical to filtering the whole isolation
 * rectangle (namespace stackpick::detail). OpenCV; the scratch images are allocated once.
 */
#pragma once

#include <algorithm>
#include <cstdint>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace stackpick {
namespace detail {

/// Kernel sizes and widths of the thesis's filter chain (HardwareNotchParams' fields).
struct FilterChain {
  int gaussian_ksize = 3;             ///< Gaussian kernel (odd)
  double gaussian_sigma = 0;          ///< 0: OpenCV derives σ from the kernel size
  int bilateral_d = 9;                ///< bilateral neighbourhood diameter
  double bilateral_sigma_color = 75;  ///< σ_r of the bilateral filter (grey levels)
  double bilateral_sigma_space = 75;  ///< σ_s of the bilateral filter (pixels)
  int box_ksize = 3;                  ///< normalised box filter (odd)

  /// How far (px) a box output pixel depends on the colour image: the three radii.
  int reach() const noexcept { return gaussian_ksize / 2 + bilateral_d / 2 + box_ksize / 2; }
};

/// Scratch of the filter stage: each filter's output, image-sized, zero until written.
struct BandFilterScratch {
  cv::Mat gauss;      ///< Gaussian output
  cv::Mat bilateral;  ///< bilateral output
  cv::Mat filtered;   ///< box output: what the colour scan reads

  /// Allocates the three images (once, at construction of the detector).
  void create(cv::Size size) {
    for (cv::Mat* m : {&gauss, &bilateral, &filtered}) {
      m->create(size, CV_8UC3);
      m->setTo(0);
    }
  }
};

/**
 * @brief Gaussian → bilateral → box such that @p s.filtered is exactly, on @p band, what
 * filtering the whole of @p iso gives (borders reflected at @p iso's edges, as with
 * BORDER_REFLECT_101 | BORDER_ISOLATED on @p iso).
 *
 * Each filter computes only what the next one reads: its source is a header over the
 * pixels it may read (what it writes grown by its radius, clipped to @p iso), so OpenCV's
 * non-isolated border takes the real pixels beyond and reflects exactly where filtering
 * the whole isolation reflects. The Gaussian alone runs isolated on all it reads: OpenCV's
 * fixed-point Gaussian rounds differently (one grey level) when it takes its border from
 * a parent image. @p band = @p iso gives the thesis's full filtering.
 */
inline void filter_band(const cv::Mat& color, const cv::Rect& iso, const cv::Rect& band,
                        const FilterChain& fc, BandFilterScratch& s) {
  const auto clip = [&](int x0, int y0, int x1, int y1) {
    x0 = std::max(x0, iso.x);
    y0 = std::max(y0, iso.y);
    x1 = std::min(x1, iso.x + iso.width);
    y1 = std::min(y1, iso.y + iso.height);
    return cv::Rect(x0, y0, std::max(0, x1 - x0), std::max(0, y1 - y0));
  };
  const auto grow = [&](const cv::Rect& r, int d) {
    return clip(r.x - d, r.y - d, r.x + r.width + d, r.y + r.height + d);
  };
  const bool whole = band == iso;
  const cv::Rect o3 = grow(band, 0);  // box output
  if (o3.area() <= 0) return;
  const cv::Rect o2 = grow(o3, whole ? 0 : fc.box_ksize / 2);       // bilateral output
  const cv::Rect o1 = grow(o2, whole ? 0 : fc.bilateral_d / 2);     // Gaussian output
  const cv::Rect o0 = grow(o1, whole ? 0 : fc.gaussian_ksize / 2);  // colour read
  const auto header = [](const cv::Mat& m, const cv::Rect& r) {
    // A Mat over user data knows no parent: locateROI() sees exactly these pixels.
    return cv::Mat(r.height, r.width, m.type(), const_cast<std::uint8_t*>(m.ptr(r.y, r.x)), m.step[0]);
  };
  const auto part = [](const cv::Mat& h, const cv::Rect& outer, const cv::Rect& r) {
    return h(cv::Rect(r.x - outer.x, r.y - outer.y, r.width, r.height));
  };
  const int border = cv::BORDER_REFLECT_101;
  cv::Mat gdst = header(s.gauss, o0), bdst = header(s.bilateral, o2), fdst = header(s.filtered, o3);
  cv::GaussianBlur(header(color, o0), gdst, cv::Size(fc.gaussian_ksize, fc.gaussian_ksize), fc.gaussian_sigma,
                   fc.gaussian_sigma, border | cv::BORDER_ISOLATED);
  cv::bilateralFilter(part(header(s.gauss, o1), o1, o2), bdst, fc.bilateral_d, fc.bilateral_sigma_color,
                      fc.bilateral_sigma_space, border);
  cv::blur(part(header(s.bilateral, o2), o2, o3), fdst, cv::Size(fc.box_ksize, fc.box_ksize),
           cv::Point(-1, -1), border);
}

}  // namespace detail
}  // namespace stackpick
