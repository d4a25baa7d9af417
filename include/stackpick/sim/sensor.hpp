/**
 * @file
 * @brief Sensor models of the simulated RGB-D camera: exposure (auto or fixed) under
 * 42–418 lux, photon shot noise and read noise, gamma and 8-bit quantisation for colour;
 * the stereo depth error σ_z = z²·s/(f·B), the sensor's limited effective resolution,
 * edge blur, holes and depth_scale quantisation for depth.
 *
 * Colour radiometry (after an optional Gaussian lens blur): a pixel's linear radiance ρ is in units of a white (albedo 1) top
 * face under the scene's light. The sensor collects n_e = ρ·E·t_exp·k electrons
 * (E illuminance in lux, t_exp the exposure time, k `electrons_per_lux_second`), adds
 * Poisson shot noise (Gaussian, σ = √n_e) and Gaussian read noise, multiplies by the
 * analog gain, clips at the full well, and maps the fraction of full scale through a
 * 12-bit ADC and a gamma 1/γ curve to 8 bits. Auto exposure picks t_exp (then gain) so
 * that the image's mean signal is `auto_target` of full scale, like a camera's mean
 * metering; fixed exposure keeps t_exp and gain, so dim light gives a dark, low-contrast,
 * noisy image.
 *
 * Depth (thesis section 4.2: the hardware depth is too coarse and noisy for notches): a
 * stereo sensor with baseline B and sub-pixel disparity error s has σ_z = z²·s/(f·B)
 * (≈ 1.3 mm at 1 m for the D455 defaults). Its block matching cannot resolve structures
 * narrower than its window: the ideal per-pixel depth is median-filtered over
 * `resolve_window` pixels (separably: rows, then columns), so a sub-pixel notch envelope
 * vanishes while faces larger than the window survive; then Gaussian edge blur, holes (random, and at depth
 * discontinuities), noise, and quantisation to `depth_scale` units (0 = no data).
 *
 * Thin protrusions (the notch plates and their side faces, thesis 4.2: "Notches, being
 * quite thin, pose a challenge for RGB-D cameras"; 4.3: the hardware depth "is not precise
 * enough to get the notch depths") are modelled before all of that, by
 * `DepthSensorParams::protrusions`: `Absent` (the default, what the thesis's D455
 * showed: depth as if the protrusion were not there), `Smeared` (only faces wider than
 * the matching window show, eroded, ringed by pixels with no data) or `Resolved` (the
 * exact geometry). Colour always sees the true geometry.
 */
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "stackpick/core/error.hpp"

