/**
 * @file
 * @brief The inclined packing box of thesis chapter 5 (Figure 5.3): box frame, the
 * thesis's placing equations, pre-place and place poses, and filled-length bookkeeping.
 *
 * Box frame B: origin cb at the centre of the box's inner floor; B_x along the length
 * L1 (the stacking direction), B_y along the breadth L2 (the envelopes' width), B_z
 * along the height L3, out of the opening. The box is inclined about +y_W by θ:
 * world_R_B = R_y(θ), so B_x = (cos θ, 0, −sin θ): for θ > 0 the +B_x end wall is the
 * low one, and the stacks lean on it. The thesis's equations
 *
 *   x_world = cb_x + (L1/2 − a)·cos|θ| + (L3 − b)·sin|θ|
 *   y_world = cb_y
 *   z_world = cb_z + (L3 − b)·cos|θ| − (L1/2 − a)·sin θ
 *
 * are exactly cb + R_y(θ)·(L1/2 − a, 0, L3 − b) for θ ≥ 0 (the thesis's θ = 0.3785):
 * a is measured from the low (+B_x) end wall, b below the rim. For θ < 0 the mixed
 * |θ| / θ is not a rotation (it changes distances, see tests/packing), so box_point()
 * uses R_y(θ) throughout and thesis_box_point() keeps the literal formula for comparison.
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <string>

#include "stackpick/core/check.hpp"
#include "stackpick/core/error.hpp"
#include "stackpick/core/scalar.hpp"
#include "stackpick/geometry/types.hpp"
#include "stackpick/packing/envelope.hpp"

namespace stackpick {

/**
 * @brief The packing box: where it is, its inner size, its inclination and how tightly
 * envelopes pack in it. Defaults: thesis section 6.1.
 */
template <typename Scalar_>
struct InclinedBox {
  using Scalar = Scalar_;
  /// cb (m, W): centre of the inner floor. The thesis puts the box "behind the robot"
  /// on the same table (section 6.1, Figure 6.1) without coordinates; this default is
  /// ours, chosen so every place pose is well inside the UR10's 1.3 m reach.
  Vector3<Scalar> origin = Vector3<Scalar>(Scalar(-0.75), Scalar(0), Scalar(0.15));
  Scalar length = Scalar(0.568);        ///< m, L1, stacking direction (section 6.1)
  Scalar breadth = Scalar(0.254);       ///< m, L2, across the envelopes' width (section 6.1)
  Scalar height = Scalar(0.35);         ///< m, L3, floor to rim (section 6.1)
  Scalar inclination = Scalar(0.3785);  ///< rad, θ about +y_W (section 6.1)
  /// Packed thickness / thickness on the belt. The thesis's box holds 1000 envelopes
  /// (5 stacks of 200, section 6.3.1) in L1 = 0.568 m, i.e. 0.568 mm per envelope,
  /// while they stand 0.775 mm apart on the belt: leaning on the incline presses them
  /// 27 % tighter. Default 0.568 / 0.775 (ours, derived from the thesis's numbers).
  Scalar packing_ratio = Scalar(0.568) / Scalar(0.775);
  /// m: a stack may exceed the room left by this much (envelopes give a little). Ours.
  Scalar fit_tolerance = Scalar(0.001);
};

STACKPICK_DOUBLE_ALIAS(InclinedBox);

/**
 * @brief Checks the box: finite origin, positive sizes, |θ| < π/2, packing ratio in (0, 1].
 * @throws InvalidArgument naming the field ("box.length", "box.inclination", ...).
 */
template <typename Scalar>
void validate(const InclinedBox<Scalar>& b) {
  STACKPICK_CHECK(detail::all_finite(b.origin), "box.origin", "must be finite");
  stackpick::check_positive(b.length, "box.length");
  stackpick::check_positive(b.breadth, "box.breadth");
  stackpick::check_positive(b.height, "box.height");
  STACKPICK_CHECK(std::isfinite(b.inclination) && std::abs(b.inclination) < pi<Scalar> / Scalar(2),
                  "box.inclination", "must be finite with |theta| < pi/2");
  STACKPICK_CHECK(
      std::isfinite(b.packing_ratio) && b.packing_ratio > Scalar(0) && b.packing_ratio <= Scalar(1),
      "box.packing_ratio", "must be in (0, 1]");
  STACKPICK_CHECK(std::isfinite(b.fit_tolerance) && b.fit_tolerance >= Scalar(0), "box.fit_tolerance",
                  "must be finite and >= 0");
}

/// world_R_B = R_y(θ): the box's axes in W (columns B_x, B_y, B_z).
template <typename Scalar>
Matrix3<Scalar> box_rotation(const InclinedBox<Scalar>& b) {
  const Scalar c = std::cos(b.inclination), s = std::sin(b.inclination);
  Matrix3<Scalar> R;
  R << c, Scalar(0), s, Scalar(0), Scalar(1), Scalar(0), -s, Scalar(0), c;
  return R;
}

