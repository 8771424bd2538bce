// The dangerfield command-line tool. Exit codes: 0 success, 2 bad input
// (message on stderr naming the option or key and what was expected), 1 other.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "campaign_command.hpp"
#include "cell_commands.hpp"
#include "dangerfield/io/field_grid.hpp"
#include "dangerfield/io/field_json.hpp"
#include "dangerfield/io/resources.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "dangerfield/io/text_file.hpp"
#include "dangerfield/supervisor.hpp"
#include "sim_command.hpp"

namespace {

using dangerfield::Vec3;
using nlohmann::json;

struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

using dangerfield::io::vec_json;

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
                 {"position", vec_json(Vec3(tool.translation()))},
                 {"quaternion_wxyz", json::array({quat.w(), quat.x(), quat.y(), quat.z()})}};
  out["tool_jacobian"] = matrix_json(data.tool_jacobian);
  out["links"] = dangerfield::io::links_json(model, data);
  std::cout << out.dump(2) << "\n";
  return 0;
}

// The largest JSON input of `eval` and `field` (bytes): a cloud of 10^6 points fits.
constexpr std::size_t kMaxJsonBytes = std::size_t{64} << 20;

// Reads a JSON document from a file, or stdin for "" or "-": at most
// kMaxJsonBytes, and every object's keys once (the files are strict).
json read_json(const std::string& path, std::string* source) {
  std::string text;
  if (path.empty() || path == "-") {
    *source = "stdin";
    text = dangerfield::io::read_limited(std::cin, kMaxJsonBytes, *source);
  } else {
    *source = path;
    text = dangerfield::io::read_text_file(path, kMaxJsonBytes);
  }
  return dangerfield::io::parse_json_strict(text, *source);
}

// `dangerfield eval`: one query in, one answer out.
int run_eval(const std::string& input) {
  std::string source;
  const json doc = read_json(input, &source);
  const auto e = dangerfield::io::evaluate_field_query(doc, source);
  const json answer = dangerfield::io::eval_answer_json(*e);
  std::cout << answer.dump(2) << "\n";
  return 0;
}

// Runs a plotting script with the system interpreter (where apt puts
// matplotlib), whatever python3 comes first on PATH. Returns a message.
std::string run_plot_script(const std::string& script, const std::string& args) {
  const std::string python = "/usr/bin/python3";
  if (!std::filesystem::exists(python))
    return "figures skipped: " + python + " not found (make deps installs python3-matplotlib)";
  // Only a missing matplotlib gets the install hint; any other failure is the script's.
  const std::string probe = python + " -c 'import matplotlib' >/dev/null 2>&1";
  if (std::system(probe.c_str()) != 0)
    return "figures skipped: python3-matplotlib is not installed (make deps installs it)";
  const std::string cmd = python + " " + script + " " + args;
  const int rc = std::system(cmd.c_str());
  if (rc != 0)
    return "figures skipped: " + script + " failed (exit status " + std::to_string(rc) +
           "; its messages are above)";
  return "";
}

// `dangerfield field`: the field of the robot state on a grid: a VTK image for
// ParaView and three slices through a point as PNG pictures (paper Fig. 1).
int run_field(const std::string& input, std::vector<double> bounds, double resolution,
              std::vector<double> through, const std::string& out_dir) {
  namespace io = dangerfield::io;
  std::string source;
  const json doc = read_json(input, &source);
  const auto e = io::evaluate_field_query(doc, source);
  // The options as the library's grid and slices take them (io/field_grid.hpp).
  if (!bounds.empty() && bounds.size() != 6)
    throw BadInput("--bounds: expected 6 numbers xmin,xmax,ymin,ymax,zmin,zmax (m)");
  if (!through.empty() && through.size() != 3)
    throw BadInput("--through: expected 3 numbers x,y,z (m)");
  std::array<double, 6> box{};
  if (bounds.empty())
    box = io::link_bounds(e->data, 0.5);  // the wire model's box, 0.5 m larger on every side
  else
    std::copy(bounds.begin(), bounds.end(), box.begin());
  io::FieldGrid grid;
  try {
    grid = io::make_field_grid(box, resolution);
  } catch (const dangerfield::Error& err) {
    throw BadInput("--" + err.key() + ": " + err.expected());
  }
  const Vec3 centre = through.empty()
                          ? Vec3(dangerfield::tool_pose(e->model, e->data).translation())
                          : Vec3(through[0], through[1], through[2]);

  std::filesystem::create_directories(out_dir);
  const std::string vtk_path = out_dir + "/field.vtk";
  io::sample_field(e->field, e->data, e->query.qd, grid);
  io::write_vtk(grid, e->model.name(), vtk_path);
  const std::string slices_path = out_dir + "/field_slices.json";
  std::ofstream(slices_path)
      << io::field_slices_json(e->field, e->model, e->data, e->query.qd, grid, centre).dump();
  std::cout << "wrote " << vtk_path << " (" << grid.n[0] << " x " << grid.n[1] << " x " << grid.n[2]
            << " points; arrays sdf, ddf, df) and " << slices_path << "\n";
  const std::string note =
      run_plot_script(io::data_file("scripts/plot_field.py"), slices_path + " " + out_dir);
  if (!note.empty()) {
    std::cerr << "warning: " << note << "\n";
  } else {
    std::cout << "wrote " << out_dir << "/field_yz.png, field_xz.png, field_xy.png\n";
  }
  return 0;
}

