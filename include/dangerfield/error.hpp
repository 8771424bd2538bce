// The one error type of the library: every complaint about an input (a
// parameter, a robot description, a file) is a dangerfield::Error with its
// parts as fields, so that a caller (the file readers, the CLI, a binding)
// reads them instead of parsing the message. Thrown at setup and validation
// only; the real-time paths return a status instead.
#pragma once

#include <stdexcept>
#include <string>

namespace dangerfield {

/// what(): "[FILE[:LINE]: ][CONTEXT ]KEY: EXPECTED". Derived from
/// std::invalid_argument: it is always the caller's input that is wrong.
/// (Environmental failures, a file that cannot be written, stay
/// std::runtime_error / std::system_error.)
class Error : public std::invalid_argument {
 public:
  /// A parameter: KEY is its name ("df_sup"), EXPECTED what it must be and
  /// what it was ("expected a finite value > 0, got -1"), CONTEXT where it is
  /// when not at the top ("waypoint 2 (pick)").
  Error(std::string key, std::string expected, std::string context = {})
      : Error({}, 0, std::move(key), std::move(expected), std::move(context)) {}
  /// In a file: line 0 when unknown, KEY the element's path ("links[2].from";
  /// "" for the file itself).
  Error(std::string file, int line, std::string key, std::string expected, std::string context = {})
      : std::invalid_argument(format(file, line, context, key, expected)),
        file_(std::move(file)),
        line_(line),
        key_(std::move(key)),
        expected_(std::move(expected)),
        context_(std::move(context)) {}

  const std::string& file() const noexcept { return file_; }
  int line() const noexcept { return line_; }
  const std::string& key() const noexcept { return key_; }
  const std::string& expected() const noexcept { return expected_; }
  const std::string& context() const noexcept { return context_; }

 private:
  static std::string format(const std::string& file, int line, const std::string& context,
                            const std::string& key, const std::string& expected) {
    // Appends only: GCC 12 warns falsely (-Wrestrict) on chains of operator+.
    // A path or key from the user is cut too (a hostile one may be megabytes).
    const auto cut = [](const std::string& t) {
      return t.size() <= 256 ? t : t.substr(0, 256).append("...");
    };
    std::string s = cut(file);
    if (line > 0) s.append(":").append(std::to_string(line));
    std::string name = cut(context);
    if (!key.empty()) name.append(name.empty() ? "" : " ").append(cut(key));
    if (!name.empty()) s.append(s.empty() ? "" : ": ").append(name);
    s.append(s.empty() ? "" : ": ").append(expected);
    return s;
  }
  std::string file_;
  int line_;
  std::string key_;
  std::string expected_;
  std::string context_;
};

}  // namespace dangerfield
