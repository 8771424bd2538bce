// `dangerfield run` and the simulated devices it can run against:
// `fake-robot`, `fake-ur`, `fake-ft`, `fake-person`.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "dangerfield/robot_model.hpp"

namespace dangerfield::app {

/// Adds the five subcommands to `app`; run() runs whichever was parsed and
/// returns its exit code, or -1 if none of them was. Bad options throw
/// CLI::ValidationError (exit code 2).
class CellCommands {
 public:
  explicit CellCommands(CLI::App& app);
  int run() const;

 private:
  // One subcommand and its options each.
  void add_run(CLI::App& app);
  void add_fake_robot(CLI::App& app);
  void add_fake_ur(CLI::App& app);
  void add_fake_ft(CLI::App& app);
  void add_fake_person(CLI::App& app);
  int fake_robot() const;
  int fake_ft() const;
  int fake_person() const;
  int fake_ur() const;
  CLI::App *run_ = nullptr, *fake_robot_ = nullptr, *fake_ft_ = nullptr, *fake_person_ = nullptr,
           *fake_ur_ = nullptr;
  // run
  std::string config_, log_dir_;
  double duration_s_ = -1.0;
  // fake-robot
  std::string robot_ = kDefaultRobot, pc_ = "127.0.0.1:6511", robot_bind_ = "127.0.0.1:6510",
              report_;
  std::vector<double> q0_deg_;
  double robot_duration_s_ = 10.0, loss_ = 0.0, duplicate_ = 0.0, reorder_ = 0.0, corrupt_ = 0.0,
         delay_ = 0.0, delay_s_ = 0.0, silence_every_s_ = 0.0, silence_s_ = 0.0,
         not_ready_from_s_ = -1.0, not_ready_s_ = 0.0, lag_delay_s_ = 0.012, lag_hz_ = 8.0;
  int seed_ = 1;
  // fake-ft
  std::string ft_bind_ = "127.0.0.1:49152";
  double ft_rate_hz_ = 1000.0, ft_duration_s_ = 10.0, ft_loss_ = 0.0, ft_truncate_ = 0.0,
         ft_status_error_ = 0.0, ft_out_of_range_ = 0.0, counts_per_force_ = 1e6,
         counts_per_torque_ = 1e6;
  std::vector<double> ft_offset_;
  std::vector<std::vector<double>> pushes_;  // each FROM_S,TO_S,fx,fy,fz
  // fake-ur
  std::string ur_robot_ = "ur5e", ur_rtde_ = "127.0.0.1:30004", ur_script_ = "127.0.0.1:30002",
              ur_report_;
  std::vector<double> ur_q0_deg_;
  double ur_duration_s_ = 10.0, ur_protective_at_s_ = -1.0, ur_protective_s_ = 1.0,
         ur_speed_scaling_ = 1.0, ur_speed_scaling_at_s_ = 0.0, ur_drop_at_s_ = -1.0,
         ur_stall_at_s_ = -1.0, ur_stall_s_ = 0.0, ur_garbage_at_s_ = -1.0;
  int ur_in_use_below_ = 24;
  // fake-person
  std::string person_to_ = "127.0.0.1:5005", person_bind_ = "127.0.0.1:5006", person_source_,
              person_layout_ = "nite15";
  bool person_loop_ = false;
  double person_duration_s_ = 0.0;
};

}  // namespace dangerfield::app