/// world_T_box: the box frame B in W (origin cb, rotation R_y(θ)).
template <typename Scalar>
Pose<Scalar> world_T_box(const InclinedBox<Scalar>& b) {
  Pose<Scalar> T = Pose<Scalar>::Identity();
  T.linear() = box_rotation(b);
  T.translation() = b.origin;
  return T;
}

/**
 * @brief The thesis's Figure 5.3 equations, literally (|θ| in x, θ in z).
 * @param[in] b the box
 * @param[in] a distance along the length from the low end wall, m (the filled length)
 * @param[in] d depth below the rim, m (the thesis's b; it uses the envelope height)
 * @return the point in W. Equals box_point() for θ ≥ 0 only.
 */
template <typename Scalar>
Vector3<Scalar> thesis_box_point(const InclinedBox<Scalar>& b, Scalar a, Scalar d) {
  const Scalar u = b.length / Scalar(2) - a, w = b.height - d;
  const Scalar t = std::abs(b.inclination);
  return Vector3<Scalar>(b.origin.x() + u * std::cos(t) + w * std::sin(t), b.origin.y(),
                         b.origin.z() + w * std::cos(t) - u * std::sin(b.inclination));
}

/**
 * @brief A point inside the box, rigidly: cb + R_y(θ)·(L1/2 − a, 0, L3 − d).
 * @param[in] b the box
 * @param[in] a distance from the low end wall along B_x, m
 * @param[in] d depth below the rim along −B_z, m
 */
template <typename Scalar>
Vector3<Scalar> box_point(const InclinedBox<Scalar>& b, Scalar a, Scalar d) {
  return b.origin + box_rotation(b) * Vector3<Scalar>(b.length / Scalar(2) - a, Scalar(0), b.height - d);
}

/**
 * @brief Tool orientation for placing: the tool frame used at the pick (frame A: x =
 * y × z, y from the fixed jaw toward the moving jaw, z along the jaw, down) turned so
 * that the jaws point into the box (tool z = −B_z), the fixed jaw is on the low-wall
 * side (tool y = −B_x: the stack extends from it toward the open end) and tool x = −B_y.
 */
template <typename Scalar>
Matrix3<Scalar> place_rotation(const InclinedBox<Scalar>& b) {
  Matrix3<Scalar> B_R_tool;
  B_R_tool << Scalar(0), Scalar(-1), Scalar(0), Scalar(-1), Scalar(0), Scalar(0), Scalar(0), Scalar(0),
      Scalar(-1);
  return box_rotation(b) * B_R_tool;
}

/// How the gripper enters the box. Thesis chapter 5, steps 14–15; numbers are ours.
template <typename Scalar_>
struct PlaceParams {
  using Scalar = Scalar_;
  /// m, the tool point (fixed-jaw tip) below the top of the held stack. Must match the
  /// pick: 0.02 touchdown + d_z1 0.005 + d_z2 0.045 = 0.07 m, the 7 cm jaw contact
  /// square of section 3.3.
  Scalar grasp_depth = Scalar(0.07);
  /// m, the stack is released this far above the floor (ours: the thesis gives none).
  Scalar floor_clearance = Scalar(0.005);
  /// m, at the pre-place pose the bottom of the held stack is this far above the rim
  /// along B_z (ours).
  Scalar rim_clearance = Scalar(0.05);
};

STACKPICK_DOUBLE_ALIAS(PlaceParams);

/// The two poses of steps 14–15 (tool point in W) and the Figure 5.3 arguments used.
template <typename Scalar_>
struct PlacePoses {
  using Scalar = Scalar_;
  Pose<Scalar> pre_place = Pose<Scalar>::Identity();  ///< above the box, inclined like it
  Pose<Scalar> place = Pose<Scalar>::Identity();      ///< stack standing on the floor, fixed jaw at a
  Scalar a = Scalar(0);                               ///< m, Figure 5.3's a (the filled length)
  Scalar depth_place = Scalar(0);                     ///< m, Figure 5.3's b for the place pose
  Scalar depth_pre_place = Scalar(0);  ///< m, Figure 5.3's b for the pre-place pose (negative: above the rim)
};

STACKPICK_DOUBLE_ALIAS(PlacePoses);

/**
 * @brief Pre-place and place poses of the tool point for a given filled length.
 *
 * The fixed jaw's gripping face goes at a = @p filled_length from the low wall (the
 * thesis: "a = filled length"); the tool point sits floor_clearance + height −
 * grasp_depth above the floor, i.e. at Figure 5.3's b = L3 − that. The pre-place pose
 * is straight above it along B_z so that the move into the box is a line along −B_z.
 * @throws InvalidArgument naming "filled_length" outside [0, L1], or the PlaceParams /
 * box / envelope field that is invalid (grasp_depth must be in (0, envelope height)).
 */
