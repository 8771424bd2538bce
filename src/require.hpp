// Setup-time parameter checks: std::invalid_argument "NAME: expected WHAT, got VALUE".
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace dangerfield::detail {

inline void require(bool ok, const std::string& name, const std::string& expected) {
  if (!ok) throw std::invalid_argument(name + ": expected " + expected);
}

inline void require(bool ok, const std::string& name, const std::string& expected, double got) {
  if (ok) return;
  std::ostringstream s;
  s << name << ": expected " << expected << ", got " << got;
  throw std::invalid_argument(s.str());
}

}  // namespace dangerfield::detail
