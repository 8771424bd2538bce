// Setup-time parameter checks: a dangerfield::Error at KEY, "expected WHAT[, got VALUE]".
#pragma once

#include <sstream>
#include <string>

#include "dangerfield/error.hpp"

namespace dangerfield::detail {

/// A parameter: KEY as its file names it, CONTEXT the element it is in
/// ("waypoint 2 (pick)"; empty at the top level).
inline void require_in(bool ok, const std::string& context, const std::string& key,
                       const std::string& expected) {
  if (!ok) throw Error(key, "expected " + expected, context);
}

inline void require_in(bool ok, const std::string& context, const std::string& key,
                       const std::string& expected, double got) {
  if (ok) return;
  std::ostringstream s;
  s << "expected " << expected << ", got " << got;
  throw Error(key, s.str(), context);
}

/// A parameter at the top level.
inline void require(bool ok, const std::string& key, const std::string& expected) {
  require_in(ok, {}, key, expected);
}

inline void require(bool ok, const std::string& key, const std::string& expected, double got) {
  require_in(ok, {}, key, expected, got);
}

}  // namespace dangerfield::detail
