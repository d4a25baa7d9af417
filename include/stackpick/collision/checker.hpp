/**
 * @file
 * @brief Collision and clearance queries of the arm (UrCollisionModel) against the cell
 * (cell_obstacles()) and itself: per configuration (every pair, or the minimum with its
 * pair), and along a sampled joint trajectory with a guarantee that no contact between
 * samples is missed, however thin the object (the 0.775 mm notch plate included).
 *
 * Swept guarantee (conservative advancement, docs/collision.md): between two samples the
 * joints move linearly. Every point of a body rigid with DH frame k then moves by at most
 * B = Σ_i |Δq_i|·ρ_i from where it was at a sample (UrCollisionModel's bound); an obstacle
 * riding the belt moves |v|·Δt. A pair whose distance d at a sample exceeds the sum of the
 * two bounds cannot touch until the bounds reach d. The check re-evaluates a pair only
 * when its accumulated bound eats into its clearance, and bisects between two samples
 * when one step is too large, until the clearance exceeds the bound (certified) or the
 * distance at an evaluated configuration is ≤ the contact tolerance (a collision, with
 * its time). Every interval of the path is therefore either certified clear or reported.
 *
 * Allowed contacts are explicit: a (body, obstacle) pair marked allowed is not checked,
 * and the report lists none of it (e.g. the jaws and the line they grip, the held stack
 * and the box floor while placing).
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "stackpick/collision/cell_obstacles.hpp"
#include "stackpick/collision/distance.hpp"
#include "stackpick/collision/ur_model.hpp"
#include "stackpick/core/error.hpp"

namespace stackpick {

/// Number of arm bodies: the link capsules, then the tool boxes (ToolPart order).
inline constexpr int arm_body_count = ur_link_count + tool_part_count;

/// The body index of a tool part.
constexpr int body_index(ToolPart p) noexcept { return ur_link_count + static_cast<int>(p); }

/// @brief A pair checked by CollisionChecker: an arm body and an obstacle (or, for
/// self pairs, a tool body and a link).
struct CollisionPair {
  int body = 0;       ///< arm body index (links, then tool parts)
  int other = 0;      ///< obstacle index, or link index when @c self
  bool self = false;  ///< tool body against an arm link
};

/// @brief The distance of one pair at one configuration and time.
struct PairClearance {
  CollisionPair pair;                                         ///< which pair
  double distance = std::numeric_limits<double>::infinity();  ///< m, see DistanceResult
  Eigen::Vector3d point_body = Eigen::Vector3d::Zero();       ///< m, W, closest point on the body
  Eigen::Vector3d point_other = Eigen::Vector3d::Zero();      ///< m, W, closest point on the other
};

/// @brief The minimum clearance over every checked pair at one configuration.
struct ClearanceReport {
  bool colliding = false;  ///< some checked pair has distance ≤ 0
  PairClearance closest;   ///< the pair with the smallest distance
  int pairs_checked = 0;   ///< number of pairs evaluated
};

/// @brief Parameters of the swept check along a trajectory.
struct SweptParams {
  /// m: an evaluated distance at or below this is a contact. 0.1 mm (ours): far below the
  /// 0.775 mm notch plate and the cell's positioning errors.
  double contact_tolerance = 1e-4;
  /// A pair is certified over an interval when its distance minus the motion bound stays
  /// ≥ this share of the distance (and ≥ contact_tolerance): the certified lower bound is
  /// then at least this fraction of the evaluated clearance (ours: 0.5).
  double certified_fraction = 0.5;
  /// m: pairs whose bounding spheres are farther apart than this are bounded by the
  /// sphere distance instead of an exact query (ours: 0.10 m).
  double sphere_shortcut = 0.10;
  int max_bisections = 40;  ///< deepest bisection of one sample step (2⁻⁴⁰ of a step)
  /// evaluations allowed to certify one sample step of one pair; a grazing pair that
  /// needs more is reported as a contact (ours: 2000)
  long bisection_budget = 2000;
  bool stop_at_first = false;  ///< stop at the first contact found
};

/// @brief Result of the swept check.
struct SweptReport {
  bool collision_free = true;  ///< no contact anywhere on the interpolated path
  /// s: time of the first contact found (NaN when collision free)
  double first_contact_time = std::numeric_limits<double>::quiet_NaN();
  PairClearance first_contact;  ///< the pair and distance at that time
  /// m: the smallest exact distance evaluated (an upper bound of the path's true minimum)
  double min_evaluated = std::numeric_limits<double>::infinity();
  double min_evaluated_time = 0.0;  ///< s, when
  PairClearance min_pair;           ///< the pair at min_evaluated
  /// m: the path's clearance is certified ≥ this everywhere (when collision free)
  double certified_clearance = std::numeric_limits<double>::infinity();
  long exact_queries = 0;   ///< exact distance evaluations
  long sphere_queries = 0;  ///< bounding-sphere evaluations that sufficed
  long bisections = 0;      ///< configurations evaluated between samples
};

/**
 * @brief The arm against the cell: which pairs are checked, and the queries.
 *
 * Pairs: every arm body against every obstacle, and the tool boxes against the base,
 * shoulder, upper arm, elbow and forearm capsules (self collision of the gripper with the
 * arm). The held stack takes part only while holding() is true. Not thread-safe to
 * mutate; queries are const.
 */
