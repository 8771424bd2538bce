// Shared test helpers: a fixed-seed generator and case counts set from the
// environment (DANGERFIELD_TEST_SCALE=10 runs ten times as many cases).
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "dangerfield/danger_field.hpp"
#include "dangerfield/person.hpp"
#include "dangerfield/robot_model.hpp"

namespace dangerfield::testing {

// DANGERFIELD_TEST_SCALE multiplies every case count (e.g. 10 for a longer
// run, 0.05 for the sanitizer build, where each case is ~50x slower); at least 1.
inline int test_count(int base) {
  const char* s = std::getenv("DANGERFIELD_TEST_SCALE");
  const double scale = s != nullptr ? std::atof(s) : 1.0;
  return std::max(1, static_cast<int>(base * (scale > 0.0 ? scale : 1.0)));
}

/// Deterministic generator: each test seeds its own.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}
  double uniform(double lo = 0.0, double hi = 1.0) {
    return std::uniform_real_distribution<double>(lo, hi)(engine_);
  }
  int integer(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(engine_); }
  bool chance(double p) { return uniform() < p; }
  Eigen::Vector3d vec3(double half_width = 1.0) {
    return {uniform(-half_width, half_width), uniform(-half_width, half_width),
            uniform(-half_width, half_width)};
  }
  Eigen::Vector3d unit() {
    Eigen::Vector3d v;
    do v = vec3();
    while (v.norm() < 1e-3 || v.norm() > 1.0);
    return v.normalized();
  }
  /// Uniform in the joint limits.
  /// A uniformly random rotation (normalised Gaussian quaternion).
  Eigen::Matrix3d rotation() {
    std::normal_distribution<double> n;
    return Eigen::Quaterniond(n(engine_), n(engine_), n(engine_), n(engine_))
        .normalized()
        .toRotationMatrix();
  }
  Eigen::VectorXd config(const RobotModel& model) {
    Eigen::VectorXd q(model.dof());
    for (int k = 0; k < model.dof(); ++k) {
      const auto& l = model.joints()[static_cast<std::size_t>(k)].limits;
      q[k] = uniform(l.lower, l.upper);
    }
    return q;
  }
  std::mt19937_64& engine() { return engine_; }

 private:
  std::mt19937_64 engine_;
};

/// Central differences of a scalar function of q, each coordinate by +-eps.
template <typename F>
Eigen::VectorXd central_gradient(const F& f, const Eigen::VectorXd& q, double eps) {
  Eigen::VectorXd g(q.size());
  for (Eigen::Index k = 0; k < q.size(); ++k) {
    Eigen::VectorXd qp = q, qm = q;
    qp[k] += eps;
    qm[k] -= eps;
    g[k] = (f(qp) - f(qm)) / (2 * eps);
  }
  return g;
}