int run_main(int argc, char** argv) {
  CLI::App app{
      "dangerfield: sensor-based trajectory generation around people, on the danger field"};
  app.require_subcommand(1);

  std::string robot = dangerfield::kDefaultRobot;
  std::vector<double> q;
  bool degrees = false;
  CLI::App* robot_cmd = app.add_subcommand(
      "robot", "Print a robot's joints, limits and wire model, and its kinematics at q (JSON)");
  robot_cmd->add_option("robot", robot, "Shipped robot name or path to its YAML")
      ->capture_default_str();
  robot_cmd->add_option("--q", q, "Joint positions (rad, m; comma separated); default all zero")
      ->delimiter(',');
  robot_cmd->add_flag("--deg", degrees, "Revolute values of --q are in degrees");

  std::string eval_input;
  CLI::App* eval_cmd = app.add_subcommand(
      "eval", "Danger field of a robot state against obstacles: JSON query in, JSON answer out");
  eval_cmd->add_option("--input", eval_input, "Query file (default: standard input)");

  std::string field_input, field_out = "field_out";
  std::vector<double> bounds, through;
  double resolution = 0.02;
  CLI::App* field_cmd = app.add_subcommand(
      "field", "The field of a robot state on a 3-D grid: field.vtk (ParaView) and PNG slices");
  field_cmd->add_option("--input", field_input, "Query file as for eval (default: standard input)");
  field_cmd
      ->add_option("--bounds", bounds,
                   "Grid box xmin,xmax,ymin,ymax,zmin,zmax (m); default: robot +0.5 m")
      ->delimiter(',');
  field_cmd->add_option("--resolution", resolution, "Grid spacing (m)")->capture_default_str();
  field_cmd
      ->add_option("--through", through,
                   "Point the slices pass through x,y,z (m); default: the tool")
      ->delimiter(',');
  field_cmd->add_option("--out", field_out, "Output directory")->capture_default_str();

  std::string sim_scenario = dangerfield::app::default_scenario();
  dangerfield::app::SimOutputs sim_outputs;
  CLI::App* sim_cmd = app.add_subcommand(
      "sim",
      "Run a scenario (default: the paper's machine-tending experiment) faster than real "
      "time: log.csv, summary.json and figures");
  sim_cmd->add_option("scenario", sim_scenario, "Scenario YAML")->capture_default_str();
  sim_cmd->add_option("--out", sim_outputs.out_dir, "Output directory")->capture_default_str();
  bool no_replay = false, no_figures = false;
  sim_cmd->add_flag("--no-replay", no_replay, "Do not record and write replay.html (faster)");
  sim_cmd->add_flag("--no-figures", no_figures, "Do not draw the PNG figures");
  sim_cmd
      ->add_option("--log-every", sim_outputs.log_every,
                   "Write every N-th cycle to log.csv (a long run's log is about 0.3 kB a row)")
      ->check(CLI::Range(1L, 1000000L))
      ->capture_default_str();
  sim_cmd->add_option("--record-person", sim_outputs.record_person,
                      "Also write the person's tracker frames to this file (skeleton stream "
                      "format, JSON lines)");
  sim_cmd
      ->add_option("--controller", sim_outputs.controller,
                   "Run this controller instead of the scenario's (docs/ssm.md)")
      ->check(CLI::IsMember(dangerfield::controller_names()));
  bool no_baseline = false;
  sim_cmd->add_flag("--no-baseline", no_baseline,
                    "Do not run the scenario with nobody for summary.json's cycle_time_loss_s");

  const dangerfield::app::CellCommands cell_commands(app);
  const dangerfield::app::CampaignCommand campaign_command(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    if (robot_cmd->parsed()) return run_robot(robot, q, degrees);
    if (eval_cmd->parsed()) return run_eval(eval_input);
    if (field_cmd->parsed()) return run_field(field_input, bounds, resolution, through, field_out);
    if (sim_cmd->parsed()) {
      sim_outputs.replay = !no_replay;
      sim_outputs.figures = !no_figures;
      sim_outputs.baseline = !no_baseline;
      return dangerfield::app::run_sim(sim_scenario, sim_outputs, run_plot_script);
    }
    if (const int code = cell_commands.run(); code >= 0) return code;
    if (const int code = campaign_command.run(); code >= 0) return code;
  } catch (const CLI::Error& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const dangerfield::io::ConfigError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const dangerfield::Error& e) {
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

}  // namespace

// The options' defaults (the data directory's robot and scenario) are found
// before the command line is parsed: a missing data directory is an error
// message too, not an abort.
int main(int argc, char** argv) {
  try {
    return run_main(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
}
