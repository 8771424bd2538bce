// Reading a user's text input with a size limit: a device, a huge file or an
// endless stream is refused with a clear error instead of filling memory.
#pragma once

#include <cstddef>
#include <filesystem>
#include <fstream>
#include <istream>
#include <string>

#include "dangerfield/io/config_error.hpp"

namespace dangerfield::io {

/// Reads `in` to its end, at most max_bytes; more is a ConfigError naming
/// `name` and the limit. Setup only (allocates).
inline std::string read_limited(std::istream& in, std::size_t max_bytes, const std::string& name) {
  std::string text;
  char chunk[65536];
  while (in) {
    in.read(chunk, sizeof chunk);
    const auto n = static_cast<std::size_t>(in.gcount());
    if (text.size() + n > max_bytes)
      throw ConfigError(name, 0, "",
                        "larger than the limit of " + std::to_string(max_bytes) + " bytes");
    text.append(chunk, n);
  }
  return text;
}

/// Reads a regular file of at most max_bytes (ConfigError otherwise: a
/// directory, a device or a pipe, which could block or never end, is refused).
inline std::string read_text_file(const std::string& path, std::size_t max_bytes) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw ConfigError(path, 0, "", "cannot open file");
  if (!std::filesystem::is_regular_file(path, ec))
    throw ConfigError(path, 0, "", "not a regular file (a directory, device or pipe)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path, 0, "", "cannot open file");
  return read_limited(in, max_bytes, path);
}

}  // namespace dangerfield::io
