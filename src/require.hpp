// Setup-time parameter checks: a dangerfield::Error at KEY, "expected WHAT[, got VALUE]".
#pragma once

#include <sstream>
#include <string>

#include "dangerfield/error.hpp"

namespace dangerfield::detail {

inline void require(bool ok, const std::string& key, const std::string& expected) {
  if (!ok) throw Error(key, "expected " + expected);
}

inline void require(bool ok, const std::string& key, const std::string& expected, double got) {
  if (ok) return;
  std::ostringstream s;
  s << "expected " << expected << ", got " << got;
  throw Error(key, s.str());
}

/// The same for a parameter inside a list: CONTEXT names the element
/// ("waypoint 2 (pick)"), KEY the parameter as its file names it.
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

}  // namespace dangerfield::detail
