#pragma once

#include <functional>
#include <string>

namespace dangerfield::app {

/// The shipped default scenario (the paper's experiment).
std::string default_scenario();

/// What `dangerfield sim` writes besides summary.json.
struct SimOutputs {
  std::string out_dir = "sim_out";
  std::string record_person;  ///< A file for the person's frames, or empty.
  bool replay = true;         ///< replay.html.
  bool figures = true;        ///< The PNG figures.
  long log_every = 1;         ///< log.csv keeps every log_every-th cycle (>= 1).
  std::string controller;     ///< Instead of the scenario's `controller:`, or empty.
  /// Also run the scenario with nobody, for summary.json's cycle_time_loss_s.
  bool baseline = true;
};

/// `dangerfield sim`: the log is streamed, so memory does not grow with the
/// run's length. `plot(script, args)` runs a figure script and returns an
/// empty string or why it could not.
int run_sim(const std::string& scenario_path, const SimOutputs& outputs,
            const std::function<std::string(const std::string&, const std::string&)>& plot);

}  // namespace dangerfield::app
