#include "dangerfield/io/robot_loader.hpp"

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "dangerfield/io/mesh_loader.hpp"
#include "dangerfield/io/resources.hpp"
#include "dangerfield/io/text_file.hpp"
#include "io/yaml_map.hpp"

namespace dangerfield::io {
namespace fs = std::filesystem;
namespace {

constexpr double kDeg = M_PI / 180.0;

// Collects urdfdom's console messages while it parses, so that they end up in
// our exception instead of on stderr.
class CapturingOutput : public console_bridge::OutputHandler {
 public:
  CapturingOutput() { console_bridge::useOutputHandler(this); }
  ~CapturingOutput() override { console_bridge::restorePreviousOutputHandler(); }
  CapturingOutput(const CapturingOutput&) = delete;
  CapturingOutput& operator=(const CapturingOutput&) = delete;
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN)
      text_ += (text_.empty() ? "" : "; ") + text;
  }
  const std::string& text() const { return text_; }

 private:
  std::string text_;
};

// A URDF of at most 4 MiB (a real one is a few kB to a few hundred kB).
std::string read_text(const std::string& path) {
  return read_text_file(path, std::size_t{4} << 20);
}

// 1-based line of <tag ... name="name" in an XML text, 0 if not found.
int xml_line(const std::string& text, const std::string& tag, const std::string& name) {
  std::string escaped;
  for (char c : name) {
    if (std::string("\\^$.|?*+()[]{}").find(c) != std::string::npos) escaped += '\\';
    escaped += c;
  }
  const std::regex re("<" + tag + "\\b[^>]*\\bname\\s*=\\s*[\"']" + escaped + "[\"']");
  std::smatch m;
  if (!std::regex_search(text, m, re)) return 0;
  const auto pos = static_cast<std::size_t>(m.position(0));
  return 1 +
         static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(pos), '\n'));
}

Eigen::Isometry3d to_isometry(const urdf::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Vec3(p.position.x, p.position.y, p.position.z);
  t.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  return t;
}

Eigen::Isometry3d xyz_rpy(const Vec3& xyz, const Vec3& rpy) {
  // URDF convention: fixed-axis roll (x), pitch (y), yaw (z): R = Rz Ry Rx.
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = xyz;
  t.linear() = rotation_rpy(rpy);
  return t;
}

std::string join(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

// Limits of one joint as read so far, with where each came from.
struct LimitSource {
  bool has_position = false, has_velocity = false, has_acceleration = false;
  JointLimits limits{0, 0, 0, 0};
  std::string file;
  int line = 0;
};

// Reads joints.NAME from the YAML into `src` (overriding the URDF's values).
void read_yaml_limits(YamlMap m, bool revolute, LimitSource& src) {
  const auto pick = [&](const char* si, const char* deg, bool is_pair, double* out) {
    const bool has_si = m.has(si), has_deg = m.has(deg);
    if (has_si && has_deg)
      m.fail(deg, std::string("give either '") + si + "' or '" + deg + "', not both");
    if (has_deg && !revolute)
      m.fail(deg, "degrees are for revolute joints; use '" + std::string(si) + "'");
    if (!has_si && !has_deg) return false;
    const char* key = has_si ? si : deg;
    const double scale = has_si ? 1.0 : kDeg;
    if (is_pair) {
      const auto v = as_doubles(m.file(), m.optional(key), m.child(key), 2);
      out[0] = v[0] * scale;
      out[1] = v[1] * scale;
      if (!(out[0] < out[1]))
        m.fail(key, "position limits out of order: expected [lower, upper] with lower < upper");
    } else {
      out[0] = as_double(m.file(), m.optional(key), m.child(key)) * scale;
      if (!(out[0] > 0.0)) m.fail(key, "expected a limit > 0");
    }
    src.file = m.file();
    src.line = line_of(m.optional(key));
    return true;
  };
  double pos[2];
  if (pick("position", "position_deg", true, pos)) {
    src.limits.lower = pos[0];
    src.limits.upper = pos[1];
    src.has_position = true;
  }
  src.has_velocity |= pick("velocity", "velocity_deg", false, &src.limits.velocity);
  src.has_acceleration |= pick("acceleration", "acceleration_deg", false, &src.limits.acceleration);
  m.finish();
}

FramePoint read_frame_point(YamlMap& link, const std::string& key,
                            const std::map<std::string, int>& frames,
                            const std::string& urdf_file) {
  const YAML::Node n = link.required(key);
  std::string frame;
  Vec3 offset = Vec3::Zero();
  if (n.IsScalar()) {
    frame = n.Scalar();
  } else {
    YamlMap m(link.file(), n, link.child(key));
    frame = m.get_string("frame");
    offset = m.get_vec3("offset", offset);
    m.finish();
  }
  const auto it = frames.find(frame);
  if (it == frames.end()) {
    std::vector<std::string> names;
    for (const auto& [name, index] : frames) names.push_back(name);
    link.fail(key, "no link or frame '" + frame + "' in URDF '" + urdf_file +
                       "'; expected one of: " + join(names));
  }
  return {it->second, offset};
}

}  // namespace

