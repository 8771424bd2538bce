#include "io/yaml_map.hpp"

#include <yaml-cpp/eventhandler.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <utility>
#include <vector>

#include "dangerfield/io/text_file.hpp"

namespace dangerfield::io {
namespace {

const char* kind_of(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Null:
      return "null";
    case YAML::NodeType::Scalar:
      return "a scalar";
    case YAML::NodeType::Sequence:
      return "a sequence";
    case YAML::NodeType::Map:
      return "a mapping";
    default:
      return "nothing";
  }
}

[[noreturn]] void type_error(const std::string& file, const YAML::Node& node,
                             const std::string& path, const std::string& expected) {
  std::string got = kind_of(node);
  if (node.IsScalar()) got += " " + excerpt(node.Scalar());
  throw ConfigError(file, line_of(node), path, "expected " + expected + ", got " + got);
}

// Where the parser starts each document (the first two), and how many nodes
// the first has once its aliases are expanded: each anchored node's expanded
// size is kept, so an alias adds it in one step (a "billion laughs" file is
// measured in the time it takes to parse, not to walk). An alias inside the
// node it names (`a: &a [*a]`) makes yaml-cpp build a cycle, which no count
// bounds: it is refused where it stands.
struct DocumentStarts : YAML::EventHandler {
  int count = 0;
  YAML::Mark first, second;
  long expanded = 0;           // nodes so far, saturating above kMaxYamlNodes
  YAML::Mark too_many;         // where `expanded` first passed kMaxYamlNodes
  std::vector<long> anchored;  // expanded size by anchor id
  std::vector<std::pair<YAML::anchor_t, long>> open;  // containers: anchor, size so far
  bool cycle = false;                                 // an alias inside its own anchor's node
  YAML::Mark cycle_at;                                // the first such alias

  void OnDocumentStart(const YAML::Mark& mark) override {
    (count == 0 ? first : second) = mark;
    ++count;
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t anchor) override { node(mark, anchor, 1); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    const bool inside =
        std::any_of(open.begin(), open.end(), [&](const auto& o) { return o.first == anchor; });
    if (inside && !cycle) cycle_at = mark;
    cycle = cycle || inside;
    node(mark, 0, anchor < anchored.size() ? anchored[anchor] : 1);
  }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                const std::string&) override {
    node(mark, anchor, 1);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                       YAML::EmitterStyle::value) override {
    start(mark, anchor);
  }
  void OnSequenceEnd() override { end(); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                  YAML::EmitterStyle::value) override {
    start(mark, anchor);
  }
  void OnMapEnd() override { end(); }

 private:
  static long add(long a, long b) { return std::min(a + b, kMaxYamlNodes + 1); }
  void count_nodes(const YAML::Mark& mark, long n) {
    if (count != 1) return;  // the first document only
    const bool below = expanded <= kMaxYamlNodes;
    expanded = add(expanded, n);
    if (below && expanded > kMaxYamlNodes) too_many = mark;
  }
  void record(YAML::anchor_t anchor, long size) {
    if (anchor == 0) return;
    if (anchored.size() <= anchor) anchored.resize(anchor + 1, 1);
    anchored[anchor] = size;
  }
  void node(const YAML::Mark& mark, YAML::anchor_t anchor, long size) {
    count_nodes(mark, size);
    record(anchor, size);
    if (!open.empty()) open.back().second = add(open.back().second, size);
  }
  void start(const YAML::Mark& mark, YAML::anchor_t anchor) {
    count_nodes(mark, 1);
    open.emplace_back(anchor, 1);
  }
  void end() {
    if (open.empty()) return;
    const auto [anchor, size] = open.back();
    open.pop_back();
    record(anchor, size);
    if (!open.empty()) open.back().second = add(open.back().second, size);
  }
};

