/**
 * @file
 * @brief Image utilities the notch detectors share (namespace stackpick::detail):
 * Otsu's threshold and the median of a histogram, BGR colour distance and per-channel
 * medians, a robust (iteratively trimmed) line fit, and a 50 % colour crossing along a
 * pixel walk. Allocation-free.
 */
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include <opencv2/core.hpp>

namespace stackpick {
namespace detail {

/// Otsu's threshold over a histogram (returns the last bin of the lower class).
inline int otsu_bin(const int* hist, int n) noexcept {
  double total = 0, sum = 0;
  for (int i = 0; i < n; ++i) {
    total += hist[i];
    sum += double(i) * hist[i];
  }
  if (total <= 0) return -1;
  double w0 = 0, sum0 = 0, best = -1;
  int best_i = -1;
  for (int i = 0; i < n - 1; ++i) {
    // An empty bin repeats the previous bin's split (which did not, or did, become the
    // best already): skipping it changes nothing, and most of the bins are empty.
    if (hist[i] == 0) continue;
    w0 += hist[i];
    sum0 += double(i) * hist[i];
    if (w0 <= 0) continue;
    const double w1 = total - w0;
    if (w1 <= 0) break;
    const double m0 = sum0 / w0, m1 = (sum - sum0) / w1;
    const double between = w0 * w1 * (m0 - m1) * (m0 - m1);
    if (between > best) {
      best = between;
      best_i = i;
    }
  }
  return best_i;
}

/// Median bin of hist[lo..hi], or -1 when empty.
inline int median_bin(const int* hist, int lo, int hi) noexcept {
  long total = 0;
  for (int i = lo; i <= hi; ++i) total += hist[i];
  if (total == 0) return -1;
  long acc = 0;
  for (int i = lo; i <= hi; ++i) {
    acc += hist[i];
    if (2 * acc >= total) return i;
  }
  return hi;
}

/// Colour of a BGR pixel as floats.
inline std::array<float, 3> bgr(const cv::Mat& m, int row, int col) noexcept {
  const cv::Vec3b& p = m.at<cv::Vec3b>(row, col);
  return {float(p[0]), float(p[1]), float(p[2])};
}

inline float colour_distance(const std::array<float, 3>& a, const std::array<float, 3>& b) noexcept {
  const float d0 = a[0] - b[0], d1 = a[1] - b[1], d2 = a[2] - b[2];
  return std::sqrt(d0 * d0 + d1 * d1 + d2 * d2);
}

/// Per-channel median of up to N colours (destroys the input order).
template <std::size_t N>
std::array<float, 3> median_colour(std::array<std::array<float, N>, 3>& ch, std::size_t n) noexcept {
  std::array<float, 3> out{{0, 0, 0}};
  if (n == 0) return out;
  for (int c = 0; c < 3; ++c) {
    auto* b = ch[std::size_t(c)].data();
    std::nth_element(b, b + n / 2, b + n);
    out[std::size_t(c)] = b[n / 2];
  }
  return out;
}

/**
 * @brief Per-channel median of 8-bit colours by counting: the same value as
 * median_colour() on the same colours as floats (the element of rank n/2), without its
 * data-dependent branches. Four interleaved count tables over the values' own range
 * break the store-to-load chains of repeated values (a belt is nearly one colour).
 */
class ByteMedian {
 public:
  /// Per-channel median of @p n colours at @p px (n ≥ 0; n = 0 gives zeros).
  std::array<float, 3> median(const cv::Vec3b* px, int n) noexcept {
    std::array<float, 3> out{{0, 0, 0}};
    if (n <= 0) return out;
    for (int c = 0; c < 3; ++c) {
      int lo = 255, hi = 0;
      for (int i = 0; i < n; ++i) {
        lo = std::min(lo, int(px[i][c]));
        hi = std::max(hi, int(px[i][c]));
      }
      for (int i = 0; i < n; ++i) ++count_[std::size_t(i & 3)][std::size_t(px[i][c])];
      // The element of rank n/2 (0-based): the first value whose cumulative count exceeds it.
      const int rank = n / 2;
      int acc = 0, v = lo;
      for (; v < hi; ++v) {
        acc += count_[0][std::size_t(v)] + count_[1][std::size_t(v)] + count_[2][std::size_t(v)] +
               count_[3][std::size_t(v)];
        if (acc > rank) break;
      }
      out[std::size_t(c)] = float(v);
      for (auto& t : count_) std::fill(t.begin() + lo, t.begin() + hi + 1, std::uint16_t(0));
    }
    return out;
  }

