/**
 * @file
 * @brief The analytic scene of the reference cell (docs/cell-model.md): belt, envelope
 * line with its notches, holder rails, clutter, a glare patch and the light, as plain
 * parameter structs, and its decomposition into world-frame axis-aligned boxes at a time t.
 *
 * Frames: everything is in the world frame W (z up, belt surface z = 0, belt moving along
 * +y_W). The envelope line and clutter boxes ride on the belt: at time t a point that was
 * at y at t = 0 is at y + v·t. Rails, the glare patch and the light are fixed in W.
 *
 * Envelope numbering: envelope k = 0 is the most downstream one (the line's leading
 * face); envelope k occupies y ∈ [y_lead − (k+1)·e, y_lead − k·e] (+ v·t), e the
 * envelope thickness. Stack s holds envelopes s·N … (s+1)·N − 1; its last (upstream)
 * envelope (s+1)·N − 1 is the notch, shifted by l_notch toward −x_W (thesis section 4.1,
 * docs/cell-model.md "Envelopes and notches").
 */
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <algorithm>
#include <cstdint>
#include <vector>

#include "stackpick/core/error.hpp"
#include "stackpick/core/scalar.hpp"

namespace stackpick {

/// A linear reflectance (albedo) per channel, **BGR order** (OpenCV's), each in [0, 1].
using ReflectanceBGR = Eigen::Vector3d;

/// @brief The conveyor belt: the plane z = 0 of W, dark, moving along +y_W.
struct BeltParams {
  double speed = 0.019;  ///< m/s along +y_W (the thesis tested 0.014–0.024 m/s, chapter 6)
  ReflectanceBGR albedo{0.050, 0.048, 0.045};  ///< dark rubber belt
};

/**
 * @brief The envelope line: stacks of upright envelopes face to face, each stack ended by
 * its notch envelope (docs/cell-model.md "Envelopes and notches").
 */
struct EnvelopeLineParams {
  int stacks = 8;                  ///< complete stacks (each ends with a notch)
  int envelopes_per_stack = 200;   ///< N, including the notch envelope
  int trailing_envelopes = 100;    ///< envelopes upstream of the last notch (an unfinished stack, no notch)
  double envelope_width = 0.241;   ///< across the belt (x_W), m
  double envelope_height = 0.105;  ///< z_W, m; the stack-top height
  double envelope_thickness = 0.000775;  ///< along the belt (y_W), m
  double l_notch = 0.015;                ///< sideways shift of each notch envelope toward −x_W, m
  double center_x = 0.80;                ///< x_W of the line's centre (the belt centre line), m
  double leading_y = 0.62;               ///< y_W of the leading (downstream) face at t = 0, m
  /// Colour of stack s = stack_colors[s % size()] (the trailing envelopes take the next
  /// index); empty means every stack is `default_color`.
  std::vector<ReflectanceBGR> stack_colors{};
  ReflectanceBGR default_color{0.80, 0.82, 0.83};  ///< white paper, slightly warm
  /// Relative standard deviation of each envelope's brightness (paper and print
  /// differences; 0 = uniform). Seen through a pixel-footprint box filter, so the
  /// sub-pixel envelopes do not alias.
  double envelope_variation = 0.03;
  std::uint64_t variation_seed = 7;  ///< seed of the per-envelope variation
};

/**
 * @brief How the stacks of a real line differ from each other (all ranges empty = the
 * nominal line of EnvelopeLineParams). Each stack draws its values uniformly from the
 * ranges with `seed`; a range whose max is not above its min is the nominal value.
 * The thesis's line was hand-loaded: stacks are not all N envelopes, not all aligned.
 */
struct LineVariation {
  int envelopes_min = 0;    ///< fewest envelopes in a stack (incl. its notch); 0 = envelopes_per_stack
  int envelopes_max = 0;    ///< most envelopes in a stack; 0 = envelopes_per_stack
  double cross_shift = 0;   ///< each stack shifted across the belt by U(−a, a), m
  double l_notch_min = 0;   ///< smallest notch protrusion, m (0 = line.l_notch)
  double l_notch_max = 0;   ///< largest notch protrusion, m
  double height_min = 0;    ///< lowest stack top, m (0 = line.envelope_height)
  double height_max = 0;    ///< highest stack top, m
  std::uint64_t seed = 11;  ///< seed of the per-stack draws
};

/// @brief One stack of the line as laid out (scene_boxes(), ground_truth()).
struct StackLayout {
  int first_envelope = 0;  ///< global index of its most downstream envelope
  int envelopes = 0;       ///< envelopes in it, including the notch (the trailing part: no notch)
  double cross_shift = 0;  ///< shift along +x_W of the whole stack, m
  double l_notch = 0;      ///< its notch's protrusion toward −x_W, m
  double height = 0;       ///< its stack-top height, m
};

/// @brief Holder rails on both sides of the line (fixed in W, not moving with the belt).
struct HolderRailsParams {
  bool enabled = true;
  double height = 0.03;  ///< m (docs/cell-model.md)
  double width = 0.02;   ///< m across the belt
  double near_gap =
      0.025;  ///< gap between the line's near (−x) face and the near rail, m (must exceed l_notch)
  double far_gap = 0.005;  ///< gap between the line's far (+x) face and the far rail, m
  double y_min = -3.0;     ///< rail extent along the belt, m
  double y_max = 3.0;
  ReflectanceBGR albedo{0.30, 0.31, 0.32};  ///< brushed aluminium, matte approximation
};

/// @brief An axis-aligned box (world frame at t = 0), e.g. a stray object on the belt.
struct ClutterBox {
  Eigen::Vector3d min{0.45, -0.30, 0.0};    ///< lower corner, m
  Eigen::Vector3d max{0.52, -0.22, 0.04};   ///< upper corner, m
  ReflectanceBGR albedo{0.20, 0.45, 0.70};  ///< default: a brown cardboard box
  bool on_belt = true;                      ///< moves with the belt (false: fixed in W)
};

/**
 * @brief A specular highlight on the belt (a reflection of the ceiling light): a Gaussian
 * spot fixed in W, added to the belt's radiance regardless of its albedo (thesis 4.2
 * names glare from reflective surfaces as a disturbance).
 */
struct GlarePatch {
  bool enabled = false;
  Eigen::Vector2d center_xy{0.55, 0.35};  ///< spot centre on the belt, m (x_W, y_W)
  double sigma = 0.04;                    ///< Gaussian radius, m
  double peak = 2.5;                      ///< added radiance at the centre, in units of a white top face
};

/**
 * @brief Lighting: one distant light plus ambient (Lambertian, no cast shadows).
 *
 * Shading of a surface with normal n: ambient + (1 − ambient)·max(0, n·L)/L_z, so a top
 * face (n = +z) gets exactly 1 and vertical faces get between `ambient` and
 * ambient + (1 − ambient)·|L_xy|/L_z: top faces are always the brightest.
 */
struct LightingParams {
  double illuminance_lux = 200.0;               ///< on the belt; the thesis ranged 42–418 lux (chapter 6)
  Eigen::Vector3d direction{0.25, -0.15, 1.0};  ///< toward the light, W (normalised on use); must point up
  double ambient = 0.30;                        ///< share of diffuse sky light, [0, 1]
};

/// @brief The whole cell scene. Defaults: docs/cell-model.md.
struct CellScene {
  BeltParams belt{};
  EnvelopeLineParams line{};
  HolderRailsParams rails{};
  LineVariation variation{};
  /// Boxes fixed in W or riding on the belt; one at 0.2–0.6 m above the belt over the
  /// line is the gripper/arm hanging into the view (gripper_occluder()).
  std::vector<ClutterBox> clutter{};
  GlarePatch glare{};
  LightingParams lighting{};
};

/// What a scene box is made of (decides its texture).
enum class SurfaceKind : std::uint8_t { Belt, Envelopes, Rail, Clutter };

/**
 * @brief One axis-aligned box of the scene at a given time, world frame.
 *
 * Envelope boxes carry the global index of their most downstream envelope and the y of
 * that envelope's downstream face, so that a hit point maps back to its envelope.
 */
struct SceneBox {
  Eigen::Vector3d min{};  ///< lower corner, m (W)
  Eigen::Vector3d max{};  ///< upper corner, m (W)
  ReflectanceBGR albedo{};
  SurfaceKind kind = SurfaceKind::Clutter;
  int stack = -1;          ///< stack index (envelope boxes), −1 otherwise
  bool notch = false;      ///< the box is a notch envelope
  double protrusion = 0;   ///< notch boxes: how far it is shifted toward −x_W out of its stack, m
  int first_envelope = 0;  ///< global index of the downstream-most envelope in the box
  double y_leading = 0;    ///< y_W of the line's leading face at this time (envelope boxes)
};

/**
 * @brief Checks a scene's parameters (configuration time).
 * @throws InvalidArgument naming the field ("line.l_notch", ...) when unusable.
 */
inline void validate_scene(const CellScene& s) {
  const auto& L = s.line;
  STACKPICK_CHECK(std::isfinite(s.belt.speed), "belt.speed", "must be finite");
  STACKPICK_CHECK(L.stacks >= 0 && L.stacks <= 10000, "line.stacks", "must be in [0, 10000]");
  STACKPICK_CHECK(L.envelopes_per_stack >= 2 && L.envelopes_per_stack <= 100000, "line.envelopes_per_stack",
                  "must be in [2, 100000]");
  STACKPICK_CHECK(L.trailing_envelopes >= 0 && L.trailing_envelopes <= 100000, "line.trailing_envelopes",
                  "must be in [0, 100000]");
  STACKPICK_CHECK(std::isfinite(L.envelope_width) && L.envelope_width > 0, "line.envelope_width",
                  "must be positive");
  STACKPICK_CHECK(std::isfinite(L.envelope_height) && L.envelope_height > 0, "line.envelope_height",
                  "must be positive");
  STACKPICK_CHECK(std::isfinite(L.envelope_thickness) && L.envelope_thickness > 0, "line.envelope_thickness",
                  "must be positive");
  STACKPICK_CHECK(std::isfinite(L.l_notch) && L.l_notch >= 0 && L.l_notch < L.envelope_width, "line.l_notch",
                  "must be in [0, envelope_width)");
  STACKPICK_CHECK(std::isfinite(L.center_x) && std::isfinite(L.leading_y), "line.center_x",
                  "centre and leading_y must be finite");
  STACKPICK_CHECK(
      std::isfinite(L.envelope_variation) && L.envelope_variation >= 0 && L.envelope_variation < 0.5,
      "line.envelope_variation", "must be in [0, 0.5)");
  if (s.rails.enabled) {
    STACKPICK_CHECK(std::isfinite(s.rails.height) && s.rails.height > 0, "rails.height", "must be positive");
    STACKPICK_CHECK(std::isfinite(s.rails.width) && s.rails.width > 0, "rails.width", "must be positive");
    STACKPICK_CHECK(
        std::isfinite(s.rails.near_gap) &&
            s.rails.near_gap > std::max(L.l_notch, s.variation.l_notch_max) + s.variation.cross_shift,
        "rails.near_gap", "must exceed line.l_notch (the notches would cut into the rail)");
    STACKPICK_CHECK(std::isfinite(s.rails.far_gap) && s.rails.far_gap >= s.variation.cross_shift,
                    "rails.far_gap", "must be >= 0 and >= variation.cross_shift");
    STACKPICK_CHECK(s.rails.y_max > s.rails.y_min, "rails.y_max", "must exceed rails.y_min");
  }
  for (const auto& c : s.clutter)
    STACKPICK_CHECK(c.min.allFinite() && c.max.allFinite() && (c.max - c.min).minCoeff() > 0, "clutter",
                    "box corners must be finite with max > min");
  if (s.glare.enabled)
    STACKPICK_CHECK(
        std::isfinite(s.glare.sigma) && s.glare.sigma > 0 && std::isfinite(s.glare.peak) && s.glare.peak >= 0,
        "glare", "sigma must be positive and peak non-negative");
  STACKPICK_CHECK(std::isfinite(s.lighting.illuminance_lux) && s.lighting.illuminance_lux > 0,
                  "lighting.illuminance_lux", "must be positive");
  STACKPICK_CHECK(s.lighting.direction.allFinite() && s.lighting.direction.z() > 0, "lighting.direction",
                  "must be finite and point up (z > 0)");
  STACKPICK_CHECK(s.lighting.ambient >= 0 && s.lighting.ambient <= 1, "lighting.ambient",
                  "must be in [0, 1]");
}

/// Colour of stack @p s (the trailing unfinished stack is s = stacks).
inline ReflectanceBGR stack_color(const EnvelopeLineParams& L, int s) {
  if (L.stack_colors.empty()) return L.default_color;
  return L.stack_colors[static_cast<std::size_t>(s) % L.stack_colors.size()];
}

/**
 * @brief The line's stacks as laid out: `stacks` entries plus one for the trailing
 * (unfinished, notch-less) envelopes, most downstream first. Nominal values where
 * @p V leaves a range empty; otherwise uniform draws from its ranges, seeded.
 */
inline std::vector<StackLayout> stack_layout(const EnvelopeLineParams& L, const LineVariation& V = {}) {
  std::vector<StackLayout> out(static_cast<std::size_t>(L.stacks) + 1);
  std::uint64_t state = V.seed * 0x9E3779B97F4A7C15ull + 0x2545F4914F6CDD1Dull;
  auto uniform = [&state]() {  // splitmix64 → [0, 1)
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return static_cast<double>((z ^ (z >> 31)) >> 11) * (1.0 / 9007199254740992.0);
  };
  auto draw = [&](double lo, double hi, double nominal) {
    const double u = uniform();  // drawn in every case: one stack's draws do not depend on the ranges used
    return hi > lo ? lo + (hi - lo) * u : nominal;
  };
  int first = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    StackLayout& st = out[i];
    const bool trailing = i + 1 == out.size();
    const int n_lo = V.envelopes_min > 0 ? V.envelopes_min : L.envelopes_per_stack;
    const int n_hi = V.envelopes_max > 0 ? V.envelopes_max : L.envelopes_per_stack;
    const double un = uniform();
    st.envelopes = trailing
                       ? L.trailing_envelopes
                       : (n_hi > n_lo ? n_lo + std::min(n_hi - n_lo, static_cast<int>(un * (n_hi - n_lo + 1)))
                                      : L.envelopes_per_stack);
    st.first_envelope = first;
    first += st.envelopes;
    st.cross_shift = V.cross_shift > 0 ? (2.0 * uniform() - 1.0) * V.cross_shift : (uniform(), 0.0);
    st.l_notch = draw(V.l_notch_min, V.l_notch_max, L.l_notch);
    st.height = draw(V.height_min, V.height_max, L.envelope_height);
  }
  return out;
}

