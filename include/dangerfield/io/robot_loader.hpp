// Loading a robot from a URDF plus a YAML side file (setup only, not real-time).
//
// The YAML side file (docs/formats.md, "Robots") names the URDF, the tool
// frame, the wire-model links with their radii, and completes or overrides the
// URDF's joint limits (accelerations are not in URDF and must be given).
#pragma once

#include <string>
#include <vector>

#include "dangerfield/io/config_error.hpp"
#include "dangerfield/robot_model.hpp"

namespace dangerfield::io {

/// Directory of the shipped robots: $DANGERFIELD_ROBOTS_DIR if set, else
/// data_file("robots") (resources.hpp: relative to the install).
std::string robots_dir();

/// Names of the shipped robots (sub-directories of robots_dir() holding NAME.yaml).
std::vector<std::string> shipped_robots();

/// A shipped robot's name ("irb140") or a path to a YAML side file -> the
/// YAML path. Throws ConfigError when neither exists.
std::string resolve_robot(const std::string& name_or_path);

/// Loads and validates the robot. Throws ConfigError naming the file, line,
/// element and what was expected.
RobotModel load_robot(const std::string& name_or_path);

}  // namespace dangerfield::io