 private:
  std::array<std::array<std::uint16_t, 256>, 4> count_{};
};

/// Least-squares line y = a + b x through weighted points with iterative rejection of
/// points farther than max(min_tol, 3·MAD) from the fit. Returns false with fewer than
/// min_points inliers. Arrays are scratch (modified: rejected points get weight 0).
inline bool robust_line_fit(const float* x, const float* y, float* w, int n, int min_points, float min_tol,
                            double& a, double& b, double& rms, int& used) noexcept {
  float resid[1024];
  if (n > 1024) n = 1024;
  for (int iter = 0; iter < 4; ++iter) {
    double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    int cnt = 0;
    for (int i = 0; i < n; ++i) {
      if (w[i] <= 0) continue;
      sw += w[i];
      sx += w[i] * x[i];
      sy += w[i] * y[i];
      sxx += w[i] * double(x[i]) * x[i];
      sxy += w[i] * double(x[i]) * y[i];
      ++cnt;
    }
    if (cnt < min_points) return false;
    const double mx = sx / sw, my = sy / sw;
    const double vxx = sxx / sw - mx * mx;
    if (vxx > 1e-9) {
      b = (sxy / sw - mx * my) / vxx;
    } else {
      b = 0;
    }
    a = my - b * mx;
    int m = 0;
    double ss = 0;
    for (int i = 0; i < n; ++i) {
      if (w[i] <= 0) continue;
      const double r = std::abs(y[i] - (a + b * x[i]));
      resid[m++] = float(r);
      ss += r * r;
    }
    rms = std::sqrt(ss / m);
    used = m;
    std::nth_element(resid, resid + m / 2, resid + m);
    const float tol = std::max(min_tol, 3.0f * 1.4826f * resid[m / 2]);
    bool changed = false;
    for (int i = 0; i < n; ++i) {
      if (w[i] <= 0) continue;
      if (std::abs(y[i] - float(a + b * x[i])) > tol) {
        w[i] = 0;
        changed = true;
      }
    }
    if (!changed) return true;
  }
  return true;
}

/// 50 % crossing between colour levels `from` and `to` along a pixel walk starting at
/// (row0, col0) and stepping (drow, dcol) for up to n steps; returns the fractional step
/// index of the crossing (linear interpolation of the projection), or -1.
inline float crossing_along(const cv::Mat& img, int row0, int col0, int drow, int dcol, int n,
                            const std::array<float, 3>& from, const std::array<float, 3>& to) noexcept {
  const float d0 = to[0] - from[0], d1 = to[1] - from[1], d2 = to[2] - from[2];
  const float den = d0 * d0 + d1 * d1 + d2 * d2;
  if (!(den > 1.0f)) return -1;
  float prev = 0;
  for (int k = 0; k < n; ++k) {
    const int r = row0 + k * drow, c = col0 + k * dcol;
    if (r < 0 || c < 0 || r >= img.rows || c >= img.cols) return -1;
    const auto p = bgr(img, r, c);
    const float s = ((p[0] - from[0]) * d0 + (p[1] - from[1]) * d1 + (p[2] - from[2]) * d2) / den;
    if (k > 0 && s >= 0.5f && prev < 0.5f) return float(k - 1) + (0.5f - prev) / (s - prev);
    prev = s;
  }
  return -1;
}

}  // namespace detail
}  // namespace stackpick
