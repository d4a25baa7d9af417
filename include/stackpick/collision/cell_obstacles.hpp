/**
 * @file
 * @brief The reference cell's objects as collision solids (docs/cell-model.md): belt,
 * holder rails, the envelope line and its notch plates moving with the belt, the inclined
 * box (floor and walls, whose top faces are the rim), the stacks already placed in it, and
 * the ceiling camera with its mount.
 *
 * Every obstacle is a box or a capsule in W at time t = 0 with a constant velocity: at
 * time t it is translated by velocity·t (zero for fixed objects; the belt velocity for the
 * line and the notches). Units: metres, seconds.
 */
#pragma once

#include <string>
#include <vector>

#include "stackpick/collision/shapes.hpp"
#include "stackpick/core/error.hpp"
#include "stackpick/packing/envelope.hpp"
#include "stackpick/packing/inclined_box.hpp"

namespace stackpick {

/// What kind of cell object an obstacle is (to select allowed contacts by kind).
enum class ObstacleKind { Belt, Rail, Line, Notch, BoxFloor, BoxWall, PlacedStacks, Camera, Other };

/// A short name of an obstacle kind ("notch", ...).
inline const char* to_string(ObstacleKind k) noexcept {
  switch (k) {
    case ObstacleKind::Belt: return "belt";
    case ObstacleKind::Rail: return "rail";
    case ObstacleKind::Line: return "line";
    case ObstacleKind::Notch: return "notch";
    case ObstacleKind::BoxFloor: return "box_floor";
    case ObstacleKind::BoxWall: return "box_wall";
    case ObstacleKind::PlacedStacks: return "placed_stacks";
    case ObstacleKind::Camera: return "camera";
    case ObstacleKind::Other: return "other";
  }
  return "unknown";
}

/// @brief One cell object: a box or a capsule at t = 0 moving at a constant velocity.
struct Obstacle {
  std::string name;                                    ///< for reports ("notch_1", "box_wall_low", ...)
  ObstacleKind kind = ObstacleKind::Other;             ///< what it is
  bool is_capsule = false;                             ///< capsule (true) or box (false)
  Obbd box;                                            ///< the box at t = 0 (when !is_capsule)
  Capsuled capsule;                                    ///< the capsule at t = 0 (when is_capsule)
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  ///< m/s, W (belt velocity for objects on the belt)
};

/**
 * @brief Where the cell's objects are. Defaults: docs/cell-model.md and sim/scene.hpp
 * (belt centre line x = 0.80, rails 0.03 m high, 0.025 / 0.005 m from the line), the
 * packing box of packing/inclined_box.hpp; sizes marked "ours" are not in the thesis.
 */
struct CellLayout {
  double belt_speed = 0.019;     ///< m/s along +y_W (thesis tested 0.014–0.024, chapter 6)
  double belt_center_x = 0.80;   ///< m, belt and line centre line (cell model)
  double belt_width = 0.50;      ///< m across the belt (ours)
  double belt_y_min = -1.5;      ///< m, belt extent along y_W (ours)
  double belt_y_max = 1.5;       ///< m
  double belt_thickness = 0.05;  ///< m, the belt's slab below z = 0 (ours)
  bool rails = true;             ///< holder rails along both sides of the line
  double rail_height = 0.03;     ///< m (cell model)
  double rail_width = 0.02;      ///< m (sim/scene.hpp)
  double rail_near_gap = 0.025;  ///< m, line's near face to the near rail (sim/scene.hpp; > l_notch)
  double rail_far_gap = 0.005;   ///< m, line's far face to the far rail (sim/scene.hpp)
  /// m, y_W of the line's leading (downstream) face at t = 0.
  double line_leading_y = 0.62;
  /// m, thickness of each stack along the belt, most downstream first; each ends in a notch.
  std::vector<double> stack_thicknesses{0.155, 0.155, 0.155};
  double trailing_length = 0.0775;  ///< m of envelopes upstream of the last notch (an unfinished stack)
  EnvelopeGeometryd envelope{};     ///< envelope and notch sizes
  InclinedBoxd box{};               ///< the packing box (thesis 6.1)
  double wall_thickness = 0.005;    ///< m, cardboard walls and floor (ours)
  double placed_length = 0.0;       ///< m, packed length of the stacks already in the box (from the low wall)
  bool camera = true;               ///< the ceiling camera and its mount
  Eigen::Vector3d camera_center{0.80, 0.0, 1.0};  ///< m, W (cell model: 1.0 m above the belt centre line)
  Eigen::Vector3d camera_size{0.029, 0.124,
                              0.026};  ///< m: a D455 body, 124 × 26 × 29 mm, long side along y_W (camera x)
  double mount_radius = 0.02;          ///< m, the mount's post (ours)
  double mount_top_z = 1.6;  ///< m, the post runs from the camera up to here (ours: the ceiling frame)
};

/**
 * @brief Checks the layout.
 * @throws InvalidArgument naming the field ("layout.belt_width", ...).
 */
inline void validate(const CellLayout& c) {
  auto pos = [](double x) { return std::isfinite(x) && x > 0.0; };
  STACKPICK_CHECK(std::isfinite(c.belt_speed), "layout.belt_speed", "must be finite");
  STACKPICK_CHECK(pos(c.belt_width), "layout.belt_width", "must be finite and > 0");
  STACKPICK_CHECK(c.belt_y_max > c.belt_y_min, "layout.belt_y_max", "must exceed belt_y_min");
  STACKPICK_CHECK(pos(c.belt_thickness), "layout.belt_thickness", "must be finite and > 0");
  STACKPICK_CHECK(pos(c.rail_height) && pos(c.rail_width), "layout.rail_height", "rail sizes must be > 0");
  STACKPICK_CHECK(std::isfinite(c.rail_near_gap) && c.rail_near_gap > c.envelope.notch_offset,
                  "layout.rail_near_gap", "must exceed the notch offset");
  STACKPICK_CHECK(std::isfinite(c.rail_far_gap) && c.rail_far_gap >= 0.0, "layout.rail_far_gap",
                  "must be >= 0");
  for (double t : c.stack_thicknesses) STACKPICK_CHECK(pos(t), "layout.stack_thicknesses", "must be > 0");
  STACKPICK_CHECK(std::isfinite(c.trailing_length) && c.trailing_length >= 0.0, "layout.trailing_length",
                  "must be >= 0");
  validate(c.envelope);
  validate(c.box);
  STACKPICK_CHECK(pos(c.wall_thickness), "layout.wall_thickness", "must be finite and > 0");
  STACKPICK_CHECK(std::isfinite(c.placed_length) && c.placed_length >= 0.0 && c.placed_length <= c.box.length,
                  "layout.placed_length", "must be in [0, box length]");
  STACKPICK_CHECK(detail::all_finite(c.camera_center) && detail::all_finite(c.camera_size) &&
                      c.camera_size.minCoeff() > 0.0,
                  "layout.camera_size", "must be finite and > 0");
  STACKPICK_CHECK(pos(c.mount_radius) && c.mount_top_z > c.camera_center.z(), "layout.mount_top_z",
                  "must be above the camera");
}

/**
 * @brief The y_W of each notch's mid-plane at t = 0 (most downstream first).
 * @param[in] c the layout
 */
inline std::vector<double> notch_positions_y(const CellLayout& c) {
  std::vector<double> y;
  double face = c.line_leading_y;
  for (double t : c.stack_thicknesses) {
    face -= t;  // upstream face of the stack = rear face of its notch
    y.push_back(face + c.envelope.thickness / 2.0);
  }
  return y;
}

/**
 * @brief The cell's obstacles at t = 0.
 * @param[in] c the layout
 * @throws InvalidArgument for an invalid layout.
 */
inline std::vector<Obstacle> cell_obstacles(const CellLayout& c) {
  validate(c);
  std::vector<Obstacle> out;
  const Eigen::Vector3d v_belt(0.0, c.belt_speed, 0.0);
  auto add_box = [&out](std::string name, ObstacleKind kind, const Obbd& b, const Eigen::Vector3d& v) {
    Obstacle o;
    o.name = std::move(name);
    o.kind = kind;
    o.box = b;
    o.velocity = v;
    out.push_back(std::move(o));
  };
  const EnvelopeGeometryd& e = c.envelope;
  const double x_near = c.belt_center_x - e.width / 2.0, x_far = c.belt_center_x + e.width / 2.0;
  add_box("belt", ObstacleKind::Belt,
          aabb_box<double>({c.belt_center_x - c.belt_width / 2, c.belt_y_min, -c.belt_thickness},
                           {c.belt_center_x + c.belt_width / 2, c.belt_y_max, 0.0}),
          Eigen::Vector3d::Zero());
  if (c.rails) {
    add_box("rail_near", ObstacleKind::Rail,
            aabb_box<double>({x_near - c.rail_near_gap - c.rail_width, c.belt_y_min, 0.0},
                             {x_near - c.rail_near_gap, c.belt_y_max, c.rail_height}),
            Eigen::Vector3d::Zero());
    add_box("rail_far", ObstacleKind::Rail,
            aabb_box<double>({x_far + c.rail_far_gap, c.belt_y_min, 0.0},
                             {x_far + c.rail_far_gap + c.rail_width, c.belt_y_max, c.rail_height}),
            Eigen::Vector3d::Zero());
  }
  // The line: every stack without its notch, plus the trailing envelopes, as one slab per
  // stack (its envelopes are face to face); the notch plates apart, shifted toward −x.
  double face = c.line_leading_y;
  int i = 0;
  for (double t : c.stack_thicknesses) {
    const double rear = face - t;
    add_box("stack_" + std::to_string(i), ObstacleKind::Line,
            aabb_box<double>({x_near, rear + e.thickness, 0.0}, {x_far, face, e.height}), v_belt);
    add_box("notch_" + std::to_string(i), ObstacleKind::Notch,
            aabb_box<double>({x_near - e.notch_offset, rear, 0.0},
                             {x_far - e.notch_offset, rear + e.thickness, e.height}),
            v_belt);
    face = rear;
    ++i;
  }
  if (c.trailing_length > 0.0)
    add_box("trailing", ObstacleKind::Line,
            aabb_box<double>({x_near, face - c.trailing_length, 0.0}, {x_far, face, e.height}), v_belt);
  // The box, in its frame B (origin: centre of the inner floor; B_x toward the low wall).
  const Posed wTb = world_T_box(c.box);
  const double L1 = c.box.length, L2 = c.box.breadth, L3 = c.box.height, w = c.wall_thickness;
  auto add_box_part = [&](std::string name, ObstacleKind kind, const Eigen::Vector3d& lo,
                          const Eigen::Vector3d& hi) {
    add_box(std::move(name), kind, aabb_box<double>(lo, hi).transformed(wTb), Eigen::Vector3d::Zero());
  };
  add_box_part("box_floor", ObstacleKind::BoxFloor, {-L1 / 2 - w, -L2 / 2 - w, -w},
               {L1 / 2 + w, L2 / 2 + w, 0.0});
  add_box_part("box_wall_low", ObstacleKind::BoxWall, {L1 / 2, -L2 / 2 - w, 0.0},
               {L1 / 2 + w, L2 / 2 + w, L3});
  add_box_part("box_wall_high", ObstacleKind::BoxWall, {-L1 / 2 - w, -L2 / 2 - w, 0.0},
               {-L1 / 2, L2 / 2 + w, L3});
  add_box_part("box_wall_left", ObstacleKind::BoxWall, {-L1 / 2, -L2 / 2 - w, 0.0}, {L1 / 2, -L2 / 2, L3});
  add_box_part("box_wall_right", ObstacleKind::BoxWall, {-L1 / 2, L2 / 2, 0.0}, {L1 / 2, L2 / 2 + w, L3});
  if (c.placed_length > 0.0)
    add_box_part("placed_stacks", ObstacleKind::PlacedStacks, {L1 / 2 - c.placed_length, -e.width / 2, 0.0},
                 {L1 / 2, e.width / 2, e.height});
  if (c.camera) {
    add_box("camera", ObstacleKind::Camera,
            aabb_box<double>(c.camera_center - c.camera_size / 2, c.camera_center + c.camera_size / 2),
            Eigen::Vector3d::Zero());
    Obstacle m;
    m.name = "camera_mount";
    m.kind = ObstacleKind::Camera;
    m.is_capsule = true;
    m.capsule.p0 = c.camera_center + Eigen::Vector3d(0, 0, c.camera_size.z() / 2 + c.mount_radius);
    m.capsule.p1 = Eigen::Vector3d(c.camera_center.x(), c.camera_center.y(), c.mount_top_z);
    m.capsule.radius = c.mount_radius;
    out.push_back(std::move(m));
  }
  return out;
}

}  // namespace stackpick
