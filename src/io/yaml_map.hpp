// Strict reading of YAML mappings: every key typed and checked, unknown keys
// rejected, every error with file, line and the key's path.
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <set>
#include <string>
#include <vector>

#include "dangerfield/io/config_error.hpp"

namespace dangerfield::io {

/// 1-based line of a node (0 when yaml-cpp does not know it).
inline int line_of(const YAML::Node& node) {
  const int line = node.Mark().line;
  return line >= 0 ? line + 1 : 0;
}

/// The largest YAML file read (bytes): yaml-cpp needs ~80 times a file's size
/// in memory, so a larger one is refused before it is parsed.
constexpr std::size_t kMaxYamlBytes = std::size_t{4} << 20;
/// Mappings and sequences nested deeper than this are refused.
constexpr int kMaxYamlDepth = 64;
/// Nodes in a file once its aliases are expanded: a few aliases of aliases
/// ("billion laughs") must not make the readers walk 10^9 nodes.
constexpr long kMaxYamlNodes = 1L << 22;

/// Loads a YAML file of one document: a file that cannot be read, is larger
/// than kMaxYamlBytes, has a syntax error, a second document, a key twice in
/// one mapping, nesting deeper than kMaxYamlDepth or more than kMaxYamlNodes
/// nodes (aliases expanded) is a ConfigError with the
/// line (both lines for a duplicate key).
YAML::Node load_yaml_file(const std::string& path);
/// The same checks on text already read (`file` names it in messages).
YAML::Node load_yaml_text(const std::string& text, const std::string& file);

/// A typed scalar or sequence read from a node, failing with file:line: path.
double as_double(const std::string& file, const YAML::Node& node, const std::string& path);
int as_int(const std::string& file, const YAML::Node& node, const std::string& path);
bool as_bool(const std::string& file, const YAML::Node& node, const std::string& path);
std::string as_string(const std::string& file, const YAML::Node& node, const std::string& path);
std::vector<double> as_doubles(const std::string& file, const YAML::Node& node,
                               const std::string& path, int size = -1);
Eigen::Vector3d as_vec3(const std::string& file, const YAML::Node& node, const std::string& path);

/// View of one YAML mapping. Call finish() when done: keys never asked for
/// are reported as unknown, with the keys that are allowed.
class YamlMap {
 public:
  YamlMap(std::string file, YAML::Node node, std::string path);

  bool has(const std::string& key);
  /// The child node; throws if missing.
  YAML::Node required(const std::string& key);
  /// The child node or an undefined node (marks the key as known either way).
  YAML::Node optional(const std::string& key);

  double get_double(const std::string& key);
  double get_double(const std::string& key, double fallback);
  int get_int(const std::string& key);
  int get_int(const std::string& key, int fallback);
  bool get_bool(const std::string& key, bool fallback);
  std::string get_string(const std::string& key);
  std::string get_string(const std::string& key, const std::string& fallback);
  Eigen::Vector3d get_vec3(const std::string& key);
  Eigen::Vector3d get_vec3(const std::string& key, const Eigen::Vector3d& fallback);
  YamlMap map(const std::string& key);
  std::vector<YAML::Node> seq(const std::string& key);

  /// Path of a child key, for messages ("links[2].from"); "" is the mapping.
  std::string child(const std::string& key) const;
  const std::string& file() const noexcept { return file_; }
  const YAML::Node& node() const noexcept { return node_; }
  int line() const { return line_of(node_); }
  /// The ConfigError at the key's line ("" for the mapping itself).
  ConfigError error(const std::string& key, const std::string& message) const;
  /// Throws error(key, message).
  [[noreturn]] void fail(const std::string& key, const std::string& message) const;

  void finish() const;

 private:
  std::string file_;
  YAML::Node node_;
  std::string path_;
  std::set<std::string> known_;
};

}  // namespace dangerfield::io
