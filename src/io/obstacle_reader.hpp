// One reader of obstacle entries for every file format: eval's JSON, and the
// static obstacles of scenario and cell files (YAML). The format supplies
// typed access to one entry's keys (with its own file:line:key errors); the
// reader holds the types, their keys and their ranges.
#pragma once

#include <filesystem>
#include <initializer_list>
#include <string>

#include "dangerfield/io/config_error.hpp"
#include "dangerfield/obstacle.hpp"

namespace dangerfield::io {

/// The keys of one obstacle entry, as its file format reads them. Each getter
/// reads a required key and fails (file, line, key) if it is missing or of
/// the wrong type.
class ObstacleFields {
 public:
  virtual ~ObstacleFields() = default;
  virtual bool has(const char* key) = 0;
  virtual std::string text(const char* key) = 0;
  virtual double number(const char* key) = 0;
  virtual Vec3 vec3(const char* key) = 0;
  /// Rejects every key of the entry but `type`, `allowed` and the format's own.
  virtual void only(std::initializer_list<const char*> allowed) = 0;
  /// The error at `key` of this entry ("" for the entry), with its file and line.
  virtual ConfigError error(const char* key, const std::string& what) const = 0;
  [[noreturn]] void fail(const char* key, const std::string& what) const { throw error(key, what); }
};

/// The type names read_obstacle() accepts, for messages: "point, segment,
/// triangle, sphere, capsule, box or mesh".
std::string obstacle_type_list(const char* last_alternative = nullptr);

/// Reads one obstacle of `type` (as obstacle_type_list()); a mesh's file is
/// relative to `base_dir` and loaded into `meshes` (nullptr: a mesh is
/// refused); `other_type` names a type the caller reads itself, for the
/// message of an unknown one. Setup only.
Obstacle read_obstacle(ObstacleFields& entry, const std::string& type, MeshStore* meshes,
                       const std::filesystem::path& base_dir, const char* other_type = nullptr);

}  // namespace dangerfield::io