/// Total number of envelopes in the line (nominal stacks of envelopes_per_stack).
inline int total_envelopes(const EnvelopeLineParams& L) noexcept {
  return L.stacks * L.envelopes_per_stack + L.trailing_envelopes;
}

/// Total number of envelopes in the scene's line, its variation included.
inline int total_envelopes(const CellScene& s) {
  const auto lay = stack_layout(s.line, s.variation);
  return lay.back().first_envelope + lay.back().envelopes;
}

/**
 * @brief A box standing for the gripper and arm hanging into the camera's view over the
 * line (fixed in W): @p y0 … @p y1 along the belt, across the whole line and its near
 * side, from @p z_bottom to 0.6 m. Notches it hides are not in the ground truth.
 */
inline ClutterBox gripper_occluder(const EnvelopeLineParams& L, double y0, double y1,
                                   double z_bottom = 0.25) {
  ClutterBox b;
  b.min = Eigen::Vector3d(L.center_x - 0.5 * L.envelope_width - 0.06, y0, z_bottom);
  b.max = Eigen::Vector3d(L.center_x + 0.5 * L.envelope_width * 0.4, y1, 0.6);
  b.albedo = ReflectanceBGR(0.22, 0.23, 0.25);  // anodised aluminium and a dark pneumatic cylinder
  b.on_belt = false;
  return b;
}

