// Where the project's data is found at run time: the shipped robots, the
// scenarios, the plot scripts and the replay viewer's page. An installed
// program finds them relative to its install; a program of the build tree
// finds them in the source and build trees. Setup only.
#pragma once

#include <string>

namespace dangerfield::io {

/// The data directory (robots/, scenarios/, scripts/, viewer/), the first of:
///  1. $DANGERFIELD_DATA_DIR, if set;
///  2. PREFIX/share/dangerfield beside the running program, if it runs from
///     PREFIX/bin (an installed program, wherever the install was moved);
///  3. the directory set by set_data_dir_fallback(), if it exists (the
///     Python module, whose program is the interpreter, sets its own);
///  4. the data directory of the install this library was configured for
///     (CMAKE_INSTALL_PREFIX/share/dangerfield), if it exists;
///  5. the source tree, if the running program is inside the build tree.
/// Throws dangerfield::Error naming the places tried when none exists. (A
/// program of another project that links the library: CMake's
/// find_package(dangerfield) sets dangerfield_DATA_DIR to the install's.)
std::string data_dir();

/// Sets step 3 of data_dir() ("" clears it). Setup only, not thread-safe.
void set_data_dir_fallback(std::string dir);

/// A file of the data: data_dir() + "/" + relative; the viewer's page
/// ("viewer/replay_template.html") is built, so in the build tree it is the
/// build tree's.
std::string data_file(const std::string& relative);

}  // namespace dangerfield::io
