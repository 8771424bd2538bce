// Errors in user-supplied files (robot YAML, URDF, scenarios, JSON input).
#pragma once

#include <string>

#include "dangerfield/error.hpp"

namespace dangerfield::io {

/// A user's value for a message: quoted, with control and non-ASCII bytes as
/// \xNN, cut to its first max_chars characters with its full size after it,
/// so that a message never repeats a whole file or a hostile value. Without
/// the quotes for a library's message that quotes the value itself.
inline std::string excerpt(const std::string& value, std::size_t max_chars = 40,
                           bool quoted = true) {
  static const char* hex = "0123456789abcdef";
  std::string out = quoted ? "'" : "";
  std::size_t shown = 0;
  for (const char ch : value) {
    if (shown == max_chars) break;
    const auto c = static_cast<unsigned char>(ch);
    if (c >= 0x20 && c < 0x7f && c != '\\') {
      out += static_cast<char>(c);
    } else {
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    }
    ++shown;
  }
  if (quoted) out += "'";
  if (value.size() > max_chars) out += "... (" + std::to_string(value.size()) + " bytes)";
  return out;
}

/// An Error in a user's file, named by the file, the line (0 if unknown),
/// the element or key and what was expected:
/// "robots/x.yaml:12: links[2].from: no frame 'link_9' in ...".
class ConfigError : public Error {
 public:
  ConfigError(std::string file, int line, std::string element, std::string message)
      : Error(std::move(file), line, std::move(element), std::move(message)) {}
  const std::string& element() const noexcept { return key(); }
};

}  // namespace dangerfield::io