/// y_W of the line's leading (downstream) face at time @p t, m.
inline double leading_face_y(const CellScene& s, double t) noexcept {
  return s.line.leading_y + s.belt.speed * t;
}

/**
 * @brief The scene at time @p t as world-frame axis-aligned boxes (the belt plane z = 0
 * is implicit): per stack one box of its N − 1 aligned envelopes and one notch box, the
 * trailing envelopes, the rails and the clutter.
 * @param[in] s the scene
 * @param[in] t time, s (the line and on-belt clutter have moved by v·t along +y_W)
 */
inline std::vector<SceneBox> scene_boxes(const CellScene& s, double t) {
  std::vector<SceneBox> boxes;
  const auto& L = s.line;
  const double e = L.envelope_thickness;
  const double y0 = leading_face_y(s, t);
  const std::vector<StackLayout> lay = stack_layout(L, s.variation);
  auto envelope_box = [&](int k_first, int count, bool notch, int stack) {
    const StackLayout& st = lay[static_cast<std::size_t>(stack)];
    SceneBox b;
    const double shift = notch ? st.l_notch : 0.0;
    const double x_near = L.center_x + st.cross_shift - 0.5 * L.envelope_width;
    b.min = Eigen::Vector3d(x_near - shift, y0 - (k_first + count) * e, 0.0);
    b.max = Eigen::Vector3d(x_near + L.envelope_width - shift, y0 - k_first * e, st.height);
    b.albedo = stack_color(L, stack);
    b.kind = SurfaceKind::Envelopes;
    b.stack = stack;
    b.notch = notch;
    b.protrusion = shift;
    b.first_envelope = k_first;
    b.y_leading = y0;
    boxes.push_back(b);
  };
  for (int st = 0; st < L.stacks; ++st) {
    const StackLayout& sl = lay[static_cast<std::size_t>(st)];
    envelope_box(sl.first_envelope, sl.envelopes - 1, false, st);
    envelope_box(sl.first_envelope + sl.envelopes - 1, 1, true, st);
  }
  if (lay.back().envelopes > 0)
    envelope_box(lay.back().first_envelope, lay.back().envelopes, false, L.stacks);
  const double x_near = L.center_x - 0.5 * L.envelope_width;
  const double x_far = L.center_x + 0.5 * L.envelope_width;
  if (s.rails.enabled) {
    const auto& R = s.rails;
    SceneBox near_rail, far_rail;
    near_rail.min = Eigen::Vector3d(x_near - R.near_gap - R.width, R.y_min, 0.0);
    near_rail.max = Eigen::Vector3d(x_near - R.near_gap, R.y_max, R.height);
    far_rail.min = Eigen::Vector3d(x_far + R.far_gap, R.y_min, 0.0);
    far_rail.max = Eigen::Vector3d(x_far + R.far_gap + R.width, R.y_max, R.height);
    for (SceneBox* b : {&near_rail, &far_rail}) {
      b->albedo = R.albedo;
      b->kind = SurfaceKind::Rail;
      boxes.push_back(*b);
    }
  }
  for (const auto& c : s.clutter) {
    SceneBox b;
    const Eigen::Vector3d shift(0.0, c.on_belt ? s.belt.speed * t : 0.0, 0.0);
    b.min = c.min + shift;
    b.max = c.max + shift;
    b.albedo = c.albedo;
    b.kind = SurfaceKind::Clutter;
    boxes.push_back(b);
  }
  return boxes;
}

