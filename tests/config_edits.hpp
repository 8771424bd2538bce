// Config-file error tests: edit a file, load the copy, check the message.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "dangerfield/io/config_error.hpp"
#include "test_util.hpp"

namespace dangerfield::testing {

/// Edits of one config file, each loaded from a temporary copy: the
/// ConfigError's message must name that copy and say `what`.
struct ConfigEdits {
  std::string file;       ///< The file edited.
  std::string temp_name;  ///< Its copy, next to it (paths relative to the file still resolve).
  std::function<void(const std::string&)> load;

  std::string temp_path() const {
    return (std::filesystem::path(file).parent_path() / ("." + temp_name)).string();
  }
  /// The message for `file` with its first `from` replaced by `to` ("no error" if none).
  std::string error_of(const std::string& from, const std::string& to) const {
    std::string text = read_file(file);
    const auto pos = text.find(from);
    if (pos == std::string::npos) return "the test's pattern is not in the file: " + from;
    text.replace(pos, from.size(), to);
    std::ofstream(temp_path()) << text;
    std::string message = "no error";
    try {
      load(temp_path());
    } catch (const io::ConfigError& e) {
      message = e.what();
    }
    std::filesystem::remove(temp_path());
    return message;
  }
  void expect(const std::string& from, const std::string& to, const std::string& what) const {
    const std::string e = error_of(from, to);
    EXPECT_NE(e.find(temp_path() + ":"), std::string::npos) << e;
    EXPECT_NE(e.find(what), std::string::npos) << "got: " << e << "\nwanted: " << what;
  }
};

}  // namespace dangerfield::testing
