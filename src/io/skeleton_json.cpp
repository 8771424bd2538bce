#include "dangerfield/io/skeleton_json.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "json_checks.hpp"

namespace dangerfield::io {
namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& source, int line, const std::string& key,
                       const std::string& what) {
  throw ConfigError(source, line, key, what);
}

}  // namespace

SkeletonLayout skeleton_layout(const std::string& name, const std::string& source, int line) {
  if (name == "nite15") return SkeletonLayout::nite15();
  if (name == "azure_kinect32") return SkeletonLayout::azure_kinect32();
  fail(source, line, "layout",
       "unknown skeleton layout '" + name + "'; expected nite15 or azure_kinect32");
}

std::string skeleton_json(const Skeleton& frame, const SkeletonLayout& layout) {
  std::string out;
  char buf[160];
  std::snprintf(buf, sizeof buf, R"({"t":%.4f,"frame":%ld,"person":%d,"layout":"%s","joints":{)",
                frame.t_s, frame.frame, frame.person, layout.name.c_str());
  out += buf;
  bool first = true;
  for (std::size_t i = 0; i < layout.joints.size(); ++i) {
    if (!(frame.confidence[i] > 0.0)) continue;
    const Vec3& p = frame.position[i];
    std::snprintf(buf, sizeof buf, R"(%s"%s":[%.3f,%.3f,%.3f,%.2g])", first ? "" : ",",
                  layout.joints[i].c_str(), p.x(), p.y(), p.z(), frame.confidence[i]);
    out += buf;
    first = false;
  }
  return out + "}}";
}

namespace {

// The joints object of one body into s (key prefix for messages).
void parse_joints(const json& joints, const SkeletonLayout& layout, const std::string& source,
                  int line, const std::string& prefix, Skeleton& s) {
  if (!joints.is_object()) fail(source, line, prefix + "joints", "expected an object of joints");
  for (const auto& [name, v] : joints.items()) {
    const std::string key = prefix + "joints." + name;
    const int i = layout.index(name);
    if (i < 0) fail(source, line, key, "unknown joint of the " + layout.name + " layout");
    if (!v.is_array() || v.size() != 4) fail(source, line, key, "expected [x, y, z, confidence]");
    const auto k = static_cast<std::size_t>(i);
    s.position[k] = Vec3(json_number(v[0], source, line, key + "[0]"),
                         json_number(v[1], source, line, key + "[1]"),
                         json_number(v[2], source, line, key + "[2]"));
    const double c = json_number(v[3], source, line, key + "[3]");
    if (c < 0.0 || c > 1.0) fail(source, line, key + "[3]", "expected a confidence in [0, 1]");
    s.confidence[k] = c;
  }
}

int parse_person_id(const json& v, const std::string& source, int line, const std::string& key) {
  if (!v.is_number_integer()) fail(source, line, key, "expected an integer");
  const long id = v.get<long>();
  if (id < -1 || id > 1000000000L) fail(source, line, key, "expected -1 or an id in [0, 1e9]");
  return static_cast<int>(id);
}

json parse_document(const std::string& text, const SkeletonLayout& layout,
                    const std::string& source, int line, bool bodies_allowed) {
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::exception& e) {  // syntax, and numbers out of range
    fail(source, line, "", std::string("malformed JSON: ") + e.what());
  }
  if (!doc.is_object()) fail(source, line, "", "expected a JSON object (one frame)");
  const bool list = bodies_allowed && doc.contains("bodies");
  for (const auto& [key, _] : doc.items()) {
    const bool common = key == "t" || key == "frame" || key == "layout";
    if (list ? !(common || key == "bodies") : !(common || key == "person" || key == "joints"))
      fail(source, line, key,
           list ? "unknown key; expected t, frame, layout, bodies (a list: no person or joints)"
                : std::string("unknown key; expected t, frame, person, layout, joints") +
                      (bodies_allowed ? " (or bodies)" : ""));
  }
  for (const char* key : {"t", "layout"})
    if (!doc.contains(key)) fail(source, line, key, "required key is missing");
  if (!list && !doc.contains("joints")) fail(source, line, "joints", "required key is missing");
  if (!doc["layout"].is_string()) fail(source, line, "layout", "expected a string");
  if (doc["layout"].get<std::string>() != layout.name)
    fail(source, line, "layout",
         "expected '" + layout.name + "', got '" + doc["layout"].get<std::string>() + "'");
  if (doc.contains("frame") && !doc["frame"].is_number_integer())
    fail(source, line, "frame", "expected an integer");
  return doc;
}

