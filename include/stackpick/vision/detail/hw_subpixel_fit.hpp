/**
 * @file
 * @brief The hardware pipeline's sub-pixel localisation: per image row the outer edge of
 * a notch's face from the raw linear colour (the area-sampling model belt | top sliver |
 * face, or the strip's own profile where the face is seen edge-on), a robust line
 * through the rows, the point on the notch's own stack-top plane, checked against the
 * face's position in depth where the sensor shows it (namespace stackpick::detail).
 */
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>

#include <opencv2/core.hpp>

#include "stackpick/vision/detail/hw_depth_evidence.hpp"
#include "stackpick/vision/detail/hw_isolation.hpp"
#include "stackpick/vision/detail/image_utils.hpp"
#include "stackpick/vision/detection_types.hpp"

namespace stackpick {
namespace detail {

/// Most image rows one notch's fit uses.
inline constexpr int kHwMaxFit = 256;
/// Longest strip profile (px) of the edge-on model.
inline constexpr int kHwMaxProfile = 512;
/// The model window: the seed ± this many px (the depth sensor's smear of about 2 px,
/// the colour seed's pixel).
inline constexpr int kHwFitHalf = 3;
/// The belt colour beyond the edge: from just past the window to this many px past it.
inline constexpr int kHwFitBeltPx = 7;
/// Coarse and fine steps (px) of the edge search: 1/8 px, then 1/80 px around the best.
inline constexpr float kHwFitCoarseStep = 0.125f;
inline constexpr float kHwFitFineStep = 0.0125f;
/// A row's model must explain at least three quarters of its window's signal: at most
/// this share of the squared signal left over.
inline constexpr float kHwFitMaxResidualShare = 0.25f;
/// Colour seed: the belt is sampled this far beyond the run's outer end (px), past the
/// filters' spread ...
inline constexpr int kHwSeedBeltNear = 4;
/// ... to this far (px).
inline constexpr int kHwSeedBeltFar = 10;
/// Colour seed: a pixel is the strip's when it differs from the belt by this share of the
/// line top's contrast (the top sliver, a fraction of a pixel, mixes at least that much
/// into its pixel or the next one).
inline constexpr float kHwSeedContrastDiv = 3.0f;
/// A row is fitted only where its top/belt contrast reaches this share of min_contrast
/// (the score floor of the colour scan).
inline constexpr float kHwMinRowContrastShare = 0.5f;
/// Edge-on model: the strip's pixels stand above this share of the top level (side faces,
/// lit from above, are darker than tops) ...
inline constexpr float kHwStripBarShare = 0.15f;
/// ... and its face a plateau above this share of the top level for the wide-row model.
inline constexpr float kHwPlateauShare = 0.2f;
/// Edge-on model: a strip of at least this many px has a plateau of its own.
inline constexpr int kHwMinPlateauPx = 5;
/// Edge-on model: pixels beyond the run on each side the profile reads.
inline constexpr int kHwProfilePad = 3;
/// Wide rows enough for a fit without the narrow rows' centroids.
inline constexpr int kHwMinWideRows = 3;
/// The robust line through the rows' edges: fewest rows, and its least outlier tolerance (px).
inline constexpr int kHwMinFitRows = 3;
inline constexpr float kHwFitMinTolPx = 0.5f;

/// Scratch of the sub-pixel stage: the rows' edges and the linearising table.
struct HwFitScratch {
  std::array<float, kHwMaxFit> fx{};                  ///< image row of each edge point
  std::array<float, kHwMaxFit> fy{};                  ///< image column of each edge point
  std::array<float, kHwMaxFit> fw{};                  ///< weight of each edge point
  std::array<bool, kHwMaxFit> wide{};                 ///< from the wide-row model
  std::array<std::array<float, kHwMedMax>, 3> med{};  ///< median scratch
  std::array<float, 256> lut{};                       ///< 8-bit value → linear intensity (0..255)

