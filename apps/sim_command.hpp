#pragma once

#include <functional>
#include <string>

namespace dangerfield::app {

/// The shipped default scenario (the paper's experiment).
std::string default_scenario();

/// `dangerfield sim`; `record_person`: a file for the person's frames (or
/// empty); `with_replay`: write replay.html; `plot(script, args)` runs a
/// figure script and returns an empty string or why it could not.
int run_sim(const std::string& scenario_path, const std::string& out_dir,
            const std::string& record_person, bool with_replay,
            const std::function<std::string(const std::string&, const std::string&)>& plot);

}  // namespace dangerfield::app