/// The names of the robots shipped in robots/ (each robots/NAME/NAME.yaml):
/// tests over robots take them all, so a new robot is tested by adding it.
inline std::vector<std::string> shipped_robots() {
  std::vector<std::string> names;
  const std::string root = std::string(DANGERFIELD_SOURCE_DIR) + "/robots";
  for (const auto& entry : std::filesystem::directory_iterator(root)) {
    const std::string name = entry.path().filename().string();
    if (std::filesystem::exists(entry.path() / (name + ".yaml"))) names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

/// What `make test` checks a shipped robot against, from its own folder
/// (robots/NAME/expected.yaml): no test names a robot or assumes its axes.
struct RobotExpectations {
  int dof = 0;                   ///< Joints of the chain.
  std::string urdf;              ///< The URDF file (robots/NAME/...).
  std::string urdf_tip;          ///< The URDF link the tool frame sits on.
  Eigen::Vector3d tool_at_zero;  ///< The tool frame's origin at q = 0 (m), from the maker's data.
  /// More joints than a pose has coordinates: a branch holds a family of
  /// solutions (the self-motion), not one.
  bool redundant() const { return dof > 6; }
};

inline RobotExpectations robot_expectations(const std::string& name) {
  const std::string dir = std::string(DANGERFIELD_SOURCE_DIR) + "/robots/" + name;
  const YAML::Node e = YAML::LoadFile(dir + "/expected.yaml");
  const YAML::Node robot = YAML::LoadFile(dir + "/" + name + ".yaml");
  RobotExpectations x;
  x.dof = e["dof"].as<int>();
  x.urdf = dir + "/" + robot["urdf"].as<std::string>();
  x.urdf_tip = e["urdf_tip"].as<std::string>();
  const auto t = e["tool_at_zero"].as<std::vector<double>>();
  x.tool_at_zero = Eigen::Vector3d(t.at(0), t.at(1), t.at(2));
  return x;
}

/// A person standing at floor point (x, y) in the NiTE layout, every joint at
/// `confidence` (the legs included: hips, knees, feet).
inline Skeleton standing_person(int id, double x, double y, double confidence = 1.0) {
  const SkeletonLayout nite = SkeletonLayout::nite15();
  Skeleton s = Skeleton::for_layout(nite);
  s.person = id;
  const std::pair<const char*, Eigen::Vector3d> joints[] = {{"head", {0, 0, 1.65}},
                                                            {"neck", {0, 0, 1.5}},
                                                            {"torso", {0, 0, 1.2}},
                                                            {"left_shoulder", {0, 0.2, 1.45}},
                                                            {"left_elbow", {0, 0.25, 1.15}},
                                                            {"left_hand", {0.05, 0.25, 0.9}},
                                                            {"right_shoulder", {0, -0.2, 1.45}},
                                                            {"right_elbow", {0, -0.25, 1.15}},
                                                            {"right_hand", {0.05, -0.25, 0.9}},
                                                            {"left_hip", {0, 0.1, 0.93}},
                                                            {"left_knee", {0.03, 0.1, 0.5}},
                                                            {"left_foot", {0, 0.1, 0.05}},
                                                            {"right_hip", {0, -0.1, 0.93}},
                                                            {"right_knee", {0.03, -0.1, 0.5}},
                                                            {"right_foot", {0, -0.1, 0.05}}};
  for (const auto& [name, p] : joints) {
    const auto i = static_cast<std::size_t>(nite.index(name));
    s.position[i] = Eigen::Vector3d(x, y, 0.0) + p;
    s.confidence[i] = confidence;
  }
  return s;
}

/// The paper's person in front of the IRB 140 (4 arm segments, a torso
/// triangle, a head sphere), shifted by `offset` (m).
inline std::vector<Obstacle> paper_person(const Eigen::Vector3d& offset = Eigen::Vector3d::Zero()) {
  const Eigen::Vector3d o = offset;
  return {
      Segment{Vec3(0.75, 0.45, 1.35) + o, Vec3(0.72, 0.40, 1.08) + o},
      Segment{Vec3(0.72, 0.40, 1.08) + o, Vec3(0.60, 0.30, 0.95) + o},
      Segment{Vec3(0.80, 0.05, 1.35) + o, Vec3(0.78, 0.02, 1.08) + o},
      Segment{Vec3(0.78, 0.02, 1.08) + o, Vec3(0.70, 0.10, 0.95) + o},
      Triangle{Vec3(0.75, 0.45, 1.35) + o, Vec3(0.80, 0.05, 1.35) + o, Vec3(0.80, 0.25, 0.90) + o},
      Sphere{Vec3(0.80, 0.25, 1.55) + o, 0.12}};
}

/// The same person with legs (docs/ssm.md): thigh and shank capsules from
/// hips beside the torso's lowest point down to the floor, 0.3 m below it.
inline std::vector<Obstacle> person_with_legs(
    const Eigen::Vector3d& offset = Eigen::Vector3d::Zero()) {
  std::vector<Obstacle> p = paper_person(offset);
  const Eigen::Vector3d o = offset;
  for (const double side : {0.1, -0.1}) {
    const Vec3 hip = Vec3(0.80, 0.25 + side, 0.90) + o, knee = Vec3(0.77, 0.25 + side, 0.47) + o,
               foot = Vec3(0.80, 0.25 + side, 0.02) + o;
    p.push_back(Capsule{{hip, knee}, 0.10});
    p.push_back(Capsule{{knee, foot}, 0.07});
  }
  return p;
}

inline std::string read_file(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

inline std::string data_path(const std::string& name) {
  return std::string(DANGERFIELD_TEST_DATA) + "/" + name;
}

}  // namespace dangerfield::testing