namespace detail {

/// The per-envelope brightness factors g_k (mean 1) as a prefix sum C[k] = Σ_{j<k} g_j,
/// so that the mean factor over any stretch of the line is one subtraction.
inline std::vector<double> envelope_brightness_prefix(const EnvelopeLineParams& L, int n) {
  std::vector<double> c(static_cast<std::size_t>(n) + 1, 0.0);
  std::uint64_t state = L.variation_seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull;
  for (int k = 0; k < n; ++k) {
    // splitmix64 → two uniforms → a triangular (sum of two uniforms) deviate with unit std
    state += 0x9E3779B97F4A7C15ull;
    std::uint64_t z = state;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    const double u1 = static_cast<double>(z >> 40) / 16777216.0;
    const double u2 = static_cast<double>((z >> 16) & 0xFFFFFF) / 16777216.0;
    const double dev = (u1 + u2 - 1.0) * std::sqrt(6.0);
    c[static_cast<std::size_t>(k) + 1] = c[static_cast<std::size_t>(k)] + 1.0 + L.envelope_variation * dev;
  }
  return c;
}

/// Mean brightness factor over the line stretch q ∈ [q1, q2] (q in envelope units from
/// the leading face), clamped to the line; the pixel-footprint box filter of the texture.
inline double mean_envelope_brightness(const std::vector<double>& prefix, double q1, double q2) noexcept {
  const double n = static_cast<double>(prefix.size() - 1);
  auto cum = [&](double q) {
    q = q < 0.0 ? 0.0 : (q > n ? n : q);
    const auto k = static_cast<std::size_t>(q);
    if (k >= prefix.size() - 1) return prefix.back();
    return prefix[k] + (q - static_cast<double>(k)) * (prefix[k + 1] - prefix[k]);
  };
  q1 = q1 < 0.0 ? 0.0 : (q1 > n ? n : q1);
  q2 = q2 < 0.0 ? 0.0 : (q2 > n ? n : q2);
  if (q2 - q1 < 1e-9) {
    const double q = 0.5 * (q1 + q2);
    const auto k = static_cast<std::size_t>(q < 0.0 ? 0.0 : (q >= n ? n - 1 : q));
    return prefix[k + 1] - prefix[k];
  }
  return (cum(q2) - cum(q1)) / (q2 - q1);
}

}  // namespace detail
}  // namespace stackpick
