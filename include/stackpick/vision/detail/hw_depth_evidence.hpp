/**
 * @file
 * @brief The hardware pipeline's depth evidence, where the sensor shows a notch's face
 * at all (never required): faces as candidates of their own, the checks depth makes on a
 * colour candidate, the face's along-belt position in depth and the notch's own stack-top
 * height (namespace stackpick::detail).
 */
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include <opencv2/core.hpp>

#include "stackpick/vision/depth_uncertainty.hpp"
#include "stackpick/vision/detail/hw_candidates.hpp"
#include "stackpick/vision/detail/hw_colour_scan.hpp"
#include "stackpick/vision/detail/hw_isolation.hpp"

namespace stackpick {
namespace detail {

/// Capacity of the depth runs (three scan rows, a few faces and stack pieces each).
inline constexpr std::size_t kHwMaxDepthRuns = 1024;
/// Faces placed from depth before depth may veto a colour candidate: one could be a
/// chance reading, two show that this sensor resolves this line's faces.
inline constexpr int kHwMinFacesSeen = 2;
/// The local stack top: a patch from this far (px) from the notch and the edge ...
inline constexpr int kHwTopPatchNear = 6;
/// ... to this far (px): inside one stack (a stack is over 50 px at the reference cell).
inline constexpr int kHwTopPatchFar = 40;
/// Fewest readings for a local stack-top height.
inline constexpr int kHwMinTopPatch = 16;
/// A face's position in depth from the rows of this fraction of the protrusion ...
inline constexpr double kHwFaceRowMin = 0.25;
/// ... to this one (away from the line top and the belt beyond the tip, both smeared in).
inline constexpr double kHwFaceRowMax = 0.75;
/// Fewest face pixels for a position in depth: fewer say little about their spread.
inline constexpr int kHwMinFacePixels = 16;
/// The interquartile range of a normal variable is 1.349 σ (the shortest half's range).
inline constexpr float kIqrToSigma = 1.349f;

/// Scratch of the depth-evidence stage, reserved once.
struct HwDepthScratch {
  std::vector<HwRun> druns;           ///< scan-row runs above the support
  std::vector<HwCandidate> dcands;    ///< faces found in depth
  std::array<float, kHwMedMax> dy{};  ///< heights or along-belt positions (sorted in place)