namespace stackpick {

/// How the colour sensor sets its exposure.
enum class ExposureMode { Auto, Fixed };

/// @brief Colour sensor parameters (defaults: a D455-class global-shutter RGB sensor).
struct ColorSensorParams {
  ExposureMode exposure = ExposureMode::Auto;
  double exposure_time_s = 0.010;      ///< fixed mode: exposure time, s (white paper ≈ 90 % at 418 lux)
  double gain = 1.0;                   ///< fixed mode: analog gain
  double auto_target = 0.18;           ///< auto mode: mean signal as a fraction of full scale
  double min_exposure_time_s = 1e-4;   ///< auto mode limits
  double max_exposure_time_s = 0.033;  ///< one frame at 30 fps
  double max_gain = 8.0;
  double electrons_per_lux_second = 2500.0;  ///< k: electrons per lux·s for a white top face
  double full_well_electrons = 10000.0;      ///< saturation
  double read_noise_electrons = 4.0;         ///< RMS read noise
  double gamma = 2.2;                        ///< output curve v = x^(1/γ)
  bool noise = true;                         ///< false: noiseless (exact exposure and quantisation only)
  /// Gaussian σ of the lens's blur, px, applied to the radiance before exposure. 0 (the
  /// default) keeps the optics ideal; real M12/C-mount lenses are about 0.4–0.7 px.
  double optical_blur_px = 0.0;
  /// Smear the radiance over the exposure time along the belt's image motion (the line
  /// moves v·t_exp during one exposure: 0.19 mm at 0.019 m/s and 10 ms, 0.6 mm at 33 ms).
  bool motion_blur = false;
  int edge_samples_per_axis = 4;  ///< supersampling grid in pixels with mixed coverage (n×n samples)
  bool supersample_all = false;   ///< supersample every pixel (the naive reference; slow)
};

/**
 * @brief How the depth sensor sees thin protrusions (the notch plates, about 1 mm thick,
 * sticking 10–20 mm out of the line, and their side faces). to_string(): `absent`,
 * `smeared`, `resolved`.
 */
enum class ThinProtrusionDepth {
  Absent,  ///< not in the depth image at all: depth as if the protrusion were not there (thesis 4.2/4.3, default)
  Smeared,   ///< only faces wider than the matching window show, eroded, with invalid pixels around them
  Resolved,  ///< the exact geometry (an idealised sensor)
};

/// `absent`, `smeared` or `resolved`.
inline const char* to_string(ThinProtrusionDepth m) noexcept {
  switch (m) {
    case ThinProtrusionDepth::Absent: return "absent";
    case ThinProtrusionDepth::Smeared: return "smeared";
    case ThinProtrusionDepth::Resolved: return "resolved";
  }
  return "?";
}

/// @brief Depth sensor parameters (defaults: a D455-class active stereo camera).
struct DepthSensorParams {
  /// How thin protrusions (notches) show in depth; the default is what the thesis's
  /// D455 gave at 1 m (section 4.2): not at all.
  ThinProtrusionDepth protrusions = ThinProtrusionDepth::Absent;
  int matching_window_px =
      7;  ///< smeared: stereo matching window; a protrusion region narrower than this in either image direction vanishes
  int smear_erode_px = 1;      ///< smeared: what survives is eroded by this many pixels
  int smear_invalid_px = 2;    ///< smeared: pixels with no data around what survives
  double depth_scale = 0.001;  ///< metres per depth unit (docs/cell-model.md)
  double subpixel = 0.08;      ///< s: RMS disparity error, pixels
  double baseline = 0.095;     ///< B: stereo baseline, m (D455)
  int resolve_window =
      5;  ///< median window (3 or 5 px; 1 = off): structures narrower than ~half of it vanish
  double edge_blur_px = 1.2;               ///< Gaussian σ of the edge blur, px (0 = off)
  double edge_hole_threshold = 0.03;       ///< depth step within 3×3 px that counts as a discontinuity, m
  double edge_hole_probability = 0.35;     ///< chance that a pixel at a discontinuity has no data
  double random_hole_probability = 0.002;  ///< chance that any pixel has no data
  double min_range = 0.2;                  ///< m; nearer is no data
  double max_range = 6.0;                  ///< m; farther is no data
  bool noise = true;                       ///< false: no noise and no holes (blur and quantisation kept)
};

/// @brief The exposure a colour frame was taken with.
struct ExposureInfo {
  double exposure_time_s = 0;
  double gain = 1;
  double mean_signal = 0;  ///< mean signal as a fraction of full scale (before noise)
};

/// @throws InvalidArgument naming the field when a colour sensor parameter is unusable.
inline void validate_color_sensor(const ColorSensorParams& p) {
  STACKPICK_CHECK(std::isfinite(p.exposure_time_s) && p.exposure_time_s > 0, "color.exposure_time_s",
                  "must be positive");
  STACKPICK_CHECK(std::isfinite(p.gain) && p.gain > 0, "color.gain", "must be positive");
  STACKPICK_CHECK(std::isfinite(p.auto_target) && p.auto_target > 0 && p.auto_target < 1, "color.auto_target",
                  "must be in (0, 1)");
  STACKPICK_CHECK(p.min_exposure_time_s > 0 && p.max_exposure_time_s >= p.min_exposure_time_s,
                  "color.max_exposure_time_s", "must satisfy 0 < min <= max");
  STACKPICK_CHECK(std::isfinite(p.max_gain) && p.max_gain >= 1, "color.max_gain", "must be >= 1");
  STACKPICK_CHECK(std::isfinite(p.electrons_per_lux_second) && p.electrons_per_lux_second > 0,
                  "color.electrons_per_lux_second", "must be positive");
  STACKPICK_CHECK(std::isfinite(p.full_well_electrons) && p.full_well_electrons > 0,
                  "color.full_well_electrons", "must be positive");
  STACKPICK_CHECK(std::isfinite(p.read_noise_electrons) && p.read_noise_electrons >= 0,
                  "color.read_noise_electrons", "must be >= 0");
  STACKPICK_CHECK(std::isfinite(p.gamma) && p.gamma >= 1 && p.gamma <= 4, "color.gamma", "must be in [1, 4]");
  STACKPICK_CHECK(std::isfinite(p.optical_blur_px) && p.optical_blur_px >= 0 && p.optical_blur_px <= 10,
                  "color.optical_blur_px", "must be in [0, 10]");
  STACKPICK_CHECK(p.edge_samples_per_axis >= 1 && p.edge_samples_per_axis <= 16,
                  "color.edge_samples_per_axis", "must be in [1, 16]");
}

/// @throws InvalidArgument naming the field when a depth sensor parameter is unusable.
inline void validate_depth_sensor(const DepthSensorParams& p) {
  STACKPICK_CHECK(std::isfinite(p.depth_scale) && p.depth_scale > 0, "depth.depth_scale", "must be positive");
  STACKPICK_CHECK(std::isfinite(p.subpixel) && p.subpixel >= 0, "depth.subpixel", "must be >= 0");
  STACKPICK_CHECK(std::isfinite(p.baseline) && p.baseline > 0, "depth.baseline", "must be positive");
  STACKPICK_CHECK(p.resolve_window == 1 || p.resolve_window == 3 || p.resolve_window == 5,
                  "depth.resolve_window", "must be 1, 3 or 5");
  STACKPICK_CHECK(std::isfinite(p.edge_blur_px) && p.edge_blur_px >= 0 && p.edge_blur_px <= 10,
                  "depth.edge_blur_px", "must be in [0, 10]");
  STACKPICK_CHECK(p.edge_hole_probability >= 0 && p.edge_hole_probability <= 1, "depth.edge_hole_probability",
                  "must be in [0, 1]");
  STACKPICK_CHECK(p.random_hole_probability >= 0 && p.random_hole_probability <= 1,
                  "depth.random_hole_probability", "must be in [0, 1]");
  STACKPICK_CHECK(std::isfinite(p.edge_hole_threshold) && p.edge_hole_threshold > 0,
                  "depth.edge_hole_threshold", "must be positive");
  STACKPICK_CHECK(p.min_range >= 0 && p.max_range > p.min_range, "depth.max_range",
                  "must exceed min_range >= 0");
  STACKPICK_CHECK(p.max_range / p.depth_scale < 65535.0, "depth.max_range",
                  "does not fit 16 bits at this depth_scale");
  STACKPICK_CHECK(p.protrusions == ThinProtrusionDepth::Absent ||
                      p.protrusions == ThinProtrusionDepth::Smeared ||
                      p.protrusions == ThinProtrusionDepth::Resolved,
                  "depth.protrusions", "must be Absent, Smeared or Resolved");
  STACKPICK_CHECK(p.matching_window_px >= 1 && p.matching_window_px <= 31, "depth.matching_window_px",
                  "must be in [1, 31]");
  STACKPICK_CHECK(p.smear_erode_px >= 0 && p.smear_erode_px <= 10, "depth.smear_erode_px",
                  "must be in [0, 10]");
  STACKPICK_CHECK(p.smear_invalid_px >= 0 && p.smear_invalid_px <= 10, "depth.smear_invalid_px",
                  "must be in [0, 10]");
}

/// @brief The RMS depth error of a stereo sensor at depth z: σ_z = z²·s/(f·B), m.
/// @param[in] z depth, m; @param[in] f focal length, px; @param[in] p the sensor
inline double depth_noise_sigma(double z, double f, const DepthSensorParams& p) noexcept {
  return z * z * p.subpixel / (f * p.baseline);
}

namespace detail {

/// Fast seeded noise: splitmix64 bits; unit Gaussians from a 4096-entry quantile table
/// (normalised to exactly unit variance; tails cut at ±3.5σ), four per 64-bit draw.
class NoiseSource {
 public:
  explicit NoiseSource(std::uint64_t seed) noexcept
      : state_(seed * 0xD1B54A32D192ED03ull + 0x8CB92BA72F3D8DD7ull) {}

