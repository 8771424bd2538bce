// What the campaign's files share (not installed).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace dangerfield::sim {

struct Campaign;

/// The shortest text that reads back as exactly v ("0.1", "1e-05"; .inf, .nan as YAML).
std::string shortest(double v);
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
CampaignSpec read_campaign_spec(const std::string& out_dir);

}  // namespace dangerfield::sim