class CollisionChecker {
 public:
  /**
   * @brief A checker for @p model among @p obstacles (cell_obstacles() or your own).
   * @param[in] model     the arm
   * @param[in] obstacles the cell's objects at t = 0 with their velocities
   */
  CollisionChecker(UrCollisionModel model, std::vector<Obstacle> obstacles)
      : model_(std::move(model)),
        obstacles_(std::move(obstacles)),
        allowed_(static_cast<std::size_t>(arm_body_count) * obstacles_.size(), 0) {
    rebuild();
  }

  /// The arm model (set_tool_state() changes the jaw opening and stack thickness).
  UrCollisionModel& model() noexcept { return model_; }
  /// The arm model.
  const UrCollisionModel& model() const noexcept { return model_; }
  /// The obstacles.
  const std::vector<Obstacle>& obstacles() const noexcept { return obstacles_; }

  /// Whether the gripper holds a stack (the held-stack body is checked).
  bool holding() const noexcept { return holding_; }
  /// @brief Sets whether the gripper holds a stack. @param[in] h true while holding
  void set_holding(bool h) {
    holding_ = h;
    rebuild();
  }

  /**
   * @brief Marks the pair (body, obstacle) allowed (not checked) or not.
   * @param[in] body     arm body index (body_index(ToolPart) for tool parts)
   * @param[in] obstacle obstacle index
   * @param[in] allowed  true: contact allowed
   * @throws InvalidArgument ("body", "obstacle") for an index out of range.
   */
  void allow(int body, int obstacle, bool allowed = true) {
    STACKPICK_CHECK(body >= 0 && body < arm_body_count, "body", "out of range");
    STACKPICK_CHECK(obstacle >= 0 && obstacle < static_cast<int>(obstacles_.size()), "obstacle",
                    "out of range");
    allowed_[index(body, obstacle)] = allowed ? 1 : 0;
    rebuild();
  }
  /**
   * @brief Allows (or forbids) contact of one tool part with every obstacle of a kind.
   * @param[in] part    tool part
   * @param[in] kind    obstacle kind
   * @param[in] allowed true: contact allowed
   */
  void allow(ToolPart part, ObstacleKind kind, bool allowed = true) {
    for (std::size_t o = 0; o < obstacles_.size(); ++o)
      if (obstacles_[o].kind == kind)
        allowed_[index(body_index(part), static_cast<int>(o))] = allowed ? 1 : 0;
    rebuild();
  }
  /// Forbids every contact again.
  void clear_allowed() {
    std::fill(allowed_.begin(), allowed_.end(), 0);
    rebuild();
  }
  /// @brief True when (body, obstacle) is an allowed contact. @param[in] body arm body @param[in] obstacle obstacle index
  bool allowed(int body, int obstacle) const noexcept { return allowed_[index(body, obstacle)] != 0; }

