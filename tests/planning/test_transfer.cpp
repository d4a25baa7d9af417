// Transfer moves (planning/transfer.hpp) on the UR10 of the reference cell against closed-form
// truth: points on the commanded line, the via point's geometry, the shoulder column
// where no IK exists (|p5_xy| < d4), the trapezoid's closed-form duration, and the joint
// limits checked independently on every sample.
#include <cmath>
#include <limits>

#include <stackpick/kinematics/ur.hpp>
#include <stackpick/planning/blended_transfer.hpp>
#include <stackpick/planning/transfer.hpp>

#include "catch.hpp"

using namespace stackpick;
using Catch::Matchers::StartsWith;
using Catch::Matchers::WithinAbs;

namespace {

template <typename S>
using J6 = Eigen::Matrix<S, 6, 1>;

/// The cell's arm: UR10 with the fixed jaw's tip 0.25 m along the flange z.
template <typename S>
UrInverseKinematics<S> cell_ik() {
  SerialChain<6, S> chain = ur10<S>();
  Pose<S> tool = Pose<S>::Identity();
  tool.translation() = Vector3<S>(S(0), S(0), S(0.25));
  chain.set_tool(tool);
  return UrInverseKinematics<S>(chain);
}

/// Jaws down, tool y along +y_W (frame A of the reference cell), at p.
template <typename S>
Pose<S> jaw_down(S x, S y, S z) {
  Pose<S> T = Pose<S>::Identity();
  T.linear() = Vector3<S>(S(-1), S(1), S(-1)).asDiagonal();
  T.translation() = Vector3<S>(x, y, z);
  return T;
}

template <typename S>
J6<S> joints_at(const UrInverseKinematics<S>& ik, const Pose<S>& T) {
  const J6<S> nominal = (J6<S>() << S(0), S(-1.9), S(1.9), S(-1.57), S(-1.57), S(0)).finished();
  const auto q = ik.nearest(T, nominal);
  REQUIRE(q.has_value());
  return *q;
}

/// Independent checks of any plan: times increase to the duration, every sample within
/// the position limits, every joint speed (finite differences) within its limit, the
/// goal solved exactly.
template <typename S>
void check_limits(const UrInverseKinematics<S>& ik, const J6<S>& q0, const TransferPlan<S>& plan,
                  const Pose<S>& goal, double tol) {
  REQUIRE(plan.ok());
  REQUIRE(plan.q.size() == plan.time.size());
  REQUIRE(!plan.q.empty());
  const auto& lim = ik.chain().limits();
  J6<S> prev = q0;
  S prev_t = S(0);
  double worst = 0;
  for (std::size_t k = 0; k < plan.q.size(); ++k) {
    REQUIRE(plan.time[k] > prev_t);
    REQUIRE(ik.chain().within_limits(plan.q[k]));
    const J6<S> v = (plan.q[k] - prev) / (plan.time[k] - prev_t);
    worst = std::max(worst, double((v.cwiseAbs().array() / lim.max_velocity.array()).maxCoeff()));
    prev = plan.q[k];
    prev_t = plan.time[k];
  }
  CHECK(worst <= 1.0 + (std::is_same<S, float>::value ? 1e-3 : 1e-6));
  CHECK_THAT(double(plan.time.back()), WithinAbs(double(plan.duration), 1e-12));
  const Pose<S> end = ik.chain().forward(plan.q.back());
  CHECK((end.translation() - goal.translation()).norm() <= tol);
  CHECK((end.linear() - goal.linear()).cwiseAbs().maxCoeff() <= tol);
}

/// Closed form of a synchronised rest-to-rest movej (one s(t) for all joints): in s,
/// v_s = min_i v_i/|dq_i| and a_s = min_i a/|dq_i| (3 rad/s²), T = 1/v_s + v_s/a_s, or
/// 2/sqrt(a_s) when the cruise speed is not reached (Biagiotti–Melchiorri §3.2.2).
template <typename S>
double movej_duration(const UrInverseKinematics<S>& ik, const J6<S>& dq) {
  const auto& vmax = ik.chain().limits().max_velocity;
  double vs = 1e300, as = 1e300;
  for (int i = 0; i < 6; ++i) {
    const double d = std::abs(double(dq(i)));
    if (d < 1e-12) continue;
    vs = std::min(vs, double(vmax(i)) / d);
    as = std::min(as, 3.0 / d);
  }
  return vs * vs < as ? 1 / vs + vs / as : 2 / std::sqrt(as);
}

}  // namespace

