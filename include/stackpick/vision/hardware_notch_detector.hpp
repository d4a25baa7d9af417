/**
 * @file
 * @brief The hardware notch pipeline of thesis section 4.2, made illumination- and
 * colour-adaptive, tilt-tolerant and sub-pixel accurate: the parameters, the detector and
 * its detect(). Depth isolates the line and gives the stack tops; colour finds the notch
 * across the whole isolated line; a face the depth sensor shows is evidence, never
 * required. The stages, each a set of functions over its own scratch struct (buffers
 * reserved at construction, none allocated per frame), in namespace stackpick::detail:
 *
 * 1. segmentation, notch-side edge, deprojection: detail/detection_core.hpp (shared with
 *    the edges pipeline);
 * 2. isolation and the scan geometry: detail/hw_isolation.hpp;
 * 3. filters on the band the scan reads: detail/band_filter.hpp;
 * 4.–5. adaptive colour threshold and row scan: detail/hw_colour_scan.hpp;
 *    grouping the rows' runs into candidates: detail/hw_candidates.hpp;
 * depth evidence (faces in depth, vetoes, the face's y_W, the notch's own stack top):
 *    detail/hw_depth_evidence.hpp;
 * sub-pixel localisation: detail/hw_subpixel_fit.hpp.
 *
 * docs/detection.md describes each stage, its parameters and its measured limits.
 */
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>

#include <opencv2/core.hpp>

#include "stackpick/core/scalar.hpp"
#include "stackpick/vision/depth_uncertainty.hpp"
#include "stackpick/vision/detail/band_filter.hpp"
#include "stackpick/vision/detail/detect_front.hpp"
#include "stackpick/vision/detail/detection_core.hpp"
#include "stackpick/vision/detail/hw_candidates.hpp"
#include "stackpick/vision/detail/hw_colour_scan.hpp"
#include "stackpick/vision/detail/hw_depth_evidence.hpp"
#include "stackpick/vision/detail/hw_isolation.hpp"
#include "stackpick/vision/detail/hw_subpixel_fit.hpp"
#include "stackpick/vision/detection_types.hpp"
#include "stackpick/vision/notch_cell_geometry.hpp"
#include "stackpick/vision/stack_dimensions.hpp"