std::string robots_dir() {
  if (const char* env = std::getenv("DANGERFIELD_ROBOTS_DIR"); env != nullptr && *env != '\0')
    return env;
  return data_file("robots");
}

std::vector<std::string> shipped_robots() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(robots_dir(), ec)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_directory() && fs::exists(entry.path() / (name + ".yaml"))) names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::string resolve_robot(const std::string& name_or_path) {
  std::error_code ec;  // a hostile name (too long, odd bytes) is "not there", never a throw
  if (name_or_path.find('/') != std::string::npos || fs::path(name_or_path).has_extension()) {
    if (!fs::is_regular_file(name_or_path, ec))
      throw ConfigError(excerpt(name_or_path, 200, false), 0, "",
                        "robot file does not exist (or is not a file)");
    return name_or_path;
  }
  const bool plain_name =
      !name_or_path.empty() && name_or_path.size() <= 64 &&
      std::all_of(name_or_path.begin(), name_or_path.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
      });
  const fs::path shipped = fs::path(robots_dir()) / name_or_path / (name_or_path + ".yaml");
  if (!plain_name || !fs::exists(shipped, ec))
    throw ConfigError(
        "robot", 0, excerpt(name_or_path),
        "unknown robot; expected a path to a robot YAML or one of: " + join(shipped_robots()));
  return shipped.string();
}

