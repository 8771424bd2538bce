// Errors in user-supplied files (robot YAML, URDF, scenarios, JSON input).
#pragma once

#include <stdexcept>
#include <string>

namespace dangerfield::io {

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
    std::string s = file;
    if (line > 0) s.append(":").append(std::to_string(line));
    if (!element.empty()) s.append(": ").append(element);
    s.append(": ").append(message);
    return s;
  }
  std::string file_;
  int line_;
  std::string element_;
};

}  // namespace dangerfield::io