TEMPLATE_TEST_CASE("transfer: a line stays on the line, ends exactly at the goal, within the limits",
                   "[pick][transfer]", float, double) {
  using S = TestType;
  const double tol = std::is_same<S, float>::value ? 2e-4 : 1e-9;
  const auto ik = cell_ik<S>();
  const Pose<S> a = jaw_down<S>(S(0.65), S(0.2), S(0.40)), b = jaw_down<S>(S(0.70), S(-0.15), S(0.25));
  const J6<S> q0 = joints_at(ik, a);
  const Vector3<S> pa = ik.chain().forward(q0).translation(), d = (b.translation() - pa).normalized();
  for (TransferTiming timing : {TransferTiming::Duration, TransferTiming::JointLimits}) {
    const TransferPlan<S> plan = plan_transfer(ik, q0, b, S(2), timing);
    CHECK(plan.kind == TransferKind::Line);
    CHECK(plan.reason == TransferReason::None);
    CHECK(plan.legs == 1);
    check_limits(ik, q0, plan, b, tol);
    // every sample's tool point is on the segment, the orientation unchanged (both ends equal)
    double off_line = 0, off_rot = 0;
    for (const auto& q : plan.q) {
      const Pose<S> T = ik.chain().forward(q);
      const Vector3<S> r = T.translation() - pa;
      off_line = std::max(off_line, double((r - r.dot(d) * d).norm()));
      off_rot = std::max(off_rot, double((T.linear() - b.linear()).cwiseAbs().maxCoeff()));
    }
    CHECK(off_line <= tol);
    CHECK(off_rot <= tol);
    if (timing == TransferTiming::Duration) {
      // 0.40 m in 2 s is far inside the joint limits: the commanded duration holds exactly
      CHECK_THAT(double(plan.duration), WithinAbs(2.0, 1e-12));
      CHECK(plan.max_speed_ratio < 0.5);
      CHECK(plan.max_acceleration_ratio <= S(1) + S(std::is_same<S, float>::value ? 0.1 : 1e-6));
    } else {
      // at the limits: the binding joint reaches its speed or the acceleration limit
      CHECK(std::max(plan.max_speed_ratio, plan.max_acceleration_ratio) >=
            S(std::is_same<S, float>::value ? 0.85 : 0.95));
      CHECK(plan.max_acceleration_ratio <= S(1) + S(std::is_same<S, float>::value ? 0.1 : 1e-6));
      CHECK(plan.duration < S(1));
    }
  }
}

TEST_CASE("transfer: a belt-to-box line through the base column goes round a via point", "[pick][transfer]") {
  const auto ik = cell_ik<double>();
  // belt side (azimuth 0) to box side (azimuth pi): the straight line crosses the base axis
  const Posed belt = jaw_down(0.80, 0.0, 0.30);
  Posed box = jaw_down(-0.40, 0.0, 0.45);
  box.linear() = (Eigen::AngleAxisd(pi<double> / 2, Eigen::Vector3d::UnitZ()) * box.linear()).eval();
  const auto via = via_point(belt, box);
  REQUIRE(via.has_value());
  // ends pi apart: the negative way round, the via at azimuth -pi/2, radius
  // max(0.65, (0.8 + 0.4)/2) = 0.65, the higher end's height, the slerp midpoint
  CHECK_THAT(via->translation().x(), WithinAbs(0.0, 1e-12));
  CHECK_THAT(via->translation().y(), WithinAbs(-0.65, 1e-12));
  CHECK_THAT(via->translation().z(), WithinAbs(0.45, 1e-12));
  const Eigen::Quaterniond mid =
      Eigen::Quaterniond(belt.linear()).slerp(0.5, Eigen::Quaterniond(box.linear()));
  CHECK(Eigen::Quaterniond(via->linear()).angularDistance(mid) < 1e-12);
  // a line clear of the column, or ends less than 90° apart, needs none
  CHECK_FALSE(via_point(belt, jaw_down(0.60, 0.5, 0.40)).has_value());
  CHECK_FALSE(via_point(jaw_down(0.30, 0.0, 0.30), jaw_down(0.30, 0.0, 0.60)).has_value());

  const J6<double> q0 = joints_at(ik, belt);
  for (TransferTiming timing : {TransferTiming::Duration, TransferTiming::JointLimits}) {
    const TransferPland plan = plan_transfer(ik, q0, box, 5.0, timing);
    CHECK(plan.kind == TransferKind::ViaPoint);
    CHECK(plan.legs == 2);
    check_limits(ik, q0, plan, box, 1e-9);
    CHECK(plan.max_acceleration_ratio <= 1.0 + 1e-6);
    // the tool passes exactly through the via point (the end of the first leg) and never
    // comes closer to the base axis than the two legs' closed-form closest approach
    double via_err = 1e9, closest = 1e9;
    for (const auto& q : plan.q) {
      const Eigen::Vector3d p = ik.chain().forward(q).translation();
      via_err = std::min(via_err, (p - via->translation()).norm());
      closest = std::min(closest, p.head<2>().norm());
    }
    CHECK(via_err < 1e-9);
    auto approach = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v) {
      const Eigen::Vector2d d = v - u;
      const double s = std::clamp(-u.dot(d) / d.squaredNorm(), 0.0, 1.0);
      return (u + s * d).norm();
    };
    const double expect = std::min(approach(belt.translation().head<2>(), via->translation().head<2>()),
                                   approach(via->translation().head<2>(), box.translation().head<2>()));
    CHECK(closest >= expect - 1e-9);
    CHECK(expect > 0.34);  // 0.3407 m: twice d4 away from the axis
  }
}

