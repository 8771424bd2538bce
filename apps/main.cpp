// The dangerfield command-line tool. Exit codes: 0 success, 2 bad input
// (message on stderr naming the option or key and what was expected), 1 other.
#include <CLI/CLI.hpp>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "dangerfield/io/robot_loader.hpp"

namespace {

using dangerfield::Vec3;
using nlohmann::json;

struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

json vec_json(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }

json matrix_json(const Eigen::MatrixXd& m) {
  json rows = json::array();
  for (int r = 0; r < m.rows(); ++r) {
    json row = json::array();
    for (int c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

// `dangerfield robot`: the model, and its kinematics at one configuration.
int run_robot(const std::string& robot, std::vector<double> q_in, bool degrees) {
  const dangerfield::RobotModel model = dangerfield::io::load_robot(robot);
  dangerfield::VecX q = dangerfield::VecX::Zero(model.dof());
  if (!q_in.empty()) {
    if (static_cast<int>(q_in.size()) != model.dof())
      throw BadInput("--q: expected " + std::to_string(model.dof()) + " joint values, got " +
                     std::to_string(q_in.size()));
    for (int k = 0; k < model.dof(); ++k) {
      const double v = q_in[static_cast<std::size_t>(k)];
      if (!std::isfinite(v))
        throw BadInput("--q[" + std::to_string(k) + "]: expected a finite number");
      q[k] = degrees && model.joints()[static_cast<std::size_t>(k)].type ==
                            dangerfield::JointType::kRevolute
                 ? v * M_PI / 180.0
                 : v;
    }
  }
  dangerfield::RobotData data(model);
  dangerfield::forward_kinematics(model, data, q);
  dangerfield::compute_tool_jacobian(model, data);

  json out;
  out["robot"] = model.name();
  out["dof"] = model.dof();
  out["q"] = json(std::vector<double>(q.data(), q.data() + q.size()));
  json joints = json::array();
  for (const auto& j : model.joints())
    joints.push_back(
        {{"name", j.name},
         {"type", j.type == dangerfield::JointType::kRevolute ? "revolute" : "prismatic"},
         {"lower", j.limits.lower},
         {"upper", j.limits.upper},
         {"velocity", j.limits.velocity},
         {"acceleration", j.limits.acceleration}});
  out["joints"] = joints;
  const auto check = dangerfield::check_limits(model, q, dangerfield::VecX::Zero(model.dof()),
                                               dangerfield::VecX());
  out["within_limits"] = check.ok();
  const Eigen::Isometry3d& tool = dangerfield::tool_pose(model, data);
  const Eigen::Quaterniond quat(tool.linear());
  out["tool"] = {{"frame", model.frames()[static_cast<std::size_t>(model.tool_frame())].name},
                 {"position", vec_json(tool.translation())},
                 {"quaternion_wxyz", json::array({quat.w(), quat.x(), quat.y(), quat.z()})}};
  out["tool_jacobian"] = matrix_json(data.tool_jacobian);
  json links = json::array();
  for (std::size_t i = 0; i < model.links().size(); ++i)
    links.push_back({{"name", model.links()[i].name},
                     {"a", vec_json(data.link_segments[i].a)},
                     {"b", vec_json(data.link_segments[i].b)},
                     {"radius", model.links()[i].radius}});
  out["links"] = links;
  std::cout << out.dump(2) << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "dangerfield: sensor-based trajectory generation around people, on the danger field"};
  app.require_subcommand(1);

  std::string robot = "irb140";
  std::vector<double> q;
  bool degrees = false;
  CLI::App* robot_cmd = app.add_subcommand(
      "robot", "Print a robot's joints, limits and wire model, and its kinematics at q (JSON)");
  robot_cmd->add_option("robot", robot, "Shipped robot name or path to its YAML")
      ->capture_default_str();
  robot_cmd->add_option("--q", q, "Joint positions (rad, m; comma separated); default all zero")
      ->delimiter(',');
  robot_cmd->add_flag("--deg", degrees, "Revolute values of --q are in degrees");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    if (robot_cmd->parsed()) return run_robot(robot, q, degrees);
  } catch (const dangerfield::io::ConfigError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const BadInput& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 1;
}
