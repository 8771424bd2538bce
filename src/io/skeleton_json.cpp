#include "dangerfield/io/skeleton_json.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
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

Skeleton parse_skeleton_json(const std::string& text, const SkeletonLayout& layout,
                             const std::string& source, int line) {
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::exception& e) {  // syntax, and numbers out of range
    fail(source, line, "", std::string("malformed JSON: ") + e.what());
  }
  if (!doc.is_object()) fail(source, line, "", "expected a JSON object (one frame)");
  for (const auto& [key, _] : doc.items())
    if (key != "t" && key != "frame" && key != "person" && key != "layout" && key != "joints")
      fail(source, line, key, "unknown key; expected t, frame, person, layout, joints");
  for (const char* key : {"t", "layout", "joints"})
    if (!doc.contains(key)) fail(source, line, key, "required key is missing");
  Skeleton s = Skeleton::for_layout(layout);
  s.t_s = json_number(doc["t"], source, line, "t");
  if (doc.contains("frame")) {
    if (!doc["frame"].is_number_integer()) fail(source, line, "frame", "expected an integer");
    s.frame = doc["frame"].get<long>();
  }
  if (doc.contains("person")) {
    if (!doc["person"].is_number_integer()) fail(source, line, "person", "expected an integer");
    s.person = doc["person"].get<int>();
  }
  if (!doc["layout"].is_string()) fail(source, line, "layout", "expected a string");
  if (doc["layout"].get<std::string>() != layout.name)
    fail(source, line, "layout",
         "expected '" + layout.name + "', got '" + doc["layout"].get<std::string>() + "'");
  const json& joints = doc["joints"];
  if (!joints.is_object()) fail(source, line, "joints", "expected an object of joints");
  for (const auto& [name, v] : joints.items()) {
    const std::string key = "joints." + name;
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
  return s;
}

std::vector<Skeleton> read_skeleton_file(const std::string& path, const SkeletonLayout& layout) {
  // At most 256 MiB (a day at 30 Hz of compact frames); a device is refused.
  constexpr std::uintmax_t kMaxBytes = std::uintmax_t{256} << 20;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    fail(path, 0, "", "cannot open the recording (not a regular file)");
  if (std::filesystem::file_size(path, ec) > kMaxBytes)
    fail(path, 0, "", "larger than the limit of " + std::to_string(kMaxBytes) + " bytes");
  std::ifstream in(path);
  if (!in) fail(path, 0, "", "cannot open the recording");
  std::vector<Skeleton> frames;
  std::string text;
  for (int line = 1; std::getline(in, text); ++line) {
    if (text.find_first_not_of(" \t\r") == std::string::npos) continue;
    frames.push_back(parse_skeleton_json(text, layout, path, line));
    if (frames.size() > 1 && !(frames.back().t_s > frames[frames.size() - 2].t_s))
      fail(path, line, "t", "expected times to increase from line to line");
  }
  if (frames.empty()) fail(path, 0, "", "expected at least one frame");
  return frames;
}

}  // namespace dangerfield::io