TEST_CASE("transfer: the joint-space fallback where the line has no IK solution", "[pick][transfer]") {
  const auto ik = cell_ik<double>();
  // With the tool vertical, the wrist centre p5 is straight above the tool point, and the
  // closed form has no solution where |p5_xy| < d4 = 0.1639 m: a line through the base
  // axis cannot be followed. Without via points it must go joint-space.
  TransferParamsd p;
  p.via_radius = 0.0;
  const Posed a = jaw_down(0.60, 0.0, 0.40);
  Posed b = jaw_down(-0.50, 0.0, 0.40);
  b.linear() = (Eigen::AngleAxisd(pi<double>, Eigen::Vector3d::UnitZ()) * b.linear()).eval();
  const J6<double> q0 = joints_at(ik, a);
  for (TransferTiming timing : {TransferTiming::Duration, TransferTiming::JointLimits}) {
    const TransferPland plan = plan_transfer(ik, q0, b, 4.4, timing, p);
    CHECK(plan.kind == TransferKind::JointSpace);
    CHECK(plan.reason == TransferReason::NoSolution);
    check_limits(ik, q0, plan, b, 1e-9);
    // a movej: every sample on the joint-space segment from q0 to the goal solution
    // nearest q0
    const J6<double> qe = *ik.nearest(b, q0);
    const J6<double> dq = qe - q0;
    double off = 0;
    for (const auto& q : plan.q) {
      const double s = (q - q0).dot(dq) / dq.squaredNorm();
      off = std::max(off, (q - q0 - s * dq).norm());
    }
    CHECK(off < 1e-12);
    CHECK((plan.q.back() - qe).norm() < 1e-15);
    if (timing == TransferTiming::Duration) CHECK(plan.duration >= 4.4 - 1e-12);
  }
  // the same line (with a quarter turn of the jaw instead of a half turn, which slerp
  // cannot orient) and the default via point is followed in Cartesian space
  Posed b2 = jaw_down(-0.50, 0.0, 0.40);
  b2.linear() = (Eigen::AngleAxisd(pi<double> / 2, Eigen::Vector3d::UnitZ()) * b2.linear()).eval();
  const TransferPland via = plan_transfer(ik, q0, b2, 4.4, TransferTiming::Duration);
  CHECK(via.kind == TransferKind::ViaPoint);
}

