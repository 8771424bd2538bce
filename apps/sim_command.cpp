// `dangerfield sim [SCENARIO] [--out DIR] [--record-person FILE]`: run a
// scenario faster than real time, write log.csv, summary.json and the
// figures, print a summary table.
#include "sim_command.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "dangerfield/io/resources.hpp"
#include "dangerfield/io/skeleton_json.hpp"
#include "dangerfield/sim/replay.hpp"
#include "dangerfield/sim/simulator.hpp"

namespace dangerfield::app {

std::string default_scenario() { return io::data_file("scenarios/machine_tending.yaml"); }

namespace {

// A progress bar on a terminal, one line per tenth otherwise.
std::function<void(double)> progress_printer() {
  const bool tty = isatty(fileno(stderr)) != 0;
  return [tty, last_decile = -1](double f) mutable {
    if (tty) {
      const int width = 40, filled = static_cast<int>(f * width);
      std::fprintf(stderr, "\r[%s%s] %3.0f %%",
                   std::string(static_cast<std::size_t>(filled), '#').c_str(),
                   std::string(static_cast<std::size_t>(width - filled), ' ').c_str(), 100.0 * f);
      if (f >= 1.0) std::fprintf(stderr, "\n");
    } else if (static_cast<int>(f * 10) > last_decile) {
      last_decile = static_cast<int>(f * 10);
      std::fprintf(stderr, "sim: %3.0f %%\n", 100.0 * last_decile / 10.0);
    }
  };
}

// The run's summary on the terminal (summary.json has it all).
void print_summary(const sim::Scenario& sc, const sim::SimSummary& s) {
  std::printf("\n%-28s %s\n", "scenario", sc.name.c_str());
  if (s.done)
    std::printf("%-28s done at t = %.2f s (run of %.1f s)\n", "task", s.done_at_s, s.duration_s);
  else
    std::printf("%-28s not done after %.1f s\n", "task", s.duration_s);
  std::printf("%-28s %d of %d\n", "cycles completed", s.cycles_completed, sc.task.cycles);
  // At most 20 of each list on the terminal; summary.json has more.
  constexpr std::size_t kShown = 20;
  std::string times, bands;
  char buf[64];
  for (std::size_t i = 0; i < std::min(kShown, s.cycle_times_s.size()); ++i) {
    std::snprintf(buf, sizeof buf, "%s%.2f", times.empty() ? "" : ", ", s.cycle_times_s[i]);
    times += buf;
  }
  if (s.cycles_completed > static_cast<int>(kShown)) {
    std::snprintf(buf, sizeof buf, ", ... (mean %.2f)", s.cycle_time_mean_s);
    times += buf;
  }
  std::printf("%-28s %s\n", "cycle times (s)", times.empty() ? "-" : times.c_str());
  for (std::size_t i = 0; i < std::min(kShown, s.suspensions.size()); ++i) {
    const auto& [a, b] = s.suspensions[i];
    if (b >= 0.0)
      std::snprintf(buf, sizeof buf, "%s[%.2f, %.2f]", bands.empty() ? "" : ", ", a, b);
    else
      std::snprintf(buf, sizeof buf, "%s[%.2f, end]", bands.empty() ? "" : ", ", a);
    bands += buf;
  }
  if (s.suspensions_total > static_cast<long>(kShown)) bands += ", ...";
  std::printf("%-28s %ld %s\n", "suspensions (s)", s.suspensions_total, bands.c_str());
  std::printf("%-28s %.1f (DF_sup %.1f, DF_inf %.1f)\n", "max DF", s.max_df, sc.supervisor.df_sup,
              sc.supervisor.df_inf);
  if (std::isfinite(s.min_clearance_m))
    std::printf("%-28s %.3f m\n", "min clearance to the person", s.min_clearance_m);
  else
    std::printf("%-28s -\n", "min clearance to the person");
  std::printf("%-28s %ld\n", "contacts (cycles)", s.contacts);
  if (std::isfinite(s.min_static_clearance_m))
    std::printf("%-28s %.3f m, %ld contact cycles\n", "min clearance to the cell",
                s.min_static_clearance_m, s.static_contacts);
  if (s.hand_on_tool_cycles > 0 || s.missed_grabs > 0)
    std::printf(
        "%-28s %ld, %ld of them in contact; max force %.0f N; %d grabs out of reach, "
        "%d grips lost\n",
        "hand on the tool (cycles)", s.hand_on_tool_cycles, s.guided_contact_cycles,
        s.max_hand_force_n, s.missed_grabs, s.lost_grips);
  std::printf("%-28s %s\n", "controller", s.controller.c_str());
  if (std::isfinite(s.min_separation_m))
    std::printf("%-28s %.3f m; S < S_p %.2f s moving (%ld times), %.2f s at rest\n",
                "SSM separation", s.min_separation_m, s.ssm_violation_s, s.ssm_violations,
                s.ssm_violation_standstill_s);
  if (std::isfinite(s.true_min_separation_m))
    std::printf(
        "%-28s %.3f m moving; S < S_p %.2f s (%.2f within SSM's assumptions, %.2f faster "
        "than v_h, %.2f unseen); %ld contact cycles moving\n",
        "SSM truth", s.true_min_separation_m, s.true_ssm_violation_s,
        s.true_ssm_violation_by_reason_s[2], s.true_ssm_violation_by_reason_s[0],
        s.true_ssm_violation_by_reason_s[1], s.true_contacts_moving);
  if (s.identity_jumps > 0)
    std::printf("%-28s %ld (one tracker id, two bodies)\n", "identity jumps", s.identity_jumps);
  if (std::isfinite(s.cycle_time_loss_s))
    std::printf("%-28s %+.2f s a cycle against nobody (%.0f cycles/h)\n", "cycle time loss",
                s.cycle_time_loss_s, s.throughput_cycles_per_h);
  std::printf("%-28s %ld\n", "limit violations", s.limit_violations);
  std::printf("%-28s %d\n", "protective stops", s.protective_stops);
  if (s.stalls > 0)
    std::printf("%-28s at t = %.2f s: %s (%d stall%s)\n", "GOAL NOT REACHED",
                s.goal_not_reached_at_s, s.goal_not_reached.c_str(), s.stalls,
                s.stalls == 1 ? "" : "s");
  std::printf("%-28s median %.1f us, p99 %.1f us, max %.1f us\n", "compute per cycle",
              s.compute_median_us, s.compute_p99_us, s.compute_max_us);
}

// replay.html from the recorded frames, if the viewer was built.
void write_replay_page(const sim::ReplayRecorder& replay, const std::string& out_dir,
                       const sim::SimSummary& s) {
  const std::string viewer = io::data_file("viewer/replay_template.html");
  if (std::filesystem::exists(viewer)) {
    const std::string page = out_dir + "/replay.html";
    replay.write_html(page, viewer, s);
    std::printf(
        "wrote %s (%zu frames %.2f s apart, %zu field slices, %.1f MB; open it in a browser)\n",
        page.c_str(), replay.frames(), replay.frame_dt_s(), replay.slices(),
        static_cast<double>(std::filesystem::file_size(page)) / 1e6);
  } else {
    std::fprintf(stderr,
                 "warning: replay.html skipped: the viewer was not built (%s is missing; it "
                 "needs node and npm: run scripts/install-deps.sh, then build again)\n",
                 viewer.c_str());
  }
}

}  // namespace

int run_sim(const std::string& scenario_path, const SimOutputs& outputs,
            const std::function<std::string(const std::string&, const std::string&)>& plot) {
  const std::string& out_dir = outputs.out_dir;
  const std::string& record_person = outputs.record_person;
  const bool with_replay = outputs.replay;
  const sim::Scenario sc =
      sim::with_controller(sim::load_scenario(scenario_path), outputs.controller, "--controller");
  std::fprintf(stderr, "sim: %s (%s), %.0f s of simulated time\n", sc.name.c_str(), sc.file.c_str(),
               sc.duration_s);
  for (const std::string& w : sc.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  // Optionally, the person as the tracker delivered them, in the stream format.
  std::ofstream record;
  if (!record_person.empty()) {
    record.open(record_person);
    if (!record) throw std::runtime_error(record_person + ": cannot write");
  }
  // The frames as the camera delivered them (one layout for everyone: the scenario checks it).
  const SkeletonLayout layout = !sc.replay.empty()  ? sc.replay_layout
                                : sc.people.empty() ? sim::SyntheticPerson::layout()
                                                    : sc.people.front().tracker.layout;
  const auto on_frame = [&](const TrackerFrame& f) {
    record << io::tracker_frame_line(f, layout) << "\n";
  };
  // The log is streamed and the replay page records 25 frames per second as
  // the run goes: memory does not grow with the run's length.
  const RobotModel& model = *sc.model;
  std::filesystem::create_directories(out_dir);
  sim::LogWriter log(out_dir + "/log.csv", model);
  sim::ReplayRecorder replay(model, sc);
  long cycle = 0;
  sim::RunOptions run;
  run.progress = progress_printer();
  if (!record_person.empty()) run.on_frame = on_frame;
  run.on_cycle = [&](const sim::CycleView& c) {
    if (cycle++ % outputs.log_every == 0) log.write(c.record);
    if (with_replay) replay.observe(c);
  };
  run.keep_records = false;
  sim::SimResult result = sim::run_scenario(sc, run);
  if (outputs.baseline) sim::add_cycle_time_loss(sc, result.summary);
  log.close();
  if (!record_person.empty()) {
    record.close();
    if (!record) throw std::runtime_error(record_person + ": write failed");
    std::printf("wrote the person's frames to %s\n", record_person.c_str());
  }
  sim::write_summary_json(out_dir + "/summary.json", model, sc, result);

  print_summary(sc, result.summary);
  std::printf("\nwrote %s/log.csv (%ld rows) and %s/summary.json\n", out_dir.c_str(), log.rows(),
              out_dir.c_str());
  if (with_replay) write_replay_page(replay, out_dir, result.summary);
  if (!outputs.figures) return 0;
  const std::string note = plot(io::data_file("scripts/plot_sim.py"), out_dir);
  if (!note.empty())
    std::fprintf(stderr, "warning: %s; the data are written\n", note.c_str());
  else
    std::printf("wrote %s/danger_field.png, clearance.png, separation.png, joints.png, speed.png\n",
                out_dir.c_str());
  return 0;
}

}  // namespace dangerfield::app