  std::uint64_t next() noexcept {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  /// A unit Gaussian deviate.
  float gaussian() noexcept {
    if (left_ == 0) {
      bits_ = next();
      left_ = 5;
    }
    const float g = table()[bits_ & 4095u];
    bits_ >>= 12;
    --left_;
    return g;
  }
  /// Uniform in [0, 1).
  double uniform() noexcept { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }

  static const std::array<float, 4096>& table() {
    static const std::array<float, 4096> t = [] {
      std::array<float, 4096> q{};
      double sum2 = 0;
      std::array<double, 4096> qd{};
      for (int i = 0; i < 4096; ++i) {
        const double p = (i + 0.5) / 4096.0;  // quantile by bisection on the normal CDF
        double lo = -6, hi = 6;
        for (int it = 0; it < 60; ++it) {
          const double mid = 0.5 * (lo + hi);
          (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
        }
        qd[static_cast<std::size_t>(i)] = 0.5 * (lo + hi);
        sum2 += qd[static_cast<std::size_t>(i)] * qd[static_cast<std::size_t>(i)];
      }
      const double scale = 1.0 / std::sqrt(sum2 / 4096.0);
      for (std::size_t i = 0; i < 4096; ++i) q[i] = static_cast<float>(qd[i] * scale);
      return q;
    }();
    return t;
  }

 private:
  std::uint64_t state_;
  std::uint64_t bits_ = 0;
  int left_ = 0;
};

/// The exposure (time, gain) for a frame whose mean linear radiance is @p mean_radiance.
inline ExposureInfo choose_exposure(const ColorSensorParams& p, double illuminance_lux,
                                    double mean_radiance) {
  ExposureInfo e;
  const double per_time_gain = std::max(mean_radiance, 1e-6) * illuminance_lux * p.electrons_per_lux_second;
  if (p.exposure == ExposureMode::Fixed) {
    e.exposure_time_s = p.exposure_time_s;
    e.gain = p.gain;
  } else {
    const double tg = p.auto_target * p.full_well_electrons / per_time_gain;  // required t·gain
    e.exposure_time_s = std::clamp(tg, p.min_exposure_time_s, p.max_exposure_time_s);
    e.gain = std::clamp(tg / e.exposure_time_s, 1.0, p.max_gain);
  }
  e.mean_signal = per_time_gain * e.exposure_time_s * e.gain / p.full_well_electrons;
  return e;
}

inline float median3(float a, float b, float c) noexcept {
  return std::max(std::min(a, b), std::min(std::max(a, b), c));
}
/// Median of five without branches (vectorises): median3(e, max(min(a,b), min(c,d)), min(max(a,b), max(c,d))).
inline float median5(float a, float b, float c, float d, float e) noexcept {
  return median3(e, std::max(std::min(a, b), std::min(c, d)), std::min(std::max(a, b), std::max(c, d)));
}

/**
 * @brief Separable median over a w×1 then a 1×w window (w = 3 or 5, replicated borders):
 * like a w×w median it removes structures narrower than about w/2 pixels in either image
 * direction and keeps larger steps sharp, at a fraction of the cost.
 */
inline void separable_median(const cv::Mat& in, cv::Mat& out, int w) {
  CV_Assert(in.type() == CV_32FC1 && (w == 3 || w == 5));
  const int H = in.rows, W = in.cols, r = w / 2;
  cv::Mat tmp(H, W, CV_32F);
  out.create(H, W, CV_32F);
  std::vector<float> pad(static_cast<std::size_t>(W + 2 * r));
  for (int y = 0; y < H; ++y) {
    const float* src = in.ptr<float>(y);
    for (int x = -r; x < W + r; ++x) pad[static_cast<std::size_t>(x + r)] = src[std::clamp(x, 0, W - 1)];
    const float* p = pad.data() + r;
    float* dst = tmp.ptr<float>(y);
    if (w == 5)
      for (int x = 0; x < W; ++x) dst[x] = median5(p[x - 2], p[x - 1], p[x + 1], p[x + 2], p[x]);
    else
      for (int x = 0; x < W; ++x) dst[x] = median3(p[x - 1], p[x], p[x + 1]);
  }
  for (int y = 0; y < H; ++y) {
    const float* rows[5];
    for (int k = -r; k <= r; ++k) rows[k + r] = tmp.ptr<float>(std::clamp(y + k, 0, H - 1));
    float* dst = out.ptr<float>(y);
    if (w == 5)
      for (int x = 0; x < W; ++x)
        dst[x] = median5(rows[0][x], rows[1][x], rows[3][x], rows[4][x], rows[2][x]);
    else
      for (int x = 0; x < W; ++x) dst[x] = median3(rows[0][x], rows[1][x], rows[2][x]);
  }
}

/**
 * @brief Linear radiance (CV_32FC3, BGR) → 8-bit BGR colour image with the colour
 * sensor model (see the file comment).
 */
inline void expose_color(const cv::Mat& sharp, const ColorSensorParams& p, double illuminance_lux,
                         std::uint64_t seed, cv::Mat& out, ExposureInfo* info_out = nullptr,
                         double velocity_u_px_s = 0, double velocity_v_px_s = 0) {
  CV_Assert(sharp.type() == CV_32FC3);
  cv::Mat radiance = sharp;
  if (p.optical_blur_px > 0) {
    cv::Mat blurred;
    cv::GaussianBlur(sharp, blurred, cv::Size(0, 0), p.optical_blur_px, p.optical_blur_px,
                     cv::BORDER_REPLICATE);
    radiance = blurred;
  }
  const cv::Scalar m = cv::mean(radiance);
  const double mean_rad = (m[0] + m[1] + m[2]) / 3.0;
  const ExposureInfo info = choose_exposure(p, illuminance_lux, mean_rad);
  if (info_out) *info_out = info;
  if (p.motion_blur) {
    // The exposure centred on the frame's time: a segment of length |v|·t_exp through
    // each pixel, as a kernel of 64 bilinear splats (sub-pixel lengths are kept).
    const double du = velocity_u_px_s * info.exposure_time_s, dv = velocity_v_px_s * info.exposure_time_s;
    if (std::hypot(du, dv) > 0.01) {
      const int R = static_cast<int>(std::ceil(0.5 * std::max(std::abs(du), std::abs(dv)))) + 1;
      cv::Mat k = cv::Mat::zeros(2 * R + 1, 2 * R + 1, CV_32F);
      constexpr int kSplats = 64;
      for (int i = 0; i < kSplats; ++i) {
        const double f = (i + 0.5) / kSplats - 0.5;
        const double x = R + f * du, y = R + f * dv;
        const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
        const float ax = static_cast<float>(x - x0), ay = static_cast<float>(y - y0);
        k.at<float>(y0, x0) += (1 - ax) * (1 - ay) / kSplats;
        k.at<float>(y0, x0 + 1) += ax * (1 - ay) / kSplats;
        k.at<float>(y0 + 1, x0) += (1 - ax) * ay / kSplats;
        k.at<float>(y0 + 1, x0 + 1) += ax * ay / kSplats;
      }
      cv::Mat smeared;
      cv::filter2D(radiance, smeared, CV_32F, k, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
      radiance = smeared;
    }
  }
  // 12-bit ADC code → 8-bit output through the gamma curve.
  std::array<std::uint8_t, 4097> lut;
  for (int i = 0; i < 4096; ++i)
    lut[static_cast<std::size_t>(i)] =
        static_cast<std::uint8_t>(std::lround(255.0 * std::pow(i / 4095.0, 1.0 / p.gamma)));
  lut[4096] = 255;
  const float e_per_rad =
      static_cast<float>(illuminance_lux * p.electrons_per_lux_second * info.exposure_time_s);
  const float code_per_e = static_cast<float>(4095.0 * info.gain / p.full_well_electrons);
  const float full_well = static_cast<float>(p.full_well_electrons);
  const float read2 = static_cast<float>(p.read_noise_electrons * p.read_noise_electrons);
  NoiseSource rng(seed);
  out.create(radiance.size(), CV_8UC3);
  const std::uint8_t* L = lut.data();
  const int n = radiance.cols * 3;
  for (int r = 0; r < radiance.rows; ++r) {
    const float* in = radiance.ptr<float>(r);
    std::uint8_t* o = out.ptr<std::uint8_t>(r);
    if (p.noise) {
      for (int i = 0; i < n; ++i) {
        float ne = std::max(in[i], 0.0f) * e_per_rad;
        ne += std::sqrt(ne + read2) * rng.gaussian();
        ne = std::min(std::max(ne, 0.0f), full_well);
        // ne >= 0: adding 0.5 and truncating rounds half up, cheaper than lround per pixel.
        // NOLINTNEXTLINE(bugprone-incorrect-roundings)
        o[i] = L[static_cast<int>(std::min(ne * code_per_e, 4095.0f) + 0.5f)];
      }
    } else {
      for (int i = 0; i < n; ++i) {
        const float ne = std::min(std::max(in[i], 0.0f) * e_per_rad, full_well);
        // ne >= 0: adding 0.5 and truncating rounds half up, cheaper than lround per pixel.
        // NOLINTNEXTLINE(bugprone-incorrect-roundings)
        o[i] = L[static_cast<int>(std::min(ne * code_per_e, 4095.0f) + 0.5f)];
      }
    }
  }
}

/**
 * @brief The depth the sensor's matching reports before its noise (see the file
 * comment): @p with is the exact camera z of the true scene, @p without the same scene
 * with every thin protrusion moved back into its line (CV_32FC1, metres, 0 = nothing).
 * Writes @p out (may alias neither input).
 */
inline void protrusion_depth(const cv::Mat& with, const cv::Mat& without, const DepthSensorParams& p,
                             cv::Mat& out) {
  CV_Assert(with.type() == CV_32FC1 && without.type() == CV_32FC1 && with.size() == without.size());
  if (p.protrusions == ThinProtrusionDepth::Resolved) {
    with.copyTo(out);
    return;
  }
  without.copyTo(out);
  if (p.protrusions == ThinProtrusionDepth::Absent) return;
  // Smeared: the protrusion's pixels (where the two depths differ) survive where a
  // matching window fits inside them (a morphological opening), eroded; a ring around
  // what survives has no data (the matcher's left-right check fails across the edge).
  cv::Mat diff;
  cv::absdiff(with, without, diff);
  cv::Mat region = diff > 1e-4;
  const int w = p.matching_window_px;
  cv::Mat opened;
  cv::morphologyEx(region, opened, cv::MORPH_OPEN, cv::Mat::ones(w, w, CV_8U));
  cv::Mat keep = opened;
  if (p.smear_erode_px > 0) {
    const int k = 2 * p.smear_erode_px + 1;
    cv::erode(opened, keep, cv::Mat::ones(k, k, CV_8U));
  }
  cv::Mat ring;
  if (p.smear_invalid_px > 0 && cv::countNonZero(keep) > 0) {
    const int k = 2 * (p.smear_invalid_px + p.smear_erode_px) + 1;
    cv::dilate(keep, ring, cv::Mat::ones(k, k, CV_8U));
    ring.setTo(0, keep);
  }
  with.copyTo(out, keep);
  if (!ring.empty()) out.setTo(0.0f, ring);
}

/**
 * @brief Ideal depth (CV_32F, metres, 0 = no surface) → 16-bit depth image with the depth
 * sensor model (see the file comment).
 * @param[in] focal_px the depth stream's focal length (for σ_z)
 */
inline void sense_depth(const cv::Mat& ideal, const DepthSensorParams& p, double focal_px, std::uint64_t seed,
                        cv::Mat& out) {
  CV_Assert(ideal.type() == CV_32FC1);
  cv::Mat z = ideal;
  if (p.resolve_window > 1) {
    cv::Mat med;
    separable_median(ideal, med, p.resolve_window);
    z = med;
  }
  if (p.edge_blur_px > 0) {
    cv::Mat blurred;
    cv::GaussianBlur(z, blurred, cv::Size(0, 0), p.edge_blur_px, p.edge_blur_px, cv::BORDER_REPLICATE);
    z = blurred;
  }
  cv::Mat lo, hi;
  const cv::Mat k3 = cv::Mat::ones(3, 3, CV_8U);
  if (p.noise && p.edge_hole_probability > 0) {
    cv::erode(ideal, lo, k3);
    cv::dilate(ideal, hi, k3);
  }
  NoiseSource rng(seed ^ 0xA5A5A5A5DEADBEEFull);
  (void)NoiseSource::table();  // build the table outside the loop
  const float kz = static_cast<float>(p.subpixel / (focal_px * p.baseline));
  const float inv_scale = static_cast<float>(1.0 / p.depth_scale);
  const float zmin = static_cast<float>(p.min_range), zmax = static_cast<float>(p.max_range);
  const float step = static_cast<float>(p.edge_hole_threshold);
  const double edge_p24 = p.edge_hole_probability * 16777216.0,
               rand_p24 = p.random_hole_probability * 16777216.0;
  out.create(ideal.size(), CV_16UC1);
  for (int r = 0; r < ideal.rows; ++r) {
    const float* zi = ideal.ptr<float>(r);
    const float* zs = z.ptr<float>(r);
    std::uint16_t* o = out.ptr<std::uint16_t>(r);
    const float* l = lo.empty() ? nullptr : lo.ptr<float>(r);
    const float* h = hi.empty() ? nullptr : hi.ptr<float>(r);
    for (int c = 0; c < ideal.cols; ++c) {
      float v = zs[c];
      // a pixel next to "no surface" has none either (the blur would smear the zeros)
      if (!(zi[c] > 0.0f) || (l && !(l[c] > 0.0f))) {
        o[c] = 0;
        continue;
      }
      if (p.noise) {
        const std::uint64_t bits = rng.next();  // 24 bits per hole decision
        if (static_cast<double>(bits & 0xFFFFFF) < rand_p24) {
          o[c] = 0;
          continue;
        }
        if (l && h[c] - l[c] > step && static_cast<double>((bits >> 24) & 0xFFFFFF) < edge_p24) {
          o[c] = 0;
          continue;
        }
        v += kz * v * v * NoiseSource::table()[(bits >> 48) & 4095u];
      }
      if (!(v >= zmin && v <= zmax)) {
        o[c] = 0;
        continue;
      }
      o[c] = static_cast<std::uint16_t>(std::min(v * inv_scale + 0.5f, 65535.0f));
    }
  }
}

}  // namespace detail
}  // namespace stackpick
