// Random tasks of taught joint waypoints, run through the supervisor on a
// robot that follows its reference exactly: do they all complete, in the
// taught configuration, and how long does each move take against the
// synchronised time-optimal trapezoidal profile? Shared by the test
// (tests/test_joint_tasks.cpp) and bench/joint_tasks.cpp (more tasks).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "dangerfield/supervisor.hpp"
#include "test_util.hpp"

namespace dangerfield::testing {

/// The time-optimal trapezoidal profile's duration for a distance d (>= 0)
/// at speed v and acceleration a (rest to rest).
inline double trapezoid_time(double d, double v, double a) {
  return d >= v * v / a ? d / v + v / a : 2.0 * std::sqrt(d / a);
}

/// All joints synchronised: they start and end together, so the move takes
/// the longest single joint's time (v, a: the generator's scaled limits).
inline double synchronised_trapezoid_time(const VecX& from, const VecX& to, const VecX& v,
                                          const VecX& a) {
  double t = 0.0;
  for (Eigen::Index k = 0; k < from.size(); ++k)
    t = std::max(t, trapezoid_time(std::abs(to[k] - from[k]), v[k], a[k]));
  return t;
}

/// A waypoint as the trials draw them: joint 1 in [-170, 170] deg,
/// the others over their range less 5 deg at each end, and no link end point
/// that moves in height below 0.05 m (under the floor).
inline VecX taught_waypoint(Rng& rng, const RobotModel& model) {
  RobotData data(model);
  constexpr double kDeg = M_PI / 180.0;
  for (;;) {
    VecX q(model.dof());
    for (int k = 0; k < model.dof(); ++k) {
      const JointLimits& l = model.joints()[static_cast<std::size_t>(k)].limits;
      const double lo = k == 0 ? std::max(l.lower, -170 * kDeg) : l.lower + 5 * kDeg;
      const double hi = k == 0 ? std::min(l.upper, 170 * kDeg) : l.upper - 5 * kDeg;
      q[k] = rng.uniform(lo, hi);
    }
    forward_kinematics(model, data, q);
    bool above_floor = true;
    for (std::size_t i = 0; i < model.links().size(); ++i) {
      const WireLink& link = model.links()[i];
      for (const auto& [point, end] : {std::pair{&link.a, &data.link_segments[i].a},
                                       std::pair{&link.b, &data.link_segments[i].b}}) {
        // Points moved by joint 1 alone keep their height: the base's own.
        if (model.frames()[static_cast<std::size_t>(point->frame)].joints_before <= 1) continue;
        above_floor = above_floor && (*end).z() >= 0.05;
      }
    }
    if (above_floor) return q;
  }
}

struct JointTaskStats {
  int tasks = 0, completed = 0, stalled = 0;
  int suspended = 0;  ///< Tasks suspended at least once (the person came close).
  int waypoints = 0, reached_in_configuration = 0;  ///< Every joint within 0.5 deg when reached.
  double worst_joint_error_deg = 0.0;               ///< Over the reached waypoints.
  std::vector<double> ratios;         ///< Move time / synchronised trapezoid, every move.
  std::vector<double> later_ratios;   ///< The same without each task's first move (the gamma ramp).
  std::vector<std::string> failures;  ///< What went wrong, for the first few.

