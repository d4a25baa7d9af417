/**
 * @file
 * @brief The hardware pipeline's candidates (thesis 4.2 step 5, the notch pairs): the
 * scan rows' runs grouped into the columns where they coincide, pieces of one strip
 * joined, and the checks a colour candidate must pass before its sub-pixel fit
 * (namespace stackpick::detail).
 */
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "stackpick/vision/detail/hw_colour_scan.hpp"
#include "stackpick/vision/detail/hw_isolation.hpp"

namespace stackpick {
namespace detail {

/// Capacity of the candidate lists (the cell holds at most NotchCellGeometry::max_notches,
/// 32; glare fragments and pieces of shifted stacks come on top).
inline constexpr std::size_t kHwMaxCandidates = 256;

/// One scan row's run of columns (image u, inclusive).
struct HwRun {
  int u0 = 0;   ///< first column
  int u1 = 0;   ///< last column
  int row = 0;  ///< scan row index
};

/// A notch candidate: image columns u0..u1 and the scan rows that show it.
struct HwCandidate {
  int u0 = 0;               ///< first column (image u)
  int u1 = 0;               ///< last column
  unsigned rows = 0;        ///< bit mask of the scan rows with a run there
  bool from_depth = false;  ///< a face found in depth (colour only refines it)
  unsigned blind = 0;       ///< scan rows covered there by something wider than a notch
};

/// Number of set bits among the three scan-row bits of @p m.
constexpr int hw_popcount3(unsigned m) noexcept {
  return int(m & 1u) + int((m >> 1) & 1u) + int((m >> 2) & 1u);
}

/// Scratch of the candidate stage: the colour candidates, reserved once.
struct HwCandidateScratch {
  std::vector<HwCandidate> cands;  ///< colour candidates of the frame

  /// Reserves the list (at construction of the detector).
  void reserve() { cands.reserve(kHwMaxCandidates); }
};

/**
 * @brief Groups the colour scan's runs into candidates. A notch's side face is a plane
 * y_W = const spanning the whole protrusion, so its strip covers the same columns on
 * every scan row: a candidate's core is where the runs of at least min_scan_hits rows
 * coincide (fewer where the other rows are blind there), grown by up to the filters'
 * reach where one of those rows' runs goes on. Runs that merely touch are not chained: a
 * notch next to a piece of a shifted stack or the gripper's edge on one row would become
 * one candidate wider than any notch.
 * @return false when more candidates than the list holds (TooManyNotches)
 */
template <typename Scalar>
bool hw_group_runs(const HwLine<Scalar>& line, const HwColourScanScratch& scan,
                   HwCandidateScratch& s) noexcept {
  s.cands.clear();
  const cv::Rect& iso = line.iso;
  const int n = std::min(iso.width, kHwMaxRow);
  const int creach = line.grow_reach();
  const auto& cover = scan.cover;
  const auto& blind_rows = scan.blind;
  const auto need = [&](int i) {
    const int visible = kHwScanRows - hw_popcount3(blind_rows[std::size_t(i)]);
    return std::max(1, std::min(line.p.min_scan_hits, visible));
  };
  for (int i = 0; i < n;) {
    if (hw_popcount3(cover[std::size_t(i)]) < need(i)) {
      ++i;
      continue;
    }
    int j = i;
    unsigned blind = 0;
    while (j + 1 < n && hw_popcount3(cover[std::size_t(j + 1)]) >= need(j + 1)) ++j;
    for (int q = i; q <= j; ++q) blind |= blind_rows[std::size_t(q)];
    int a = i, b = j;
    // Grown only along runs that go on from the core (the same row's run, not a piece of
    // something else starting next to it).
    while (a > 0 && (cover[std::size_t(a - 1)] & cover[std::size_t(a)]) != 0 && i - (a - 1) <= creach) --a;
    while (b + 1 < n && (cover[std::size_t(b + 1)] & cover[std::size_t(b)]) != 0 && (b + 1) - j <= creach)
      ++b;
    unsigned rows = 0;
    for (int q = a; q <= b; ++q) rows |= cover[std::size_t(q)];
    if (!s.cands.empty() && iso.x + a <= s.cands.back().u1) {
      // Grown into the previous core: the same strip, its rows coinciding in two pieces.
      s.cands.back().u1 = iso.x + b;
      s.cands.back().rows |= rows;
      s.cands.back().blind |= blind;
    } else {
      if (s.cands.size() == s.cands.capacity()) return false;
      s.cands.push_back({iso.x + a, iso.x + b, rows, false, blind});
    }
    i = j + 1;
  }
  return true;
}

/**
 * @brief One notch's strip can break into pieces (texture, a darker band on its face):
 * pieces whose joint span still fits the widest strip a notch can show there are one
 * notch, and so are pieces joined by more of the face in depth (@p joined_in_depth(a, b):
 * every pixel a..b of the middle scan row above the support) within the filters' slack.
 */
template <typename Scalar, typename JoinedFn>
void hw_merge_pieces(const HwLine<Scalar>& line, HwCandidateScratch& s, const JoinedFn& joined_in_depth) {
  auto& cands = s.cands;
  std::size_t nm = 0;
  for (std::size_t i = 0; i < cands.size(); ++i) {
    if (nm > 0) {
      HwCandidate& last = cands[nm - 1];
      const Scalar um = Scalar(last.u0 + cands[i].u1) / 2;
      const Scalar span = Scalar(cands[i].u1 - last.u0 + 1);
      const bool joined = span <= line.max_run(um) && joined_in_depth(last.u1 + 1, cands[i].u0 - 1);
      if (span <= line.max_width(um) || joined) {
        last.u1 = std::max(last.u1, cands[i].u1);
        last.rows |= cands[i].rows;
        last.blind |= cands[i].blind;
        continue;
      }
    }
    cands[nm++] = cands[i];
  }
  cands.resize(nm);
}

/// Whether a colour candidate can be a notch at all: seen on min_scan_hits rows (or on
/// every row not blind there), no wider than a strip, not cut by the isolation's ends.
template <typename Scalar>
bool hw_plausible(const HwLine<Scalar>& line, const HwCandidate& c) noexcept {
  if (hw_popcount3(c.rows) < std::max(1, std::min(line.p.min_scan_hits, kHwScanRows - hw_popcount3(c.blind))))
    return false;
  const Scalar um = Scalar(c.u0 + c.u1) / 2;
  if (Scalar(c.u1 - c.u0 + 1) > line.max_run(um)) return false;
  return !(c.u0 <= line.iso.x + 1 || c.u1 >= line.iso.x + line.iso.width - 2);
}

}  // namespace detail
}  // namespace stackpick
