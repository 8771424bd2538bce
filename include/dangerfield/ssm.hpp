// Speed and separation monitoring, ISO/TS 15066:2016 clause 5.5.4: the
// protective separation distance
//
//   S_p = S_h + S_r + S_s + C + Z_d + Z_r,
//   S_h = v_h (T_r + T_s),  S_r = v_r T_r,  S_s = the arm's travel toward the
//   person while it stops,
//
// between every link's surface and every primitive of a person, at the arm's
// velocity, and the largest scale in [0, 1] of a velocity for which
// S >= S_p holds for every pair (docs/ssm.md: every term as implemented and
// what it assumes). No I/O: part of the core.
#pragma once

#include <limits>
#include <span>
#include <vector>

#include "dangerfield/obstacle.hpp"
#include "dangerfield/robot_model.hpp"

namespace dangerfield {

/// The terms of S_p that are not the arm's own motion. Defaults: ISO 13855's
/// walking speeds; C, Z_d, Z_r as docs/ssm.md explains.
struct SsmParams {
  /// v_h, the person's speed toward the arm (m/s): ISO 13855's K = 1.6 m/s
  /// beyond near_distance_m, 2.0 m/s within it. > 0.
  double human_speed = 1.6;
  double human_speed_near = 2.0;  ///< (m/s), >= human_speed.
  double near_distance_m = 0.5;   ///< Separation below which human_speed_near holds (m), >= 0.
  /// The controller's reaction beyond one control period and the data's age
  /// (s), >= 0. T_r = age of the person's data (capture to now, the tracker's
  /// latency included) + one period + reaction_s.
  double reaction_s = 0.0;
  /// The robot's delay between a stop command and the start of braking (s),
  /// >= 0: T_s = stop_delay_s + the braking time at the deceleration limits.
  double stop_delay_s = 0.0;
  double intrusion_m = 0.0;      ///< C: how far a body part reaches past its primitive (m), >= 0.
  double sensor_error_m = 0.05;  ///< Z_d: the tracker's position uncertainty (m), >= 0.
  double robot_error_m = 0.01;   ///< Z_r: the robot's position uncertainty (m), >= 0.
  /// The controllers keep S >= S_p + guard_margin_m (m, >= 0): a reserve for
  /// what the next frame may show (the tracker's noise from frame to frame, a
  /// hand faster than v_h). S_p as reported and checked leaves it out.
  double guard_margin_m = 0.0;
  /// Throws Error naming the parameter and what was expected.
  void validate() const;
  /// v_h at separation S (m): human_speed_near when S <= near_distance_m.
  double human_speed_at(double separation_m) const noexcept {
    return separation_m <= near_distance_m ? human_speed_near : human_speed;
  }
};

/// S_p of one link and one primitive, term by term (m; times in s).
struct SsmTerms {
  double separation = 0.0;      ///< S: link surface to the primitive's (m); < 0 overlapping.
  double approach_speed = 0.0;  ///< v_r: the link point's speed toward the person (m/s), >= 0.
  double human_speed = 0.0;     ///< v_h used (m/s).
  double reaction_time = 0.0;   ///< T_r (s).
  double stopping_time = 0.0;   ///< T_s (s).
  double s_h = 0.0, s_r = 0.0, s_s = 0.0;
  double constant = 0.0;  ///< C + Z_d + Z_r (m).
  double required = 0.0;  ///< S_p (m).
  double margin() const noexcept { return separation - required; }
};

/// S_p from its inputs: S_h = v_h (T_r + T_s), S_r = v_r T_r and, braking at
/// constant deceleration after stop_delay_s, S_s = v_r (stop_delay_s +
/// braking_s / 2), braking_s = T_s - stop_delay_s; C is intrusion_m plus the
/// primitive's own `extra_intrusion_m` (m, >= 0: SsmObstacleTerms). v_r < 0
/// (moving away) counts as 0. Real-time safe.
SsmTerms protective_separation(const SsmParams& params, double separation_m, double approach_speed,
                               double reaction_s, double braking_s,
                               double extra_intrusion_m = 0.0) noexcept;

/// The braking time of a synchronised stop at the deceleration limits from
/// joint velocity qd: max_k |qd_k| / a_k (s). Sizes equal, a_k > 0. Real-time safe.
double braking_time(const Eigen::Ref<const VecX>& qd,
                    const Eigen::Ref<const VecX>& deceleration) noexcept;

/// The v_h largest_speed_scale() plans with: human_speed_near once the
/// person could be within near_distance_m before an arm at the unscaled
/// speed has stopped (S - human_speed_near (T_r + T_s) <= near_distance_m),
/// human_speed before. S_p's v_h steps up at near_distance_m: planning with
/// the near speed ahead of it keeps S >= S_p across the step. Real-time safe.
double speed_scale_human_speed(const SsmParams& params, double separation_m, double reaction_s,
                               double braking_s) noexcept;

/// The largest sigma in [0, 1] such that the pair with separation S keeps
/// S >= S_p when the arm's velocity is scaled by sigma (v_r and the braking
/// time both scale with it), v_h of speed_scale_human_speed(): the root of a
/// quadratic in sigma. 0 when even an arm at rest is too close (S < S_p(0)).
/// `extra_intrusion_m` as for protective_separation(). Real-time safe.
double largest_speed_scale(const SsmParams& params, double separation_m, double approach_speed,
                           double reaction_s, double braking_s,
                           double extra_intrusion_m = 0.0) noexcept;

/// One obstacle primitive's own part of S_p, beside its geometry (the
/// per-obstacle form of SsmMonitor::evaluate()).
struct SsmObstacleTerms {
  /// T_r (s): the age of this primitive's data + one period + reaction_s;
  /// not finite or < 0: data of unknown age, for which no separation is enough.
  double reaction_s = 0.0;
  /// Its own C (m, >= 0), added to SsmParams::intrusion_m: how far the body
  /// part it stands for may reach past it (PersonModel: an untracked leg
  /// from its hip, the legs of the paper's person past the torso).
  double intrusion_m = 0.0;
  /// Not monitored: the person guiding the arm by hand (ISO/TS 15066 5.5.3
  /// hand guiding is not SSM). Everyone else's pairs still bound the speed.
  bool exempt = false;
};

/// One (link, primitive) pair's geometry, kept between measure() and the
/// speed queries of the same cycle.
struct SsmPair {
  int link = -1;
  int obstacle = -1;
  double separation = 0.0;     ///< S (m).
  double s = 0.0;              ///< Where on the link (its parameter in [0, 1]).
  Vec3 toward = Vec3::Zero();  ///< Unit vector from the link to the person; 0 when overlapping.
};

/// One evaluation: the worst pair (the least margin) at the arm's velocity
/// and the largest scale of that velocity every pair allows.
struct SsmResult {
  bool valid = false;  ///< False: no person (every other field at its empty value).
  double min_separation = std::numeric_limits<double>::infinity();  ///< min S (m); +inf: no person.
  SsmTerms worst;  ///< The pair with the least S - S_p.
  int worst_link = -1, worst_obstacle = -1;
  double worst_s = 0.0;      ///< Where on worst_link its closest point is (in [0, 1]).
  double speed_scale = 1.0;  ///< The largest sigma in [0, 1] (1 without a person).
};

/// SSM for one robot. Immutable after construction except its workspaces
/// (the pairs, sized once for max_obstacles primitives, and the links'
/// velocities): one per thread.
class SsmMonitor {
 public:
  /// deceleration: the braking limits (size dof, > 0); throws Error otherwise
  /// and for invalid params.
  SsmMonitor(const RobotModel& model, SsmParams params, const VecX& deceleration,
             int max_obstacles);

