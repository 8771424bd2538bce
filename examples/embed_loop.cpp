// Embedding the generator and the supervisor in your own 4 ms loop.
//
// Everything before the loop runs once at setup and may allocate or throw;
// inside the loop, Supervisor::update() is noexcept, allocation-free and
// returns the state. Here the "devices" are stand-ins: a robot that follows
// the reference 12 ms late and a person who walks up to the robot and leaves.
// Replace read_robot(), read_person() and send_reference() with your drivers.
//
//   build/examples/embed_loop            # simulated time, as fast as it runs
//   build/examples/embed_loop --paced    # sleeps to a real 4 ms period
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <thread>

#include "dangerfield/io/robot_loader.hpp"
#include "dangerfield/supervisor.hpp"

using namespace dangerfield;

namespace {

// --- Stand-ins for the devices ------------------------------------------
struct FakeRobot {
  std::deque<VecX> pipeline;  // references in flight: the controller's lag
  VecX q;
  explicit FakeRobot(const VecX& q0) : pipeline(3, q0), q(q0) {}
  void command(const VecX& q_ref) {
    pipeline.push_back(q_ref);
    q = pipeline.front();
    pipeline.pop_front();
  }
};

// The paper's person (4 arm segments, torso triangle, head sphere) standing
// at distance x in front of the robot, facing it.
void person_at(double x, std::vector<Obstacle>& out) {
  const Vec3 ls(x, 0.2, 1.45), rs(x, -0.2, 1.45), le(x, 0.25, 1.15), re(x, -0.25, 1.15);
  const Vec3 lh(x - 0.1, 0.25, 0.95), rh(x - 0.1, -0.25, 0.95), hip(x, 0.0, 0.95);
  out.assign({Segment{ls, le}, Segment{le, lh}, Segment{rs, re}, Segment{re, rh},
              Triangle{ls, rs, hip}, Sphere{Vec3(x, 0.0, 1.65), 0.11}});
}

}  // namespace

int main(int argc, char** argv) {
  const bool paced = argc > 1 && std::strcmp(argv[1], "--paced") == 0;

  // --- Setup: may allocate and throw ------------------------------------
  const RobotModel model = io::load_robot("irb140");
  VecX q_pick(6), q_place(6);
  q_pick << -0.8, 0.4, -0.2, 0.0, 0.9, 0.0;
  q_place << 0.8, 0.3, -0.1, 0.0, 0.8, 0.0;
  RobotData data(model);
  Task task;
  forward_kinematics(model, data, q_pick);
  // Joint goals (the taught configurations), reached along the line in joint space.
  task.waypoints.push_back({"pick", tool_pose(model, data), 0.5, 0.005, 0.02, 1.745e-3, q_pick});
  forward_kinematics(model, data, q_place);
  task.waypoints.push_back({"place", tool_pose(model, data), 0.5, 0.005, 0.02, 1.745e-3, q_place});
  task.cycles = 3;

  GeneratorParams gp;  // defaults: docs/generator.md
  SupervisorParams sp;
  sp.df_sup = 32.0;  // thresholds for the IRB 140 and a person (docs/generator.md)
  sp.df_inf = 22.0;
  Supervisor supervisor(model, gp, sp, task);
  SupervisorInput in = supervisor.make_input();
  SupervisorOutput out = supervisor.make_output();

  FakeRobot robot(q_pick);
  std::vector<Obstacle> person;
  person.reserve(6);

  // --- The loop: one iteration per 4 ms ---------------------------------
  const double period = gp.period_s;
  auto next = std::chrono::steady_clock::now();
  long cycles = 0, limit_violations = 0;
  double max_compute_us = 0.0, min_clearance = 1e9, max_df = 0.0;
  for (double t = 0.0; t < 60.0; t += period, ++cycles) {
    // 1. Read the devices.
    in.t_s = t;
    in.has_measured = true;
    in.measured_q = robot.q;
    const double x = (t > 8.0 && t < 16.0) ? 0.5 + 1.0 * std::abs(t - 12.0) / 4.0 : 3.0;
    person_at(x, person);  // same capacity every cycle: no allocation
    in.obstacles = person;
    in.obstacles_age_s = 0.0;
    in.h_ext.setZero();

    // 2. One cycle of supervisor + generator.
    const SupervisorState state = supervisor.update(in, out);

    // 3. Send the reference (only once the session has started).
    if (out.reference_valid) {
      robot.command(out.generator.q);
      if (!check_limits(model, out.generator.q, out.generator.qd, out.generator.qdd, 1e-9).ok())
        ++limit_violations;
    }
    max_compute_us = std::max(max_compute_us, 1e6 * out.generator.compute_time_s);
    min_clearance = std::min(min_clearance, out.generator.min_clearance);
    max_df = std::max(max_df, out.generator.df);

    // 4. Outside the hard real-time part: drain the transition log.
    Transition tr;
    while (supervisor.pop_transition(tr))
      std::printf("t = %6.2f s  %-15s -> %-15s  %s (DF %.1f, cycle %d, waypoint %d)\n", tr.t_s,
                  to_string(tr.from), to_string(tr.to), to_string(tr.reason), tr.df, tr.cycle + 1,
                  tr.waypoint);
    if (state == SupervisorState::kDone) break;
    if (paced) {
      next += std::chrono::microseconds(static_cast<long>(period * 1e6));
      std::this_thread::sleep_until(next);
    }
  }
  std::printf(
      "%ld cycles (%.1f s), task %s, %ld limit violations, min clearance %.3f m, "
      "max DF %.1f, max compute %.1f us\n",
      cycles, cycles * period, to_string(out.state), limit_violations, min_clearance, max_df,
      max_compute_us);
  return out.state == SupervisorState::kDone && limit_violations == 0 ? 0 : 1;
}