  /// The pairs checked now.
  const std::vector<CollisionPair>& pairs() const noexcept { return pairs_; }

  /// @brief The name of arm body @p body ("upper_arm", "fixed_jaw", ...).
  const char* body_name(int body) const noexcept {
    if (body < ur_link_count) return model_.link_capsules()[static_cast<std::size_t>(body)].name;
    return to_string(static_cast<ToolPart>(body - ur_link_count));
  }
  /// @brief "body / other" for a report. @param[in] p the pair
  std::string pair_name(const CollisionPair& p) const {
    return std::string(body_name(p.body)) + " / " +
           (p.self ? std::string(body_name(p.other)) : obstacles_[static_cast<std::size_t>(p.other)].name);
  }

  /**
   * @brief Distance of one pair, bodies already posed.
   * @param[in] bodies the arm posed by model().pose()
   * @param[in] p      the pair
   * @param[in] t      s, time (moves the belt-riding obstacles)
   */
  PairClearance pair_distance(const UrBodies& bodies, const CollisionPair& p, double t) const noexcept {
    DistanceResultd r;
    const bool body_is_link = p.body < ur_link_count;
    if (p.self) {
      r = distance(bodies.tool[static_cast<std::size_t>(p.body - ur_link_count)],
                   bodies.links[static_cast<std::size_t>(p.other)]);
    } else {
      const Obstacle& o = obstacles_[static_cast<std::size_t>(p.other)];
      const Eigen::Vector3d shift = o.velocity * t;
      if (o.is_capsule) {
        Capsuled c = o.capsule;
        c.p0 += shift;
        c.p1 += shift;
        r = body_is_link ? distance(bodies.links[static_cast<std::size_t>(p.body)], c)
                         : distance(bodies.tool[static_cast<std::size_t>(p.body - ur_link_count)], c);
      } else {
        const Obbd b = o.box.translated(shift);
        r = body_is_link ? distance(bodies.links[static_cast<std::size_t>(p.body)], b)
                         : distance(bodies.tool[static_cast<std::size_t>(p.body - ur_link_count)], b);
      }
    }
    PairClearance c;
    c.pair = p;
    c.distance = r.distance;
    c.point_body = r.point_a;
    c.point_other = r.point_b;
    return c;
  }

  /**
   * @brief Every checked pair's distance at (q, t).
   * @param[in]  q   joint angles (rad)
   * @param[in]  t   s, time
   * @param[out] out one entry per pairs() element, same order
   */
  void pair_distances(const Eigen::Matrix<double, 6, 1>& q, double t, std::vector<PairClearance>& out) const {
    UrBodies b;
    model_.pose(q, b);
    out.resize(pairs_.size());
    for (std::size_t i = 0; i < pairs_.size(); ++i) out[i] = pair_distance(b, pairs_[i], t);
  }

  /**
   * @brief The minimum distance over every checked pair at (q, t), and that pair.
   * @param[in] q joint angles (rad)
   * @param[in] t s, time
   */
  ClearanceReport clearance(const Eigen::Matrix<double, 6, 1>& q, double t) const noexcept {
    UrBodies b;
    model_.pose(q, b);
    ClearanceReport r;
    for (const CollisionPair& p : pairs_) {
      const PairClearance c = pair_distance(b, p, t);
      ++r.pairs_checked;
      if (c.distance < r.closest.distance) r.closest = c;
    }
    r.colliding = r.closest.distance <= 0.0;
    return r;
  }

