/**
 * @file
 * @brief Exact ground truth of a simulated frame: every visible notch's world, camera
 * and pixel position by the cell-model definition, the stack each notch ends, and the
 * belt velocity; and its JSON form.
 *
 * Notch position (docs/cell-model.md "Camera", thesis section 4.1): the notch's top edge
 * at the stack-top height. Along the belt (y_W) it is the mid-plane of the notch
 * envelope, half its thickness inside its outer face; across the belt (x_W) the middle of
 * the part that sticks out, x_near − l_notch/2; height z_W = its stack's top height (the
 * nominal line or its per-stack variation, scene.hpp's stack_layout()).
 *
 * Seen from above, the side face of a notch that faces the camera shows as a trapezoid
 * whose two parallel sides are the face's top edge (at stack-top height) and bottom edge
 * (on the belt); the top edge is the radially outermost one (thesis 4.1). The truth gives
 * both edges' pixels at the middle of the protrusion, so a detector's choice of edge can
 * be scored, and the closed-form width f·Y·(1/Z_top − 1/Z_belt) checked.
 */
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "stackpick/geometry/types.hpp"
#include "stackpick/sim/scene.hpp"
#include "stackpick/vision/camera_model.hpp"

namespace stackpick {

/// @brief Ground truth of one notch in one frame.
struct NotchTruth {
  int index = 0;             ///< notch number along the line (0 = most downstream)
  Eigen::Vector3d world{};   ///< position by the cell-model definition, W, m
  Eigen::Vector3d camera{};  ///< the same point in the colour camera frame, m
  Eigen::Vector2d pixel{};   ///< its pixel (u, v) in the colour image
  /// Pixel of the camera-facing side face's top edge (the trapezoid's outer parallel
  /// side), at the middle of the protrusion; the point (x_mid, y_n ∓ e/2, z_top).
  Eigen::Vector2d face_top_pixel{};
  /// Pixel of the same face's bottom edge on the belt (inner parallel side), (x_mid, y_n ∓ e/2, 0).
  /// It can be hidden behind the neighbouring envelopes; it is given as projected.
  Eigen::Vector2d face_bottom_pixel{};
};

/// @brief Ground truth of the stack that a notch ends (docs/cell-model.md).
struct StackTruth {
  int index = 0;            ///< stack number (stack i ends at notch i)
  int envelopes = 0;        ///< envelopes in the stack, including its notch
  double thickness = 0;     ///< along the belt: envelopes × envelope thickness, m
  double length = 0;        ///< across the belt (the envelope width), m
  double height = 0;        ///< the envelope height, m
  double y_downstream = 0;  ///< y_W of the stack's downstream face at this time, m
  double y_upstream = 0;    ///< y_W of its upstream face (the notch's upstream face), m
};

/// @brief Ground truth of one frame.
struct FrameTruth {
  double timestamp = 0;             ///< s
  std::vector<NotchTruth> notches;  ///< visible notches, most downstream first
  std::vector<StackTruth> stacks;   ///< stacks[i] is the stack that notches[i] ends
  Eigen::Vector3d belt_velocity{};  ///< W, m/s
  double speed = 0;                 ///< |belt_velocity|, m/s
};

namespace detail {

/**
 * @brief Ray–box intersection (slab method). Ray o + t·d, box [lo, hi].
 * @return true when the ray enters the box at t ∈ (t_min, t_best); then t_best is the
 *         entry distance and axis the entry slab (0, 1, 2), sign the normal's sign.
 */
template <typename Scalar>
inline bool ray_box(const Eigen::Matrix<Scalar, 3, 1>& o, const Eigen::Matrix<Scalar, 3, 1>& inv_d,
                    const Eigen::Matrix<Scalar, 3, 1>& lo, const Eigen::Matrix<Scalar, 3, 1>& hi,
                    Scalar t_min, Scalar& t_best, int& axis, int& sign) noexcept {
  Scalar t_near = -std::numeric_limits<Scalar>::infinity();
  Scalar t_far = std::numeric_limits<Scalar>::infinity();
  int ax = 0, sg = 0;
  for (int a = 0; a < 3; ++a) {
    Scalar t1 = (lo[a] - o[a]) * inv_d[a];
    Scalar t2 = (hi[a] - o[a]) * inv_d[a];
    int s = -1;  // entering through the low face: normal −e_a
    if (t1 > t2) {
      std::swap(t1, t2);
      s = 1;
    }
    if (t1 > t_near) {
      t_near = t1;
      ax = a;
      sg = s;
    }
    if (t2 < t_far) t_far = t2;
  }
  if (t_near > t_far || t_near <= t_min || t_near >= t_best) return false;
  t_best = t_near;
  axis = ax;
  sign = sg;
  return true;
}

/// 1/d with zero components replaced by a huge finite value (no 0·∞ NaN in the slabs).
template <typename Scalar>
inline Eigen::Matrix<Scalar, 3, 1> safe_inverse(const Eigen::Matrix<Scalar, 3, 1>& d) noexcept {
  Eigen::Matrix<Scalar, 3, 1> r;
  for (int a = 0; a < 3; ++a) {
    const Scalar tiny = Scalar(1e-30);
    const Scalar v = std::abs(d[a]) < tiny ? (d[a] < 0 ? -tiny : tiny) : d[a];
    r[a] = Scalar(1) / v;
  }
  return r;
}

/// True when nothing in @p boxes hides world point @p p (lying on box @p own) from @p c.
inline bool point_visible(const std::vector<SceneBox>& boxes, std::size_t own, const Eigen::Vector3d& c,
                          const Eigen::Vector3d& p) {
  const Eigen::Vector3d d = p - c;
  const Eigen::Vector3d inv = safe_inverse<double>(d);
  const double t_point = 1.0;
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    double t = t_point - 1e-9;
    int axis = 0, sign = 0;
    if (i == own) continue;
    if (ray_box<double>(c, inv, boxes[i].min, boxes[i].max, 0.0, t, axis, sign)) return false;
  }
  return true;
}

inline void append_json_vec(std::string& s, const double* v, int n) {
  char buf[48];
  s += '[';
  for (int i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof buf, "%s%.9g", i ? ", " : "", v[i]);
    s += buf;
  }
  s += ']';
}

}  // namespace detail