TEST_CASE("transfer: the joint-space fallback where the line would leave the joint limits",
          "[pick][transfer]") {
  const auto ik = cell_ik<double>();
  // The tool offset is along the flange z, so turning the tool about its own z turns
  // joint 6 alone. From q6 = 2π − 0.2, a +0.5 rad turn would need q6 = 2π + 0.3, beyond
  // the UR's ±2π: the line cannot be followed (IK wraps q6 to 0.3: a 2π jump), and the
  // movej goes the other way round, −(2π − 0.5) on joint 6 only.
  J6<double> q0 = joints_at(ik, jaw_down(0.60, 0.10, 0.40));
  q0(5) = 2 * pi<double> - 0.2;
  const Posed start = ik.chain().forward(q0);
  const Posed goal = start * Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ());
  for (TransferTiming timing : {TransferTiming::Duration, TransferTiming::JointLimits}) {
    const TransferPland plan = plan_transfer(ik, q0, goal, 1.0, timing);
    CHECK(plan.kind == TransferKind::JointSpace);
    CHECK(plan.reason == TransferReason::BranchSwitch);
    check_limits(ik, q0, plan, goal, 1e-9);
    // the movej ends at the goal's IK solution nearest q0 (here the flipped wrist, which
    // is nearer than unwinding joint 6 by 2π − 0.5), never beyond +2π on joint 6
    const J6<double> qe = *ik.nearest(goal, q0);
    CHECK((plan.q.back() - qe).norm() < 1e-15);
    double q6_max = 0;
    for (const auto& q : plan.q) q6_max = std::max(q6_max, q(5));
    CHECK(q6_max <= 2 * pi<double>);
    if (timing == TransferTiming::JointLimits)
      CHECK_THAT(plan.duration, WithinAbs(movej_duration(ik, J6<double>(qe - q0)), 1e-9));
  }
  // the continuous line would need q6 = 2π + 0.3 at its end: the limit, not the goal, forbids it
  CHECK(ik.nearest(goal, q0).has_value());
  // a move that must stay straight reports it instead of going joint-space
  TransferParamsd straight;
  straight.allow_joint_fallback = false;
  const TransferPland refused = plan_transfer(ik, q0, goal, 1.0, TransferTiming::Duration, straight);
  CHECK(refused.status == TransferStatus::NotALine);
  CHECK(refused.reason == TransferReason::BranchSwitch);
  CHECK(refused.q.empty());
  // a turn that stays within the limits is followed as a line (a rotation on the spot)
  const Posed back = start * Eigen::AngleAxisd(-0.5, Eigen::Vector3d::UnitZ());
  const TransferPland line = plan_transfer(ik, q0, back, 1.0, TransferTiming::Duration);
  CHECK(line.kind == TransferKind::Line);
  CHECK_THAT(line.q.back()(5), WithinAbs(2 * pi<double> - 0.7, 1e-9));
}

TEMPLATE_TEST_CASE("transfer: a joint-space move has the closed-form trapezoid", "[pick][transfer]", float,
                   double) {
  using S = TestType;
  const double tol = std::is_same<S, float>::value ? 2e-4 : 1e-9;
  const auto ik = cell_ik<S>();
  const Pose<S> a = jaw_down<S>(S(0.70), S(0.0), S(0.30));
  Pose<S> b = jaw_down<S>(S(-0.45), S(-0.10), S(0.45));
  b.linear() = (Eigen::AngleAxis<S>(pi<S>, Vector3<S>::UnitZ()) * b.linear()).eval();
  const J6<S> q0 = joints_at(ik, a);
  const J6<S> qe = *ik.nearest(b, q0);
  TransferParams<S> p;
  p.joint_space_first = true;
  const TransferPlan<S> fast = plan_transfer(ik, q0, b, S(0), TransferTiming::JointLimits, p);
  CHECK(fast.kind == TransferKind::JointSpace);
  CHECK(fast.reason == TransferReason::Preferred);
  check_limits(ik, q0, fast, b, tol);
  // T = max over joints of the single-joint trapezoid
  const double T = movej_duration(ik, J6<S>(qe - q0));
  CHECK_THAT(double(fast.duration), WithinAbs(T, std::is_same<S, float>::value ? 1e-5 : 1e-12));
  CHECK(fast.max_speed_ratio >= S(0.99));  // the leading joint cruises at its limit
  CHECK(fast.max_acceleration_ratio <= S(1) + S(std::is_same<S, float>::value ? 0.1 : 1e-6));
  CHECK(fast.max_acceleration_ratio >= S(0.95));
  // the fastest goal solution: the movej closed form minimised over all IK solutions
  TransferParams<S> fastest = p;
  fastest.fastest_solution = true;
  const TransferPlan<S> quick = plan_transfer(ik, q0, b, S(0), TransferTiming::JointLimits, fastest);
  double T_best = 1e300;
  for (const auto& c : ik.solve_near(b, q0, q0(5)))
    T_best = std::min(T_best, movej_duration(ik, J6<S>(c - q0)));
  CHECK_THAT(double(quick.duration), WithinAbs(T_best, std::is_same<S, float>::value ? 1e-5 : 1e-12));
  CHECK(quick.duration <= fast.duration);
  check_limits(ik, q0, quick, b, tol);
  // stretched to a longer commanded duration: exactly that long
  const TransferPlan<S> slow = plan_joint_move(ik, q0, b, S(5), TransferTiming::Duration, p);
  CHECK_THAT(double(slow.duration), WithinAbs(5.0, 1e-12));
  check_limits(ik, q0, slow, b, tol);
  // a commanded duration below the limits' minimum is not obeyed: the limits win
  const TransferPlan<S> tight = plan_joint_move(ik, q0, b, S(0.5), TransferTiming::Duration, p);
  CHECK_THAT(double(tight.duration), WithinAbs(T, std::is_same<S, float>::value ? 1e-5 : 1e-12));
}

