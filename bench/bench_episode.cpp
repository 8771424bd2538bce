// One episode of the simulator as a campaign runs it: the default scenario
// (the paper's machine tending, 110 s) without log, figures or replay. The
// counter x_real_time is simulated seconds per wall second on one core.
// BM_EpisodeFirstCycles: the same scenario with the supervisor alone timed
// per cycle, for the split between the controller and the simulation.
#include <benchmark/benchmark.h>

#include <chrono>

#include "dangerfield/io/resources.hpp"
#include "dangerfield/sim/campaign.hpp"
#include "dangerfield/sim/simulator.hpp"

namespace {

using namespace dangerfield;

const sim::Scenario& default_scenario() {
  static const sim::Scenario sc =
      sim::load_scenario(std::string(DANGERFIELD_SOURCE_DIR) + "/scenarios/machine_tending.yaml");
  return sc;
}

// The episode's loop: x_real_time and the supervisor's part (its median
// cycle x cycles, in s per episode).
void run_episodes(benchmark::State& state, const sim::Scenario& sc, const sim::RunOptions& quiet) {
  double supervisor_us = 0.0, simulated = 0.0;
  for (auto _ : state) {
    const sim::SimResult r = sim::run_scenario(sc, quiet);
    benchmark::DoNotOptimize(r.summary.min_clearance_m);
    simulated += r.summary.duration_s;
    supervisor_us += r.summary.compute_median_us * r.summary.duration_s / sc.generator.period_s;
  }
  state.counters["x_real_time"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
  state.counters["supervisor_s"] =
      benchmark::Counter(supervisor_us * 1e-6, benchmark::Counter::kAvgIterations);
}

// Arg 1: as a campaign runs it; arg 0: the cell's mesh queries without the
// bounds of the last cycles (the baseline; the same results bit for bit).
void BM_EpisodeDefaultScenario(benchmark::State& state) {
  sim::RunOptions quiet;
  quiet.keep_records = false;
  quiet.mesh_query_bounds = state.range(0) == 1;
  run_episodes(state, default_scenario(), quiet);
}
BENCHMARK(BM_EpisodeDefaultScenario)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->MinTime(5.0);

// The same episode under the ssm path controller. Arg 1: as a campaign runs
// it (RunOptions::field_only_for_max_df: the field, which its motion does
// not use, exact only where it may raise max_df); arg 0: the exact field
// every cycle (the baseline; the same summary bit for bit).
void BM_EpisodeSsm(benchmark::State& state) {
  static const sim::Scenario sc = [] {
    sim::Scenario s = default_scenario();
    s.supervisor.controller = Controller::kSsm;
    return s;
  }();
  sim::RunOptions quiet;
  quiet.keep_records = false;
  quiet.field_only_for_max_df = state.range(0) == 1;
  run_episodes(state, sc, quiet);
}
BENCHMARK(BM_EpisodeSsm)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->MinTime(5.0);

}  // namespace
