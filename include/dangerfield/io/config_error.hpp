// Errors in user-supplied files (robot YAML, URDF, scenarios, JSON input).
#pragma once

#include <stdexcept>
#include <string>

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

/// Names the file, the line (0 if unknown), the element or key, and what was
/// expected: "robots/x.yaml:12: links[2].from: no frame 'link_9' in ...".
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string file, int line, std::string element, const std::string& message)
      : std::runtime_error(format(file, line, element, message)),
        file_(std::move(file)),
        line_(line),
        element_(std::move(element)) {}

  const std::string& file() const noexcept { return file_; }
  int line() const noexcept { return line_; }
  const std::string& element() const noexcept { return element_; }

 private:
  static std::string format(const std::string& file, int line, const std::string& element,
                            const std::string& message) {
    // Appends only: GCC 12 warns falsely (-Wrestrict) on chains of operator+.
    // A path or key from the user is cut too (a hostile one may be megabytes).
    const auto cut = [](const std::string& t) {
      return t.size() <= 256 ? t : t.substr(0, 256) + "...";
    };
    std::string s = cut(file);
    if (line > 0) s.append(":").append(std::to_string(line));
    if (!element.empty()) s.append(": ").append(cut(element));
    s.append(": ").append(message);
    return s;
  }
  std::string file_;
  int line_;
  std::string element_;
};

}  // namespace dangerfield::io