TEST_CASE("transfer: dwell, unreachable and invalid input; parameters by name", "[pick][transfer]") {
  const auto ik = cell_ik<double>();
  const Posed a = jaw_down(0.60, 0.1, 0.40);
  const J6<double> q0 = joints_at(ik, a);
  const TransferPland hold = plan_transfer(ik, q0, ik.chain().forward(q0), 0.5, TransferTiming::Duration);
  REQUIRE(hold.ok());
  CHECK_THAT(hold.duration, WithinAbs(0.5, 1e-12));
  CHECK_THAT(hold.time.back(), WithinAbs(0.5, 1e-12));
  for (const auto& q : hold.q) CHECK((q - q0).norm() < 1e-9);

  CHECK(plan_transfer(ik, q0, jaw_down(2.5, 0.0, 0.4), 1.0, TransferTiming::Duration).status ==
        TransferStatus::Unreachable);
  Posed nan_goal = a;
  nan_goal.translation().x() = std::numeric_limits<double>::quiet_NaN();
  CHECK(plan_transfer(ik, q0, nan_goal, 1.0, TransferTiming::Duration).status ==
        TransferStatus::InvalidInput);
  Posed skew = a;
  skew.linear()(0, 1) = 0.3;
  CHECK(plan_transfer(ik, q0, skew, 1.0, TransferTiming::Duration).status == TransferStatus::InvalidInput);
  CHECK(plan_transfer(ik, q0, a, -1.0, TransferTiming::Duration).status == TransferStatus::InvalidInput);
  CHECK(plan_transfer(ik, q0, a, 1e9, TransferTiming::Duration).status == TransferStatus::InvalidInput);
  CHECK(plan_joint_move(ik, q0, a, 1e9, TransferTiming::Duration).status == TransferStatus::InvalidInput);
  J6<double> qnan = q0;
  qnan(2) = std::numeric_limits<double>::infinity();
  CHECK(plan_transfer(ik, qnan, a, 1.0, TransferTiming::Duration).status == TransferStatus::InvalidInput);

  TransferParamsd p;
  p.sample_period = 0;
  CHECK_THROWS_WITH(plan_transfer(ik, q0, a, 1.0, TransferTiming::Duration, p),
                    StartsWith("transfer.sample_period"));
  p = TransferParamsd();
  p.max_speed_ratio = 0.5;
  CHECK_THROWS_WITH(validate(p), StartsWith("transfer.max_speed_ratio"));
  p = TransferParamsd();
  p.via_opposite = 4.0;
  CHECK_THROWS_WITH(validate(p), StartsWith("transfer.via_opposite"));
  p = TransferParamsd();
  p.cartesian.linear_velocity = -1;
  CHECK_THROWS_WITH(validate(p), StartsWith("transfer.cartesian.linear_velocity"));
  p = TransferParamsd();
  p.joint_acceleration = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(plan_joint_move(ik, q0, a, 1.0, TransferTiming::JointLimits, p),
                    StartsWith("transfer.joint_acceleration"));
}