namespace stackpick {

/**
 * @brief Parameters of the hardware pipeline. The thesis (section 4.2) names the filters
 * but no sizes; the defaults here are the usual OpenCV values and are documented in
 * docs/detection.md.
 */
struct HardwareNotchParams {
  cv::Rect roi{};                  ///< region where envelopes can be (thesis 4.2); empty = whole image
  int side_clip_px = 12;           ///< clip at both ends of the box against holder brackets (4.2 step 2)
  double top_offset_factor = 2.0;  ///< top offset = this × the projected l_notch (4.2 step 2: "a few pixels")
  int gaussian_ksize = 3;          ///< Gaussian blur kernel (4.2 step 3a), odd
  double gaussian_sigma = 0;       ///< 0: OpenCV derives σ from the kernel size
  int bilateral_d = 9;             ///< bilateral neighbourhood diameter (4.2 step 3b)
  double bilateral_sigma_color = 75;  ///< σ_r of the bilateral filter (grey levels)
  double bilateral_sigma_space = 75;  ///< σ_s of the bilateral filter (pixels)
  int box_ksize = 3;                  ///< normalised box filter (4.2 step 3c), odd
  /// Scan rows, as fractions of the projected protrusion measured from the line edge
  /// (the thesis scanned one row "a small pixel distance from the top").
  std::array<double, 3> scan_fractions{{0.2, 0.35, 0.5}};
  int min_scan_hits = 2;            ///< a notch must show in this many scan rows
  double threshold_fraction = 0.1;  ///< threshold as a fraction of the local envelope/belt contrast
  double noise_factor = 6;          ///< ... but at least this many noise σ of the scan row
  double min_contrast = 8;          ///< below this envelope/belt distance (grey levels) nothing is detected
  double width_margin_px = 4;       ///< slack on the geometric maximum width of a notch's strip
  double fit_row_min = 0.1;         ///< sub-pixel rows from this fraction of the protrusion ...
  double fit_row_max = 0.6;         ///< ... to this one (near the tip the strip is too thin)
  bool filter_whole_roi =
      false;  ///< filter the whole isolation rectangle (the thesis's way; same output, slower)
  /// Pixels at each end of a notch face's segment on a row that the depth sensor smears
  /// with what lies beyond that depth edge (stereo matching windows: a D4xx's depth edges
  /// spread about 2 px); the face's along-belt position is taken from the pixels between.
  int depth_edge_px = 2;
  /// The depth sensor's noise model (σ_z = z²·s/(f·B)): how far the pixels of a notch face
  /// seen in depth may scatter along the belt before the face is not trusted. Default: a
  /// D455-class sensor at the reference focal length (depth_uncertainty.hpp).
  StereoNoiseModel<double> depth_noise{};
  /// Transfer curve of the colour stream, v = x^(1/γ): the sub-pixel fit linearises with
  /// it, since only linear intensity mixes in proportion to pixel coverage. 2.2 for
  /// sRGB-like streams (RealSense RGB), 1 for linear raw data.
  double gamma = 2.2;
};

/// Checks the parameters; throws InvalidArgument naming the field.
inline void validate(const HardwareNotchParams& p) {
  STACKPICK_CHECK(p.roi.width >= 0 && p.roi.height >= 0, "params.roi", "negative size");
  STACKPICK_CHECK(p.side_clip_px >= 0, "params.side_clip_px", "must be >= 0");
  STACKPICK_CHECK(std::isfinite(p.top_offset_factor) && p.top_offset_factor >= 1.2,
                  "params.top_offset_factor", "must be >= 1.2 (the isolation must contain the notch)");
  STACKPICK_CHECK(p.gaussian_ksize >= 1 && p.gaussian_ksize % 2 == 1 && p.gaussian_ksize <= 31,
                  "params.gaussian_ksize", "must be odd, 1..31");
  STACKPICK_CHECK(std::isfinite(p.gaussian_sigma) && p.gaussian_sigma >= 0, "params.gaussian_sigma",
                  "must be >= 0");
  STACKPICK_CHECK(p.bilateral_d >= 1 && p.bilateral_d <= 31, "params.bilateral_d", "must be 1..31");
  STACKPICK_CHECK(std::isfinite(p.bilateral_sigma_color) && p.bilateral_sigma_color > 0,
                  "params.bilateral_sigma_color", "must be positive");
  STACKPICK_CHECK(std::isfinite(p.bilateral_sigma_space) && p.bilateral_sigma_space > 0,
                  "params.bilateral_sigma_space", "must be positive");
  STACKPICK_CHECK(p.box_ksize >= 1 && p.box_ksize % 2 == 1 && p.box_ksize <= 31, "params.box_ksize",
                  "must be odd, 1..31");
  for (double f : p.scan_fractions)
    STACKPICK_CHECK(std::isfinite(f) && f > 0 && f < 1, "params.scan_fractions", "must lie in (0, 1)");
  STACKPICK_CHECK(p.min_scan_hits >= 1 && p.min_scan_hits <= 3, "params.min_scan_hits", "must be 1..3");
  STACKPICK_CHECK(std::isfinite(p.threshold_fraction) && p.threshold_fraction > 0 && p.threshold_fraction < 1,
                  "params.threshold_fraction", "must lie in (0, 1)");
  STACKPICK_CHECK(std::isfinite(p.noise_factor) && p.noise_factor >= 0, "params.noise_factor",
                  "must be >= 0");
  STACKPICK_CHECK(std::isfinite(p.min_contrast) && p.min_contrast > 0, "params.min_contrast",
                  "must be positive");
  STACKPICK_CHECK(p.depth_edge_px >= 0 && p.depth_edge_px <= 16, "params.depth_edge_px", "must be 0..16");
  validate_noise_model(p.depth_noise);
  STACKPICK_CHECK(std::isfinite(p.gamma) && p.gamma >= 0.5 && p.gamma <= 4, "params.gamma",
                  "must be in [0.5, 4]");
  STACKPICK_CHECK(std::isfinite(p.width_margin_px) && p.width_margin_px >= 0, "params.width_margin_px",
                  "must be >= 0");
  STACKPICK_CHECK(std::isfinite(p.fit_row_min) && std::isfinite(p.fit_row_max) && p.fit_row_min > 0 &&
                      p.fit_row_max < 1 && p.fit_row_min < p.fit_row_max,
                  "params.fit_row_min", "need 0 < fit_row_min < fit_row_max < 1");
}

/**
 * @brief The hardware notch detector (thesis 4.2 + 4.3). Holds its buffers; one
 * instance per camera stream, not shared between threads.
 *
 * detect() throws InvalidArgument only for images of the wrong kind (empty, wrong type,
 * wrong size, no depth at all in the ROI); everything that depends on the scene content
 * is reported in NotchDetection::status.
 */
template <typename Scalar_ = double>
class HardwareNotchDetector {
 public:
  using Scalar = Scalar_;