/**
 * @brief The exact ground truth of the scene at time @p t seen by a camera.
 *
 * A notch is listed when its position (see the file comment) projects into the image and
 * no other box hides it from the camera centre.
 * @param[in] scene          the scene (validate_scene() first)
 * @param[in] camera         the colour camera's model
 * @param[in] world_T_camera its mounting pose
 * @param[in] t              time, s
 */
inline FrameTruth ground_truth(const CellScene& scene, const CameraModeld& camera,
                               const Posed& world_T_camera, double t) {
  FrameTruth out;
  out.timestamp = t;
  out.belt_velocity = Eigen::Vector3d(0.0, scene.belt.speed, 0.0);
  out.speed = std::abs(scene.belt.speed);
  const auto& L = scene.line;
  const double e = L.envelope_thickness;
  const double y0 = leading_face_y(scene, t);
  const Posed camera_T_world = world_T_camera.inverse();
  const Eigen::Vector3d c = world_T_camera.translation();
  const std::vector<SceneBox> boxes = scene_boxes(scene, t);
  const std::vector<StackLayout> lay = stack_layout(L, scene.variation);
  for (int s = 0; s < L.stacks; ++s) {
    const StackLayout& sl = lay[static_cast<std::size_t>(s)];
    const int k = sl.first_envelope + sl.envelopes - 1;  // the notch envelope
    const double y_n = y0 - (k + 0.5) * e;
    const double x_mid = L.center_x + sl.cross_shift - 0.5 * L.envelope_width - 0.5 * sl.l_notch;
    const Eigen::Vector3d p(x_mid, y_n, sl.height);
    const Eigen::Vector3d pc = camera_T_world * p;
    const auto px = camera.project(pc);
    if (!px || !camera.in_image(*px)) continue;
    if (!detail::point_visible(boxes, static_cast<std::size_t>(2 * s + 1), c, p)) continue;
    NotchTruth n;
    n.index = s;
    n.world = p;
    n.camera = pc;
    n.pixel = *px;
    // The side face turned toward the camera centre (the −y face when the camera is upstream).
    const double y_face = c.y() < y_n ? y_n - 0.5 * e : y_n + 0.5 * e;
    const auto top = camera.project(camera_T_world * Eigen::Vector3d(x_mid, y_face, sl.height));
    const auto bottom = camera.project(camera_T_world * Eigen::Vector3d(x_mid, y_face, 0.0));
    const double nan = std::numeric_limits<double>::quiet_NaN();
    n.face_top_pixel = top ? *top : Eigen::Vector2d(nan, nan);
    n.face_bottom_pixel = bottom ? *bottom : Eigen::Vector2d(nan, nan);
    out.notches.push_back(n);
    StackTruth st;
    st.index = s;
    st.envelopes = sl.envelopes;
    st.thickness = sl.envelopes * e;
    st.length = L.envelope_width;
    st.height = sl.height;
    st.y_downstream = y0 - sl.first_envelope * e;
    st.y_upstream = y0 - (sl.first_envelope + sl.envelopes) * e;
    out.stacks.push_back(st);
  }
  return out;
}

