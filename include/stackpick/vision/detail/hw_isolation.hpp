/**
 * @file
 * @brief The hardware pipeline's isolation stage (thesis 4.2 step 2) and the line
 * geometry every later stage reads: the isolation rectangle, the scan rows parallel to
 * the notch-side edge, the widest strip a notch can show at a column, the outer side of
 * a notch, and the filter stage run on the band the colour scan reads
 * (namespace stackpick::detail).
 */
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include <opencv2/core.hpp>

#include "stackpick/vision/detail/band_filter.hpp"
#include "stackpick/vision/detail/detection_core.hpp"
#include "stackpick/vision/detection_types.hpp"

namespace stackpick {
namespace detail {

/// Scan rows per frame (thesis 4.2 step 5 used one; three fractions of the protrusion).
inline constexpr int kHwScanRows = 3;
/// The isolation must be at least this wide (px) to hold one notch's strip and the belt
/// either side of it that the running belt median reads ...
inline constexpr int kHwMinIsolationWidth = 16;
/// ... and this high (px): the scan rows lie inside it.
inline constexpr int kHwMinIsolationHeight = 4;
/// Faces projecting narrower than this (px) are seen nearly edge-on: depth does not
/// resolve them and the sub-pixel model's face term has no pixels of its own.
inline constexpr int kHwFaceSeenPx = 6;
/// Column step (px) of the search for the columns where faces are seen edge-on.
inline constexpr int kHwZoneStep = 32;
/// Rows a filtered column chunk may add to the band of scan rows (px): a tilted camera
/// slants the band, and one chunk per this many rows of slant keeps the band thin.
inline constexpr double kHwBandSlopeRows = 8;
/// The line top's colour is read this many rows inside the notch-side edge: clear of the
/// edge's mixed pixels and the filters' reach on the edge (a box filter radius of 1).
inline constexpr int kHwTopRowInset = 3;
/// Support in depth: below this fraction of the way from the support up to the stack
/// tops (depth noise is millimetres, a stack a decimetre).
inline constexpr double kHwBeltHeightFraction = 0.2;

/// Parameters the stages read (the fields of HardwareNotchParams they use), so that the
/// detail headers do not depend on the public one.
struct HwStageParams {
  int side_clip_px = 12;                                   ///< see HardwareNotchParams
  double top_offset_factor = 2.0;                          ///< see HardwareNotchParams
  std::array<double, 3> scan_fractions{{0.2, 0.35, 0.5}};  ///< see HardwareNotchParams
  int min_scan_hits = 2;                                   ///< see HardwareNotchParams
  double threshold_fraction = 0.1;                         ///< see HardwareNotchParams
  double noise_factor = 6;                                 ///< see HardwareNotchParams
  double min_contrast = 8;                                 ///< see HardwareNotchParams
  double width_margin_px = 4;                              ///< see HardwareNotchParams
  double fit_row_min = 0.1;                                ///< see HardwareNotchParams
  double fit_row_max = 0.6;                                ///< see HardwareNotchParams
  int depth_edge_px = 2;                                   ///< see HardwareNotchParams
  bool filter_whole_roi = false;                           ///< see HardwareNotchParams
  int filter_reach = 6;  ///< the filter chain's reach (px): the three radii (FilterChain::reach())
};

/// Width (px along the row) of the widest strip a notch at column @p u can show: its
/// side face's top-to-foot projection plus the top sliver and @p margin (the thesis's
/// fixed 50 px, derived from the geometry).
template <typename Scalar>
Scalar hw_max_width_px(const DetectionCore<Scalar>& core, const EnvelopeBox<Scalar>& box, double margin,
                       Scalar u) noexcept {
  const Scalar v = box.edge_v0 + box.edge_slope * u;
  const auto p = pixel_on_plane(core.camera(), core.world_T_camera(), u, v, box.top_height);
  if (!p) return Scalar(margin);
  const Vector3<Scalar> foot(p->x(), p->y(), box.support_height);
  const auto a = world_to_pixel(core.camera(), core.world_T_camera(), *p);
  const auto b = world_to_pixel(core.camera(), core.world_T_camera(), foot);
  if (!a || !b) return Scalar(margin);
  return std::abs(a->x() - b->x()) + Scalar(1) + Scalar(margin);
}

/// Width (px along the row) of a notch face's top-to-foot projection at column @p u.
template <typename Scalar>
Scalar hw_face_width_px(const DetectionCore<Scalar>& core, const EnvelopeBox<Scalar>& box, double margin,
                        Scalar u) noexcept {
  return hw_max_width_px(core, box, margin, u) - Scalar(1) - Scalar(margin);
}

/// Image-u direction (±1) of a notch's outer edge at column @p u: the face turned away
/// from the camera along the belt (thesis 4.1's true notch); 0 when undecidable.
template <typename Scalar>
int hw_outer_side(const DetectionCore<Scalar>& core, const EnvelopeBox<Scalar>& box, Scalar u,
                  Scalar prot) noexcept {
  const Scalar ve = box.edge_v0 + box.edge_slope * u;
  const auto pm = pixel_on_plane(core.camera(), core.world_T_camera(), u,
                                 ve + Scalar(core.notch_v()) * prot / 2, box.top_height);
  if (!pm) return 0;
  return (pm->y() > core.world_T_camera().translation().y() ? 1 : -1) * core.downstream_u();
}

/// The isolated line of one frame: what the isolation stage found and every later stage
/// reads (the line's box itself stays in NotchDetection::envelope_box).
template <typename Scalar>
struct HwLine {
  const DetectionCore<Scalar>* core = nullptr;  ///< the shared depth front end
  const EnvelopeBox<Scalar>* box = nullptr;     ///< the line's box of this frame (valid during that detect())
  HwStageParams p{};                            ///< the stages' parameters
  cv::Rect iso{};                               ///< isolation rectangle (thesis Fig. 4.11a)
  Scalar uc = 0;                                ///< the box's middle column (px)
  Scalar prot = 0;                              ///< projected protrusion l_notch at uc (px)
  int nv = 0;                                   ///< image-v direction in which the notches stick out
  float belt_max = 0;                           ///< support in depth: heights at or below this (m)
  Scalar widest = 0;    ///< the widest strip a notch can show anywhere on the line (px)
  int edge_on_lo = 0;   ///< first column (relative to iso.x) where faces are seen edge-on ...
  int edge_on_hi = -1;  ///< ... and the last; empty (hi < lo) when the camera is not over the line

