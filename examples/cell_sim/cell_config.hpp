// The configuration of stackpick-cell-sim: every number the simulated cell uses that is
// not a library default, with the embedded defaults and the YAML/JSON override
// (stackpick::io, flat keys, every key with a type, a range and a unit).
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <stackpick/core/check.hpp>
#include <stackpick/core/error.hpp>
#include <stackpick/io/config_reader.hpp>
#include <stackpick/io/document.hpp>
#include <stackpick/pick/synchronised_approach.hpp>

namespace cellsim {

/// What the simulated cell is and how each pick is judged (docs/cell-sim.md).
struct Config {
  // --- world -------------------------------------------------------------------
  /// m/s, the belt speeds of thesis Table 6.2.
  std::vector<double> speeds{0.014, 0.017, 0.019, 0.022, 0.024};
  std::uint64_t seed = 1;          ///< master seed; each run derives its own from it
  int stacks_per_box = 5;          ///< stop when this many stacks are in the box (5 × 200 = full box)
  int max_attempts = 15;           ///< give up a run after this many pick attempts
  double fps = 30.0;               ///< camera frame rate (D455 colour at 1280×720)
  double perception_window = 1.0;  ///< s of frames rendered and processed before each pick
  /// m, y_W of the line's leading face at the end of the perception window (seeded ± jitter).
  double spawn_y = -0.25;
  double spawn_jitter = 0.03;  ///< m
  int line_stacks = 3;         ///< complete stacks put on the belt per attempt (the thesis's runs)
  // --- robot -------------------------------------------------------------------
  double servo_rate = 500.0;  ///< Hz, servo loop and trajectory sampling (UR10 controller rate class)
  /// m, flange to the fixed jaw's tip along flange z (collision/ur_model.hpp
  /// thesis_gripper(): the jaws, then the extrusion frame with the cylinder and the flange)
  double tool_length = 0.40;
  /// m, the jaws below the gripper body (thesis_gripper(): ≥ 0.31 m keeps the body and the
  /// wrist above the box rim while the TCP is at the placing depth)
  double jaw_length = 0.32;
  /// m, [x, y] of the flange axis in the tool frame (tool y toward the moving jaw): the
  /// flange centred on the gripper's frame, thesis Figure 3.2 (thesis_gripper():
  /// [0.035, 0.10]); [0, 0] puts it over the TCP
  std::vector<double> flange_offset{0.035, 0.10};
  /// rad, [lower, upper] of the base joint (UR's safety configuration restricts joint
  /// positions; UR10 default ±2π). Ours: [−2π, π/2]: the joint-space moves to the nearest
  /// IK solution cannot wind the base up to +2π over the cycles (unrestricted, the fifth
  /// pick at 0.024 m/s began with the base at 6.18 rad and the servo halted at the limit);
  /// [−3π/2, π/2] would cut off the thesis timing's way into the box.
  std::vector<double> base_joint_range{-6.283185, 1.570796};
  double gripper_close_min = 1.0;  ///< s, pneumatic closing to full force, drawn per pick in [min, max]
  double gripper_close_max = 2.0;  ///< s (chapter 5 intro: "1-2 seconds")
  double gripper_open_time = 0.5;  ///< s, release
  /// rad/s², joint acceleration limit of the thesis-timed moves (ours: UR's movej default
  /// is 1.4; the UR10 tolerates far more, we use a moderate 3).
  double joint_acceleration = 3.0;
  double via_radius = 0.35;  ///< m, transfer lines closer than this to the base axis go through a via point
  /// m, a stack may exceed the room left in the box by this much (InclinedBox::fit_tolerance,
  /// library default 1 mm). Ours: 4 mm, the accumulated perception error of five measured
  /// stack lengths (≈ 0.8 mm each); with 1 mm an unbiased-but-noisy measurement refuses the
  /// fifth stack of an exactly full box half of the time.
  double box_fit_tolerance = 0.004;
  /// m, W: the centre of the box's inner floor (InclinedBox::origin). The thesis puts the
  /// box behind the robot on the same table (section 6.1) without coordinates; the low
  /// wall faces the robot (Figure 5.3's equations). Ours: 0.75 m behind the base axis,
  /// standing on the base's table (the low wall's bottom corner at z = 0.004 m), so the
  /// far end's pre-place pose stays in reach with the 0.40 m tool (docs/cell-sim.md
  /// "The box and the gripper").
  std::vector<double> box_origin{-0.75, 0.0, 0.115};
  // --- judging (docs/cell-sim.md "Judging a pick") ---------------------------------
  double min_deformation = 0.004;    ///< m, gap the probe must open for the slice (jaw 2 mm + 2 mm margin)
  double max_deformation = 0.020;    ///< m, beyond this the notch envelope creases (2·d_def)
  double max_drift = 0.003;          ///< m, relative jaw–belt along-belt drift allowed while in the gap
  double min_notch_overlap = 0.005;  ///< m, the jaw's leading edge at least this far into the protrusion
  double max_into_line = 0.002;      ///< m, the jaw's leading edge at most this far over the line's near face
  /// How the final descent behind the notch is flown (pick/synchronised_approach.hpp):
  /// belt_synchronised (default: the hover point v·t_down upstream, the line to the
  /// touchdown travels with the belt) or fixed_point (the thesis's step 7: a vertical line
  /// to a fixed point of W, through which the notch plate moves).
  stackpick::DescentMode descent = stackpick::DescentMode::BeltSynchronised;
  /// The physics judge's findings (a collision, a slip: physics_judge.hpp) fail the pick.
  /// false: they are counted and listed in the report but the geometric judge alone
  /// decides each pick (to see what a cell would do without them, e.g. the fixed-point
  /// descent's notch contacts over a whole run).
  bool physics_verdict = true;
  /// The motion planner checks every planned move against the cell (the judge's model and
  /// allowed contacts, physics_judge.hpp) and repairs a colliding one (joint space, a
  /// higher lift, the other IK branch: planning/transfer.hpp) or refuses it
  /// (ExecutionFailure::Collision). false: moves are planned blind and only judged.
  bool collision_aware = true;
  // --- fast table (free-space moves at the joint limits) --------------------------
  bool fast_table = true;
  /// s, t_d when moves are fast: the blended hover movej + descent from
  /// fast_start_position at fast_joint_acceleration (0.90 s at 5 rad/s² is too short at 4) + margin (a sequence that cannot
  /// end by t1 is executed unblended, arrives late and is re-planned, CycleEvent::Late)
  double fast_lead_time = 1.0;
  /// m/s, the planner's estimate of the hover move (intercept.hover_speed: it only has to
  /// keep the estimate under t_d − t_down; the real move is the movej at the limits)
  double fast_hover_speed = 2.0;
  /// s, the planner's shortest hover move (intercept.min_move_time, thesis-timed 0.5 s):
  /// with the hover blend the cell plans the real sequence and checks it ends by t1
  double fast_hover_min_time = 0.2;
  /// s, t_down: the 0.10 m descent must still arrive at t1 exactly; 0.4 s is the shortest
  /// trapezoid at fast_linear_acceleration (2·sqrt(0.10 / 2.5))
  double fast_down_time = 0.4;
  /// m/s², Cartesian acceleration allowed to the time-critical moves (descent, into the
  /// box) in the fast table (thesis-timed moves: 0.5)
  double fast_linear_acceleration = 2.5;
  double fast_place_speed = 0.15;  ///< m/s, the planner's nominal speed into the box
  /// the move into the box (a line along −B_z) timed at the joint limits, not at fast_place_speed
  bool fast_place_at_limits = true;
  /// the transfers to P_start, to the hover pose and to the pre-place pose as joint-space
  /// moves (UR movej) at the joint limits instead of Cartesian lines
  bool fast_joint_space = true;
  /// m, zig-zag travel beyond the jaw's 0.07 m overlap with the placed stack (Table 6.3's
  /// 3 mm drag + 2 mm); the rest of the way out is a free-space move
  double fast_zigzag_margin = 0.005;
  /// rad/s², joint acceleration limit of the fast table: UR's own MoveIt configuration
  /// (Universal_Robots_ROS2_Driver, ur_moveit_config/config/joint_limits.yaml:
  /// max_acceleration 5.0 for every joint, "chosen conservatively"; the robot itself
  /// limits torques, not accelerations), lowered to 4 for the held stack: on the 0.40 m
  /// tool the movej to the box at 5 rad/s² accelerates it at 9.8–10.4 m/s², beyond the
  /// thesis's 65.4 N friction grip (grip margin 0.98; docs/cell-sim.md)
  double fast_joint_acceleration = 4.0;
  /// blend consecutive free-space moves (lift → to the box → into it; out of the box →
  /// to P_start) instead of stopping at their waypoints (planning/blended_transfer.hpp,
  /// plan_blended_transfer)
  bool fast_blend = true;
  /// m, blend radius at the top of the lift: the held stack's bottom stays above the
  /// line's other stacks inside it (lift 0.20 m − envelope height 0.105 m = 0.095 m of
  /// clearance at the top, 0.025 m left)
  double fast_blend_lift_radius = 0.07;
  /// m, blend radius at the pre-place pose (into and out of the box): the stack's bottom
  /// is rim_clearance = 0.05 m above the rim there, 0.01 m left inside the sphere
  double fast_blend_box_radius = 0.04;
  /// m, P_start of the fast table (world, tool z down as the cycle's default P_start):
  /// on the joint-space way from the box to the belt, below the thesis-timing
  /// (0.45, 0, 0.5) m, so the box → P_start → hover moves do not reverse a joint.
  /// Outside the camera's view of the line (docs/cell-sim.md "Towards 20 s": the arm
  /// ≥ 84 mm clear of the rays to the line's top face, the tool point 34 mm outside the
  /// image). Empty: the cycle's default P_start.
  std::vector<double> fast_start_position{0.40, -0.40, 0.35};
  /// m, blend radius at the hover pose (the movej to the hover pose blended into the
  /// descent, its end timed to touch down at t1); 0: stop at the hover pose and wait
  double fast_blend_hover_radius = 0.04;
};

namespace detail {
[[noreturn]] inline void fail(const std::string& file, const std::string& key, const std::string& why) {
  throw stackpick::InvalidArgument(file + ": " + key, why);
}

using stackpick::io::Field;
using stackpick::io::Node;

/// Every key of the configuration file: member, range, unit (docs/cell-sim.md
/// "Configuration"). The ranges keep every run physical and bounded: at most 120 fps ×
/// 10 s of frames per pick, a 2 kHz servo, accelerations a UR10 can be asked for.
inline const Field<Config> kFields[] = {
    {"speeds",
     +[](const Node& n, Config& c, const std::string& file, const std::string& key) {
       c.speeds = stackpick::io::to_real_list(n, file, key, 1, 10, 0.003, 0.2, "m/s");
     }},
    {"seed", &Config::seed, 0, 4294967295.0, ""},
    {"stacks_per_box", &Config::stacks_per_box, 1, 5, "stacks (5 x 200 envelopes fill the box)"},
    {"max_attempts", &Config::max_attempts, 1, 100, ""},
    {"fps", &Config::fps, 5, 120, "Hz"},
    {"perception_window", &Config::perception_window, 0.1, 10, "s"},
    {"spawn_y", &Config::spawn_y, -1, 1, "m"},
    {"spawn_jitter", &Config::spawn_jitter, 0, 0.1, "m"},
    {"line_stacks", &Config::line_stacks, 1, 10, ""},
    {"servo_rate", &Config::servo_rate, 50, 2000, "Hz"},
    {"tool_length", &Config::tool_length, 0.05, 1, "m"},
    {"jaw_length", &Config::jaw_length, 0.02, 0.9, "m"},
    {"flange_offset",
     +[](const Node& n, Config& c, const std::string& file, const std::string& key) {
       c.flange_offset = stackpick::io::to_real_list(n, file, key, 2, 2, -0.3, 0.3, "m");
     }},
    {"base_joint_range",
     +[](const Node& n, Config& c, const std::string& file, const std::string& key) {
       c.base_joint_range = stackpick::io::to_real_list(n, file, key, 2, 2, -6.283185, 6.283185, "rad");
       if (!(c.base_joint_range[0] < c.base_joint_range[1]))
         stackpick::io::fail(file, key, &n, "must be [lower, upper] with lower < upper");
     }},
    {"box_origin",
     +[](const Node& n, Config& c, const std::string& file, const std::string& key) {
       c.box_origin = stackpick::io::to_real_list(n, file, key, 3, 3, -1.5, 1.5, "m");
     }},
    {"gripper_close_min", &Config::gripper_close_min, 0.05, 10, "s"},
    {"gripper_close_max", &Config::gripper_close_max, 0.05, 10, "s"},
    {"gripper_open_time", &Config::gripper_open_time, 0.05, 10, "s"},
    {"joint_acceleration", &Config::joint_acceleration, 0.1, 40, "rad/s^2"},
    {"via_radius", &Config::via_radius, 0.01, 1, "m"},
    {"box_fit_tolerance", &Config::box_fit_tolerance, 1e-4, 0.02, "m"},
    {"min_deformation", &Config::min_deformation, 5e-4, 0.05, "m"},
    {"max_deformation", &Config::max_deformation, 1e-3, 0.1, "m"},
    {"max_drift", &Config::max_drift, 1e-4, 0.05, "m"},
    {"min_notch_overlap", &Config::min_notch_overlap, 5e-4, 0.05, "m"},
    {"max_into_line", &Config::max_into_line, 1e-4, 0.05, "m"},
    {"descent",
     +[](const Node& n, Config& c, const std::string& file, const std::string& key) {
       if (n.kind == Node::Kind::Scalar && n.text == "belt_synchronised")
         c.descent = stackpick::DescentMode::BeltSynchronised;
       else if (n.kind == Node::Kind::Scalar && n.text == "fixed_point")
         c.descent = stackpick::DescentMode::FixedPoint;
       else
         stackpick::io::fail(file, key, &n, "must be belt_synchronised or fixed_point");
     }},
    {"physics_verdict", &Config::physics_verdict},
    {"collision_aware", &Config::collision_aware},
    {"fast_table", &Config::fast_table},
    {"fast_lead_time", &Config::fast_lead_time, 0.1, 10, "s"},
    {"fast_hover_speed", &Config::fast_hover_speed, 0.05, 5, "m/s"},
    {"fast_hover_min_time", &Config::fast_hover_min_time, 0.01, 10, "s"},
    {"fast_down_time", &Config::fast_down_time, 0.05, 10, "s"},
    {"fast_linear_acceleration", &Config::fast_linear_acceleration, 0.05, 20, "m/s^2"},
    {"fast_place_speed", &Config::fast_place_speed, 0.01, 2, "m/s"},
    {"fast_place_at_limits", &Config::fast_place_at_limits},
    {"fast_joint_space", &Config::fast_joint_space},
    {"fast_zigzag_margin", &Config::fast_zigzag_margin, 0, 0.1, "m"},
    {"fast_joint_acceleration", &Config::fast_joint_acceleration, 0.1, 40, "rad/s^2"},
    {"fast_blend", &Config::fast_blend},
    {"fast_blend_lift_radius", &Config::fast_blend_lift_radius, 0, 0.2, "m"},
    {"fast_blend_box_radius", &Config::fast_blend_box_radius, 0, 0.2, "m"},
    {"fast_start_position",
     +[](const Node& n, Config& c, const std::string& file, const std::string& key) {
       c.fast_start_position = stackpick::io::to_real_list(n, file, key, 0, 3, -1.5, 1.5, "m");
       if (!c.fast_start_position.empty() && c.fast_start_position.size() != 3)
         stackpick::io::fail(file, key, &n, "must be [x, y, z] (m) or []");
     }},
    {"fast_blend_hover_radius", &Config::fast_blend_hover_radius, 0, 0.2, "m"},
};
}  // namespace detail

/// Checks the relations between keys, and the values the command line may override.
/// @throws stackpick::InvalidArgument naming the key.
inline void validate(const Config& c, const std::string& file = "config") {
  using detail::fail;
  if (c.speeds.empty()) fail(file, "speeds", "needs at least one speed");
  for (double v : c.speeds) stackpick::check_in_range(v, 0.003, 0.2, file + ": speeds");
  stackpick::check_in_range(c.stacks_per_box, 1, 5, file + ": stacks_per_box");
  if (c.gripper_close_min > c.gripper_close_max)
    fail(file, "gripper_close_min", "must be <= gripper_close_max");
  if (c.min_deformation >= c.max_deformation) fail(file, "min_deformation", "must be < max_deformation");
  if (c.jaw_length >= c.tool_length)
    fail(file, "jaw_length", "must be < tool_length (the body sits above the jaws)");
  if (c.flange_offset.size() != 2) fail(file, "flange_offset", "must be [x, y] (m)");
  if (c.box_origin.size() != 3) fail(file, "box_origin", "must be [x, y, z] (m)");
  if (c.base_joint_range.size() != 2) fail(file, "base_joint_range", "must be [lower, upper] (rad)");
  if (c.perception_window * c.fps < 5) fail(file, "perception_window", "needs at least 5 frames at fps");
  if (c.perception_window * c.fps > 1200)
    fail(file, "perception_window", "more than 1200 frames at fps per pick");
}

/// Overrides @p c with the keys of a YAML/JSON file (stackpick::io, at most 1 MiB).
/// @throws stackpick::InvalidArgument "<file>: <key>" for an unknown key or a bad value,
///         "<file>" for a file that cannot be read or parsed.
inline void load_config(const std::string& file, Config& c) {
  const stackpick::io::Node root = stackpick::io::read_document(file);
  if (root.kind != stackpick::io::Node::Kind::Null)
    stackpick::io::read_fields(root, c, detail::kFields, file);
  validate(c, file);
}

}  // namespace cellsim
