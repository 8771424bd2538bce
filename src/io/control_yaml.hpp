// Readers for the YAML sections shared by scenarios (`dangerfield sim`) and
// cell files (`dangerfield run`): generator, field, supervisor, task and body.
// Strict: unknown keys, wrong types and out-of-range values are ConfigErrors
// naming the file, line and key. Keys: docs/formats.md.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "dangerfield/io/mesh_loader.hpp"
#include "dangerfield/person.hpp"
#include "dangerfield/supervisor.hpp"
#include "io/yaml_map.hpp"

namespace dangerfield::io {

/// Fails at `key` with "expected EXPECTED" unless ok.
void check(bool ok, YamlMap& m, const std::string& key, const std::string& expected);
double positive(YamlMap& m, const std::string& key);
double positive(YamlMap& m, const std::string& key, double fallback);
double non_negative(YamlMap& m, const std::string& key, double fallback);
double probability(YamlMap& m, const std::string& key, double fallback);
/// A number in [lo, hi] (its documented sane range), `unit` for the message
/// ("s", "Hz"); the fallback when the key is absent.
double in_range(YamlMap& m, const std::string& key, double fallback, double lo, double hi,
                const std::string& unit);
/// The same for a required key.
double in_range(YamlMap& m, const std::string& key, double lo, double hi, const std::string& unit);

/// Runs the library's own validation and reports its complaint ("NAME:
/// expected ..., got ...") at the line of the key it names: one set of rules
/// for the library and the files.
void validated(YamlMap& m, const std::function<void()>& validate);

void read_generator(YamlMap m, GeneratorParams& p);
void read_field(YamlMap m, FieldParams& f);
/// `max_age_given` (if set) tells whether the file gave max_obstacle_age_s
/// (else the caller may derive it from the tracker: stale_bound_s()).
void read_supervisor(YamlMap m, SupervisorParams& s, bool* max_age_given = nullptr);
/// The `ssm` mapping's terms (ISO/TS 15066), checked together.
void read_ssm(YamlMap m, SsmParams& p);
/// `controller` (danger_field, danger_field+ssm, ssm or zone_stop; default
/// danger_field) and its sections `ssm` (GeneratorParams::ssm) and `zone`
/// (SupervisorParams::zone) of a scenario or cell file.
void read_controller(YamlMap& root, SupervisorParams& s, GeneratorParams& g);
/// A path controller's task must be joint goals: else a complaint at `controller`.
void check_controller_task(YamlMap& root, const SupervisorParams& s, const Task& task);
/// `period_s`, `generator` and `field` of a scenario, a cell file or a
/// binding's mapping: the generator's own sections.
void read_generator_sections(YamlMap& root, GeneratorParams& generator);
/// The control sections of a scenario, a cell file or a binding's mapping:
/// `period_s`, `generator`, `field`, `supervisor` (required), `controller`
/// with `ssm` and `zone`, and `task` (required; joint goals from poses in
/// the branch of `start_q` if given), in that order. `max_age_given` as for
/// read_supervisor().
void read_control(YamlMap& root, const RobotModel& model, GeneratorParams& generator,
                  SupervisorParams& supervisor, Task& task, const VecX* start_q = nullptr,
                  bool* max_age_given = nullptr);
/// Roll, pitch, yaw (deg, applied x then y then z in the fixed frame) of
/// `key`, identity if absent.
Eigen::Matrix3d rotation_rpy_deg(YamlMap& m, const std::string& key);
/// Waypoints by q_deg (joint goals) or position + rpy_deg (turned into joint
/// goals by inverse kinematics in the branch of the configuration before:
/// the last joint goal, else `start_q` if given; `branch` names it; or kept
/// Cartesian with `attraction: cartesian`). Joint goals must lie
/// position_margin (rad or m; the generator's) inside the limits.
void read_task(YamlMap m, const RobotModel& model, Task& task, const VecX* start_q = nullptr,
               double position_margin = 0.0);
/// The optional radii mapping (upper_arm, forearm, head, thigh, shank,
/// leg_reach), min_confidence and parts (full or paper) of a person section.
void read_body(YamlMap& m, BodyRadii& radii, double& min_confidence, BodyParts* parts = nullptr);
/// The robot named by `key`, its loader's complaint at that key's line.
RobotModel read_robot(YamlMap& m, const std::string& key);
/// Joint angles in degrees of `key`, as radians, checked against the limits.
VecX read_joints_deg(YamlMap& m, const RobotModel& model, const std::string& key);

/// The list `key` of named obstacles, {name, type, ...} with every type and
/// key of eval's obstacles (point, segment, triangle, sphere, capsule, box,
/// mesh; docs/formats.md), mesh files relative to the directory of the YAML
/// file; or the name of a YAML file whose `key` holds the list (relative to
/// this file), so that several files share one cell.
void read_static_obstacles(YamlMap& m, const std::string& key, StaticObstacles& out);
/// `static_obstacles` of a scenario or cell file, if present, with the
/// generator's capacity raised to hold them.
void read_static_obstacles(YamlMap& root, StaticObstacles& out, GeneratorParams& generator);

}  // namespace dangerfield::io
