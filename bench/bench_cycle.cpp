// One whole control cycle: forward kinematics, closest points, field and
// gradients, eq. 5-7, the limit stage and the supervisor, for the IRB 140 and
// the paper's person walking up to the robot and away again (so the cycles
// include running, slowing down and suspension). Besides Google Benchmark's
// mean, the per-cycle times give the tail: p50, p99, p99.9 and max (us).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "dangerfield/io/robot_loader.hpp"
#include "dangerfield/supervisor.hpp"
#include "test_util.hpp"

namespace {

using namespace dangerfield;

// `body` turned by `angle` (rad) about the base's z axis.
std::vector<Obstacle> turned(std::vector<Obstacle> body, double angle) {
  const Eigen::Matrix3d r = Eigen::AngleAxisd(angle, Vec3::UnitZ()).toRotationMatrix();
  for (Obstacle& o : body) {
    if (auto* s = std::get_if<Segment>(&o)) *s = {r * s->a, r * s->b};
    if (auto* t = std::get_if<Triangle>(&o)) *t = {r * t->a, r * t->b, r * t->c};
    if (auto* c = std::get_if<Sphere>(&o)) c->center = r * c->center;
    if (auto* c = std::get_if<Capsule>(&o)) c->axis = {r * c->axis.a, r * c->axis.b};
  }
  return body;
}

// The supervisor's cycle with the paper's person walking in and out, under
// one controller. With `people` > 0, that many people with legs, each its own
// person to the supervisor (person_primitives), spread around the base and
// out of step.
void full_cycle(benchmark::State& state, Controller controller, bool legs = false, int people = 0) {
  const RobotModel model = io::load_robot("irb140");
  RobotData data(model);
  VecX qa(6), qb(6);
  qa << -0.6, 0.3, -0.3, 0.0, 0.8, 0.0;
  qb << 0.6, 0.5, -0.1, 0.0, 0.8, 0.0;
  Task task;
  forward_kinematics(model, data, qa);
  task.waypoints.push_back({"pick", tool_pose(model, data), 0.3, 0.005, 0.02, 1.745e-3, qa});
  forward_kinematics(model, data, qb);
  task.waypoints.push_back({"place", tool_pose(model, data), 0.3, 0.005, 0.02, 1.745e-3, qb});
  task.cycles = 1 << 30;
  SupervisorParams sp;
  // With legs the person's field is about 1.7 times the paper person's: the
  // thresholds scaled alike, so that both suspend about as often.
  sp.df_sup = legs ? 54.0 : 32.0;
  sp.df_inf = legs ? 37.0 : 22.0;
  sp.controller = controller;
  GeneratorParams gp;
  gp.max_obstacles = std::max(gp.max_obstacles, 10 * people);
  Supervisor sup(model, gp, sp, task);
  SupervisorInput in = sup.make_input();
  SupervisorOutput out = sup.make_output();
  in.has_measured = true;
  in.measured_q = qa;
  std::vector<Obstacle> person = testing::paper_person();
  std::vector<double> samples;
  samples.reserve(1 << 22);
  long k = 0;
  for (auto _ : state) {
    // The person walks in from 2.5 m to 0.3 m and back every 20 s.
    const double t = 0.004 * static_cast<double>(k++);
    const double phase = std::fmod(t, 20.0) / 20.0;
    const double x = 0.3 + 2.2 * std::abs(2.0 * phase - 1.0);
    if (people == 0) {
      person = legs ? testing::person_with_legs(Vec3(x - 0.5, 0.0, -0.3))
                    : testing::paper_person(Vec3(x - 0.5, 0.0, -0.3));
    } else {
      person.clear();
      for (int i = 0; i < people; ++i) {
        const double ti = std::fmod(t + 20.0 * i / people, 20.0) / 20.0;
        const double xi = 0.3 + 2.2 * std::abs(2.0 * ti - 1.0);
        const auto body = testing::person_with_legs(Vec3(xi - 0.5, 0.0, -0.3));
        const auto around = turned(body, 2.0 * M_PI * i / people);
        person.insert(person.end(), around.begin(), around.end());
      }
      in.person_primitives = 10;
    }
    in.t_s = t;
    in.obstacles = person;
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(sup.update(in, out));
    const auto t1 = std::chrono::steady_clock::now();
    if (samples.size() < samples.capacity())
      samples.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    in.measured_q = out.generator.q;
    Transition tr;
    while (sup.pop_transition(tr)) {
    }
  }
  std::sort(samples.begin(), samples.end());
  const auto pct = [&](double p) {
    return samples[std::min(samples.size() - 1, static_cast<std::size_t>(p * samples.size()))];
  };
  state.counters["p50_us"] = pct(0.5);
  state.counters["p99_us"] = pct(0.99);
  state.counters["p999_us"] = pct(0.999);
  state.counters["max_us"] = samples.back();
  state.counters["cycles"] = static_cast<double>(samples.size());
}
void BM_FullCycleSkeleton(benchmark::State& state) { full_cycle(state, Controller::kDangerField); }
BENCHMARK(BM_FullCycleSkeleton)->MinTime(5.0);
// The same person with legs (the default body, 10 primitives): to be read
// against BM_FullCycleSkeleton of the same run.
void BM_FullCycleSkeletonWithLegs(benchmark::State& state) {
  full_cycle(state, Controller::kDangerField, true);
}
BENCHMARK(BM_FullCycleSkeletonWithLegs)->MinTime(5.0);
// The same cycle with the SSM guard under the generator (danger_field+ssm),
// and the ssm path controller: to be read against BM_FullCycleSkeleton of
// the same run.
void BM_FullCycleSsmGuard(benchmark::State& state) {
  full_cycle(state, Controller::kDangerFieldSsm);
}
BENCHMARK(BM_FullCycleSsmGuard)->MinTime(5.0);
void BM_FullCycleSsmPath(benchmark::State& state) { full_cycle(state, Controller::kSsm); }
BENCHMARK(BM_FullCycleSsmPath)->MinTime(5.0);
// Six people with legs around the arm under danger_field+ssm (both
// gradients and the SSM guard each cycle), against one such person in the
// same run.
void BM_FullCycleOnePersonSsm(benchmark::State& state) {
  full_cycle(state, Controller::kDangerFieldSsm, true, 1);
}
BENCHMARK(BM_FullCycleOnePersonSsm)->MinTime(5.0);
void BM_FullCycleSixPeople(benchmark::State& state) {
  full_cycle(state, Controller::kDangerFieldSsm, true, 6);
}
BENCHMARK(BM_FullCycleSixPeople)->MinTime(5.0);

}  // namespace