  /// The line's notch-side edge at column @p u (image v).
  Scalar edge_v(Scalar u) const noexcept { return box->edge_v0 + box->edge_slope * u; }
  /// Image row of scan row @p k at column @p u.
  int scan_row(int k, int u) const noexcept {
    return int(std::lround(double(edge_v(Scalar(u))) + nv * p.scan_fractions[std::size_t(k)] * double(prot)));
  }
  /// See hw_max_width_px() (the line's own box).
  Scalar max_width(Scalar u) const noexcept { return hw_max_width_px(*core, *box, p.width_margin_px, u); }
  /// See hw_face_width_px() (the line's own box).
  Scalar face_width(Scalar u) const noexcept { return hw_face_width_px(*core, *box, p.width_margin_px, u); }
  /// The widest strip plus the filters' spread on both sides: wider runs are not a notch.
  Scalar max_run(Scalar u) const noexcept { return max_width(u) + Scalar(2 * p.filter_reach); }
  /// How far (px) a candidate's core may grow along a run (the filters' reach and a pixel each side).
  int grow_reach() const noexcept { return p.filter_reach + 2; }
};

/**
 * @brief Thesis 4.2 step 2: the line's box grown on the notch side by the top offset and
 * clipped at its ends, except at an end on the ROI's border (the line runs out of view
 * there: no bracket, and a notch is whole up to the border).
 * @return false (NotchSideOutOfView) when no protrusion or isolation is usable; @p line.iso
 *         is set once the protrusion is.
 */
template <typename Scalar>
bool hw_isolate(const DetectionCore<Scalar>& core, const EnvelopeBox<Scalar>& box, const HwStageParams& p,
                HwLine<Scalar>& line) noexcept {
  line.core = &core;
  line.box = &box;
  line.p = p;
  const auto& bb = box.pixel_bbox;
  line.uc = Scalar(bb[0]) + Scalar(bb[2]) / 2;
  line.prot = core.protrusion_px(box, line.uc);
  if (!(line.prot > Scalar(2))) return false;
  line.nv = core.notch_v();
  const int off = int(std::ceil(p.top_offset_factor * double(line.prot)));
  int v_lo = bb[1], v_hi = bb[1] + bb[3];
  const Scalar e0 = line.edge_v(Scalar(bb[0])), e1 = line.edge_v(Scalar(bb[0] + bb[2]));
  if (line.nv < 0)
    v_lo = std::min(v_lo, int(std::floor(std::min(e0, e1))) - off);
  else
    v_hi = std::max(v_hi, int(std::ceil(std::max(e0, e1))) + off);
  const cv::Rect& roi = core.roi();
  const int clip_lo = bb[0] > roi.x ? p.side_clip_px : 0;
  const int clip_hi = bb[0] + bb[2] < roi.x + roi.width ? p.side_clip_px : 0;
  line.iso = cv::Rect(bb[0] + clip_lo, v_lo, bb[2] - clip_lo - clip_hi, v_hi - v_lo) & roi;
  if (line.iso.width < kHwMinIsolationWidth || line.iso.height < kHwMinIsolationHeight) return false;
  const cv::Rect& iso = line.iso;
  line.widest = std::max({line.max_width(Scalar(iso.x)), line.max_width(Scalar(iso.x + iso.width - 1)),
                          line.max_width(line.uc)});
  line.edge_on_lo = 1 << 30;
  line.edge_on_hi = -(1 << 30);
  const int u_end = iso.x + iso.width - 1;
  for (int u = iso.x;; u = std::min(u + kHwZoneStep, u_end)) {
    if (line.face_width(Scalar(u)) < Scalar(kHwFaceSeenPx)) {
      line.edge_on_lo = std::min(line.edge_on_lo, u - iso.x);
      line.edge_on_hi = std::max(line.edge_on_hi, u - iso.x);
    }
    if (u == u_end) break;
  }
  line.belt_max =
      float(box.support_height + Scalar(kHwBeltHeightFraction) * (box.top_height - box.support_height));
  return true;
}

/**
 * @brief Thesis 4.2 step 3 where the colour scan reads: the band of rows the scan rows
 * cover, in column chunks where the line edge is slanted (each chunk's band spans at
 * most about kHwBandSlopeRows rows more than the scan rows themselves); the whole
 * isolation with HwStageParams::filter_whole_roi. Bit-identical either way
 * (filter_band()).
 */
template <typename Scalar>
void hw_filter_scan_band(const cv::Mat& color, const HwLine<Scalar>& line, const FilterChain& chain,
                         BandFilterScratch& filt) {
  const cv::Rect& iso = line.iso;
  if (line.p.filter_whole_roi) {
    filter_band(color, iso, iso, chain, filt);
    return;
  }
  const int n = iso.width;
  // The scan rows are linear in u, so a chunk's rows range over its two end columns.
  const auto band_rows = [&](int ua, int ub, int& r0, int& r1) {
    r0 = 1 << 30;
    r1 = -(1 << 30);
    for (int k = 0; k < kHwScanRows; ++k)
      for (int u : {ua, ub}) {
        r0 = std::min(r0, line.scan_row(k, u));
        r1 = std::max(r1, line.scan_row(k, u));
      }
  };
  const double spread = std::abs(double(line.box->edge_slope)) * double(n);
  const int chunks = 1 + int(spread / kHwBandSlopeRows);
  const int cw = (n + chunks - 1) / chunks;
  for (int a = 0; a < n; a += cw) {
    const int ua = iso.x + a, ub = iso.x + std::min(a + cw, n) - 1;
    int r0 = 0, r1 = 0;
    band_rows(ua, ub, r0, r1);
    const cv::Rect r3 = cv::Rect(ua, r0, ub - ua + 1, r1 - r0 + 1) & iso;
    if (r3.area() > 0) filter_band(color, iso, r3, chain, filt);
  }
}

}  // namespace detail
}  // namespace stackpick