Skeleton one_person(const json& doc, const SkeletonLayout& layout, const std::string& source,
                    int line) {
  Skeleton s = Skeleton::for_layout(layout);
  s.t_s = json_number(doc["t"], source, line, "t");
  if (doc.contains("frame")) s.frame = doc["frame"].get<long>();
  if (doc.contains("person")) s.person = parse_person_id(doc["person"], source, line, "person");
  parse_joints(doc["joints"], layout, source, line, "", s);
  return s;
}

}  // namespace

Skeleton parse_skeleton_json(const std::string& text, const SkeletonLayout& layout,
                             const std::string& source, int line) {
  return one_person(parse_document(text, layout, source, line, false), layout, source, line);
}

TrackerFrame parse_tracker_frame(const std::string& text, const SkeletonLayout& layout,
                                 const std::string& source, int line, int max_bodies) {
  const json doc = parse_document(text, layout, source, line, true);
  TrackerFrame f;
  f.t_s = json_number(doc["t"], source, line, "t");
  if (doc.contains("frame")) f.frame = doc["frame"].get<long>();
  if (!doc.contains("bodies")) {
    Skeleton s = one_person(doc, layout, source, line);
    if (s.person < 0) {
      f.lists_everyone = true;  // nobody in view
    } else {
      f.bodies.push_back(std::move(s));
    }
    return f;
  }
  f.lists_everyone = true;
  const json& bodies = doc["bodies"];
  if (!bodies.is_array()) fail(source, line, "bodies", "expected a list of bodies");
  if (bodies.size() > static_cast<std::size_t>(max_bodies))
    fail(source, line, "bodies",
         "at most max_people = " + std::to_string(max_bodies) + " bodies, got " +
             std::to_string(bodies.size()));
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    const std::string prefix = "bodies[" + std::to_string(i) + "].";
    const json& b = bodies[i];
    if (!b.is_object())
      fail(source, line, prefix.substr(0, prefix.size() - 1), "expected {person, joints}");
    for (const auto& [key, _] : b.items())
      if (key != "person" && key != "joints")
        fail(source, line, prefix + key, "unknown key; expected person, joints");
    for (const char* key : {"person", "joints"})
      if (!b.contains(key)) fail(source, line, prefix + key, "required key is missing");
    Skeleton s = Skeleton::for_layout(layout);
    s.t_s = f.t_s;
    s.frame = f.frame;
    s.person = parse_person_id(b["person"], source, line, prefix + "person");
    if (s.person < 0) fail(source, line, prefix + "person", "expected an id >= 0 in a list");
    for (const Skeleton& other : f.bodies)
      if (other.person == s.person)
        fail(source, line, prefix + "person",
             "expected distinct ids, got " + std::to_string(s.person) + " twice");
    parse_joints(b["joints"], layout, source, line, prefix, s);
    f.bodies.push_back(std::move(s));
  }
  return f;
}

std::string tracker_frame_json(const TrackerFrame& frame, const SkeletonLayout& layout) {
  char buf[160];
  std::snprintf(buf, sizeof buf, R"({"t":%.4f,"frame":%ld,"layout":"%s","bodies":[)", frame.t_s,
                frame.frame, layout.name.c_str());
  std::string out = buf;
  for (std::size_t i = 0; i < frame.bodies.size(); ++i) {
    // A body is a one-person frame's person and joints.
    const std::string one = skeleton_json(frame.bodies[i], layout);
    const std::size_t joints = one.find(R"("joints":)");
    if (i > 0) out += ',';
    out += R"({"person":)";
    out += std::to_string(frame.bodies[i].person);
    out += ',';
    out.append(one, joints, one.size() - joints - 1);
    out += '}';
  }
  return out + "]}";
}

std::string tracker_frame_line(const TrackerFrame& frame, const SkeletonLayout& layout) {
  if (!frame.lists_everyone && frame.bodies.size() == 1)
    return skeleton_json(frame.bodies.front(), layout);
  if (frame.lists_everyone && frame.bodies.empty()) {
    Skeleton nobody = Skeleton::for_layout(layout);
    nobody.t_s = frame.t_s;
    nobody.frame = frame.frame;
    nobody.person = -1;
    return skeleton_json(nobody, layout);
  }
  return tracker_frame_json(frame, layout);
}

