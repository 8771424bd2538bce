#include "io/obstacle_reader.hpp"

#include <cmath>
#include <iterator>
#include <vector>

#include "dangerfield/io/config_error.hpp"
#include "dangerfield/io/mesh_loader.hpp"

namespace dangerfield::io {

std::string obstacle_type_list(const char* last_alternative) {
  // "a, b, ..., y or z": the table of obstacle.hpp, then the caller's own type.
  std::vector<std::string_view> names(std::begin(kObstacleTypeNames), std::end(kObstacleTypeNames));
  if (last_alternative != nullptr) names.emplace_back(last_alternative);
  std::string s;
  for (std::size_t i = 0; i < names.size(); ++i)
    s.append(i == 0 ? "" : i + 1 == names.size() ? " or " : ", ").append(names[i]);
  return s;
}

Obstacle read_obstacle(ObstacleFields& f, const std::string& type, MeshStore* meshes,
                       const std::filesystem::path& base_dir, const char* other_type) {
  const auto radius = [&] {
    const double r = f.number("radius");
    if (!(r >= 0.0)) f.fail("radius", "expected a radius >= 0 (m), got " + std::to_string(r));
    return r;
  };
  const auto rotation = [&]() -> Eigen::Matrix3d {
    return f.has("rpy_deg") ? rotation_rpy(f.vec3("rpy_deg") * (M_PI / 180.0))
                            : Eigen::Matrix3d::Identity();
  };
  if (type == "point") {
    f.only({"p"});
    return Point{f.vec3("p")};
  }
  if (type == "segment") {
    f.only({"a", "b"});
    return Segment{f.vec3("a"), f.vec3("b")};
  }
  if (type == "triangle") {
    f.only({"a", "b", "c"});
    return Triangle{f.vec3("a"), f.vec3("b"), f.vec3("c")};
  }
  if (type == "sphere") {
    f.only({"center", "radius"});
    return Sphere{f.vec3("center"), radius()};
  }
  if (type == "capsule") {
    f.only({"a", "b", "radius"});
    return Capsule{Segment{f.vec3("a"), f.vec3("b")}, radius()};
  }
  if (type == "box") {
    f.only({"center", "size", "rpy_deg"});
    const Vec3 size = f.vec3("size");
    if (!(size.array() >= 0.0).all()) f.fail("size", "expected edge lengths >= 0 (m)");
    return Box{f.vec3("center"), rotation(), 0.5 * size};
  }
  if (type == "mesh") {
    f.only({"file", "scale", "position", "rpy_deg"});
    std::filesystem::path path = f.text("file");
    if (meshes == nullptr) f.fail("", "meshes are not accepted here");
    const double scale = f.has("scale") ? f.number("scale") : 1.0;
    if (!(std::isfinite(scale) && scale > 0.0))
      f.fail("scale", "expected a scale > 0 (0.001 for a file in mm)");
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    if (f.has("position")) pose.translation() = f.vec3("position");
    pose.linear() = rotation();
    if (path.is_relative()) path = base_dir / path;
    try {
      return MeshRef{&meshes->add(load_mesh(path, scale, pose))};
    } catch (const ConfigError& e) {
      f.fail("file", e.what());
    }
  }
  f.fail("type",
         "unknown obstacle type " + excerpt(type) + "; expected " + obstacle_type_list(other_type));
}

}  // namespace dangerfield::io