/**
 * @brief One frame's truth as a JSON object, laid out like a frame of the
 * `stackpick-detect` output (docs/cell-model.md) plus the truth-only fields
 * (`index`, `face_top_pixel`, `face_bottom_pixel`, stack faces and envelope count).
 * Non-finite numbers (a face edge that does not project) are written as null.
 */
inline std::string truth_to_json(const FrameTruth& f) {
  std::string s = "{\"timestamp\": ";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", f.timestamp);
  s += buf;
  auto vec = [&](const char* key, const double* v, int n, bool comma = true) {
    s += '"';
    s += key;
    s += "\": ";
    bool finite = true;
    for (int i = 0; i < n; ++i) finite = finite && std::isfinite(v[i]);
    if (finite)
      detail::append_json_vec(s, v, n);
    else
      s += "null";
    if (comma) s += ", ";
  };
  auto num = [&](const char* key, double v, bool comma = true) {
    std::snprintf(buf, sizeof buf, "\"%s\": %.9g%s", key, v, comma ? ", " : "");
    s += buf;
  };
  s += ", \"notches\": [";
  for (std::size_t i = 0; i < f.notches.size(); ++i) {
    const NotchTruth& n = f.notches[i];
    s += i ? ", {" : "{";
    num("index", n.index);
    vec("pixel", n.pixel.data(), 2);
    vec("camera", n.camera.data(), 3);
    vec("world", n.world.data(), 3);
    vec("face_top_pixel", n.face_top_pixel.data(), 2);
    vec("face_bottom_pixel", n.face_bottom_pixel.data(), 2, false);
    s += '}';
  }
  s += "], \"stacks\": [";
  for (std::size_t i = 0; i < f.stacks.size(); ++i) {
    const StackTruth& st = f.stacks[i];
    s += i ? ", {" : "{";
    num("index", st.index);
    num("envelopes", st.envelopes);
    num("thickness", st.thickness);
    num("length", st.length);
    num("height", st.height);
    num("y_downstream", st.y_downstream);
    num("y_upstream", st.y_upstream, false);
    s += '}';
  }
  s += "], \"belt_velocity\": {";
  vec("world", f.belt_velocity.data(), 3);
  num("speed", f.speed, false);
  s += "}}";
  return s;
}

}  // namespace stackpick