  /**
   * @brief The swept check along a sampled joint trajectory (linear between samples).
   * @param[in] q samples (rad), at least one
   * @param[in] t their times (s), same size, non-decreasing
   * @param[in] sp parameters
   * @throws InvalidArgument ("q", "t", "params") for sizes that differ, an empty
   * trajectory, decreasing or non-finite times, or invalid parameters.
   */
  SweptReport check_path(const std::vector<Eigen::Matrix<double, 6, 1>>& q, const std::vector<double>& t,
                         const SweptParams& sp = {}) const {
    STACKPICK_CHECK(!q.empty() && q.size() == t.size(), "q", "needs one sample per time, at least one");
    for (std::size_t i = 0; i < t.size(); ++i) {
      STACKPICK_CHECK(std::isfinite(t[i]) && (i == 0 || t[i] >= t[i - 1]), "t",
                      "must be finite and non-decreasing");
      STACKPICK_CHECK(detail::all_finite(q[i]), "q", "must be finite");
    }
    STACKPICK_CHECK(std::isfinite(sp.contact_tolerance) && sp.contact_tolerance >= 0.0 &&
                        sp.certified_fraction >= 0.0 && sp.certified_fraction < 1.0 &&
                        sp.max_bisections >= 1 && std::isfinite(sp.sphere_shortcut),
                    "params", "contact_tolerance >= 0, certified_fraction in [0, 1), max_bisections >= 1");
    SweptReport rep;
    Run run{*this, sp, rep};
    struct State {
      std::size_t k = 0;  // checkpoint sample
      double d = 0.0;     // distance (or lower bound) at the checkpoint
      Eigen::Matrix<double, 6, 1> dev = Eigen::Matrix<double, 6, 1>::Zero();
      double bound = 0.0;
    };
    std::vector<State> st(pairs_.size());
    UrBodies b0;
    model_.pose(q[0], b0);
    for (std::size_t p = 0; p < pairs_.size(); ++p) {
      st[p].d = run.evaluate(b0, p, t[0], true);
      if (run.contact(st[p].d)) run.report_contact(b0, p, t[0]);
    }
    UrBodies bm;
    for (std::size_t m = 1; m < q.size() && !(sp.stop_at_first && !rep.collision_free); ++m) {
      bool posed = false;
      const Eigen::Matrix<double, 6, 1> step = (q[m] - q[m - 1]).cwiseAbs();
      for (std::size_t p = 0; p < pairs_.size(); ++p) {
        State& s = st[p];
        s.dev = s.dev.cwiseMax((q[m] - q[s.k]).cwiseAbs());
        const double B = bound(pairs_[p], s.dev, t[m] - t[s.k]);
        if (B <= run.allowance(s.d)) {
          s.bound = B;
          continue;
        }
        rep.certified_clearance = std::min(rep.certified_clearance, s.d - s.bound);
        if (!posed) {
          model_.pose(q[m], bm);
          posed = true;
        }
        const double dm = run.evaluate(bm, p, t[m], true);
        const double Bs = bound(pairs_[p], step, t[m] - t[m - 1]);
        if (run.contact(dm) || Bs > run.allowance(dm)) {
          // Certify the last step, or find where its contact starts.
          const double d_prev = s.k == m - 1 ? s.d : run.evaluate_at(q[m - 1], p, t[m - 1]);
          run.budget = sp.bisection_budget;
          if (!run.contact(d_prev)) run.bisect(p, q[m - 1], t[m - 1], d_prev, q[m], t[m], dm, 0);
          if (run.contact(dm)) run.report_contact(bm, p, t[m]);
        } else {
          rep.certified_clearance = std::min(rep.certified_clearance, dm - Bs);
        }
        s.k = m;
        s.d = dm;
        s.dev.setZero();
        s.bound = 0.0;
      }
    }
    for (std::size_t p = 0; p < pairs_.size(); ++p)
      rep.certified_clearance = std::min(rep.certified_clearance, st[p].d - st[p].bound);
    if (!rep.collision_free) rep.certified_clearance = std::min(rep.certified_clearance, 0.0);
    return rep;
  }