namespace {

// What the URDF gives: the frames, the joints and their limits so far, and
// the names to look them up; the YAML completes it.
struct UrdfChain {
  std::string urdf_file, urdf_text;
  RobotDescription d;
  std::map<std::string, int> frame_of;
  std::map<std::string, LimitSource> limits;
  std::vector<std::string> joint_names;  // the movable joints, in chain order
};

// Frames in depth-first preorder; movable joints must lie on the chain from
// the root to `tool_link`; every link must hang from the root.
void read_frames(const urdf::ModelInterface& urdf_model, const std::set<std::string>& on_chain,
                 const std::string& tool_link, UrdfChain& c) {
  const urdf::ModelInterface* urdf = &urdf_model;
  std::vector<urdf::LinkConstSharedPtr> stack{urdf->getRoot()};
  while (!stack.empty()) {
    const urdf::LinkConstSharedPtr link = stack.back();
    stack.pop_back();
    Frame f{link->name, -1, Eigen::Isometry3d::Identity(), -1, 0};
    if (const urdf::JointConstSharedPtr j = link->parent_joint) {
      const std::string el = "joint '" + j->name + "'";
      const int line = xml_line(c.urdf_text, "joint", j->name);
      f.parent = c.frame_of.at(j->parent_link_name);
      f.placement = to_isometry(j->parent_to_joint_origin_transform);
      // A robot's joints sit within metres of each other.
      if (!f.placement.matrix().allFinite() || f.placement.translation().norm() > 100.0)
        throw ConfigError(c.urdf_file, line, el + " <origin>",
                          "expected a finite offset within 100 m of the parent link");
      if (j->mimic) throw ConfigError(c.urdf_file, line, el, "mimic joints are not supported");
      const bool revolute = j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS;
      const bool prismatic = j->type == urdf::Joint::PRISMATIC;
      if (!revolute && !prismatic && j->type != urdf::Joint::FIXED)
        throw ConfigError(
            c.urdf_file, line, el,
            "unsupported joint type; expected revolute, continuous, prismatic or fixed");
      if (revolute || prismatic) {
        if (on_chain.count(link->name) == 0)
          throw ConfigError(
              c.urdf_file, line, el,
              "robot is not a serial chain: this movable joint branches off the chain "
              "from '" +
                  urdf->getRoot()->name + "' to the tool frame '" + tool_link +
                  "'; expected movable joints only on that chain");
        f.joint = static_cast<int>(c.d.joints.size());
        Joint joint{j->name,
                    revolute ? JointType::kRevolute : JointType::kPrismatic,
                    Vec3(j->axis.x, j->axis.y, j->axis.z),
                    {0, 0, 0, 0}};
        LimitSource src;
        src.file = c.urdf_file;
        src.line = line;
        if (j->limits) {
          if (j->type != urdf::Joint::CONTINUOUS) {
            src.limits.lower = j->limits->lower;
            src.limits.upper = j->limits->upper;
            src.has_position = true;
            if (!(src.limits.lower < src.limits.upper))
              throw ConfigError(c.urdf_file, line, el + " <limit>",
                                "position limits out of order: lower " +
                                    std::to_string(src.limits.lower) + " >= upper " +
                                    std::to_string(src.limits.upper) + "; expected lower < upper");
          }
          if (!(j->limits->velocity > 0.0) || !std::isfinite(j->limits->velocity))
            throw ConfigError(c.urdf_file, line, el + " <limit>",
                              "velocity " + std::to_string(j->limits->velocity) +
                                  " (rad/s or m/s); expected a finite value > 0");
          src.limits.velocity = j->limits->velocity;
          src.has_velocity = true;
        }
        c.limits[j->name] = src;
        c.joint_names.push_back(j->name);
        c.d.joints.push_back(joint);
      }
    }
    c.frame_of[link->name] = static_cast<int>(c.d.frames.size());
    c.d.frames.push_back(f);
    // Push children in reverse so that they are visited in document order.
    for (auto it = link->child_links.rbegin(); it != link->child_links.rend(); ++it)
      stack.push_back(*it);
  }

  // Every link hangs from the root: links a DFS from it never reached lie on
  // a cycle of joints (urdfdom finds one root and leaves the rest).
  if (c.d.frames.size() != urdf->links_.size())
    for (const auto& [name, link] : urdf->links_)
      if (c.frame_of.count(name) == 0)
        throw ConfigError(c.urdf_file, xml_line(c.urdf_text, "link", name), "link " + excerpt(name),
                          "not connected to the root link " + excerpt(urdf->getRoot()->name) +
                              " (a cycle of joints?); expected one tree");
}

// The tool point: the named frame, optionally offset.
void read_tool_offset(YamlMap& tool, UrdfChain& c) {
  if (tool.has("offset")) {
    YamlMap off = tool.map("offset");
    const Vec3 xyz = off.get_vec3("xyz", Vec3::Zero());
    const Vec3 rpy = off.get_vec3("rpy", Vec3::Zero());
    off.finish();
    c.d.frames.push_back(Frame{"tool", c.d.tool_frame, xyz_rpy(xyz, rpy), -1, 0});
    c.d.tool_frame = static_cast<int>(c.d.frames.size()) - 1;
    c.frame_of["tool"] = c.d.tool_frame;
  }
}

// Joint limits from the YAML, completing or overriding the URDF's; every
// joint ends with all of them.
void read_limits(YamlMap& root, const std::string& yaml_file, UrdfChain& c) {
  if (root.has("joints")) {
    YamlMap joints = root.map("joints");
    for (auto it = joints.node().begin(); it != joints.node().end(); ++it) {
      const std::string name = it->first.Scalar();
      const auto found = c.limits.find(name);
      if (found == c.limits.end())
        joints.fail(name, "no movable joint '" + name + "' on the chain in URDF '" + c.urdf_file +
                              "'; expected one of: " + join(c.joint_names));
      const Joint& joint = c.d.joints[static_cast<std::size_t>(
          std::find(c.joint_names.begin(), c.joint_names.end(), name) - c.joint_names.begin())];
      read_yaml_limits(joints.map(name), joint.type == JointType::kRevolute, found->second);
    }
    joints.finish();
  }
  for (Joint& j : c.d.joints) {
    const LimitSource& src = c.limits.at(j.name);
    const std::string where = "joints." + j.name;
    const char* missing = !src.has_position       ? "position"
                          : !src.has_velocity     ? "velocity"
                          : !src.has_acceleration ? "acceleration"
                                                  : nullptr;
    if (missing != nullptr)
      throw ConfigError(yaml_file, root.line(), where,
                        std::string("no ") + missing + " limit in URDF '" + c.urdf_file +
                            "' or YAML; expected '" + where + "." + missing + "'");
    j.limits = src.limits;
  }
}

// The wire model's links.
void read_links(YamlMap& root, const std::string& yaml_file, UrdfChain& c) {
  const auto link_nodes = root.seq("links");
  for (std::size_t i = 0; i < link_nodes.size(); ++i) {
    YamlMap l(yaml_file, link_nodes[i], "links[" + std::to_string(i) + "]");
    WireLink w;
    w.name = l.get_string("name");
    for (const WireLink& other : c.d.links)
      if (other.name == w.name)
        l.fail("name", "a name not used by another link, got " + excerpt(w.name));
    w.a = read_frame_point(l, "from", c.frame_of, c.urdf_file);
    w.b = read_frame_point(l, "to", c.frame_of, c.urdf_file);
    w.radius = l.get_double("radius");
    if (w.radius < 0.0) l.fail("radius", "expected a radius >= 0 (m)");
    l.finish();
    c.d.links.push_back(w);
  }
}

// Branch indicators, for inverse kinematics of waypoints given as poses.
void read_branches(YamlMap& root, const std::string& yaml_file, UrdfChain& c) {
  const auto branch_nodes = root.has("branches") ? root.seq("branches") : std::vector<YAML::Node>{};
  for (std::size_t i = 0; i < branch_nodes.size(); ++i) {
    YamlMap b(yaml_file, branch_nodes[i], "branches[" + std::to_string(i) + "]");
    BranchIndicator bi;
    bi.name = b.get_string("name");
    bi.positive = b.get_string("positive");
    bi.negative = b.get_string("negative");
    const auto joint_named = [&](const std::string& key, const std::string& name) {
      const auto it = std::find(c.joint_names.begin(), c.joint_names.end(), name);
      if (it == c.joint_names.end())
        b.fail(key, "no movable joint '" + name +
                        "' on the chain; expected one of: " + join(c.joint_names));
      return static_cast<int>(it - c.joint_names.begin());
    };
    if (b.has("joint") == b.has("point"))
      b.fail("", "expected either joint (+ singular_deg) or point (+ axes)");
    if (b.has("joint")) {
      bi.kind = BranchIndicator::Kind::kJointAngle;
      bi.joint = joint_named("joint", b.get_string("joint"));
      bi.singular = b.get_double("singular_deg") * M_PI / 180.0;
    } else {
      bi.kind = BranchIndicator::Kind::kPointSide;
      bi.frame = read_frame_point(b, "point", c.frame_of, c.urdf_file).frame;
      const YAML::Node axes = b.required("axes");
      if (!axes.IsSequence() || axes.size() != 2) b.fail("axes", "expected two joint names [a, b]");
      bi.axis_a = joint_named("axes", as_string(yaml_file, axes[0], b.child("axes") + "[0]"));
      bi.axis_b = joint_named("axes", as_string(yaml_file, axes[1], b.child("axes") + "[1]"));
    }
    b.finish();
    c.d.branches.push_back(bi);
  }
}

}  // namespace