  /**
   * @param[in] camera         colour camera model (depth aligned to it)
   * @param[in] world_T_camera camera mounting pose, checked
   * @param[in] depth_scale    metres per depth unit
   * @param[in] params         pipeline parameters, checked
   * @param[in] cell           cell geometry (envelope thickness, l_notch)
   * @throws InvalidArgument naming the field when anything is unusable
   */
  HardwareNotchDetector(const CameraModel<Scalar>& camera, const Pose<Scalar>& world_T_camera,
                        Scalar depth_scale, const HardwareNotchParams& params = {},
                        const NotchCellGeometry& cell = {})
      : p_((validate(params), params)), core_(camera, world_T_camera, depth_scale, params.roi, cell) {
    filt_.create(cv::Size(camera.width(), camera.height()));
    chain_ = {params.gaussian_ksize,        params.gaussian_sigma,        params.bilateral_d,
              params.bilateral_sigma_color, params.bilateral_sigma_space, params.box_ksize};
    stage_ = {params.side_clip_px,  params.top_offset_factor,  params.scan_fractions,
              params.min_scan_hits, params.threshold_fraction, params.noise_factor,
              params.min_contrast,  params.width_margin_px,    params.fit_row_min,
              params.fit_row_max,   params.depth_edge_px,      params.filter_whole_roi,
              chain_.reach()};
    fit_.set_gamma(params.gamma);
    noise_.subpixel = Scalar(params.depth_noise.subpixel);
    noise_.baseline = Scalar(params.depth_noise.baseline);
    noise_.focal_px = Scalar(params.depth_noise.focal_px);
    noise_.pixel_sigma = Scalar(params.depth_noise.pixel_sigma);
    cands_.reserve();
    depth_.reserve();
  }

  const HardwareNotchParams& params() const noexcept { return p_; }
  const detail::DetectionCore<Scalar>& core() const noexcept { return core_; }

  /// The filtered image (thesis 4.2 step 3) as the last detect() left it: valid on the
  /// scan rows (and the whole isolation rectangle with filter_whole_roi).
  const cv::Mat& filtered() const noexcept { return filt_.filtered; }
  /// The isolation rectangle of the last frame (thesis 4.2 step 2, Fig. 4.11a).
  const cv::Rect& isolation() const noexcept { return line_.iso; }

  /**
   * @brief Detects the notches of one aligned RGB-D frame.
   * @param[in]  color 8-bit BGR image (CV_8UC3) of the camera's size
   * @param[in]  depth 16-bit depth (CV_16UC1), aligned to @p color, 0 = no data
   * @param[out] out   cleared and filled; reuse it between frames (no allocation)
   * @return out.status
   * @throws InvalidArgument for images of the wrong kind (see the class comment)
   */
  DetectionStatus detect(const cv::Mat& color, const cv::Mat& depth, NotchDetection<Scalar>& out) {
    return detail::detect_front(
        core_, color, depth, out,
        [this](const cv::Mat& c, const cv::Mat& d, NotchDetection<Scalar>& o) { return run(c, d, o); });
  }