  const SsmParams& params() const noexcept { return params_; }
  const VecX& deceleration() const noexcept { return deceleration_; }

  /// The pairs' geometry at the state of `data` (after forward_kinematics()).
  /// False for more primitives than the workspace or an invalid one (the
  /// pairs are then empty). Real-time safe.
  bool measure(const RobotData& data, std::span<const Obstacle> person) noexcept;

  /// The worst pair and the speed scale at joint velocity qd (size dof), with
  /// reaction time T_r (s), after measure() and compute_link_jacobians() at
  /// the same state. Real-time safe.
  void evaluate(const RobotData& data, const Eigen::Ref<const VecX>& qd, double reaction_s,
                SsmResult& out) const noexcept;
  /// The same with each obstacle's own T_r (s; one per obstacle of
  /// measure(), e.g. each person's data age plus the controller's reaction):
  /// several people tracked apart, each as old as their own last frame.
  /// Real-time safe.
  void evaluate(const RobotData& data, const Eigen::Ref<const VecX>& qd,
                std::span<const double> reaction_s_per_obstacle, SsmResult& out) const noexcept;
  /// The same with each obstacle's own T_r, C and exemption (one per obstacle
  /// of measure(); an obstacle beyond the span has an unknown age). Exempt
  /// obstacles' pairs are left out of everything, min_separation included;
  /// with every pair exempt the result is that of no person. Real-time safe.
  void evaluate(const RobotData& data, const Eigen::Ref<const VecX>& qd,
                std::span<const SsmObstacleTerms> per_obstacle, SsmResult& out) const noexcept;

  std::span<const SsmPair> pairs() const noexcept { return {pairs_.data(), used_}; }

 private:
  template <class TermsOf>
  void evaluate_pairs(const RobotData& data, const Eigen::Ref<const VecX>& qd,
                      const TermsOf& terms_of, SsmResult& out) const noexcept;
  const RobotModel* model_;
  SsmParams params_;
  VecX deceleration_;
  std::vector<SsmPair> pairs_;
  std::size_t used_ = 0;
  // evaluate()'s scratch: a workspace, as the class is one per thread.
  mutable LinkEndVelocities velocities_;
};

/// v_r: the speed toward the person of the point at parameter s of link
/// `link` at joint velocity qd, along the unit vector `toward` (m/s; may be
/// negative). A zero `toward` (overlap) gives the point's full speed.
/// After compute_link_jacobians(). Real-time safe.
double approach_speed(const RobotData& data, int link, double s, const Vec3& toward,
                      const Eigen::Ref<const VecX>& qd) noexcept;

/// v_r of the point at s of `link` along unit `toward` at the joint velocity
/// of the velocities' last update(): approach_speed() of that qd, bit for
/// bit, with one product per link end instead of one per pair. Real-time safe.
double approach_speed(const LinkEndVelocities& velocities, int link, double s,
                      const Vec3& toward) noexcept;

}  // namespace dangerfield