// Every mapping's keys once and no nesting deeper than kMaxYamlDepth. (The
// expanded size is bounded before: DocumentStarts counts at least as many
// nodes as this walk visits.)
void check_tree(const std::string& file, const YAML::Node& node, const std::string& path,
                int depth) {
  if (!node.IsMap() && !node.IsSequence()) return;
  if (depth > kMaxYamlDepth)
    throw ConfigError(file, line_of(node), path,
                      "nested deeper than " + std::to_string(kMaxYamlDepth) + " levels");
  if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i)
      check_tree(file, node[i], path + "[" + std::to_string(i) + "]", depth + 1);
    return;
  }
  std::map<std::string, int> lines;
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string key = it->first.IsScalar() ? it->first.Scalar() : "";
    const std::string child = path.empty() ? key : path + "." + key;
    if (!it->first.IsScalar())
      throw ConfigError(file, line_of(it->first), path, "expected a plain key, got a structure");
    const auto [at, inserted] = lines.emplace(key, line_of(it->first));
    if (!inserted)
      throw ConfigError(file, line_of(it->first), child,
                        "duplicate key (first at line " + std::to_string(at->second) +
                            "); each key may appear once");
    check_tree(file, it->second, child, depth + 1);
  }
}

}  // namespace

YAML::Node load_yaml_text(const std::string& text, const std::string& file) {
  if (text.size() > kMaxYamlBytes)
    throw ConfigError(file, 0, "",
                      "the file is " + std::to_string(text.size()) + " bytes; the limit is " +
                          std::to_string(kMaxYamlBytes) + " bytes");
  // The first document, then the start of a second one if any. Not
  // YAML::LoadAll: yaml-cpp 0.7 loops for ever, allocating, on a stray ","
  // (jbeder/yaml-cpp#1040); its parser then starts empty documents at the
  // same place again and again, which the counter below sees.
  YAML::Node root;
  DocumentStarts starts;
  try {
    root = YAML::Load(text);
    std::istringstream in(text);
    YAML::Parser parser(in);
    for (int i = 0; i < 2 && parser.HandleNextDocument(starts); ++i) {
    }
  } catch (const YAML::Exception& e) {
    throw ConfigError(file, e.mark.line >= 0 ? e.mark.line + 1 : 0, "",
                      "YAML syntax: " + excerpt(e.msg, 120, false));
  }
  if (starts.count > 1 && starts.second.pos == starts.first.pos)
    throw ConfigError(file, starts.first.line + 1, "",
                      "YAML syntax: cannot parse from " +
                          excerpt(text.substr(static_cast<std::size_t>(starts.first.pos), 20)) +
                          "; expected a mapping of keys");
  if (starts.count > 1)
    throw ConfigError(file, starts.second.line + 1, "",
                      "a second YAML document; expected one document per file");
  if (starts.cycle)
    throw ConfigError(file, starts.cycle_at.line + 1, "",
                      "an alias inside the node its anchor names (a cycle); expected each alias "
                      "after its anchored node ends");
  if (starts.expanded > kMaxYamlNodes)
    throw ConfigError(file, starts.too_many.line + 1, "",
                      "more than " + std::to_string(kMaxYamlNodes) +
                          " nodes once aliases are expanded; expected a smaller file");
  check_tree(file, root, "", 0);
  return root;
}

YAML::Node load_yaml_file(const std::string& path) {
  return load_yaml_text(read_text_file(path, kMaxYamlBytes), path);
}

double as_double(const std::string& file, const YAML::Node& node, const std::string& path) {
  if (!node.IsScalar()) type_error(file, node, path, "a number");
  double v = 0.0;
  if (!YAML::convert<double>::decode(node, v)) type_error(file, node, path, "a number");
  if (!std::isfinite(v)) type_error(file, node, path, "a finite number");
  return v;
}

int as_int(const std::string& file, const YAML::Node& node, const std::string& path) {
  if (!node.IsScalar()) type_error(file, node, path, "an integer");
  int v = 0;
  if (!YAML::convert<int>::decode(node, v)) type_error(file, node, path, "an integer");
  return v;
}

bool as_bool(const std::string& file, const YAML::Node& node, const std::string& path) {
  bool v = false;
  if (!node.IsScalar() || !YAML::convert<bool>::decode(node, v))
    type_error(file, node, path, "true or false");
  return v;
}

std::string as_string(const std::string& file, const YAML::Node& node, const std::string& path) {
  if (!node.IsScalar()) type_error(file, node, path, "a string");
  return node.Scalar();
}

