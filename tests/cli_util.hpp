// Running the dangerfield binary from tests: exit code, stdout and stderr.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace dangerfield::testing {

struct CliResult {
  int exit_code;
  std::string out;
  std::string err;
};

/// Runs `dangerfield ARGS` (a shell-quoted string), feeding `input` on stdin.
inline CliResult run_cli(const std::string& args, const std::string& input = "") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path();
  const std::string tag = std::to_string(::getpid()) + "_" + std::to_string(std::rand());
  const fs::path in = dir / ("df_in_" + tag), out = dir / ("df_out_" + tag),
                 err = dir / ("df_err_" + tag);
  std::ofstream(in) << input;
  const std::string cmd = std::string(DANGERFIELD_CLI) + " " + args + " <" + in.string() + " >" +
                          out.string() + " 2>" + err.string();
  const int status = std::system(cmd.c_str());
  const auto slurp = [](const fs::path& p) {
    std::ifstream f(p);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
  };
  CliResult r{WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
  fs::remove(in);
  fs::remove(out);
  fs::remove(err);
  return r;
}

}  // namespace dangerfield::testing
