// Strict reading of JSON values, shared by the eval query and the skeleton
// stream: every error names the source, line (0 if none) and key.
#pragma once

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "dangerfield/io/config_error.hpp"

namespace dangerfield::io {

/// A finite number, or ConfigError(source, line, key, what was expected).
inline double json_number(const nlohmann::json& j, const std::string& source, int line,
                          const std::string& key) {
  if (!j.is_number())
    throw ConfigError(source, line, key, "expected a number, got " + std::string(j.type_name()));
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw ConfigError(source, line, key, "expected a finite number");
  return v;
}

}  // namespace dangerfield::io