namespace {

// A recording's lines, each through `parse` (at most 256 MiB: a day at 30 Hz
// of compact frames; a device is refused).
template <class Parse>
void read_lines(const std::string& path, const Parse& parse) {
  constexpr std::uintmax_t kMaxBytes = std::uintmax_t{256} << 20;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    fail(path, 0, "", "cannot open the recording (not a regular file)");
  if (std::filesystem::file_size(path, ec) > kMaxBytes)
    fail(path, 0, "", "larger than the limit of " + std::to_string(kMaxBytes) + " bytes");
  std::ifstream in(path);
  if (!in) fail(path, 0, "", "cannot open the recording");
  std::string text;
  for (int line = 1; std::getline(in, text); ++line)
    if (text.find_first_not_of(" \t\r") != std::string::npos) parse(text, line);
}

// Each person's (and the full lists', -1) newest time: strictly increasing.
void check_time(std::map<int, double>& last, int who, double t, const std::string& path, int line) {
  if (const auto it = last.find(who); it != last.end() && !(t > it->second))
    fail(path, line, "t",
         who < 0 ? std::string("expected the full lists' times to increase from list to list")
                 : "expected each person's times to increase from frame to frame (person " +
                       std::to_string(who) + ")");
  last[who] = t;
  if (last.size() > 1024) fail(path, line, "person", "at most 1024 different people");
}

}  // namespace

std::vector<Skeleton> read_skeleton_file(const std::string& path, const SkeletonLayout& layout) {
  std::vector<Skeleton> frames;
  std::map<int, double> last;  // each person's (and "nobody"'s, -1) newest time
  read_lines(path, [&](const std::string& text, int line) {
    frames.push_back(parse_skeleton_json(text, layout, path, line));
    const Skeleton& f = frames.back();
    check_time(last, f.person < 0 ? -1 : f.person, f.t_s, path, line);
  });
  if (frames.empty()) fail(path, 0, "", "expected at least one frame");
  // Several people's trackers interleave: replay them in capture order.
  std::stable_sort(frames.begin(), frames.end(),
                   [](const Skeleton& a, const Skeleton& b) { return a.t_s < b.t_s; });
  return frames;
}

std::vector<TrackerFrame> read_tracker_file(const std::string& path, const SkeletonLayout& layout,
                                            int max_people, const std::string& max_people_key) {
  std::vector<TrackerFrame> frames;
  std::vector<int> lines;
  std::map<int, double> last;
  read_lines(path, [&](const std::string& text, int line) {
    // A list longer than the tracks could ever hold is refused below, by line.
    frames.push_back(parse_tracker_frame(text, layout, path, line, 1024));
    lines.push_back(line);
    const TrackerFrame& f = frames.back();
    if (f.lists_everyone) check_time(last, -1, f.t_s, path, line);
    for (const Skeleton& b : f.bodies)
      if (!f.lists_everyone) check_time(last, b.person, f.t_s, path, line);
  });
  if (frames.empty()) fail(path, 0, "", "expected at least one frame");
  std::vector<std::size_t> order(frames.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return frames[a].t_s < frames[b].t_s; });
  // In view at once, as the tracks count them: more than max_people is refused.
  std::vector<int> in_view;
  for (const std::size_t i : order) {
    const TrackerFrame& f = frames[i];
    if (f.lists_everyone) in_view.clear();
    for (const Skeleton& b : f.bodies)
      if (std::find(in_view.begin(), in_view.end(), b.person) == in_view.end())
        in_view.push_back(b.person);
    if (static_cast<int>(in_view.size()) > max_people) {
      std::string ids;
      for (std::size_t k = 0; k < in_view.size() && k < 12; ++k)
        ids += (k == 0 ? "" : ", ") + std::to_string(in_view[k]);
      fail(path, lines[i], max_people_key,
           std::to_string(in_view.size()) + " people in view at once (ids " + ids +
               (in_view.size() > 12 ? ", ..." : "") + "), more than " + max_people_key + " = " +
               std::to_string(max_people) + ": raise " + max_people_key + " (at most 64)");
    }
  }
  std::vector<TrackerFrame> sorted;
  sorted.reserve(frames.size());
  for (const std::size_t i : order) sorted.push_back(std::move(frames[i]));
  return sorted;
}

}  // namespace dangerfield::io