template <typename Scalar>
PlacePoses<Scalar> place_poses(const InclinedBox<Scalar>& box, Scalar filled_length,
                               const EnvelopeGeometry<Scalar>& env = {}, const PlaceParams<Scalar>& p = {}) {
  validate(box);
  validate(env);
  STACKPICK_CHECK(std::isfinite(filled_length) && filled_length >= Scalar(0) &&
                      filled_length <= box.length + box.fit_tolerance,
                  "filled_length", "must be in [0, box length]");
  STACKPICK_CHECK(std::isfinite(p.grasp_depth) && p.grasp_depth > Scalar(0) && p.grasp_depth < env.height,
                  "place.grasp_depth", "must be in (0, envelope height)");
  STACKPICK_CHECK(std::isfinite(p.floor_clearance) && p.floor_clearance >= Scalar(0), "place.floor_clearance",
                  "must be finite and >= 0");
  STACKPICK_CHECK(std::isfinite(p.rim_clearance) && p.rim_clearance >= Scalar(0), "place.rim_clearance",
                  "must be finite and >= 0");
  const Scalar below_tool = env.height - p.grasp_depth;  // held stack below the tool point
  PlacePoses<Scalar> r;
  r.a = filled_length;
  r.depth_place = box.height - (p.floor_clearance + below_tool);
  r.depth_pre_place = -(p.rim_clearance + below_tool);
  const Matrix3<Scalar> R = place_rotation(box);
  r.place.linear() = R;
  r.place.translation() = box_point(box, r.a, r.depth_place);
  r.pre_place.linear() = R;
  r.pre_place.translation() = box_point(box, r.a, r.depth_pre_place);
  return r;
}

/**
 * @brief Filled-length bookkeeping of Algorithm 1 ("Filled length inside box = 0",
 * "Add stack length to filled length", "while not completely filled").
 *
 * Lengths are packed lengths along B_x: a stack measured @c t thick on the belt takes
 * t · packing_ratio in the box.
 */
template <typename Scalar_>
class BoxFill {
 public:
  using Scalar = Scalar_;

  /// @throws InvalidArgument naming the invalid box field.
  explicit BoxFill(const InclinedBox<Scalar>& box = {}) : box_(box) { validate(box_); }

  const InclinedBox<Scalar>& box() const noexcept { return box_; }
  /// m, packed length already used, from the low wall (Figure 5.3's a for the next stack).
  Scalar filled_length() const noexcept { return filled_; }
  /// Number of stacks placed since construction or reset().
  int stacks() const noexcept { return stacks_; }
  /// m, packed length still free.
  Scalar room_left() const noexcept { return box_.length - filled_; }
  /// m, the length a stack @p stack_thickness thick on the belt takes in the box.
  Scalar packed_length(Scalar stack_thickness) const noexcept { return stack_thickness * box_.packing_ratio; }

  /// "Stack thin enough to be placed in the box" (Algorithm 1): its packed length is at
  /// most the room left plus fit_tolerance, and the box is not full(). False for a
  /// non-finite or non-positive thickness. Never throws.
  bool fits(Scalar stack_thickness) const noexcept {
    return std::isfinite(stack_thickness) && stack_thickness > Scalar(0) && !full() &&
           packed_length(stack_thickness) <= room_left() + box_.fit_tolerance;
  }
  /// "Completely filled": less than fit_tolerance of room is left.
  bool full() const noexcept { return room_left() <= box_.fit_tolerance; }

  /**
   * @brief Books a placed stack: filled length += its packed length.
   * @throws InvalidArgument naming "stack_thickness" when it is not positive and
   * finite, or longer than the room left in the box.
   */
  void add(Scalar stack_thickness) {
    stackpick::check_positive(stack_thickness, "stack_thickness");
    STACKPICK_CHECK(
        fits(stack_thickness), "stack_thickness",
        "the stack is longer than the room left in the box (" + std::to_string(room_left()) + " m)");
    filled_ = std::min(box_.length, filled_ + packed_length(stack_thickness));
    ++stacks_;
  }

  /// Place poses for the next stack (at a = filled_length()). @throws as place_poses().
  PlacePoses<Scalar> next_place(const EnvelopeGeometry<Scalar>& env = {},
                                const PlaceParams<Scalar>& p = {}) const {
    return place_poses(box_, filled_, env, p);
  }

  /// An empty box (a new box was put in place).
  void reset() noexcept {
    filled_ = Scalar(0);
    stacks_ = 0;
  }

 private:
  InclinedBox<Scalar> box_;
  Scalar filled_ = Scalar(0);
  int stacks_ = 0;
};

STACKPICK_DOUBLE_ALIAS(BoxFill);

}  // namespace stackpick