  /// Reserves the lists (at construction of the detector).
  void reserve() {
    druns.reserve(kHwMaxDepthRuns);
    dcands.reserve(kHwMaxCandidates);
  }
};

/// Pixels u0..u1 of the middle scan row that stand above the support in depth.
template <typename Scalar>
int hw_elevated(const cv::Mat& depth, const HwLine<Scalar>& line, int u0, int u1) noexcept {
  int cnt = 0;
  for (int u = u0; u <= u1; ++u) {
    float h = 0;
    if (line.core->height_at(depth, u, line.scan_row(1, u), h) && h > line.belt_max) ++cnt;
  }
  return cnt;
}

/// Whether depth reads the support, and nothing else (no hole, nothing above it), on
/// every pixel u0..u1 of the middle scan row (the states of the colour scan).
template <typename Scalar>
bool hw_only_support(const HwLine<Scalar>& line, const HwColourScanScratch& scan, int u0, int u1) noexcept {
  for (int u = u0; u <= u1; ++u) {
    const int i = u - line.iso.x;
    if (i < 0 || i >= std::min(line.iso.width, kHwMaxRow)) return false;
    if (scan.dstate[1][std::size_t(i)] != HwDepthState::Support) return false;
  }
  return true;
}

/**
 * @brief Depth candidates: where a notch's side face projects wide enough for depth to
 * resolve it, the face is a run of pixels above the support on the scan rows whatever
 * its colour, exposure or glare. Runs (holes bridged) grouped over the rows like the
 * colour runs, kept when on min_scan_hits rows, not cut by the isolation, no wider than
 * a face can project there and reaching the stack tops' mid level (the face's top edge
 * crosses every scan row).
 */
template <typename Scalar>
void hw_find_depth_candidates(const HwLine<Scalar>& line, const HwColourScanScratch& scan,
                              HwDepthScratch& s) noexcept {
  const EnvelopeBox<Scalar>& box = *line.box;
  const float mid_level = float(Scalar(0.5) * (box.top_height + box.support_height));
  const cv::Rect& iso = line.iso;
  s.druns.clear();
  s.dcands.clear();
  const int n = iso.width;
  for (int k = 0; k < kHwScanRows; ++k) {
    const auto& st = scan.dstate[std::size_t(k)];
    int start = -1, last = -1;
    for (int i = 0; i <= n; ++i) {
      const HwDepthState q = i < n ? st[std::size_t(i)] : HwDepthState::NoRow;
      if (q == HwDepthState::Above) {
        if (start < 0) start = i;
        last = i;
      } else if (q != HwDepthState::Hole && start >= 0) {  // a hole inside a face is bridged
        if (s.druns.size() < s.druns.capacity()) s.druns.push_back({iso.x + start, iso.x + last, k});
        start = -1;
      }
    }
  }
  std::sort(s.druns.begin(), s.druns.end(), [](const HwRun& a, const HwRun& b) { return a.u0 < b.u0; });
  for (const HwRun& r : s.druns) {
    if (!s.dcands.empty() && r.u0 <= s.dcands.back().u1 + 1) {
      s.dcands.back().u1 = std::max(s.dcands.back().u1, r.u1);
      s.dcands.back().rows |= 1u << r.row;
    } else if (s.dcands.size() < s.dcands.capacity()) {
      s.dcands.push_back({r.u0, r.u1, 1u << r.row, true});
    }
  }
  std::size_t keep = 0;
  for (const HwCandidate& c : s.dcands) {
    if (hw_popcount3(c.rows) < line.p.min_scan_hits) continue;
    if (c.u0 <= iso.x + 1 || c.u1 >= iso.x + iso.width - 2) continue;  // cut by the isolation
    const Scalar um = Scalar(c.u0 + c.u1) / 2;
    if (Scalar(c.u1 - c.u0 + 1) > line.max_width(um) + Scalar(line.p.width_margin_px)) continue;
    float hmax = 0;
    for (int k = 0; k < kHwScanRows; ++k)
      for (int u = c.u0; u <= c.u1; ++u)
        hmax = std::max(hmax, scan.dheight[std::size_t(k)][std::size_t(u - iso.x)]);
    if (hmax < mid_level) continue;
    s.dcands[keep++] = c;
  }
  s.dcands.resize(keep);
}

/**
 * @brief Whether depth rules a colour candidate out. A sensor that shows this line's
 * faces (it placed @p faces_in_depth ≥ kHwMinFacesSeen of them) shows a face this wide at
 * least as pixels above the support or as holes at its depth edges: a colour run over
 * which it reads only the support is not a notch (glare fragments on the belt). And when
 * the face goes on in depth past the run's outer end by more than the filters' reach,
 * the run is only the foot end of a face whose top did not show in colour (low light):
 * its outer end is not the notch. Under a sensor blind to the notches neither applies.
 */
template <typename Scalar>
bool hw_vetoed_by_depth(const cv::Mat& depth, const HwLine<Scalar>& line, const HwColourScanScratch& scan,
                        const HwCandidate& c, int faces_in_depth) noexcept {
  const Scalar um = Scalar(c.u0 + c.u1) / 2;
  if (faces_in_depth >= kHwMinFacesSeen && line.face_width(um) >= Scalar(2 * kHwFaceSeenPx) &&
      hw_only_support(line, scan, c.u0, c.u1))
    return true;
  if (line.face_width(um) >= Scalar(kHwFaceSeenPx) && hw_elevated(depth, line, c.u0, c.u1) >= 2) {
    const int side = hw_outer_side(*line.core, *line.box, um, line.prot);
    const int reach = line.grow_reach();
    const int from = side > 0 ? c.u1 + 1 : c.u0 - reach - 1;
    if (side != 0 && hw_elevated(depth, line, from, from + reach) > reach) return true;
  }
  return false;
}

/**
 * @brief Moves @p box's stack-top plane to the height of the stack top just downstream
 * of column @p um (the notch's own stack: a notch ends it), from depth: the median
 * height of a patch of the line top there, through the line plane's normal (a plane
 * fitted over stacks of different heights can lean; only its local height near the
 * notch is the notch's). Unchanged when the patch has too few readings at stack-top height.
 */
template <typename Scalar>
void hw_local_top(const cv::Mat& depth, const DetectionCore<Scalar>& core, Scalar um,
                  EnvelopeBox<Scalar>& box, HwDepthScratch& s) noexcept {
  // Stack-top readings: within half the stack height of the line's top.
  const float lo = float(box.support_height + Scalar(0.5) * (box.top_height - box.support_height));
  const float hi = float(box.top_height + Scalar(0.5) * (box.top_height - box.support_height));
  const int nv = core.notch_v();
  int m = 0;
  for (int du = kHwTopPatchNear; du <= kHwTopPatchFar; du += 2) {
    const int u = int(std::lround(double(um))) + core.downstream_u() * du;
    const Scalar ve = box.edge_v0 + box.edge_slope * Scalar(u);
    for (int dv = kHwTopPatchNear; dv <= kHwTopPatchFar && m < kHwMedMax; dv += 3) {
      const int v = int(std::lround(double(ve))) - nv * dv;
      float h = 0;
      if (core.height_at(depth, u, v, h) && h > lo && h < hi) s.dy[std::size_t(m++)] = h;
    }
  }
  if (m < kHwMinTopPatch) return;
  std::nth_element(s.dy.begin(), s.dy.begin() + m / 2, s.dy.begin() + m);
  const Scalar h = Scalar(s.dy[std::size_t(m / 2)]);
  const Scalar uc = um + Scalar(core.downstream_u() * (kHwTopPatchNear + kHwTopPatchFar) / 2);
  const Scalar vc = box.edge_v0 + box.edge_slope * uc - Scalar(nv * (kHwTopPatchNear + kHwTopPatchFar) / 2);
  const auto pc = pixel_on_plane(core.camera(), core.world_T_camera(), uc, vc, h);
  if (!pc) return;
  box.top_offset = box.top_normal.dot(*pc);
  box.top_height = h;
}

/**
 * @brief y_W of a notch's side face seen in depth: every face pixel of the middle half of
 * the protrusion's rows, except the depth_edge_px outermost of each row (the occluding
 * top edge, smeared by the sensor), deprojected; the mean of the shortest half.
 * @param[in]  noise the depth sensor's noise model (HardwareNotchParams::depth_noise): a
 *             wider scatter than it allows is not a face seen in depth
 * @param[out] tol   how far a colour refinement may move it: three standard errors of
 *             that mean, and at least the along-belt footprint of one pixel there (stereo
 *             depth resolves no finer across a depth edge)
 */
template <typename Scalar>
bool hw_depth_face_y(const cv::Mat& depth, const HwLine<Scalar>& line, const StereoNoiseModel<Scalar>& noise,
                     const EnvelopeBox<Scalar>& box, const HwCandidate& c, int side, Scalar um, Scalar ve,
                     HwDepthScratch& s, float& y_face, float& tol, int& count) noexcept {
  const DetectionCore<Scalar>& core = *line.core;
  const Scalar prot = line.prot;
  const int nv = core.notch_v();
  const int ra = int(std::ceil(double(ve) + nv * kHwFaceRowMin * double(prot)));
  const int rbnd = int(std::floor(double(ve) + nv * kHwFaceRowMax * double(prot)));
  const int r_lo = std::min(ra, rbnd), r_hi = std::max(ra, rbnd);
  int m = 0, rows = 0;
  const int trim = std::max(1, line.p.depth_edge_px);
  for (int r = r_lo; r <= r_hi; ++r) {
    // This row's face segment: from the outermost pixel above the support inward while
    // the pixels stay above it (holes bridged); both of its ends are depth edges (the
    // occluding top edge outside, the ray leaving the face past the notch's tip inside).
    int o = -1;
    for (int u = c.u0 - 2; u <= c.u1 + 2; ++u) {
      float h = 0;
      if (core.height_at(depth, u, r, h) && h > line.belt_max && (side > 0 || o < 0)) o = u;
    }
    if (o < 0) continue;
    int in = o;
    for (int u = o - side;; u -= side) {
      if (std::abs(u - o) > c.u1 - c.u0 + 4) break;
      float h = 0;
      const bool ok = core.height_at(depth, u, r, h);
      if (ok && !(h > line.belt_max)) break;
      if (ok) in = u;
    }
    // Only the outer half: the outer end is the top edge, the same column on every row,
    // so the sensor smears it along the row only; the inner end moves from row to row
    // (the ray leaves the face past the tip at a different height on each), and the
    // sensor's smoothing across rows smears it over several pixels.
    const int len = std::abs(o - in) + 1;
    const int clean = len / 2 - trim;
    if (clean < 2 * trim) continue;  // too short for depth to place it: colour does
    ++rows;
    const int lo = side > 0 ? o - trim - clean + 1 : o + trim, hi = lo + clean - 1;
    for (int u = lo; u <= hi && m < kHwMedMax; ++u) {
      float y = 0;
      if (core.along_belt_at(depth, u, r, y)) s.dy[std::size_t(m++)] = y;
    }
  }
  if (rows < 2 || m < kHwMinFacePixels) return false;
  // The shortest half (the densest cluster): the face's pixels all share its y, while
  // pixels the sensor mixed with the deeper belt beyond either depth edge spread to one
  // side only (away from the camera), which would pull a median or mean.
  std::sort(s.dy.begin(), s.dy.begin() + m);
  const int hlen = (m + 1) / 2;
  int best = 0;
  for (int i = 1; i + hlen - 1 < m; ++i)
    if (s.dy[std::size_t(i + hlen - 1)] - s.dy[std::size_t(i)] <
        s.dy[std::size_t(best + hlen - 1)] - s.dy[std::size_t(best)])
      best = i;
  double sum = 0;
  const int k = hlen;
  for (int i = best; i < best + hlen; ++i) sum += double(s.dy[std::size_t(i)]);
  y_face = float(sum / k);
  // The spread from the shortest half's range, which the smeared pixels widen: few face
  // pixels, all close to a depth edge, give a wide one.
  const float sig = (s.dy[std::size_t(best + hlen - 1)] - s.dy[std::size_t(best)]) / kIqrToSigma;
  const float se = sig / std::sqrt(float(k));
  // A side face is a plane y_W = const: its pixels scatter in y_W only by the depth
  // noise, σ_y = σ_z·|(R·ray).y| (the sensor's model at this depth) and one depth unit.
  // Three of those: not a face seen in depth (a flat strip, a slanted surface).
  {
    const auto pc = core.on_top(box, um, ve + Scalar(nv) * prot / 2);
    if (!pc) return false;
    const Vector3<Scalar> d = pc->matrix() - core.world_T_camera().translation();
    const Scalar z = (core.world_T_camera().linear().transpose() * d).z();
    const Scalar sz = depth_sigma(noise, z);
    const Scalar ay = std::abs(d.y()) / std::max(z, Scalar(1e-6));
    const float sy = float(sz * ay) + float(core.depth_scale() * ay);
    if (!(sig <= 3 * sy)) return false;
  }
  // One pixel along the belt at the notch, on the stack-top plane.
  const Scalar v_mid = ve + Scalar(nv) * prot / 2;
  const auto p0 = core.on_top(box, um, v_mid), p1 = core.on_top(box, um + Scalar(1), v_mid);
  const float px_m = p0 && p1 ? float(std::abs(p1->y() - p0->y())) : 0.0f;
  tol = std::max(3 * se, px_m);
  count = k;
  return true;
}

}  // namespace detail
}  // namespace stackpick
