#include "dangerfield/io/resources.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <system_error>

#include "dangerfield/error.hpp"

#if !defined(DANGERFIELD_INSTALL_DATA_DIR) || !defined(DANGERFIELD_SOURCE_DATA_DIR) || \
    !defined(DANGERFIELD_BUILD_DIR)
#error \
    "the build defines DANGERFIELD_INSTALL_DATA_DIR, DANGERFIELD_SOURCE_DATA_DIR, DANGERFIELD_BUILD_DIR"
#endif

namespace dangerfield::io {
namespace fs = std::filesystem;
namespace {

fs::path running_program() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe;
}

// Both as the file system resolves them (a symlink in either path).
bool inside(const fs::path& file, const fs::path& dir) {
  std::error_code ec;
  const fs::path f = fs::weakly_canonical(file, ec), d = fs::weakly_canonical(dir, ec);
  const auto [end, _] = std::mismatch(d.begin(), d.end(), f.begin(), f.end());
  return end == d.end();
}

std::string& fallback_dir() {
  static std::string dir;
  return dir;
}

}  // namespace

void set_data_dir_fallback(std::string dir) { fallback_dir() = std::move(dir); }

std::string data_dir() {
  std::error_code ec;
  if (const char* env = std::getenv("DANGERFIELD_DATA_DIR"); env != nullptr && *env != '\0')
    return env;
  const fs::path exe = running_program();
  if (!exe.empty() && exe.parent_path().filename() == "bin") {
    const fs::path beside = exe.parent_path().parent_path() / "share" / "dangerfield";
    if (fs::is_directory(beside, ec)) return beside.string();
  }
  if (!fallback_dir().empty() && fs::is_directory(fallback_dir(), ec)) return fallback_dir();
  if (fs::is_directory(DANGERFIELD_INSTALL_DATA_DIR, ec)) return DANGERFIELD_INSTALL_DATA_DIR;
  if (!exe.empty() && inside(exe, DANGERFIELD_BUILD_DIR)) return DANGERFIELD_SOURCE_DATA_DIR;
  throw Error("data directory",
              "expected $DANGERFIELD_DATA_DIR, PREFIX/share/dangerfield beside the program "
              "(PREFIX/bin), or " DANGERFIELD_INSTALL_DATA_DIR "; none exists");
}

std::string data_file(const std::string& relative) {
  const std::string dir = data_dir();
  // The built page of the build tree lives in the build tree.
  if (dir == DANGERFIELD_SOURCE_DATA_DIR && relative.rfind("viewer/", 0) == 0)
    return std::string(DANGERFIELD_BUILD_DIR) + "/" + relative;
  return dir + "/" + relative;
}

}  // namespace dangerfield::io