  /// Fills the table for the colour stream's transfer curve v = x^(1/γ).
  void set_gamma(double gamma) {
    for (int i = 0; i < 256; ++i) lut[std::size_t(i)] = float(255.0 * std::pow(i / 255.0, gamma));
  }
  /// Linear colour of pixel (@p row, @p col).
  std::array<float, 3> lin(const cv::Mat& img, int row, int col) const noexcept {
    const cv::Vec3b& p = img.at<cv::Vec3b>(row, col);
    return {lut[p[0]], lut[p[1]], lut[p[2]]};
  }
  /// Mean linear colour of the three pixels around (@p row, @p col), clamped to the image.
  std::array<float, 3> lin_mean3(const cv::Mat& img, int row, int col) const noexcept {
    row = std::min(std::max(row, 0), img.rows - 1);
    std::array<float, 3> m{{0, 0, 0}};
    for (int d = -1; d <= 1; ++d) {
      const auto p = lin(img, row, std::min(std::max(col + d, 0), img.cols - 1));
      for (int c = 0; c < 3; ++c) m[std::size_t(c)] += p[std::size_t(c)] / 3.0f;
    }
    return m;
  }
  /// Median linear colour of row @p r at columns @p u0 + step·k, k = k0..k1, inside the image.
  std::array<float, 3> median_lin(const cv::Mat& img, int r, int u0, int step, int k0, int k1,
                                  int& m) noexcept {
    m = 0;
    for (int k = k0; k <= k1; ++k) {
      const int u = u0 + step * k;
      if (u < 0 || u >= img.cols) continue;
      const auto px = lin(img, r, u);
      for (int ch = 0; ch < 3; ++ch) med[std::size_t(ch)][std::size_t(m)] = px[std::size_t(ch)];
      ++m;
    }
    return m > 0 ? median_colour(med, std::size_t(m)) : std::array<float, 3>{{0, 0, 0}};
  }
};

/**
 * @brief The outer end of a notch's strip on image row @p r from colour alone: the
 * outermost pixel, walking in from the belt beyond the candidate's outer end, whose
 * linear colour differs from that belt by more than a third (kHwSeedContrastDiv) of the line
 * top's contrast, and how far the strip goes on inward (for the face colour).
 * @return false when the row shows no such pixel within the candidate.
 */
template <typename Scalar>
bool hw_colour_seed(const cv::Mat& color, const HwLine<Scalar>& line, const HwCandidate& c, int side, int r,
                    int rtop, HwFitScratch& s, int& o, int& len) noexcept {
  const int outer_end = side > 0 ? c.u1 : c.u0;
  const int w = c.u1 - c.u0 + 1;
  // The belt beyond the end, as far as the image goes (a notch near its border).
  const int far = std::min(kHwSeedBeltFar, side > 0 ? color.cols - 1 - outer_end : outer_end);
  if (far < kHwSeedBeltNear + 2) return false;
  int m = 0;
  const auto bg = s.median_lin(color, r, outer_end, side, kHwSeedBeltNear, far, m);
  const auto top = s.lin_mean3(color, rtop, outer_end - side * 2 + 3 * line.core->downstream_u());
  const float thr = std::max(colour_distance(top, bg) / kHwSeedContrastDiv,
                             float(line.p.min_contrast) * kHwMinRowContrastShare);
  o = -1;
  for (int k = -kHwSeedBeltNear + 1; k <= w + 2; ++k) {
    const int u = outer_end - side * k;
    if (u < 0 || u >= color.cols) return false;
    if (colour_distance(s.lin(color, r, u), bg) > thr) {
      o = u;
      break;
    }
  }
  if (o < 0) return false;
  // Inward while the strip stays above half that bar, one pixel's gap bridged.
  len = 1;
  int gap = 0;
  for (int u = o - side; std::abs(u - o) < w + 2 && u >= 0 && u < color.cols; u -= side) {
    if (colour_distance(s.lin(color, r, u), bg) > 0.5f * thr) {
      len = std::abs(u - o) + 1;
      gap = 0;
    } else if (++gap > 1) {
      break;
    }
  }
  return true;
}

/**
 * @brief Per-row outer edges of a notch, from the raw colour around the face's outer
 * end, seeded in depth (@p from_depth) or in colour (hw_colour_seed()): each row's linear
 * colour on the window around that end is fitted, in all three channels, by the exact
 * area-sampling model belt | top sliver (one envelope thickness @p wt px, the notch's
 * stack's top colour) | face (its colour measured inside the segment), the edge position
 * being the one unknown. Unlike one projection direction, this holds when the face is
 * darker than the belt and the sliver brighter (a bright belt), or as bright as the belt.
 * @return the number of rows written to s.fx/fy/fw.
 */
template <typename Scalar>
int hw_seeded_rows(const cv::Mat& color, const cv::Mat& depth, const HwLine<Scalar>& line,
                   const HwCandidate& c, int side, int r_lo, int r_hi, float wt, int rtop, bool from_depth,
                   HwFitScratch& s) noexcept {
  const DetectionCore<Scalar>& core = *line.core;
  int npts = 0;
  for (int r = r_lo; r <= r_hi && npts < kHwMaxFit; ++r) {
    if (r < 0 || r >= color.rows) continue;
    // This row's face segment: its outer end and its length, in depth or in colour.
    int o = -1, len = 1;
    if (from_depth) {
      for (int u = c.u0 - 2; u <= c.u1 + 2; ++u) {
        float h = 0;
        if (core.height_at(depth, u, r, h) && h > line.belt_max && (side > 0 || o < 0)) o = u;
      }
      if (o < 0) continue;
      for (int u = o - side; std::abs(u - o) <= c.u1 - c.u0 + 4; u -= side) {
        float h = 0;
        const bool ok = core.height_at(depth, u, r, h);
        if (ok && !(h > line.belt_max)) break;
        len = std::abs(u - o) + 1;
      }
    } else if (!hw_colour_seed(color, line, c, side, r, rtop, s, o, len)) {
      continue;
    }
    constexpr int kHalf = kHwFitHalf;
    // The window, the belt beyond it and the face inside it within the image.
    if (o - kHalf - (kHwFitBeltPx + 2) < 0 || o + kHalf + (kHwFitBeltPx + 2) >= color.cols) continue;
    // Belt beyond the edge; the face's colour well inside it; the sliver's colour: the
    // line top just downstream of the notch, the notch's own stack (a notch ends its
    // stack; upstream of it the next stack starts, maybe another colour).
    int m = 0;
    const auto bg = s.median_lin(color, r, o, side, kHalf + 1, kHalf + kHwFitBeltPx, m);
    m = 0;
    for (int k = kHalf; k <= std::max(kHalf, len - 3); ++k) {
      const int u = o - side * k;
      if (u < 0 || u >= color.cols) break;
      const auto px = s.lin(color, r, u);
      for (int ch = 0; ch < 3; ++ch) s.med[std::size_t(ch)][std::size_t(m)] = px[std::size_t(ch)];
      ++m;
    }
    const auto face = m > 0 ? median_colour(s.med, std::size_t(m)) : bg;
    const auto top = s.lin_mean3(color, rtop, int(std::lround(double(o + 3 * core.downstream_u()))));
    std::array<float, 3> df{}, dt{};
    for (int ch = 0; ch < 3; ++ch) {
      df[std::size_t(ch)] = face[std::size_t(ch)] - bg[std::size_t(ch)];
      dt[std::size_t(ch)] = top[std::size_t(ch)] - bg[std::size_t(ch)];
    }
    const float ct = std::sqrt(dt[0] * dt[0] + dt[1] * dt[1] + dt[2] * dt[2]);
    if (!(ct >= float(line.p.min_contrast) * kHwMinRowContrastShare)) continue;
    float prof[2 * kHalf + 1][3];
    for (int i = 0; i <= 2 * kHalf; ++i) {
      const auto px = s.lin(color, r, o - kHalf + i);
      for (int ch = 0; ch < 3; ++ch) prof[i][ch] = px[std::size_t(ch)] - bg[std::size_t(ch)];
    }
    // Coverage of pixel [x − ½, x + ½] by the interval [a, b].
    const auto cover = [](float x, float a, float b) {
      return std::max(0.0f, std::min(x + 0.5f, b) - std::max(x - 0.5f, a));
    };
    const float x0 = float(o - kHalf), x1 = float(o + kHalf);
    const auto cost = [&](float e) {
      // side > 0: face below e − wt, sliver [e − wt, e], belt beyond; mirrored for side < 0.
      float sum = 0;
      for (int i = 0; i <= 2 * kHalf; ++i) {
        const float x = x0 + float(i);
        const float cf = side > 0 ? cover(x, x0 - 1, e - wt) : cover(x, e + wt, x1 + 1);
        const float cs = side > 0 ? cover(x, e - wt, e) : cover(x, e, e + wt);
        for (int ch = 0; ch < 3; ++ch) {
          const float d = prof[i][ch] - cf * df[std::size_t(ch)] - cs * dt[std::size_t(ch)];
          sum += d * d;
        }
      }
      return sum;
    };
    float best_e = 0, best_c = std::numeric_limits<float>::max();
    for (float e = x0 + 0.5f; e <= x1 - 0.5f; e += kHwFitCoarseStep) {
      const float cc = cost(e);
      if (cc < best_c) {
        best_c = cc;
        best_e = e;
      }
    }
    for (float e = best_e - kHwFitCoarseStep; e <= best_e + kHwFitCoarseStep; e += kHwFitFineStep) {
      const float cc = cost(e);
      if (cc < best_c) {
        best_c = cc;
        best_e = e;
      }
    }
    // Not this row's edge: the edge within a pixel of the window's ends (the depth end is
    // off by more than its smear, as where the sensor mixes rows near the notch's tip),
    // or the model explaining too little of the window's signal.
    float energy = 0;
    for (int i = 0; i <= 2 * kHalf; ++i)
      for (int ch = 0; ch < 3; ++ch) energy += prof[i][ch] * prof[i][ch];
    if (best_e < x0 + 1.0f || best_e > x1 - 1.0f || !(best_c <= kHwFitMaxResidualShare * energy)) continue;
    s.fx[std::size_t(npts)] = float(r);
    s.fy[std::size_t(npts)] = best_e;
    s.fw[std::size_t(npts)] = 1.0f;
    ++npts;
  }
  return npts;
}

/**
 * @brief The edge-on rows (faces projecting under kHwFaceSeenPx, where the model's face
 * term has no pixels of its own): each row's strip profile along the colour direction of
 * its brightest pixel from the belt beyond the run; wide rows (a plateau) give the edge
 * from the excess intensity beyond an anchor two pixels inside the outer end, narrow
 * rows from the strip's excess and centroid, the edge half its width out.
 * @return the number of rows written to s.fx/fy/fw/wide; @p nwide of them wide.
 */
template <typename Scalar>
int hw_profile_rows(const cv::Mat& color, const HwLine<Scalar>& line, const HwCandidate& c, int side,
                    int r_lo, int r_hi, float wt, const std::array<float, 3>& c_top, HwFitScratch& s,
                    int& nwide) noexcept {
  int npts = 0;
  nwide = 0;
  const int pad = kHwProfilePad;
  for (int r = r_lo; r <= r_hi && npts < kHwMaxFit; ++r) {
    if (r < 0 || r >= color.rows) continue;
    const int a0 = c.u0 - 1, a1 = c.u1 + 1;  // the filtered run, a little wider
    const int outer_end = side > 0 ? a1 : a0;
    // Outer background: median of pixels just beyond the run on the outer side.
    int m = 0;
    const auto bgo = s.median_lin(color, r, outer_end, side, 2, kHwFitBeltPx + 1, m);
    if (m < 3) continue;
    // Direction of the strip's colour from the background.
    float best = 0;
    std::array<float, 3> cmax{{0, 0, 0}};
    for (int u = a0; u <= a1; ++u) {
      if (u < 0 || u >= color.cols) continue;
      const auto px = s.lin(color, r, u);
      const float d = colour_distance(px, bgo);
      if (d > best) {
        best = d;
        cmax = px;
      }
    }
    if (best < float(line.p.min_contrast) * kHwMinRowContrastShare) continue;
    std::array<float, 3> dir{
        {(cmax[0] - bgo[0]) / best, (cmax[1] - bgo[1]) / best, (cmax[2] - bgo[2]) / best}};
    const auto proj = [&](const std::array<float, 3>& px) {
      return (px[0] - bgo[0]) * dir[0] + (px[1] - bgo[1]) * dir[1] + (px[2] - bgo[2]) * dir[2];
    };
    const int w0 = a0 - pad, w1 = a1 + pad;
    if (w0 < 0 || w1 >= color.cols) continue;
    float prof[kHwMaxProfile];
    const int len = w1 - w0 + 1;
    if (len > kHwMaxProfile) continue;
    float smax = 0;
    int imax = 0;
    for (int i = 0; i < len; ++i) {
      prof[i] = proj(s.lin(color, r, w0 + i));
      if (prof[i] > smax) {
        smax = prof[i];
        imax = i;
      }
    }
    // Raw run: contiguous pixels around the peak clearly above the belt.
    const float btop = std::max(proj(c_top), 0.0f);
    const float bar = kHwStripBarShare * std::max(smax, btop);
    int ia = imax, ib = imax;
    while (ia > 0 && prof[ia - 1] > bar) --ia;
    while (ib < len - 1 && prof[ib + 1] > bar) ++ib;
    float e = 0;
    // The face's plateau (its interior, without the sliver and the partial pixels).
    float bface = 0;
    if (ib - ia + 1 >= kHwMinPlateauPx) {
      int mm = 0;
      for (int i = ia + 1; i <= ib - 1; ++i) s.med[0][std::size_t(mm++)] = prof[i];
      std::nth_element(s.med[0].begin(), s.med[0].begin() + mm / 2, s.med[0].begin() + mm);
      bface = s.med[0][std::size_t(mm / 2)];
    }
    // A face as bright as the belt (a bright belt) leaves only the sliver: narrow model.
    const bool wide = ib - ia + 1 >= kHwMinPlateauPx && bface > std::max(bar, kHwPlateauShare * btop);
    if (wide) {
      // Anchor two pixels inside the outer end; the notch's top is the same paper under
      // the same light as the line top next to it.
      const float bt = btop > 0 ? btop : bface;
      float sum = 0;
      if (side > 0) {
        const int k = ib - 2;
        for (int i = k + 1; i < len; ++i) sum += prof[i];
        e = float(w0 + k) + 0.5f + wt + (sum - wt * bt) / bface;
      } else {
        const int k = ia + 2;
        for (int i = 0; i < k; ++i) sum += prof[i];
        e = float(w0 + k) - 0.5f - wt - (sum - wt * bt) / bface;
      }
    } else {
      const float bref = std::max(smax, btop);
      float sum = 0, mom = 0;
      for (int i = std::max(0, ia - 2); i <= std::min(len - 1, ib + 2); ++i) {
        sum += prof[i];
        mom += prof[i] * float(w0 + i);
      }
      if (!(sum > 0)) continue;
      const float w = sum / bref;
      e = mom / sum + float(side) * 0.5f * w;
    }
    s.fx[std::size_t(npts)] = float(r);
    s.fy[std::size_t(npts)] = e;
    s.fw[std::size_t(npts)] = 1.0f;
    s.wide[std::size_t(npts)] = wide;
    nwide += wide ? 1 : 0;
    ++npts;
  }
  return npts;
}

/**
 * @brief Sub-pixel outer edge of candidate @p c over its rows (fit_row_min..fit_row_max
 * of the protrusion), a robust line through them evaluated at the middle of the
 * protrusion, on the notch's own stack-top plane, half an envelope thickness inward
 * (docs/cell-model.md); for a face found in depth its y_W from depth checks the colour
 * edge (beyond the face's tolerance depth wins).
 * @return false when no position is found.
 */
template <typename Scalar>
bool hw_localise(const cv::Mat& color, const cv::Mat& depth, const HwLine<Scalar>& line,
                 const StereoNoiseModel<Scalar>& noise, const HwCandidate& c, HwFitScratch& s,
                 HwDepthScratch& ds, Notch<Scalar>& n) noexcept {
  const DetectionCore<Scalar>& core = *line.core;
  const HwStageParams& p = line.p;
  const Scalar prot = line.prot;
  // The notch is at its own stack's top height (stacks differ by millimetres, which
  // off-centre move the ray's along-belt crossing by as much).
  EnvelopeBox<Scalar> box = *line.box;
  hw_local_top(depth, core, Scalar(c.u0 + c.u1) / 2, box, ds);
  const auto& cam = core.camera();
  const auto& T = core.world_T_camera();
  const int nv = core.notch_v();
  const Scalar um = Scalar(c.u0 + c.u1) / 2;
  const Scalar ve = box.edge_v0 + box.edge_slope * um;
  // Outer side: the face turned away from the camera centre along the belt.
  const auto pm = pixel_on_plane(cam, T, um, ve + Scalar(nv) * prot / 2, box.top_height);
  if (!pm) return false;
  const int side_y = pm->y() > T.translation().y() ? 1 : -1;
  const int side = side_y * core.downstream_u();
  // Width of the top sliver (one envelope thickness) in pixels.
  const auto q0 = world_to_pixel(cam, T, *pm);
  const auto q1 = world_to_pixel(
      cam, T, Vector3<Scalar>(*pm + Vector3<Scalar>(0, Scalar(core.cell().envelope_thickness), 0)));
  if (!q0 || !q1) return false;
  const float wt = float(std::abs(q1->x() - q0->x()));
  // Line-top colour next to the notch (the sliver's brightness).
  const int rtop = int(std::lround(double(ve))) - nv * kHwTopRowInset;
  if (rtop < 0 || rtop >= color.rows) return false;
  const auto c_top = s.lin_mean3(color, rtop, int(std::lround(double(um))));
  const int ra = int(std::ceil(double(ve) + nv * p.fit_row_min * double(prot)));
  const int rbnd = int(std::floor(double(ve) + nv * p.fit_row_max * double(prot)));
  const int r_lo = std::min(ra, rbnd), r_hi = std::max(ra, rbnd);
  int npts = 0, nwide = 0;
  // The belt | sliver | face model, seeded per row by the face's outer end in depth or,
  // from colour alone, by the run's outer end; the strip's own profile where the face is
  // seen nearly edge-on.
  const bool model_fit =
      c.from_depth || hw_face_width_px(core, box, p.width_margin_px, um) >= Scalar(kHwFaceSeenPx);
  if (model_fit) {
    npts = hw_seeded_rows(color, depth, line, c, side, r_lo, r_hi, wt, rtop, c.from_depth, s);
    nwide = npts;
    for (int i = 0; i < npts; ++i) s.wide[std::size_t(i)] = true;
  } else {
    npts = hw_profile_rows(color, line, c, side, r_lo, r_hi, wt, c_top, s, nwide);
  }
  // The wide-row model is exact for a uniform face; the narrow-row centroid assumes one
  // brightness across sliver and face. Narrow rows only when wide ones are too few.
  if (nwide >= kHwMinWideRows)
    for (int i = 0; i < npts; ++i)
      if (!s.wide[std::size_t(i)]) s.fw[std::size_t(i)] = 0.0f;
  double a = 0, b = 0, rms = 0;
  int used = 0;
  const bool colour_ok = robust_line_fit(s.fx.data(), s.fy.data(), s.fw.data(), npts, kHwMinFitRows,
                                         kHwFitMinTolPx, a, b, rms, used);
  // Middle of the protrusion: halfway between the line edge and the tip, on the top plane.
  const Scalar v_mid = ve + Scalar(nv) * prot / 2;
  const Scalar half_e = Scalar(core.cell().envelope_thickness) / 2;
  std::optional<Scalar> y_mid;  // the notch envelope's mid-plane, y_W
  if (colour_ok) {
    const auto P = core.on_top(box, Scalar(a + b * double(v_mid)), v_mid);
    if (P) y_mid = P->y() - Scalar(side_y) * half_e;
  }
  if (c.from_depth) {
    // The face seen in depth: its y_W and how far that can be trusted. The colour edge
    // refines it only within that reach; beyond it the colour edge is something else
    // (the face's foot, glare-lit belt) and depth wins.
    float y_face = 0, tol = 0;
    int nd = 0;
    if (hw_depth_face_y(depth, line, noise, box, c, side, um, ve, ds, y_face, tol, nd)) {
      const Scalar y_d = Scalar(y_face) + Scalar(side_y) * half_e;
      if (!y_mid || std::abs(*y_mid - y_d) > Scalar(tol)) {
        y_mid = y_d;
        used = nd;
        rms = 0;
      }
    }
  }
  if (!y_mid) return false;
  // Along the belt from the outer edge; across from the world edge (lens-free).
  Vector3<Scalar> w = core.notch_point(box, *y_mid);
  const Vector3<Scalar> pc = T.linear().transpose() * (w - T.translation());
  const auto px = cam.project(pc);
  if (!px) return false;
  n.world = w;
  n.camera = pc;
  n.pixel = *px;
  // The outer edge's pixel at the middle of the protrusion (from the point found).
  const Vector3<Scalar> edge_w(w.x(), w.y() + Scalar(side_y) * half_e, w.z());
  const auto pe = world_to_pixel(cam, T, edge_w);
  n.outer_edge_pixel = pe ? *pe : *px;
  n.outer_side = side;
  n.edge_rows = used;
  n.edge_rms = Scalar(rms);
  return true;
}

}  // namespace detail
}  // namespace stackpick
