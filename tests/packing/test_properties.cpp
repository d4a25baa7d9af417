// Property tests of the packing module on seeded random boxes and fills:
// every place pose puts the held stack inside the box (between the end walls, on the
// centre line, from floor_clearance above the floor up), the pre-place pose straight
// above it out of the opening, the jaws along -B_z; BoxFill never books past the far
// wall; box_point() is the thesis's Figure 5.3 formula for theta >= 0.
#include <cmath>

#include <stackpick/packing/inclined_box.hpp>

#include "catch.hpp"
#include "random.hpp"
#include "sanitized.hpp"

using namespace stackpick;

namespace {

constexpr int kScale = test::kSanitizedScale;

InclinedBoxd random_box(test::Random& rng) {
  InclinedBoxd b;
  b.origin = rng.vector(1.0);
  b.length = rng.uniform(0.05, 1.0);
  b.breadth = rng.uniform(0.05, 0.5);
  b.height = rng.uniform(0.05, 0.6);
  b.inclination = rng.uniform(-1.5, 1.5);
  b.packing_ratio = rng.uniform(0.3, 1.0);
  b.fit_tolerance = rng.uniform(0.0, 0.002);
  return b;
}

}  // namespace

TEST_CASE("place poses put the held stack inside random boxes", "[packing][property]") {
  test::Random rng(1201);
  const int n = 200000 / kScale;
  double worst = 0;
  for (int i = 0; i < n; ++i) {
    const InclinedBoxd box = random_box(rng);
    EnvelopeGeometryd env;
    env.height = rng.uniform(0.02, box.height);  // a stack that fits under the rim
    PlaceParamsd p;
    p.grasp_depth = rng.uniform(1e-3, 0.999) * env.height;
    p.floor_clearance = rng.uniform(0.0, box.height - env.height);
    p.rim_clearance = rng.uniform(0.0, 0.1);
    const double a = rng.uniform(0.0, box.length);
    const PlacePosesd pp = place_poses(box, a, env, p);
    REQUIRE(pp.place.matrix().allFinite());
    REQUIRE(pp.pre_place.matrix().allFinite());
    const Posed B_T_W = world_T_box(box).inverse();
    const Eigen::Vector3d tool = B_T_W * pp.place.translation();
    const Eigen::Vector3d pre = B_T_W * pp.pre_place.translation();
    const double below_tool = env.height - p.grasp_depth;
    // The fixed jaw at a from the low (+B_x) wall, on the centre line.
    worst = std::max(worst, std::abs(tool.x() - (box.length / 2 - a)));
    worst = std::max(worst, std::abs(tool.y()));
    // The stack from its bottom (tool - below_tool) to its top (tool + grasp_depth) is
    // between the floor and the rim.
    const double bottom = tool.z() - below_tool, top = tool.z() + p.grasp_depth;
    CHECK(bottom >= p.floor_clearance - 1e-12);
    CHECK(top <= box.height + 1e-12);
    CHECK(tool.x() >= -box.length / 2 - 1e-12);
    CHECK(tool.x() <= box.length / 2 + 1e-12);
    // Pre-place: the same B_x, B_y; the stack's bottom rim_clearance above the rim.
    worst = std::max(worst, (pre.head<2>() - tool.head<2>()).norm());
    worst = std::max(worst, std::abs(pre.z() - below_tool - (box.height + p.rim_clearance)));
    // Jaws into the box: tool z = -B_z; rigid rotations.
    const Eigen::Matrix3d B_R_tool = box_rotation(box).transpose() * pp.place.linear();
    worst = std::max(worst, (B_R_tool.col(2) + Eigen::Vector3d::UnitZ()).norm());
    worst = std::max(worst, (B_R_tool.transpose() * B_R_tool - Eigen::Matrix3d::Identity()).norm());
    if (box.inclination >= 0)
      worst = std::max(worst, (thesis_box_point(box, a, pp.depth_place) - pp.place.translation()).norm());
  }
  CHECK(worst < 1e-12);
}

TEST_CASE("BoxFill on random stack sequences never books past the far wall", "[packing][property]") {
  test::Random rng(1202);
  const int boxes = 20000 / kScale;
  for (int i = 0; i < boxes; ++i) {
    BoxFilld fill(random_box(rng));
    const double L = fill.box().length;
    int guard = 0;
    while (!fill.full() && ++guard < 200) {
      const double t = rng.uniform(1e-3, 0.6 * L);
      const double before = fill.filled_length();
      if (!fill.fits(t)) {
        CHECK_THROWS_AS(fill.add(t), InvalidArgument);
        CHECK(fill.filled_length() == before);
        if (rng.integer(0, 3) == 0) break;
        continue;
      }
      const PlacePosesd pp = fill.next_place();
      CHECK(pp.a == before);
      fill.add(t);
      CHECK(fill.filled_length() > before);
      CHECK(fill.filled_length() <= L);
      CHECK(before + fill.packed_length(t) <= L + fill.box().fit_tolerance + 1e-12);
    }
    CHECK(fill.room_left() >= 0.0);
  }
}