RobotModel load_robot(const std::string& name_or_path) {
  const std::string yaml_file = resolve_robot(name_or_path);
  YamlMap root(yaml_file, load_yaml_file(yaml_file), "");

  UrdfChain c;
  c.d.name = root.get_string("name");
  const std::string urdf_rel = root.get_string("urdf");
  c.urdf_file = (fs::path(yaml_file).parent_path() / urdf_rel).string();
  const std::string& urdf_file = c.urdf_file;
  if (!fs::exists(urdf_file)) root.fail("urdf", "URDF file '" + urdf_file + "' does not exist");

  // Parse the URDF, keeping urdfdom's diagnostics for the message.
  c.urdf_text = read_text(urdf_file);
  const std::string& urdf_text = c.urdf_text;
  urdf::ModelInterfaceSharedPtr urdf;
  // urdfdom's links own their children: a cycle of joints would leak. Cut
  // every link's children when done, whatever happens.
  struct CutTree {
    urdf::ModelInterfaceSharedPtr& model;
    ~CutTree() {
      if (!model) return;
      for (auto& [name, link] : model->links_) {
        link->child_links.clear();
        link->child_joints.clear();
      }
    }
  } cut_tree{urdf};
  {
    CapturingOutput capture;
    urdf = urdf::parseURDF(urdf_text);
    if (!urdf)
      throw ConfigError(
          urdf_file, 0, "",
          "malformed URDF: " + (capture.text().empty() ? "parse failed" : capture.text()));
  }

  // Tool frame and the chain from the URDF root to it.
  YamlMap tool = root.map("tool");
  const std::string tool_link = tool.get_string("frame");
  if (!urdf->getLink(tool_link)) {
    std::vector<std::string> names;
    for (const auto& [name, link] : urdf->links_) names.push_back(name);
    tool.fail("frame", "no link '" + tool_link + "' in URDF '" + urdf_file +
                           "'; expected one of: " + join(names));
  }
  // The chain from the tool up to the root; a chain longer than the URDF has
  // links goes round a cycle of joints.
  std::set<std::string> on_chain;
  for (urdf::LinkConstSharedPtr l = urdf->getLink(tool_link); l; l = l->getParent())
    if (!on_chain.insert(l->name).second)
      throw ConfigError(urdf_file, xml_line(urdf_text, "link", l->name), "link " + excerpt(l->name),
                        "the joints form a cycle through this link; expected a tree");

  read_frames(*urdf, on_chain, tool_link, c);
  c.d.tool_frame = c.frame_of.at(tool_link);
  read_tool_offset(tool, c);
  tool.finish();
  read_limits(root, yaml_file, c);
  read_links(root, yaml_file, c);
  read_branches(root, yaml_file, c);
  root.finish();

  try {
    return RobotModel(std::move(c.d));
  } catch (const ModelError& e) {
    throw ConfigError(yaml_file, 0, e.key(), e.expected());
  }
}

}  // namespace dangerfield::io
