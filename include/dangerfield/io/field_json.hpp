// JSON for the danger field: the `dangerfield eval` query and its answer
// (setup/offline only, not real-time). Schema: docs/formats.md, "Eval queries".
#pragma once

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "dangerfield/danger_field.hpp"
#include "dangerfield/io/config_error.hpp"
#include "dangerfield/io/mesh_loader.hpp"

namespace dangerfield::io {

/// The joint magnitudes a field query accepts (eval's JSON and Python):
/// beyond them the kinematics or the field lose all precision.
inline constexpr double kMaxQueryJoint = 100.0;           ///< |q| (rad or m)
inline constexpr double kMaxQueryJointVelocity = 1000.0;  ///< |qd| (rad/s or m/s)

/// A parsed query. The robot is loaded by the caller from `robot`.
struct FieldQuery {
  std::string robot = kDefaultRobot;
  VecX q;   ///< rad (m for prismatic); required.
  VecX qd;  ///< rad/s; default zeros.
  FieldParams params;
  std::vector<Obstacle> obstacles;
  /// Each obstacle's index in the query's list (its clouds counted): what a
  /// pair's `obstacle` names.
  std::vector<int> obstacle_index;
  PointCloud cloud;          ///< Every {"type":"cloud"} obstacle, merged (after its voxel filter).
  CloudParams cloud_params;  ///< "cloud_params": {"cutoff_m", "exact_ratio"}.
  /// The meshes of {"type":"mesh"} obstacles (shared: the obstacles point into it).
  std::shared_ptr<MeshStore> meshes = std::make_shared<MeshStore>();
};

/// Parses JSON text strictly: every object's keys once (a duplicate is a
/// ConfigError naming it; the parser would keep the last silently), syntax
/// errors and numbers that overflow (1e999) as ConfigError with a short excerpt.
nlohmann::json parse_json_strict(const std::string& text, const std::string& source);

/// Parses the robot name and field parameters (no robot needed yet); throws
/// ConfigError(source, 0, key, what was expected).
FieldQuery parse_field_query_header(const nlohmann::json& doc, const std::string& source);

/// Completes the query for a robot with `dof` joints: q, qd, obstacles (mesh
/// files relative to the directory of `source`, or the working directory).
void parse_field_query_body(const nlohmann::json& doc, const std::string& source, int dof,
                            FieldQuery& query);

/// A query evaluated: its robot, the field and the answer. Members are built
/// in order (the field refers to the model).
struct FieldAnswer {
  FieldAnswer(FieldQuery q, RobotModel m);  ///< Evaluates (setup: allocates, throws).
  FieldQuery query;
  RobotModel model;
  RobotData data;
  DangerField field;
  FieldResult result;
  CloudWorkspace cloud_workspace;
  CloudStats cloud_stats;
};
/// Parses a query (the robot loaded by its name), evaluates it: the work of
/// `dangerfield eval` and `field`. Throws ConfigError for bad input.
std::unique_ptr<FieldAnswer> evaluate_field_query(const nlohmann::json& doc,
                                                  const std::string& source);

/// The whole answer of `dangerfield eval` to a query: field_result_json()
/// with "within_limits" and "joints_outside_limits" (the field is defined
/// outside the joint limits too: flagged, not refused).
nlohmann::json eval_answer_json(const FieldAnswer& answer);

/// Reads {"k1",...,"d_min","quadrature_order"} over defaults; unknown keys are errors.
FieldParams parse_field_params(const nlohmann::json& j, const std::string& source,
                               const std::string& key, FieldParams defaults = {});

/// One obstacle primitive: {"type":"point","p":[..]}, {"type":"segment","a","b"},
/// {"type":"triangle","a","b","c"}, {"type":"sphere","center","radius"},
/// {"type":"capsule","a","b","radius"}, {"type":"box","center","size"[,"rpy_deg"]},
/// {"type":"mesh","file"[,"scale","position","rpy_deg"]} (the file relative to
/// `base_dir`, loaded into `meshes`; without a store a mesh is an error).
/// (Clouds are read by parse_field_query_body: an unknown type's message
/// lists `cloud` among the types; clouds_elsewhere false where none is taken.)
Obstacle parse_obstacle(const nlohmann::json& j, const std::string& source, const std::string& key,
                        MeshStore* meshes = nullptr, const std::filesystem::path& base_dir = {},
                        bool clouds_elsewhere = true);

/// [x, y, z] and [v0, v1, ...].
nlohmann::json vec_json(const Vec3& v);
nlohmann::json vec_json(const VecX& v);

/// The wire model at the current configuration: [{name, a, b, radius}, ...].
nlohmann::json links_json(const RobotModel& model, const RobotData& data);

/// The answer of `dangerfield eval`; `cloud` (the points and how their pairs
/// were integrated) when the query had a cloud. obstacle_index: each
/// obstacle's index in the input list (FieldQuery::obstacle_index); empty:
/// its own index.
nlohmann::json field_result_json(const RobotModel& model, const RobotData& data,
                                 const FieldResult& result, const PointCloud* cloud = nullptr,
                                 const CloudStats* cloud_stats = nullptr,
                                 std::span<const int> obstacle_index = {});

}  // namespace dangerfield::io