std::vector<double> as_doubles(const std::string& file, const YAML::Node& node,
                               const std::string& path, int size) {
  const std::string expected =
      size < 0 ? "a list of numbers" : "a list of " + std::to_string(size) + " numbers";
  if (!node.IsSequence()) type_error(file, node, path, expected);
  if (size >= 0 && static_cast<int>(node.size()) != size)
    throw ConfigError(file, line_of(node), path,
                      "expected " + expected + ", got " + std::to_string(node.size()));
  std::vector<double> out;
  for (std::size_t i = 0; i < node.size(); ++i)
    out.push_back(as_double(file, node[i], path + "[" + std::to_string(i) + "]"));
  return out;
}

Eigen::Vector3d as_vec3(const std::string& file, const YAML::Node& node, const std::string& path) {
  const std::vector<double> v = as_doubles(file, node, path, 3);
  return {v[0], v[1], v[2]};
}

YamlMap::YamlMap(std::string file, YAML::Node node, std::string path)
    : file_(std::move(file)), node_(std::move(node)), path_(std::move(path)) {
  if (!node_.IsMap()) type_error(file_, node_, path_.empty() ? "(document)" : path_, "a mapping");
}

std::string YamlMap::child(const std::string& key) const {
  if (key.empty()) return path_;  // the mapping itself
  return path_.empty() ? key : path_ + "." + key;
}

ConfigError YamlMap::error(const std::string& key, const std::string& message) const {
  const YAML::Node n = node_[key];
  return ConfigError(file_, n ? line_of(n) : line_of(node_), child(key), message);
}

void YamlMap::fail(const std::string& key, const std::string& message) const {
  throw error(key, message);
}

bool YamlMap::has(const std::string& key) {
  known_.insert(key);
  return static_cast<bool>(node_[key]);
}

YAML::Node YamlMap::required(const std::string& key) {
  known_.insert(key);
  YAML::Node n = node_[key];
  if (!n) throw ConfigError(file_, line_of(node_), child(key), "required key is missing");
  return n;
}

YAML::Node YamlMap::optional(const std::string& key) {
  known_.insert(key);
  return node_[key];
}

double YamlMap::get_double(const std::string& key) {
  return as_double(file_, required(key), child(key));
}
double YamlMap::get_double(const std::string& key, double fallback) {
  return has(key) ? as_double(file_, node_[key], child(key)) : fallback;
}
int YamlMap::get_int(const std::string& key) { return as_int(file_, required(key), child(key)); }
int YamlMap::get_int(const std::string& key, int fallback) {
  return has(key) ? as_int(file_, node_[key], child(key)) : fallback;
}
bool YamlMap::get_bool(const std::string& key, bool fallback) {
  return has(key) ? as_bool(file_, node_[key], child(key)) : fallback;
}
std::string YamlMap::get_string(const std::string& key) {
  return as_string(file_, required(key), child(key));
}
std::string YamlMap::get_string(const std::string& key, const std::string& fallback) {
  return has(key) ? as_string(file_, node_[key], child(key)) : fallback;
}
Eigen::Vector3d YamlMap::get_vec3(const std::string& key) {
  return as_vec3(file_, required(key), child(key));
}
Eigen::Vector3d YamlMap::get_vec3(const std::string& key, const Eigen::Vector3d& fallback) {
  return has(key) ? as_vec3(file_, node_[key], child(key)) : fallback;
}

YamlMap YamlMap::map(const std::string& key) { return {file_, required(key), child(key)}; }

std::vector<YAML::Node> YamlMap::seq(const std::string& key) {
  const YAML::Node n = required(key);
  if (!n.IsSequence()) type_error(file_, n, child(key), "a list");
  return {n.begin(), n.end()};
}

void YamlMap::finish() const {
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    const std::string key = it->first.Scalar();
    if (known_.count(key) != 0) continue;
    std::string allowed;
    for (const std::string& k : known_) allowed += (allowed.empty() ? "" : ", ") + k;
    throw ConfigError(file_, line_of(it->first), child(key),
                      "unknown key; expected one of: " + allowed);
  }
}

}  // namespace dangerfield::io