  static double quantile(std::vector<double> v, double p) {
    if (v.empty()) return -1.0;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
  }
  void print(const char* robot) const {
    std::printf(
        "%s: %d/%d tasks completed, %d stalled, %d suspended; %d/%d waypoints reached with every "
        "joint within 0.5 deg (worst %.3f deg)\n",
        robot, completed, tasks, stalled, suspended, reached_in_configuration, waypoints,
        worst_joint_error_deg);
    std::printf(
        "%s: move time / synchronised trapezoid: median %.3f, p95 %.3f, max %.3f (all %zu moves); "
        "median %.3f, p95 %.3f without the first move of a task (gamma ramp)\n",
        robot, quantile(ratios, 0.5), quantile(ratios, 0.95), quantile(ratios, 1.0), ratios.size(),
        quantile(later_ratios, 0.5), quantile(later_ratios, 0.95));
    for (const std::string& f : failures) std::printf("  %s\n", f.c_str());
  }
};

/// An optional person standing still until `leaves_at_s`.
struct StandingPerson {
  std::vector<Obstacle> body;
  double leaves_at_s = 0.0;
};

/// Runs `tasks` random tasks of `waypoints` joint waypoints (one cycle, no
/// dwell) from a random start, at velocity_scale 0.5; each may take
/// max_time_s. `person` places a person per task. by_pose: the same
/// waypoints as Cartesian goals (the tool pose of each), the way they were
/// run before joint goals, for comparison.
template <typename PersonFn>
JointTaskStats run_joint_tasks(const RobotModel& model, int tasks, std::uint64_t seed,
                               PersonFn person, bool by_pose = false, int waypoints = 3,
                               double max_time_s = 60.0) {
  GeneratorParams gp;
  gp.limits.velocity_scale = 0.5;
  SupervisorParams sp;
  sp.df_sup = 25.0;
  sp.df_inf = 18.0;
  Rng rng(seed);
  JointTaskStats st;
  for (int i = 0; i < tasks; ++i) {
    const VecX start = taught_waypoint(rng, model);
    Task task;
    std::vector<VecX> taught;
    RobotData data(model);
    for (int w = 0; w < waypoints; ++w) {
      Waypoint wp;
      wp.name = std::string("w").append(std::to_string(w));  // (not "w" + : GCC 12 -Wrestrict)
      taught.push_back(taught_waypoint(rng, model));
      forward_kinematics(model, data, taught.back());
      wp.pose = tool_pose(model, data);
      if (!by_pose) wp.q = taught.back();
      task.waypoints.push_back(wp);
    }
    const StandingPerson who = person(rng, model, task);
    Supervisor sup(model, gp, sp, task);
    SupervisorInput in = sup.make_input();
    SupervisorOutput out = sup.make_output();
    const double h = gp.period_s;
    in.has_measured = true;
    in.measured_q = start;
    int current = 0;
    double move_start = 0.0;
    VecX from = start;
    bool stalled = false, suspended = false;
    for (int k = 0; k * h < max_time_s; ++k) {
      in.t_s = k * h;
      in.obstacles = in.t_s < who.leaves_at_s ? std::span<const Obstacle>(who.body)
                                              : std::span<const Obstacle>();
      const SupervisorState s = sup.update(in, out);
      if (out.reference_valid) in.measured_q = out.generator.q;
      Transition tr;
      while (sup.pop_transition(tr)) {
        suspended = suspended || tr.to == SupervisorState::kSuspended;
        if (tr.reason == TransitionReason::kStalled) {
          stalled = true;
          if (st.failures.size() < 5)
            st.failures.push_back(std::string(model.name()) + " task " + std::to_string(i) + ": " +
                                  tr.detail);
        }
      }
      // A waypoint is reached in the cycle the supervisor moves on from it.
      const bool done = s == SupervisorState::kDone;
      if (out.waypoint != current || done) {
        const VecX& goal = taught[static_cast<std::size_t>(current)];
        const double err = (out.generator.q - goal).cwiseAbs().maxCoeff() * 180.0 / M_PI;
        st.worst_joint_error_deg = std::max(st.worst_joint_error_deg, err);
        ++st.waypoints;
        st.reached_in_configuration += err <= 0.5;
        const double ideal = synchronised_trapezoid_time(
            from, goal, sup.generator().velocity_bounds(), sup.generator().acceleration_bounds());
        const double ratio = (in.t_s + h - move_start) / std::max(ideal, h);
        st.ratios.push_back(ratio);
        if (current > 0) st.later_ratios.push_back(ratio);
        from = goal;
        move_start = in.t_s + h;
        current = out.waypoint;
        if (done) break;
      }
      if (s == SupervisorState::kProtectiveStop) break;
    }
    ++st.tasks;
    st.stalled += stalled;
    st.suspended += suspended;
    const bool completed = sup.state() == SupervisorState::kDone;
    st.completed += completed;
    if (!completed && !stalled && st.failures.size() < 5)
      st.failures.push_back(std::string(model.name()) + " task " + std::to_string(i) + ": " +
                            to_string(sup.state()) + " at waypoint " +
                            std::to_string(out.waypoint));
    // Waypoints never reached count as not reached in their configuration.
    if (!completed) st.waypoints += waypoints - current;
  }
  return st;
}

inline StandingPerson nobody(Rng&, const RobotModel&, const Task&) { return {}; }

// A person stands near the path (beside a point of a move, outside the arm)
// for 4-12 s, then leaves: the arm may wait or go round, but no task stays
// stalled once they are gone.
inline StandingPerson beside_the_path(Rng& rng, const RobotModel& model, const Task& task) {
  const Waypoint& a = task.waypoints[static_cast<std::size_t>(rng.integer(0, 1))];
  const Waypoint& b = task.waypoints[static_cast<std::size_t>(rng.integer(1, 2))];
  RobotData data(model);
  forward_kinematics(model, data, a.q + rng.uniform(0.2, 0.8) * (b.q - a.q));
  const Vec3 tool = tool_pose(model, data).translation();
  Vec3 out(tool.x(), tool.y(), 0.0);
  out = out.norm() > 1e-3 ? out.normalized() : Vec3(1, 0, 0);
  const Vec3 feet = Vec3(tool.x(), tool.y(), 0.0) + rng.uniform(0.3, 0.8) * out;
  // The paper's person stands about (0.78, 0.25) on the floor at z = -0.3.
  return {paper_person(Vec3(feet.x() - 0.78, feet.y() - 0.25, -0.3)), rng.uniform(4.0, 12.0)};
}

}  // namespace dangerfield::testing
