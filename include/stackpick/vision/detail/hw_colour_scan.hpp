/**
 * @file
 * @brief The hardware pipeline's colour scan (thesis 4.2 steps 4–5): on each scan row the
 * distance in BGR from a running median of the local belt colour, thresholded against a
 * fraction of the local envelope/belt contrast and the row's own noise; runs a notch
 * can show are marked per column, wider ones mark the row blind there except at the
 * notch edges found inside them in the raw colour (a glare spot). The scan rows' depth
 * readings are kept for the depth-evidence stage (namespace stackpick::detail).
 */
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include <opencv2/core.hpp>

#include "stackpick/vision/detail/hw_isolation.hpp"
#include "stackpick/vision/detail/image_utils.hpp"
#include "stackpick/vision/detection_types.hpp"

namespace stackpick {
namespace detail {

/// Column step (px) of the running belt median and the contrast samples.
inline constexpr int kHwStep = 8;
/// Longest isolation row (px) the fixed buffers hold.
inline constexpr int kHwMaxRow = 4096;
/// Most values one median reads.
inline constexpr int kHwMedMax = 512;
/// Fewest pixels a belt median (or the noise median) is taken from.
inline constexpr int kHwMinBelt = 8;
/// The running belt median's half-window: this much wider (px) on each side than the
/// widest strip a notch can show, so that a strip fills less than half a window.
inline constexpr int kHwMedianSlackPx = 8;
/// A belt pixel lies within this share of the top/belt contrast of a belt reference.
inline constexpr double kHwBeltRefTolerance = 0.15;
/// Scan rows with fewer pixels inside the isolation than this are not scanned.
inline constexpr int kHwMinScanPixels = 16;
/// The median absolute value of a zero-mean normal variable is 0.6745 σ: σ = 1.4826 MAD.
inline constexpr float kMadToSigma = 1.4826f;
/// A notch's edge is looked for this many px beyond a too-wide run's ends (the filters'
/// reach on one side: a Gaussian, bilateral and box radius of 1 + 4 + 1 by default).
inline constexpr int kHwEdgeSlackPx = 6;
/// An 8-bit level at or above which a channel is clipped (a highlight, not a lit face).
inline constexpr float kHwClippedLevel = 250.0f;
/// Below this share of min_contrast no score is a run (the threshold's floor).
inline constexpr float kHwScoreFloorShare = 0.5f;

/// What a scan-row pixel reads in depth.
enum class HwDepthState : std::uint8_t {
  NoRow = 0,    ///< the scan row is outside the isolation there
  Hole = 1,     ///< no depth reading
  Support = 2,  ///< at the support's height (the belt, glare included)
  Above = 3     ///< above the support (a stack top or a notch's face)
};

/// Scratch of the colour scan: per isolation column and scan row, fixed arrays (no
/// allocation per frame).
struct HwColourScanScratch {
  std::array<std::uint8_t, kHwMaxRow> cover{};  ///< per column: scan rows with a notch-wide run (bits)
  std::array<std::uint8_t, kHwMaxRow> blind{};  ///< ... and rows under a run wider than any notch
  std::array<std::array<HwDepthState, kHwMaxRow>, kHwScanRows> dstate{};  ///< the rows' depth states
  std::array<std::array<float, kHwMaxRow>, kHwScanRows> dheight{};        ///< ... their heights (m), 0 = none
  std::array<int, kHwMaxRow> rowv{};       ///< image row of the current scan row per column, −1 outside
  std::array<float, kHwMaxRow> score{};    ///< distance from the local belt colour
  std::array<bool, kHwMaxRow> belt{};      ///< support in depth
  std::array<bool, kHwMaxRow> near_ref{};  ///< near the edge-on belt reference
  std::array<std::array<float, 3>, kHwMaxRow / kHwStep + 2> bg{};        ///< belt colour per sample
  std::array<float, kHwMaxRow / kHwStep + 2> contrast{};                 ///< top/belt contrast per sample
  std::array<std::array<float, 3>, kHwMaxRow / kHwStep + 2> outer_bg{};  ///< the outermost row's belt colour
  std::array<float, kHwMaxRow / kHwStep + 2> outer_tol{};                ///< ... and its belt tolerance
  std::array<std::array<float, kHwMedMax>, 3> med{};                     ///< median scratch
  std::array<cv::Vec3b, kHwMedMax> bytes{};  ///< 8-bit colours for the running belt median
  ByteMedian byte_median{};                  ///< counting median of bytes
  float contrast_max = 0;                    ///< the largest top/belt contrast of the frame
};

/// The filtered pixel at (@p r, @p u) as floats.
inline std::array<float, 3> hw_pixel(const cv::Mat& filtered, int r, int u) noexcept {
  const cv::Vec3b& px = filtered.at<cv::Vec3b>(r, u);
  return {{float(px[0]), float(px[1]), float(px[2])}};
}

/**
 * @brief Notches inside a run too wide for one (columns @p a..@p b − 1 of scan row @p k,
 * relative to the isolation): a specular highlight lights the belt around the notches
 * into one smooth run, but a notch's outer edge stays sharp in the raw colour, where its
 * top sliver (one envelope thickness, a fraction of a pixel) pulls one or two pixels
 * toward the line top's colour, away from both the face inside and the belt beyond
 * (the filters smooth that sliver away; the sub-pixel fit reads it raw). A highlight
 * changes by a few grey levels per pixel (a reflection of an extended light off a rough
 * belt spans tens of pixels) and a stack top shifted across the belt is the top colour
 * throughout: neither has such an extremum. Each one found, by more than @p thr on both
 * sides, marks the columns a face's strip can cover inward from it as this row's run.
 */
template <typename Scalar>
void hw_split_wide_run(const cv::Mat& color, const HwLine<Scalar>& line, int k, int a, int b, float thr,
                       HwColourScanScratch& s) noexcept {
  const int ux = line.iso.x;
  const int nv = line.nv;
  // The edge can lie just outside the run: the filtered score dips where the face's
  // colour crosses the local belt median's, which ends a run at the face's outer end.
  const int n = std::min(line.iso.width, kHwMaxRow);
  for (int j = std::max(1, a - kHwEdgeSlackPx); j + 2 < std::min(n, b + kHwEdgeSlackPx); ++j) {
    const int r = s.rowv[std::size_t(j)];
    if (r < 0) continue;
    const int u = ux + j;
    const int rt = int(std::lround(double(line.edge_v(Scalar(u))))) - nv * kHwTopRowInset;
    if (rt < 0 || rt >= color.rows) continue;
    const std::array<float, 3> top = bgr(color, rt, u);
    // The sliver on one pixel (u) or shared by two (u, u + 1): brighter toward the top's
    // colour than both neighbours outside it by more than thr, along the direction from
    // their mean to the top colour. A mixed pixel of a plain step lies between its
    // neighbours and is no such extremum, whatever colour it passes through.
    const auto sliver = [&](int x0, int x1) {
      const auto cl = bgr(color, r, x0 - 1), cr = bgr(color, r, x1 + 1);
      std::array<float, 3> m{}, e{};
      for (int c = 0; c < 3; ++c) {
        m[std::size_t(c)] = 0.5f * (cl[std::size_t(c)] + cr[std::size_t(c)]);
        e[std::size_t(c)] = top[std::size_t(c)] - m[std::size_t(c)];
      }
      const float en = std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
      if (!(en > thr)) return false;  // the top no brighter than the belt and face around
      const auto proj = [&](const std::array<float, 3>& px) {
        return ((px[0] - m[0]) * e[0] + (px[1] - m[1]) * e[1] + (px[2] - m[2]) * e[2]) / en;
      };
      float pin = 0;  // the sliver's pixels together (a sliver shared by two splits its light)
      for (int x = x0; x <= x1; ++x) pin += proj(bgr(color, r, x)) / float(x1 - x0 + 1);
      return pin > std::max(proj(cl), proj(cr)) + thr;
    };
    int width = sliver(u, u) ? 1 : sliver(u, u + 1) ? 2 : 0;
    int side = 0;
    if (width == 0) {
      // Where the highlight clips, the sliver is lost in the belt's white: the edge is a
      // step from the face, flat and unclipped over kHwFaceSeenPx px on the inner side,
      // across at most one mixed pixel to the clipped belt beyond (a face's inner end has
      // its face on the outer side; a clipped highlight is not a face).
      const auto c0 = bgr(color, r, u), c2 = bgr(color, r, u + 2);
      if (!(colour_distance(c0, c2) > 2 * thr)) continue;
      side = hw_outer_side(*line.core, *line.box, Scalar(u), line.prot);
      const int in = side > 0 ? u : u + 2;  // the face's last pixel
      const auto cf = bgr(color, r, in), cb = bgr(color, r, side > 0 ? u + 2 : u);
      bool flat = side != 0 && std::max({cf[0], cf[1], cf[2]}) < kHwClippedLevel &&
                  std::max({cb[0], cb[1], cb[2]}) >= kHwClippedLevel;
      for (int q = 1; flat && q < kHwFaceSeenPx; ++q) {
        const int x = in - side * q;
        flat = x - ux >= 0 && x - ux < n && colour_distance(bgr(color, r, x), cf) <= 0.5f * thr;
      }
      if (!flat) continue;
      width = 1;
      ++j;  // the mixed pixel between face and belt stands for the sliver
    } else {
      side = hw_outer_side(*line.core, *line.box, Scalar(u), line.prot);
    }
    if (side == 0) continue;
    const int face = int(std::ceil(double(line.face_width(Scalar(u)))));
    const int outer = side > 0 ? j + width - 1 : j;  // the sliver's outermost pixel
    const int inner = outer - side * (face + width + 1);
    for (int q = std::max(0, std::min(outer, inner)); q <= std::min(n - 1, std::max(outer, inner)); ++q) {
      s.cover[std::size_t(q)] |= std::uint8_t(1u << k);
      s.blind[std::size_t(q)] &= std::uint8_t(~(1u << k));
    }
    j += width;
  }
}

/**
 * @brief Thesis 4.2 steps 4–5 on every scan row, the outermost first.
 *
 * Which pixels enter each window of the running belt median: the support pixels in
 * depth where depth tells some apart; otherwise those near a belt reference taken where
 * the faces are seen edge-on, or near the outermost scan row's own belt colour at the
 * same column (a face's visible part is a wedge, shortest at the outer row); the plain
 * median otherwise.
 * @return Ok, or NotchSideOutOfView when the isolation is wider than the buffers.
 */
template <typename Scalar>
DetectionStatus hw_scan_colour(const cv::Mat& color, const cv::Mat& depth, const cv::Mat& filtered,
                               const HwLine<Scalar>& line, HwColourScanScratch& s,
                               NotchDetection<Scalar>& out) noexcept {
  const cv::Rect& iso = line.iso;
  const HwStageParams& p = line.p;
  const DetectionCore<Scalar>& core = *line.core;
  const int nv = line.nv;
  s.contrast_max = 0;
  for (auto& row : s.dstate) row.fill(HwDepthState::NoRow);
  std::fill(s.cover.begin(), s.cover.begin() + std::min(iso.width, kHwMaxRow), std::uint8_t(0));
  std::fill(s.blind.begin(), s.blind.begin() + std::min(iso.width, kHwMaxRow), std::uint8_t(0));
  // The outermost scan row first: the strips a notch shows are narrowest there (the
  // face's part near the line top is seen longest), so its belt colour is the cleanest
  // reference for the rows inside it when depth cannot tell faces from belt.
  bool have_outer = false;
  std::array<int, kHwScanRows> order{{0, 1, 2}};
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return p.scan_fractions[std::size_t(a)] > p.scan_fractions[std::size_t(b)];
  });
  const int n = iso.width;
  const int ux = iso.x;
  for (int kk = 0; kk < kHwScanRows; ++kk) {
    const int k = order[std::size_t(kk)];
    if (n > kHwMaxRow) return DetectionStatus::NotchSideOutOfView;
    int valid = 0;
    for (int i = 0; i < n; ++i) {
      const int r = line.scan_row(k, ux + i);
      s.rowv[std::size_t(i)] = (r >= iso.y && r < iso.y + iso.height) ? r : -1;
      if (s.rowv[std::size_t(i)] >= 0) ++valid;
    }
    if (valid < kHwMinScanPixels) continue;
    // Which scan-row pixels are the support in depth (the belt, glare included): the
    // notches' faces, seen in perspective, stand up to a stack long in the band next to
    // the line and are not belt, whatever their colour.
    for (int i = 0; i < n; ++i) {
      const int r = s.rowv[std::size_t(i)];
      float h = 0;
      const bool ok = r >= 0 && core.height_at(depth, ux + i, r, h);
      s.belt[std::size_t(i)] = ok && h <= line.belt_max;
      s.dstate[std::size_t(k)][std::size_t(i)] = r < 0                ? HwDepthState::NoRow
                                                 : !ok                ? HwDepthState::Hole
                                                 : h <= line.belt_max ? HwDepthState::Support
                                                                      : HwDepthState::Above;
      s.dheight[std::size_t(k)][std::size_t(i)] = ok ? h : 0.0f;
    }
    const int* rv = s.rowv.data();
    const bool* bl = s.belt.data();
    // Local belt colour: running median every kHwStep px over a window wider than any
    // notch, of the pixels that are support in depth (all of them where too few are).
    // Where depth cannot tell faces from belt, the strips seen in perspective can fill
    // half a window toward the line's ends and pull a plain median: there only the
    // pixels near the belt colour seen where faces are edge-on (a reference from the
    // columns where they project under kHwFaceSeenPx) enter the median, when enough do.
    const int half = int(std::ceil(double(line.widest))) + kHwMedianSlackPx;
    const int nsamp = (n + kHwStep - 1) / kHwStep;
    std::array<float, 3> ref{{0, 0, 0}};
    float ref_tol = -1;
    if (line.edge_on_hi >= line.edge_on_lo) {
      int m = 0;
      for (int i = std::max(0, line.edge_on_lo - half);
           i <= std::min(n - 1, line.edge_on_hi + half) && m < kHwMedMax; i += 2) {
        const int r = rv[i];
        if (r < 0) continue;
        const auto px = hw_pixel(filtered, r, ux + i);
        for (int c = 0; c < 3; ++c) s.med[std::size_t(c)][std::size_t(m)] = px[std::size_t(c)];
        ++m;
      }
      if (m >= kHwMinBelt) {
        ref = median_colour(s.med, std::size_t(m));
        const int uc_i = std::clamp((line.edge_on_lo + line.edge_on_hi) / 2, 0, n - 1);
        const int rt = int(std::lround(double(line.edge_v(Scalar(ux + uc_i))))) - nv * kHwTopRowInset;
        if (rt >= 0 && rt < color.rows)
          ref_tol = float(kHwBeltRefTolerance) * colour_distance(bgr(color, rt, ux + uc_i), ref);
      }
    }
    // Whether each scan pixel is near the edge-on reference (the same test for every
    // window that reads it).
    for (int i = 0; i < n; ++i)
      s.near_ref[std::size_t(i)] =
          ref_tol > 0 && rv[i] >= 0 && colour_distance(hw_pixel(filtered, rv[i], ux + i), ref) <= ref_tol;
    for (int q = 0; q < nsamp; ++q) {
      const int ic = std::min(q * kHwStep, n - 1);
      const int i0 = std::max(0, ic - half), i1 = std::min(n - 1, ic + half);
      int nb = 0, nr = 0, no = 0;
      const auto& oref = s.outer_bg[std::size_t(q)];
      const float otol = have_outer ? s.outer_tol[std::size_t(q)] : -1.0f;
      for (int i = i0; i <= i1; i += 2) {
        nb += bl[i] ? 1 : 0;
        nr += s.near_ref[std::size_t(i)] ? 1 : 0;
        if (otol > 0 && rv[i] >= 0)
          no += colour_distance(hw_pixel(filtered, rv[i], ux + i), oref) <= otol ? 1 : 0;
      }
      const bool only_belt = nb >= kHwMinBelt && nb < (i1 - i0) / 2 + 1;  // depth told some apart
      const bool near_ref = !only_belt && nr >= kHwMinBelt;
      // No edge-on reference here: the outer row's belt colour at this sample.
      const bool near_outer = !only_belt && !near_ref && no >= kHwMinBelt;
      int m = 0;
      for (int i = i0; i <= i1; i += 2) {
        const int r = rv[i];
        if (r < 0 || (only_belt && !bl[i])) continue;
        const cv::Vec3b& px = filtered.at<cv::Vec3b>(r, ux + i);
        if (near_ref && !s.near_ref[std::size_t(i)]) continue;
        if (near_outer && colour_distance(hw_pixel(filtered, r, ux + i), oref) > otol) continue;
        s.bytes[std::size_t(m)] = px;
        if (++m >= kHwMedMax) break;
      }
      s.bg[std::size_t(q)] = s.byte_median.median(s.bytes.data(), m);
    }
    // Envelope colour just inside the line edge, per sample, for the contrast.
    for (int q = 0; q < nsamp; ++q) {
      const int u = ux + std::min(q * kHwStep, n - 1);
      const int r = int(std::lround(double(line.edge_v(Scalar(u))))) - nv * kHwTopRowInset;
      if (r < 0 || r >= color.rows) {
        s.contrast[std::size_t(q)] = 0;
        continue;
      }
      s.contrast[std::size_t(q)] = colour_distance(bgr(color, r, u), s.bg[std::size_t(q)]);
      s.contrast_max = std::max(s.contrast_max, s.contrast[std::size_t(q)]);
    }
    if (kk == 0) {
      for (int q = 0; q < nsamp; ++q) {
        s.outer_bg[std::size_t(q)] = s.bg[std::size_t(q)];
        s.outer_tol[std::size_t(q)] = float(kHwBeltRefTolerance) * s.contrast[std::size_t(q)];
      }
      have_outer = true;
    }
    // Score: distance from the local belt colour (linear between samples); the noise σ
    // from the median score of every fourth support pixel.
    int m = 0;
    for (int i = 0; i < n; ++i) {
      const int r = rv[i];
      if (r < 0) {
        s.score[std::size_t(i)] = 0;
        continue;
      }
      const int q = i / kHwStep;
      const float t = float(i - q * kHwStep) / float(kHwStep);
      const auto& a = s.bg[std::size_t(q)];
      const auto& b = s.bg[std::size_t(std::min(q + 1, nsamp - 1))];
      const cv::Vec3b& px = filtered.at<cv::Vec3b>(r, ux + i);
      float d2 = 0;
      for (int c = 0; c < 3; ++c) {
        const float bgc = a[std::size_t(c)] + t * (b[std::size_t(c)] - a[std::size_t(c)]);
        const float d = float(px[c]) - bgc;
        d2 += d * d;
      }
      s.score[std::size_t(i)] = std::sqrt(d2);
      if ((i & 3) == 0 && m < kHwMedMax && bl[i]) s.med[0][std::size_t(m++)] = s.score[std::size_t(i)];
    }
    // The noise scale from the support pixels only: on a short piece of line the
    // notches' faces can cover most of a scan row, which would put the median score (and
    // so the threshold) above the notches themselves. Too few: all pixels.
    if (m < kHwMinBelt) {
      m = 0;
      for (int i = 0; i < n && m < kHwMedMax; i += 4)
        if (rv[i] >= 0) s.med[0][std::size_t(m++)] = s.score[std::size_t(i)];
    }
    if (m == 0) continue;
    std::nth_element(s.med[0].begin(), s.med[0].begin() + m / 2, s.med[0].begin() + m);
    const float sigma = kMadToSigma * s.med[0][std::size_t(m / 2)];
    int start = -1;
    float run_thr = 0;  // the largest threshold over the current run
    for (int i = 0; i <= n; ++i) {
      bool on = false;
      if (i < n) {
        const float c = s.contrast[std::size_t(i / kHwStep)];
        const float thr = std::max({float(p.threshold_fraction) * c, float(p.noise_factor) * sigma,
                                    kHwScoreFloorShare * float(p.min_contrast)});
        on = c >= float(p.min_contrast) && s.score[std::size_t(i)] > thr;
        if (on) run_thr = start < 0 ? thr : std::max(run_thr, thr);
      }
      if (on && start < 0) start = i;
      if (!on && start >= 0) {
        // A run wider than any strip a notch can show there is something else (a stack
        // shifted across the belt, the gripper, glare): dropped alone, so that it does
        // not swallow a notch's run on another scan row when the rows are grouped. The
        // row is blind under it (a stack's top covers the row there), which is no
        // evidence against a notch.
        const bool too_wide = Scalar(i - start) > line.max_run(Scalar(ux + (start + i - 1) / 2));
        for (int j = start; j < i; ++j)
          (too_wide ? s.blind : s.cover)[std::size_t(j)] |= std::uint8_t(1u << k);
        if (too_wide) hw_split_wide_run(color, line, k, start, i, run_thr, s);
        start = -1;
      }
    }
    if (out.scan_segments.size() + 2 <= out.scan_segments.capacity()) {
      const int ua = ux, ub = ux + n - 1;
      out.scan_segments.push_back({{ua, line.scan_row(k, ua), ub, line.scan_row(k, ub)}});
    }
  }
  if (s.contrast_max < float(p.min_contrast)) return DetectionStatus::LowContrast;
  return DetectionStatus::Ok;
}

}  // namespace detail
}  // namespace stackpick