namespace {

/// Largest speed and acceleration ratios of blended samples (uniform, from rest to rest).
void blended_ratios(const UrInverseKinematics<double>& ik, const J6<double>& q0,
                    const BlendedTransferPland& b, double amax, double& vr, double& ar) {
  const J6<double>& vmax = ik.chain().limits().max_velocity;
  vr = ar = 0;
  J6<double> prev = q0, pv = J6<double>::Zero();
  double prev_t = 0;
  for (std::size_t k = 0; k < b.q.size(); ++k) {
    const double h = b.time[k] - prev_t;
    const J6<double> v = (b.q[k] - prev) / h;
    vr = std::max(vr, (v.cwiseAbs().array() / vmax.array()).maxCoeff());
    ar = std::max(ar, (v - pv).cwiseAbs().maxCoeff() / (h * amax));
    pv = v;
    prev = b.q[k];
    prev_t = b.time[k];
  }
  ar = std::max(ar, pv.cwiseAbs().maxCoeff() / ((b.time[1] - b.time[0]) * amax));
}

}  // namespace

TEST_CASE("transfer: a blended sequence of one step is plan_transfer's trajectory", "[pick][transfer]") {
  const auto ik = cell_ik<double>();
  const J6<double> q0 = joints_at(ik, jaw_down(0.75, -0.20, 0.10));
  TransferStepd up;
  up.goal = jaw_down(0.75, -0.20, 0.30);
  up.allow_joint_fallback = false;
  TransferParamsd p;
  p.allow_joint_fallback = false;
  const TransferPland alone = plan_transfer(ik, q0, up.goal, 0.0, TransferTiming::JointLimits, p);
  const BlendedTransferPland seq = plan_blended_transfer(ik, q0, {up}, p);
  REQUIRE(alone.ok());
  REQUIRE(seq.ok());
  REQUIRE(seq.q.size() == alone.q.size());  // ⌈T / period⌉ samples
  for (std::size_t k = 0; k + 1 < seq.q.size(); ++k)
    CHECK((seq.q[k] - alone.q[k]).cwiseAbs().maxCoeff() < 1e-12);
  CHECK(seq.q.back() == alone.q.back());
  CHECK(seq.duration >= alone.duration);
  CHECK(seq.duration < alone.duration + p.sample_period);
  CHECK(seq.steps.size() == 1);
  CHECK(seq.step_end.back() == seq.duration);
}