 private:
  DetectionStatus run(const cv::Mat& color, const cv::Mat& depth, NotchDetection<Scalar>& out) noexcept {
    auto& box = out.envelope_box;
    if (!core_.segment(depth, box)) return DetectionStatus::NoEnvelopes;
    if (!core_.fit_notch_edge(color, box, p_.side_clip_px)) return DetectionStatus::NotchSideOutOfView;
    if (!detail::hw_isolate(core_, box, stage_, line_)) return DetectionStatus::NotchSideOutOfView;
    detail::hw_filter_scan_band(color, line_, chain_, filt_);
    const DetectionStatus scanned = detail::hw_scan_colour(color, depth, filt_.filtered, line_, scan_, out);
    if (scanned != DetectionStatus::Ok) return scanned;
    if (!detail::hw_group_runs(line_, scan_, cands_)) return DetectionStatus::TooManyNotches;
    detail::hw_merge_pieces(line_, cands_, [&](int u0, int u1) {
      return detail::hw_elevated(depth, line_, u0, u1) == u1 - u0 + 1;
    });
    const std::size_t max_notches = std::min(out.notches.capacity(), std::size_t(core_.cell().max_notches));
    // Faces found in depth that localise replace the colour candidates over them; one
    // that does not (a face the sensor eroded, smeared or holed) leaves them to colour.
    detail::hw_find_depth_candidates(line_, scan_, depth_);
    const int reach = line_.grow_reach();
    int faces_in_depth = 0;
    for (const detail::HwCandidate& d : depth_.dcands) {
      Notch<Scalar> n;
      if (!detail::hw_localise(color, depth, line_, noise_, d, fit_, depth_, n)) continue;
      ++faces_in_depth;
      auto& cands = cands_.cands;
      cands.erase(std::remove_if(cands.begin(), cands.end(),
                                 [&](const detail::HwCandidate& c) {
                                   return !(c.u1 < d.u0 - reach || c.u0 > d.u1 + reach);
                                 }),
                  cands.end());
      if (out.notches.size() >= max_notches) return DetectionStatus::TooManyNotches;
      out.notches.push_back(n);
    }
    for (const detail::HwCandidate& c : cands_.cands) {
      if (!detail::hw_plausible(line_, c) ||
          detail::hw_vetoed_by_depth(depth, line_, scan_, c, faces_in_depth))
        continue;
      Notch<Scalar> n;
      if (!detail::hw_localise(color, depth, line_, noise_, c, fit_, depth_, n)) continue;
      if (out.notches.size() >= max_notches) return DetectionStatus::TooManyNotches;
      out.notches.push_back(n);
    }
    std::sort(out.notches.begin(), out.notches.end(),
              [](const Notch<Scalar>& a, const Notch<Scalar>& b) { return a.world.y() > b.world.y(); });
    // Thesis 4.3: stack dimensions.
    const auto lead = core_.leading_end(depth, box);
    const Scalar length = core_.line_length(depth, box);
    fill_stack_dimensions(out, core_.camera(), core_.world_T_camera(),
                          Scalar(core_.cell().envelope_thickness), length, lead, core_.downstream_u());
    return DetectionStatus::Ok;
  }

  HardwareNotchParams p_;
  detail::DetectionCore<Scalar> core_;
  detail::HwStageParams stage_{};       // the fields of p_ the stages read
  StereoNoiseModel<Scalar> noise_{};    // p_.depth_noise in Scalar
  detail::FilterChain chain_{};         // p_.gaussian_* / bilateral_* / box_ksize
  detail::HwLine<Scalar> line_{};       // the isolated line of the last frame
  detail::BandFilterScratch filt_{};    // the filter stage's images
  detail::HwColourScanScratch scan_{};  // the colour scan's rows
  detail::HwCandidateScratch cands_{};  // colour candidates
  detail::HwDepthScratch depth_{};      // depth evidence
  detail::HwFitScratch fit_{};          // sub-pixel fit
};

STACKPICK_DOUBLE_ALIAS(HardwareNotchDetector);

}  // namespace stackpick