  /**
   * @brief The motion bound of a pair (m) for joint deviations @p dev over @p dt seconds.
   * @param[in] p   the pair
   * @param[in] dev per-joint max |Δq| (rad)
   * @param[in] dt  s, elapsed time (for belt-riding obstacles)
   */
  double bound(const CollisionPair& p, const Eigen::Matrix<double, 6, 1>& dev, double dt) const noexcept {
    double B = rho(p.body).dot(dev);
    if (p.self)
      B += rho(p.other).dot(dev);
    else
      B += obstacle_speed_[static_cast<std::size_t>(p.other)] * std::abs(dt);
    return B;
  }

 private:
  // One swept check's bookkeeping.
  struct Run {
    const CollisionChecker& c;
    const SweptParams& sp;
    SweptReport& rep;

    double allowance(double d) const noexcept {
      return d - std::max(sp.contact_tolerance, sp.certified_fraction * d);
    }
    bool contact(double d) const noexcept { return d <= sp.contact_tolerance; }

    // Distance or a sphere lower bound of pair p.
    double evaluate(const UrBodies& b, std::size_t p, double t, bool allow_sphere) {
      const CollisionPair& pr = c.pairs_[p];
      if (allow_sphere) {
        const double lb = c.sphere_lower_bound(b, pr, t);
        if (lb > sp.sphere_shortcut) {
          ++rep.sphere_queries;
          return lb;
        }
      }
      ++rep.exact_queries;
      const PairClearance pc = c.pair_distance(b, pr, t);
      if (pc.distance < rep.min_evaluated) {
        rep.min_evaluated = pc.distance;
        rep.min_evaluated_time = t;
        rep.min_pair = pc;
      }
      return pc.distance;
    }
    double evaluate_at(const Eigen::Matrix<double, 6, 1>& q, std::size_t p, double t) {
      UrBodies b;
      c.model_.pose(q, b);
      return evaluate(b, p, t, true);
    }
    void report_contact(const UrBodies& b, std::size_t p, double t) {
      if (rep.collision_free || t < rep.first_contact_time) {
        rep.first_contact_time = t;
        rep.first_contact = c.pair_distance(b, c.pairs_[p], t);
      }
      rep.collision_free = false;
    }
    // Certifies the joint-linear interval (a, b) of pair p, or reports its first contact.
    // Precondition: a is clear (da > contact_tolerance). A contact at a midpoint ends the
    // search to its right (only an earlier contact matters); the left part is refined.
    // Below depth 12 the certified fraction is relaxed to the bare tolerance, and a
    // grazing pair that still needs more than `budget` evaluations is reported as a contact
    // (conservative: unresolved is never passed as clear).
    void bisect(std::size_t p, const Eigen::Matrix<double, 6, 1>& qa, double ta, double da,
                const Eigen::Matrix<double, 6, 1>& qb, double tb, double db, int depth) {
      const double best = contact(db) ? da : std::max(da, db);
      const double B = c.bound(c.pairs_[p], (qb - qa).cwiseAbs(), tb - ta);
      const double need =
          depth < 12 ? std::max(sp.contact_tolerance, sp.certified_fraction * best) : sp.contact_tolerance;
      if (best - B >= need) {
        rep.certified_clearance = std::min(rep.certified_clearance, best - B);
        return;
      }
      if (depth >= sp.max_bisections || budget <= 0) {
        UrBodies b;
        c.model_.pose(qa, b);
        report_contact(b, p, ta);
        return;
      }
      --budget;
      const Eigen::Matrix<double, 6, 1> qm = (qa + qb) / 2.0;
      const double tm = (ta + tb) / 2.0;
      UrBodies b;
      c.model_.pose(qm, b);
      ++rep.bisections;
      const double dm = evaluate(b, p, tm, true);
      if (contact(dm)) {
        report_contact(b, p, tm);
        if (!sp.stop_at_first) bisect(p, qa, ta, da, qm, tm, dm, depth + 1);
        return;
      }
      bisect(p, qa, ta, da, qm, tm, dm, depth + 1);
      if (!rep.collision_free && rep.first_contact_time <= tm) return;  // only the earliest contact matters
      bisect(p, qm, tm, dm, qb, tb, db, depth + 1);
    }
    long budget = 0;
  };