TEST_CASE("transfer: lift, movej and a line into the box blended: lines kept outside the spheres",
          "[pick][transfer]") {
  const auto ik = cell_ik<double>();
  const Posed grasp = jaw_down(0.75, -0.20, 0.10);
  const J6<double> q0 = joints_at(ik, grasp);
  TransferParamsd p;
  p.joint_acceleration = 5.0;
  std::vector<TransferStepd> steps(3);
  steps[0].goal = jaw_down(0.75, -0.20, 0.30);  // the lift: a line
  steps[0].allow_joint_fallback = false;
  steps[0].blend_radius = 0.07;
  steps[1].goal = jaw_down(-0.45, 0.35, 0.45);  // to the pre-place pose: a movej
  steps[1].joint_space_first = true;
  steps[1].blend_radius = 0.06;
  steps[2].goal = jaw_down(-0.45, 0.35, 0.10);  // into the box: a line
  steps[2].allow_joint_fallback = false;
  const BlendedTransferPland b = plan_blended_transfer(ik, q0, steps, p);
  REQUIRE(b.ok());
  REQUIRE(b.steps.size() == 3);
  CHECK(b.steps[0].kind == TransferKind::Line);
  CHECK(b.steps[1].kind == TransferKind::JointSpace);
  CHECK(b.steps[2].kind == TransferKind::Line);
  double stopped = 0;
  for (const auto& s : b.steps) stopped += std::ceil(s.duration / p.sample_period - 1e-9) * p.sample_period;
  CHECK(b.stopped_duration == Approx(stopped).margin(1e-9));
  CHECK(b.overlap[0] + b.overlap[1] > 0.05);  // it does blend
  CHECK(b.duration <= b.stopped_duration - b.overlap[0] - b.overlap[1] + 2 * p.sample_period + 1e-9);
  // limits on every sample, independently
  double vr = 0, ar = 0;
  blended_ratios(ik, q0, b, p.joint_acceleration, vr, ar);
  CHECK(vr <= 1 + 1e-9);
  CHECK(ar <= 1 + 1e-9);
  CHECK(b.max_speed_ratio == Approx(vr).margin(1e-9));
  for (const auto& q : b.q) REQUIRE(ik.chain().within_limits(q));
  CHECK(b.q.back() == b.steps.back().q.back());
  // the lift and the line into the box are exact outside the spheres; inside, the tool
  // stays within the blend radius of its waypoint
  const Vector3<double> w0 = steps[0].goal.translation(), w1 = steps[1].goal.translation();
  double off_lift = 0, off_box = 0, farthest0 = 0, farthest1 = 0;
  int on_lift = 0, on_box = 0;
  for (std::size_t k = 0; k < b.q.size(); ++k) {
    const Vector3<double> x = ik.chain().forward(b.q[k]).translation();
    const double t = b.time[k];
    if (t < b.step_end[0] && (x - w0).norm() > steps[0].blend_radius) {
      off_lift = std::max(off_lift, std::hypot(x.x() - 0.75, x.y() + 0.20));
      ++on_lift;
    }
    if (t > b.step_end[1] && (x - w1).norm() > steps[1].blend_radius) {
      off_box = std::max(off_box, std::hypot(x.x() + 0.45, x.y() - 0.35));
      ++on_box;
    }
    if (b.overlap[0] > 0 && t >= b.step_end[0] - b.overlap[0] / 2 && t <= b.step_end[0] + b.overlap[0] / 2)
      farthest0 = std::max(farthest0, (x - w0).norm());
    if (b.overlap[1] > 0 && t >= b.step_end[1] - b.overlap[1] / 2 && t <= b.step_end[1] + b.overlap[1] / 2)
      farthest1 = std::max(farthest1, (x - w1).norm());
  }
  CHECK(on_lift > 20);
  CHECK(on_box > 20);
  CHECK(off_lift < 1e-9);
  CHECK(off_box < 1e-9);
  CHECK(farthest0 <= steps[0].blend_radius + 1e-12);
  CHECK(farthest1 <= steps[1].blend_radius + 1e-12);
  CHECK(b.max_blend_distance <= 0.07 + 1e-12);
  // radius 0: the same moves stopping at every waypoint
  steps[0].blend_radius = steps[1].blend_radius = 0;
  const BlendedTransferPland s = plan_blended_transfer(ik, q0, steps, p);
  REQUIRE(s.ok());
  CHECK(s.overlap[0] == 0.0);
  CHECK(s.overlap[1] == 0.0);
  CHECK(s.duration == Approx(s.stopped_duration).margin(2 * p.sample_period + 1e-9));
  CHECK(s.duration > b.duration);
}

TEST_CASE("transfer: a blended sequence reports the step that cannot be planned", "[pick][transfer]") {
  const auto ik = cell_ik<double>();
  const J6<double> q0 = joints_at(ik, jaw_down(0.75, -0.20, 0.10));
  std::vector<TransferStepd> steps(2);
  steps[0].goal = jaw_down(0.75, -0.20, 0.30);
  steps[1].goal = jaw_down(3.0, 0.0, 0.3);  // beyond the UR10's reach
  const BlendedTransferPland b = plan_blended_transfer(ik, q0, steps);
  CHECK(b.status == TransferStatus::Unreachable);
  CHECK(b.failed_step == 1);
  CHECK(b.q.empty());
  CHECK(plan_blended_transfer(ik, q0, std::vector<TransferStepd>{}).status == TransferStatus::InvalidInput);
  steps[1].goal = jaw_down(0.6, 0.0, 0.3);
  // a step already at its goal is a one-sample hold, not an error
  std::vector<TransferStepd> here(2);
  here[0].goal = ik.chain().forward(q0);
  here[0].blend_radius = 0.05;
  here[1].goal = steps[0].goal;
  const BlendedTransferPland h = plan_blended_transfer(ik, q0, here);
  REQUIRE(h.ok());
  CHECK(h.q.back() == h.steps[1].q.back());
  CHECK(h.duration <= h.steps[1].duration + 2 * 0.002 + 1e-12);
  steps[0].blend_radius = -0.01;
  CHECK(plan_blended_transfer(ik, q0, steps).status == TransferStatus::InvalidInput);
  steps[0].blend_radius = std::numeric_limits<double>::quiet_NaN();
  CHECK(plan_blended_transfer(ik, q0, steps).status == TransferStatus::InvalidInput);
}
