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

// Arg 1: as a campaign runs it; arg 0: the cell's mesh queries without the
// bounds of the last cycles (the baseline; the same results bit for bit).
void BM_EpisodeDefaultScenario(benchmark::State& state) {
  const sim::Scenario& sc = default_scenario();
  sim::RunOptions quiet;
  quiet.keep_records = false;
  quiet.mesh_query_bounds = state.range(0) == 1;
  double supervisor_us = 0.0, simulated = 0.0;
  for (auto _ : state) {
    const sim::SimResult r = sim::run_scenario(sc, quiet);
    benchmark::DoNotOptimize(r.summary.min_clearance_m);
    simulated += r.summary.duration_s;
    supervisor_us += r.summary.compute_median_us * r.summary.duration_s / sc.generator.period_s;
  }
  state.counters["x_real_time"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
  // The supervisor's part of the episode (median cycle x cycles), in s per episode.
  state.counters["supervisor_s"] =
      benchmark::Counter(supervisor_us * 1e-6, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_EpisodeDefaultScenario)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->MinTime(5.0);

}  // namespace
