// What the campaign's files share (not installed).
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace dangerfield::sim {

struct Campaign;

/// The shortest text that reads back as exactly v ("0.1", "1e-05"; .inf, .nan as YAML).
std::string shortest(double v);
/// A scenario file's text with `key` ("name" or "section.name") set to the
/// YAML scalar `value` (its comments are not kept): --tune's and --set's edit.
std::string set_scenario_key(const std::string& text, const std::string& file,
                             const std::string& key, const std::string& value);
/// Writes a file whole or not at all (a temporary file renamed over it).
void write_file_atomically(const std::string& path, const std::string& text);
/// The complete lines of a JSON-lines file (results, parts, searches), parsed;
/// a last line without its newline (cut off by a stop) is left out. A line
/// that is not a JSON object is an Error naming the file and line.
std::vector<nlohmann::ordered_json> read_json_lines(const std::string& path);

/// What a results directory says of its campaign (DIR/spec.json, written by
/// every run): enough to merge and report without the files it was run with.
struct CampaignSpec {
  std::string name, file, scenario_file;  ///< The paths absolute.
  std::vector<std::string> controllers;
  long episodes = 0;
};
void write_campaign_spec(const Campaign& campaign, const std::string& out_dir);

/// The mean and its 95 % confidence interval's half width (normal approximation).
struct MeanCi {
  double mean = std::numeric_limits<double>::quiet_NaN(), half = 0.0;
  long n = 0;
};
MeanCi mean_ci(const std::vector<double>& values);

/// Writes n bytes to fd whole (EINTR retried); false if the pipe or file failed.
bool write_all(int fd, const void* data, std::size_t n);
inline bool write_all(int fd, const std::string& s) { return write_all(fd, s.data(), s.size()); }
/// fork() for a worker process: in the child, the parent's death (even by
/// SIGKILL) ends it, and a parent already gone ends it at once. `what` names
/// the caller in the error thrown when fork() fails.
pid_t fork_worker(const char* what);
CampaignSpec read_campaign_spec(const std::string& out_dir);

}  // namespace dangerfield::sim
