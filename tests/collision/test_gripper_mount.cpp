// The gripper's mount (collision/ur_model.hpp): thesis_gripper() puts the flange on the
// body's top face, centred over the frame, and flange_T_tool() is the transform that makes
// the model's tool boxes hang from that flange; the jaws reach the depth the box needs.
#include <stackpick/collision/ur_model.hpp>
#include <stackpick/kinematics/ur.hpp>

#include "catch.hpp"

using namespace stackpick;

TEST_CASE("thesis_gripper: the flange sits on the body's top face, centred over the frame", "[collision]") {
  const GripperGeometry g = thesis_gripper();
  const Posed T = flange_T_tool(g);
  // the flange origin in the tool frame
  const Eigen::Vector3d f = T.inverse().translation();
  const auto boxes = tool_boxes(g, g.stroke, 0.1);
  const Obbd& body = boxes[static_cast<std::size_t>(ToolPart::Body)];
  const Eigen::Vector3d lo = body.center - body.half_extents, hi = body.center + body.half_extents;
  CHECK(f.z() == Approx(lo.z()).margin(1e-12));  // on the top face (tool z points down the jaws)
  CHECK(f.x() == Approx(body.center.x()).margin(1e-12));
  CHECK(f.y() == Approx(body.center.y()).margin(1e-12));
  CHECK(f.y() > lo.y());
  CHECK(f.y() < hi.y());
  // the body starts 0.31 m above the TCP or higher: clear of a 0.35 m rim at 0.04 m above the floor
  CHECK(g.jaw_length >= 0.35 - 0.04);
  // a chain with that tool puts the flange where the model's body is
  SerialChain<6, double> ur = ur10();
  ur.set_tool(T);
  const UrCollisionModel model(ur, g);
  Eigen::Matrix<double, 6, 1> q;
  q << 0.3, -1.2, 1.6, -1.97, -1.5708, 0.0;
  UrBodies b;
  model.pose(q, b);
  std::array<Posed, 7> F;
  model.dh_frames(q, F);
  const Eigen::Vector3d flange_in_tool = b.world_T_tool.inverse() * F[6].translation();
  CHECK((flange_in_tool - f).norm() < 1e-9);
}

TEST_CASE("validate(GripperGeometry): a flange off the body is refused by name", "[collision]") {
  GripperGeometry g = thesis_gripper();
  g.flange_y = g.stroke + 0.1;
  CHECK_THROWS_WITH(validate(g), Catch::Matchers::StartsWith("gripper.flange_y:"));
  g = thesis_gripper();
  g.flange_x = 1.0;
  CHECK_THROWS_WITH(flange_T_tool(g), Catch::Matchers::StartsWith("gripper.flange_x:"));
  CHECK_NOTHROW(validate(GripperGeometry{}));  // the compact default: flange over the TCP
}
