// What the campaign's files share (not installed).
#pragma once

#include <string>

namespace dangerfield::sim {

/// The shortest text that reads back as exactly v ("0.1", "1e-05"; .inf, .nan as YAML).
std::string shortest(double v);
/// Writes a file whole or not at all (a temporary file renamed over it).
void write_file_atomically(const std::string& path, const std::string& text);

}  // namespace dangerfield::sim