  std::size_t index(int body, int obstacle) const noexcept {
    return static_cast<std::size_t>(body) * obstacles_.size() + static_cast<std::size_t>(obstacle);
  }
  const Eigen::Matrix<double, 6, 1>& rho(int body) const noexcept {
    return body < ur_link_count ? model_.link_rho(body) : model_.tool_rho();
  }

  // Bounding-sphere distance: a lower bound of the pair's distance.
  double sphere_lower_bound(const UrBodies& b, const CollisionPair& p, double t) const noexcept {
    Eigen::Vector3d ca, cb;
    double ra, rb;
    sphere_of_body(b, p.body, ca, ra);
    if (p.self) {
      sphere_of_body(b, p.other, cb, rb);
    } else {
      const Obstacle& o = obstacles_[static_cast<std::size_t>(p.other)];
      cb = obstacle_center_[static_cast<std::size_t>(p.other)] + o.velocity * t;
      rb = obstacle_radius_[static_cast<std::size_t>(p.other)];
    }
    return (ca - cb).norm() - ra - rb;
  }
  static void sphere_of_body(const UrBodies& b, int body, Eigen::Vector3d& c, double& r) noexcept {
    if (body < ur_link_count) {
      const Capsuled& k = b.links[static_cast<std::size_t>(body)];
      c = (k.p0 + k.p1) / 2.0;
      r = (k.p1 - k.p0).norm() / 2.0 + k.radius;
    } else {
      const Obbd& o = b.tool[static_cast<std::size_t>(body - ur_link_count)];
      c = o.center;
      r = o.half_extents.norm();
    }
  }

  void rebuild() {
    pairs_.clear();
    const int n_body = holding_ ? arm_body_count : arm_body_count - 1;
    static_assert(static_cast<int>(ToolPart::HeldStack) == tool_part_count - 1,
                  "held stack is the last body");
    for (int b = 0; b < n_body; ++b)
      for (int o = 0; o < static_cast<int>(obstacles_.size()); ++o)
        if (!allowed(b, o)) pairs_.push_back({b, o, false});
    for (int b = ur_link_count; b < n_body; ++b)
      for (int l = 0; l < 5; ++l) pairs_.push_back({b, l, true});  // base … forearm
    obstacle_speed_.resize(obstacles_.size());
    obstacle_center_.resize(obstacles_.size());
    obstacle_radius_.resize(obstacles_.size());
    for (std::size_t o = 0; o < obstacles_.size(); ++o) {
      const Obstacle& ob = obstacles_[o];
      obstacle_speed_[o] = ob.velocity.norm();
      if (ob.is_capsule) {
        obstacle_center_[o] = (ob.capsule.p0 + ob.capsule.p1) / 2.0;
        obstacle_radius_[o] = (ob.capsule.p1 - ob.capsule.p0).norm() / 2.0 + ob.capsule.radius;
      } else {
        obstacle_center_[o] = ob.box.center;
        obstacle_radius_[o] = ob.box.half_extents.norm();
      }
    }
  }

  UrCollisionModel model_;
  std::vector<Obstacle> obstacles_;
  std::vector<unsigned char> allowed_;
  bool holding_ = false;
  std::vector<CollisionPair> pairs_;
  std::vector<double> obstacle_speed_;
  std::vector<Eigen::Vector3d> obstacle_center_;
  std::vector<double> obstacle_radius_;
};

}  // namespace stackpick
