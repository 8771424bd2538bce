// Goal-achievement trials of the generator on the IRB 140: random start/goal
// pairs in one IK branch, without and with a static obstacle. Shared by the
// test (default gains) and bench/goal_sweep.cpp (any gains).
#pragma once

#include <algorithm>
#include <cstdio>
#include <limits>
#include <tuple>
#include <vector>

#include "dangerfield/generator.hpp"
#include "test_util.hpp"

namespace dangerfield::testing {

// One IK branch of the IRB 140 away from its singularities (elbow up, wrist
// not flipped, wrist centre off axis 1): the region a taught task lives in.
constexpr double kWorkingLower[6] = {-2.0, -0.5, -1.2, -1.5, 0.35, -2.0};
constexpr double kWorkingUpper[6] = {2.0, 1.0, 0.5, 1.5, 1.8, 2.0};

inline VecX working_config(Rng& rng) {
  VecX q(6);
  for (int k = 0; k < 6; ++k) q[k] = rng.uniform(kWorkingLower[k], kWorkingUpper[k]);
  return q;
}

/// A configuration within +-spread (rad) of q on every joint, in the region.
inline VecX nearby_working_config(Rng& rng, const VecX& q, double spread) {
  VecX out(6);
  for (int k = 0; k < 6; ++k)
    out[k] = std::clamp(q[k] + rng.uniform(-spread, spread), kWorkingLower[k], kWorkingUpper[k]);
  return out;
}

inline Eigen::Isometry3d tool_at(const RobotModel& model, const VecX& q) {
  RobotData data(model);
  forward_kinematics(model, data, q);
  return tool_pose(model, data);
}

struct GoalStats {
  int tried = 0, reached = 0;
  std::vector<double> times;  ///< Of the reached goals (s).
  double min_clearance = std::numeric_limits<double>::infinity();
  double quantile(double p) const {
    std::vector<double> t = times;
    std::sort(t.begin(), t.end());
    return t.empty() ? -1.0 : t[std::min(t.size() - 1, static_cast<std::size_t>(p * t.size()))];
  }
};

struct GoalTrials {
  GoalStats near;        ///< Goal within +-0.6 rad per joint of the start (a taught neighbour).
  GoalStats far;         ///< Goal anywhere in the branch.
  GoalStats obstructed;  ///< Near pairs with a ball of 0.15 m away from the goal.
  long cycles = 0, limited_cycles = 0;
  void print() const {
    const auto line = [](const char* what, const GoalStats& s) {
      std::printf("%-28s reached %3d/%3d (%5.1f %%), time to goal median %5.2f s, p90 %5.2f s\n",
                  what, s.reached, s.tried, 100.0 * s.reached / s.tried, s.quantile(0.5),
                  s.quantile(0.9));
    };
    line("near pairs, no obstacle", near);
    line("far pairs, no obstacle", far);
    line("near pairs, static obstacle", obstructed);
    std::printf(
        "closest approach to the static obstacle %.3f m; limit stage active in %.1f %% "
        "of cycles\n",
        obstructed.min_clearance, 100.0 * limited_cycles / std::max(1L, cycles));
  }
};

// A ball placed away from the goal and clear of the arm at start and goal.
inline Sphere obstacle_away_from(Rng& rng, const RobotModel& model, const VecX& q0,
                                 const VecX& qg) {
  RobotData d0(model), dg(model);
  forward_kinematics(model, d0, q0);
  forward_kinematics(model, dg, qg);
  const Vec3 goal = tool_pose(model, dg).translation();
  for (;;) {
    const Sphere s{Vec3(rng.uniform(-0.9, 0.9), rng.uniform(-0.9, 0.9), rng.uniform(0.1, 1.3)),
                   0.15};
    if ((s.center - goal).norm() < 0.45) continue;
    bool clear = true;
    for (const RobotData* d : {&d0, &dg})
      for (std::size_t l = 0; l < d->link_segments.size(); ++l)
        clear = clear &&
                closest_points(d->link_segments[l], s).distance > model.links()[l].radius + 0.15;
    if (clear) return s;
  }
}

// From q0 towards target for at most 20 s; the time to reach 5 mm and
// 0.02 rad, or -1.
inline double time_to_goal(TrajectoryGenerator& gen, GeneratorInput& in, GeneratorOutput& out,
                           const VecX& q0, const Eigen::Isometry3d& target,
                           std::span<const Obstacle> obstacles, GoalStats& stats,
                           GoalTrials& trials) {
  in.target = target;
  in.obstacles = obstacles;
  in.h_ext.setZero();
  if (gen.reset(q0, VecX::Zero(q0.size())) != GeneratorStatus::kOk) return -1.0;
  const double h = gen.params().period_s;
  for (int k = 0; k * h < 20.0; ++k) {
    if (gen.update(in, out) != GeneratorStatus::kOk) return -1.0;
    ++trials.cycles;
    trials.limited_cycles += out.limited;
    stats.min_clearance = std::min(stats.min_clearance, out.min_clearance);
    if (out.position_error < 0.005 && out.orientation_error < 0.02) return k * h;
  }
  return -1.0;
}

inline GoalTrials run_goal_trials(const RobotModel& model, const GeneratorParams& params, int pairs,
                                  std::uint64_t seed) {
  TrajectoryGenerator gen(model, params);
  GeneratorInput in = gen.make_input();
  GeneratorOutput out = gen.make_output();
  Rng rng(seed);
  GoalTrials r;
  for (int i = 0; i < pairs; ++i) {
    const VecX q0 = working_config(rng);
    VecX qn = nearby_working_config(rng, q0, 0.6);
    VecX qf = working_config(rng);
    const std::vector<Obstacle> none;
    const std::vector<Obstacle> ball{obstacle_away_from(rng, model, q0, qn)};
    for (auto [stats, qg, obs] : {std::tuple{&r.near, &qn, &none}, std::tuple{&r.far, &qf, &none},
                                  std::tuple{&r.obstructed, &qn, &ball}}) {
      const double t = time_to_goal(gen, in, out, q0, tool_at(model, *qg), *obs, *stats, r);
      ++stats->tried;
      if (t >= 0.0) {
        ++stats->reached;
        stats->times.push_back(t);
      }
    }
  }
  return r;
}

/// One pick-to-place motion of the IRB 140, optionally with the paper's
/// person standing in its path (no supervisor).
struct PassBy {
  double peak_tool_speed = 0.0;  ///< (m/s)
  double time_to_goal = -1.0;    ///< (s), -1 if not reached in 12 s.
  double min_clearance = std::numeric_limits<double>::infinity();
  double max_df = 0.0;
  void print(const PassBy& alone) const {
    std::printf(
        "pick to place: peak tool speed %.2f m/s alone, %.2f m/s past the person (%.0f %%); "
        "time to goal %.2f s / %.2f s; closest approach %.3f m, max DF %.1f\n",
        alone.peak_tool_speed, peak_tool_speed, 100.0 * peak_tool_speed / alone.peak_tool_speed,
        alone.time_to_goal, time_to_goal, min_clearance, max_df);
  }
};

inline PassBy pass_by_person(const RobotModel& model, const GeneratorParams& params,
                             bool with_person) {
  VecX q0(6), qg(6);
  q0 << -0.8, 0.4, -0.2, 0.0, 0.9, 0.0;
  qg << 0.8, 0.3, -0.1, 0.0, 0.8, 0.0;
  TrajectoryGenerator gen(model, params);
  GeneratorInput in = gen.make_input();
  GeneratorOutput out = gen.make_output();
  RobotData data(model);
  const std::vector<Obstacle> person =
      with_person ? paper_person(Vec3(0.0, -0.25, -0.3)) : std::vector<Obstacle>{};
  in.target = tool_at(model, qg);
  in.obstacles = person;
  PassBy r;
  if (gen.reset(q0, VecX::Zero(6)) != GeneratorStatus::kOk) return r;
  const double h = params.period_s;
  for (int k = 0; k * h < 12.0; ++k) {
    if (gen.update(in, out) != GeneratorStatus::kOk) return r;
    forward_kinematics(model, data, out.q);
    compute_tool_jacobian(model, data);
    r.peak_tool_speed =
        std::max(r.peak_tool_speed, (data.tool_jacobian.topRows<3>() * out.qd).norm());
    r.min_clearance = std::min(r.min_clearance, out.min_clearance);
    r.max_df = std::max(r.max_df, out.df);
    if (r.time_to_goal < 0.0 && out.position_error < 0.005 && out.orientation_error < 0.02)
      r.time_to_goal = k * h;
  }
  return r;
}

}  // namespace dangerfield::testing
