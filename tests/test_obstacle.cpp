// The obstacle module: one reader for JSON and YAML (every type in eval, in
// scenarios and in cells alike), the dispatch, and the drawings of the replay.
#include <gtest/gtest.h>

#include <limits>

#include <filesystem>
#include <fstream>

#include "dangerfield/io/field_json.hpp"
#include "dangerfield/obstacle.hpp"
#include "dangerfield/sim/simulator.hpp"
#include "test_util.hpp"

namespace dangerfield {
namespace {

// One entry of each type, as YAML flow mappings (also valid JSON once quoted).
struct Entry {
  const char* type;
  const char* keys;  // after "type"
};
// Behind the IRB 140 (x < 0), beside the arm's sweep of no_person.yaml.
const Entry kEntries[] = {
    {"point", R"("p": [-0.6, 0.1, 0.5])"},
    {"segment", R"("a": [-0.6, -0.2, 0.3], "b": [-0.6, 0.2, 0.9])"},
    {"triangle", R"("a": [-0.5, 0, 0.2], "b": [-0.7, 0.1, 0.2], "c": [-0.6, 0.3, 0.6])"},
    {"sphere", R"("center": [-0.7, 0.3, 0.6], "radius": 0.12)"},
    {"capsule", R"("a": [-0.5, -0.5, 0.3], "b": [-0.6, -0.4, 1.0], "radius": 0.06)"},
    {"box", R"("center": [-0.8, 0, 0.3], "size": [0.2, 0.3, 0.4], "rpy_deg": [0, 0, 30])"},
    {"mesh", R"("file": "cell/machine.obj", "scale": 0.5, "position": [-1.6, 0, 0])"},
};

// no_person.yaml with these instead of its cell.
std::string scenario_with_every_type() {
  const std::filesystem::path dir = std::filesystem::path(DANGERFIELD_SOURCE_DIR) / "scenarios";
  std::string s = testing::read_file((dir / "no_person.yaml").string());
  const std::string cell = "static_obstacles: cell/machine_tending_cell.yaml";
  s.replace(s.find(cell), cell.size(), "# (cell replaced)");
  s += "static_obstacles:\n";
  for (const Entry& e : kEntries)
    s += std::string("  - {\"name\": \"") + e.type + "\", \"type\": \"" + e.type + "\", " + e.keys +
         "}\n";
  return s;
}

// A scenario and eval read every type to the same obstacle: the same type,
// the same closest points to random links (bitwise: one reader).
TEST(Obstacle, EveryTypeReadsTheSameFromAScenarioAndFromEval) {
  const std::filesystem::path dir = std::filesystem::path(DANGERFIELD_SOURCE_DIR) / "scenarios";
  const sim::Scenario sc =
      sim::parse_scenario(scenario_with_every_type(), (dir / "every_type.yaml").string());
  ASSERT_EQ(sc.statics.obstacles.size(), std::size(kEntries));
  MeshStore meshes;
  testing::Rng rng(17);
  for (std::size_t i = 0; i < std::size(kEntries); ++i) {
    const nlohmann::json j = nlohmann::json::parse(std::string("{\"type\": \"") + kEntries[i].type +
                                                   "\", " + kEntries[i].keys + "}");
    const Obstacle from_json = io::parse_obstacle(j, "eval.json", "obstacles[0]", &meshes, dir);
    const Obstacle& from_yaml = sc.statics.obstacles[i];
    EXPECT_EQ(type_name(from_yaml), kEntries[i].type);
    EXPECT_EQ(type_name(from_json), kEntries[i].type);
    EXPECT_EQ(sc.statics.names[i], kEntries[i].type);
    for (int k = 0; k < 20; ++k) {
      const Segment link{rng.vec3(1.5), rng.vec3(1.5)};
      const ClosestPoints a = closest_points(link, from_yaml), b = closest_points(link, from_json);
      EXPECT_EQ(a.distance, b.distance) << kEntries[i].type;
      EXPECT_EQ(a.on_second, b.on_second) << kEntries[i].type;
      EXPECT_EQ(signed_clearance(link, 0.05, from_yaml), signed_clearance(link, 0.05, from_json));
      // Given its closest points, the same clearance (apart and overlapping).
      EXPECT_NEAR(signed_clearance(link, 0.05, from_yaml, a),
                  signed_clearance(link, 0.05, from_yaml), 1e-12)
          << kEntries[i].type;
    }
  }
}

// A scenario with a static obstacle of every type runs: the arm keeps its
// clearance to them, and they are in the field, not only in the file.
TEST(Obstacle, EveryTypeIsAnObstacleOfTheSimulation) {
  const std::filesystem::path dir = std::filesystem::path(DANGERFIELD_SOURCE_DIR) / "scenarios";
  sim::Scenario sc =
      sim::parse_scenario(scenario_with_every_type(), (dir / "every_type.yaml").string());
  sc.task.cycles = 1;
  sc.duration_s = 30.0;
  // Deflecting from any distance (the paper's field), so that every type
  // moves the arm wherever it stands.
  sc.generator.gains.static_band_m = std::numeric_limits<double>::infinity();
  const sim::SimResult r = sim::run_scenario(sc);
  std::printf("with every type: done %d, static contacts %ld, min static clearance %.3f m\n",
              r.summary.done, r.summary.static_contacts, r.summary.min_static_clearance_m);
  EXPECT_EQ(r.summary.static_contacts, 0);
  EXPECT_GT(r.summary.min_static_clearance_m, 0.0);
  // The field saw them: without them the arm moves otherwise.
  sc.statics.obstacles.clear();
  sc.statics.names.clear();
  const sim::SimResult blind = sim::run_scenario(sc);
  ASSERT_EQ(blind.records.size(), r.records.size());
  double differs = 0.0;
  for (std::size_t k = 0; k < r.records.size(); ++k)
    differs = std::max(differs, (r.records[k].q - blind.records[k].q).cwiseAbs().maxCoeff());
  std::printf("largest joint difference to the run blind to them: %.2e rad\n", differs);
  EXPECT_GT(differs, 1e-6);
}

// Every drawing lies on its obstacle's surface (within the tessellation's
// chord error) and covers it: each type draws at least one triangle.
TEST(Obstacle, DrawingsLieOnTheSurface) {
  const double edge = 0.02;
  const Sphere sphere{Vec3(0.1, 0.2, 0.3), 0.25};
  const Capsule capsule{Segment{Vec3(0, 0, 0), Vec3(0.3, 0.4, 0.5)}, 0.1};
  const Capsule flat{Segment{Vec3(1, 1, 1), Vec3(1, 1, 1)}, 0.1};  // degenerate: a sphere
  const Box box{Vec3(0, 0, 1), Eigen::Matrix3d::Identity(), Vec3(0.1, 0.2, 0.3)};
  const Point point{Vec3(1, 2, 3)};
  const Segment segment{Vec3(0, 0, 0), Vec3(0, 0, 1)};
  const auto check = [&](const Obstacle& o, auto&& distance_to_surface, double tol) {
    std::vector<Triangle> t;
    append_drawing(o, edge, t);
    EXPECT_FALSE(t.empty()) << type_name(o);
    double worst = 0.0;
    for (const Triangle& x : t)
      for (const Vec3* v : {&x.a, &x.b, &x.c}) worst = std::max(worst, distance_to_surface(*v));
    EXPECT_LT(worst, tol) << type_name(o);
    return t.size();
  };
  const auto n = check(
      sphere, [&](const Vec3& v) { return std::abs((v - sphere.center).norm() - sphere.radius); },
      1e-12);
  check(
      capsule,
      [&](const Vec3& v) {
        return std::abs(closest_points(capsule.axis, v).distance - capsule.radius);
      },
      1e-12);
  check(
      flat, [&](const Vec3& v) { return std::abs((v - flat.axis.a).norm() - flat.radius); }, 1e-12);
  check(
      box,
      [&](const Vec3& v) {
        return closest_points(Segment{v, v}, box).distance;
      },
      1e-12);
  check(
      point, [&](const Vec3& v) { return (v - point.p).norm() > edge ? 1.0 : 0.0; }, 0.5);
  check(
      segment,
      [&](const Vec3& v) { return closest_points(segment, v).distance > edge ? 1.0 : 0.0; }, 0.5);
  // The chord error shrinks with the edge: a finer drawing has more triangles.
  std::vector<Triangle> fine;
  append_drawing(sphere, edge / 2, fine);
  EXPECT_GT(fine.size(), n);
}

}  // namespace
}  // namespace dangerfield
