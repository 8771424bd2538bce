// `dangerfield run --config CELL.yaml` and the simulated devices:
// `fake-robot`, `fake-ft`, `fake-person`. SIGINT/SIGTERM stop each of them;
// `run` then brakes to standstill while still answering the robot.
#include "cell_commands.hpp"

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "dangerfield/cell/cell.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "dangerfield/io/skeleton_json.hpp"
#include "dangerfield/peers/fake_robot.hpp"
#include "dangerfield/peers/fake_sensors.hpp"
#include "dangerfield/peers/fake_ur.hpp"
#include "dangerfield/sim/simulator.hpp"

namespace dangerfield::app {
namespace {

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free, "set from a signal handler");

extern "C" void on_signal(int) { g_stop = true; }

void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

// An ADDRESS:PORT option, or a CLI error naming it.
drivers::UdpEndpoint endpoint(const std::string& option, const std::string& text) {
  try {
    return drivers::parse_endpoint(text);
  } catch (const Error& e) {
    throw CLI::ValidationError(option, e.what());
  }
}

// A fake robot's --q0-deg (rad; empty: all zero), one value per joint.
VecX start_joints(const std::vector<double>& q0_deg, const RobotModel& model) {
  if (q0_deg.empty()) return VecX();
  if (static_cast<int>(q0_deg.size()) != model.dof())
    throw CLI::ValidationError("--q0-deg", "expected " + std::to_string(model.dof()) +
                                               " values, got " + std::to_string(q0_deg.size()));
  return Eigen::Map<const VecX>(q0_deg.data(), model.dof()) * (M_PI / 180.0);
}

void write_file(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text << "\n";
  if (!f) throw std::runtime_error(path + ": cannot write");
}

int run_cell(const std::string& config_path, const std::string& log_dir, double duration_s) {
  cell::CellConfig config = cell::load_cell_config(config_path);
  if (duration_s >= 0.0) config.duration_s = duration_s;
  std::string cycles_csv;
  std::ofstream transitions;
  if (!log_dir.empty()) {
    std::filesystem::create_directories(log_dir);
    cycles_csv = log_dir + "/cycles.csv";
    transitions.open(log_dir + "/transitions.csv");
    if (!transitions) throw std::runtime_error(log_dir + "/transitions.csv: cannot write");
    transitions << "t_s,from,to,reason,df,cycle,waypoint\n";
  }
  cell::CellRunner runner(config, cycles_csv);
  if (config.protocol == cell::RobotProtocol::kRtde)
    std::fprintf(stderr, "run: %s, RTDE to %s:%u (program to port %u)", config.file.c_str(),
                 config.rtde.client.controller.address.c_str(), config.rtde.client.controller.port,
                 config.rtde.client.script_port);
  else
    std::fprintf(stderr, "run: %s, EGM on %s:%u (allowed: %zu address(es))", config.file.c_str(),
                 config.egm.server.bind.address.c_str(), runner.egm_port(),
                 config.egm.server.allowed.size());
  if (config.tracker)
    std::fprintf(stderr, ", tracker on %s:%u", config.tracker->bind.address.c_str(),
                 runner.tracker_port());
  if (config.force)
    std::fprintf(stderr, ", Net F/T %s:%u", config.force->netft.sensor.address.c_str(),
                 config.force->netft.sensor.port);
  std::fprintf(stderr, "\nrun: waiting for the robot; Ctrl-C brakes to standstill and stops\n");
  install_signal_handlers();
  cell::CellHooks hooks;
  hooks.on_transition = [&](const Transition& t) {
    std::fprintf(stderr, "run: t = %8.3f s  %s -> %s: %s%s%s (DF %.2f, cycle %d, waypoint %d)\n",
                 t.t_s, to_string(t.from), to_string(t.to), to_string(t.reason),
                 t.detail[0] != '\0' ? ": " : "", t.detail, t.df, t.cycle + 1, t.waypoint + 1);
    if (t.reason == TransitionReason::kStalled)
      std::fprintf(stderr,
                   "run: the task cannot go on by itself: the arm holds still; stop the run "
                   "(Ctrl-C), correct the task and start again\n");
    if (transitions.is_open())
      transitions << t.t_s << "," << to_string(t.from) << "," << to_string(t.to) << ",\""
                  << to_string(t.reason) << (t.detail[0] != '\0' ? ": " : "") << t.detail << "\","
                  << t.df << "," << t.cycle << "," << t.waypoint << "\n";
  };
  const cell::RunStats stats = runner.run(g_stop, hooks);
  for (const std::string& w : stats.realtime.warnings)
    std::fprintf(stderr, "warning: %s\n", w.c_str());
  std::printf("%s", stats.to_text().c_str());
  if (!log_dir.empty()) {
    write_file(log_dir + "/run_stats.json", stats.to_json());
    std::printf("wrote %s/run_stats.json, cycles.csv, transitions.csv\n", log_dir.c_str());
  }
  return 0;
}

// A probability option in [0, 1], its default shown.
void add_probability(CLI::App* cmd, const std::string& name, double& value,
                     const std::string& what) {
  cmd->add_option(name, value, what)->check(CLI::Range(0.0, 1.0))->capture_default_str();
}

}  // namespace

CellCommands::CellCommands(CLI::App& app) {
  add_run(app);
  add_fake_robot(app);
  add_fake_ur(app);
  add_fake_ft(app);
  add_fake_person(app);
}

void CellCommands::add_run(CLI::App& app) {
  run_ = app.add_subcommand(
      "run",
      "The real-time loop against a robot (ABB EGM or UR RTDE), a Net F/T and a body tracker");
  run_->add_option("--config", config_, "Cell file (YAML; keys: docs/formats.md)")->required();
  run_->add_option("--log", log_dir_,
                   "Directory for run_stats.json, cycles.csv (every cycle) and transitions.csv");
  run_->add_option("--duration", duration_s_, "Stop (braking) after this many seconds")
      ->check(CLI::NonNegativeNumber);
}

void CellCommands::add_fake_robot(CLI::App& app) {
  fake_robot_ = app.add_subcommand(
      "fake-robot",
      "A simulated IRC5 on EGM: sends EgmRobot every 4 ms, follows the references with a lag, "
      "injects faults, reports what it received");
  fake_robot_->add_option("--robot", robot_, "Robot name or YAML")->capture_default_str();
  fake_robot_->add_option("--pc", pc_, "The EGM server (ADDRESS:PORT)")->capture_default_str();
  fake_robot_
      ->add_option("--bind", robot_bind_,
                   "Our address (ADDRESS:PORT; the cell's egm.allowed names it)")
      ->capture_default_str();
  fake_robot_->add_option("--duration", robot_duration_s_, "Seconds to run")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  fake_robot_->add_option("--q0-deg", q0_deg_, "Start joints (deg, comma separated)")
      ->delimiter(',');
  add_probability(fake_robot_, "--loss", loss_, "Probability that a message is not sent");
  add_probability(fake_robot_, "--duplicate", duplicate_, "... that it is sent twice");
  add_probability(fake_robot_, "--reorder", reorder_, "... that it is sent after the next one");
  add_probability(fake_robot_, "--corrupt", corrupt_, "... that 3 of its bytes are changed");
  add_probability(fake_robot_, "--delay", delay_, "... that it is delayed by --delay-s");
  fake_robot_->add_option("--delay-s", delay_s_, "Delay of a delayed message (s)")
      ->check(CLI::NonNegativeNumber);
  fake_robot_->add_option("--silence-every", silence_every_s_, "A burst of silence every S s")
      ->check(CLI::NonNegativeNumber);
  fake_robot_->add_option("--silence", silence_s_, "Length of a burst of silence (s)")
      ->check(CLI::NonNegativeNumber);
  fake_robot_->add_option("--not-ready-from", not_ready_from_s_, "Motors off from this time (s)");
  fake_robot_->add_option("--not-ready", not_ready_s_, "... for this long (s)")
      ->check(CLI::NonNegativeNumber);
  fake_robot_->add_option("--lag-delay", lag_delay_s_, "The arm's pure delay (s)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  fake_robot_->add_option("--lag-hz", lag_hz_, "Natural frequency of the arm's lag (Hz)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  fake_robot_->add_option("--seed", seed_, "Random seed")->check(CLI::NonNegativeNumber);
  fake_robot_->add_option("--report", report_, "Write the report (JSON) to this file");
}

void CellCommands::add_fake_ur(CLI::App& app) {
  fake_ur_ = app.add_subcommand(
      "fake-ur",
      "A simulated UR e-Series controller: RTDE v2 on the 500 Hz clock, the script port, the "
      "servo program's keep-alive stop, a servo lag, faults");
  fake_ur_->add_option("--robot", ur_robot_, "Robot name or YAML (6 joints)")
      ->capture_default_str();
  fake_ur_->add_option("--rtde", ur_rtde_, "Our RTDE port (ADDRESS:PORT)")->capture_default_str();
  fake_ur_->add_option("--script", ur_script_, "Our script port (ADDRESS:PORT)")
      ->capture_default_str();
  fake_ur_->add_option("--duration", ur_duration_s_, "Seconds to run")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  fake_ur_->add_option("--q0-deg", ur_q0_deg_, "Start joints (deg, comma separated)")
      ->delimiter(',');
  fake_ur_->add_option("--protective-stop-at", ur_protective_at_s_,
                       "A protective stop at this time (s): the program ends");
  fake_ur_->add_option("--protective-stop", ur_protective_s_, "... lasting this long (s)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  fake_ur_->add_option("--speed-scaling", ur_speed_scaling_, "The speed slider, [0, 1]")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  fake_ur_->add_option("--speed-scaling-at", ur_speed_scaling_at_s_, "... from this time (s)")
      ->check(CLI::NonNegativeNumber);
  fake_ur_->add_option("--drop-at", ur_drop_at_s_, "Close the RTDE connection at this time (s)");
  fake_ur_->add_option("--stall-at", ur_stall_at_s_, "Send no state from this time (s)");
  fake_ur_->add_option("--stall", ur_stall_s_, "... for this long (s)")
      ->check(CLI::NonNegativeNumber);
  fake_ur_->add_option("--garbage-at", ur_garbage_at_s_, "Send a broken header at this time (s)");
  fake_ur_
      ->add_option("--registers-in-use-below", ur_in_use_below_,
                   "Input registers below this are held by another client (IN_USE)")
      ->check(CLI::Range(0, 48))
      ->capture_default_str();
  fake_ur_->add_option("--report", ur_report_, "Write the report (JSON) to this file");
}

void CellCommands::add_fake_ft(CLI::App& app) {
  fake_ft_ = app.add_subcommand(
      "fake-ft", "A simulated ATI Net F/T: answers RDT requests and streams records");
  fake_ft_->add_option("--bind", ft_bind_, "Our address (ADDRESS:PORT)")->capture_default_str();
  fake_ft_->add_option("--rate", ft_rate_hz_, "Records per second")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  fake_ft_->add_option("--duration", ft_duration_s_, "Seconds to run")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  fake_ft_->add_option("--offset", ft_offset_, "The sensor's offset fx,fy,fz,tx,ty,tz (N, N m)")
      ->delimiter(',')
      ->expected(6);
  fake_ft_
      ->add_option("--push", pushes_,
                   "A push FROM_S,TO_S,fx,fy,fz (N, sensor frame; time from the start of "
                   "streaming); repeatable")
      ->delimiter(',');
  fake_ft_->add_option("--counts-per-force", counts_per_force_)->check(CLI::PositiveNumber);
  fake_ft_->add_option("--counts-per-torque", counts_per_torque_)->check(CLI::PositiveNumber);
  add_probability(fake_ft_, "--loss", ft_loss_, "Probability that a record is not sent");
  add_probability(fake_ft_, "--truncate", ft_truncate_, "... that it is cut short");
  add_probability(fake_ft_, "--status-error", ft_status_error_, "... that it reports a fault");
  add_probability(fake_ft_, "--out-of-range", ft_out_of_range_, "... that it reads 100 kN");
}

void CellCommands::add_fake_person(CLI::App& app) {
  fake_person_ = app.add_subcommand(
      "fake-person",
      "A simulated body tracker: streams a scenario's person, a recording, or nobody in view");
  fake_person_->add_option("source", person_source_,
                           "Scenario YAML (its person) or recording (.jsonl); none: nobody");
  fake_person_->add_option("--to", person_to_, "The tracker port of `run` (ADDRESS:PORT)")
      ->capture_default_str();
  fake_person_
      ->add_option("--bind", person_bind_,
                   "Our address (ADDRESS:PORT; the cell's tracker.allowed names it)")
      ->capture_default_str();
  fake_person_->add_option("--layout", person_layout_, "Layout of a recording")
      ->capture_default_str();
  fake_person_->add_flag("--loop", person_loop_, "Start again after the last frame");
  fake_person_->add_option("--duration", person_duration_s_, "Seconds to stream (0: all frames)")
      ->check(CLI::NonNegativeNumber);
}

int CellCommands::run() const {
  if (run_->parsed()) return run_cell(config_, log_dir_, duration_s_);
  if (fake_robot_->parsed()) return fake_robot();
  if (fake_ft_->parsed()) return fake_ft();
  if (fake_person_->parsed()) return fake_person();
  if (fake_ur_->parsed()) return fake_ur();
  return -1;
}

// `dangerfield fake-robot`: the simulated IRC5 with its faults.
int CellCommands::fake_robot() const {
  const RobotModel model = io::load_robot(robot_);
  peers::FakeRobotParams p;
  p.pc = endpoint("--pc", pc_);
  p.bind = endpoint("--bind", robot_bind_);
  p.duration_s = robot_duration_s_;
  p.q0 = start_joints(q0_deg_, model);
  p.loss = loss_;
  p.duplicate = duplicate_;
  p.reorder = reorder_;
  p.corrupt = corrupt_;
  p.delay = delay_;
  p.delay_s = delay_s_;
  p.silence_every_s = silence_every_s_;
  p.silence_s = silence_s_;
  p.not_ready_from_s = not_ready_from_s_;
  p.not_ready_s = not_ready_s_;
  p.arm.delay_s = lag_delay_s_;
  p.arm.natural_frequency_hz = lag_hz_;
  p.seed = static_cast<std::uint64_t>(seed_);
  install_signal_handlers();
  std::fprintf(stderr, "fake-robot: %s, sending to %s:%u for %.1f s\n", model.name().c_str(),
               p.pc.address.c_str(), p.pc.port, p.duration_s);
  const peers::FakeRobotReport r = peers::run_fake_robot(model, p, &g_stop);
  std::printf("%s\n", r.to_json().c_str());
  if (!report_.empty()) write_file(report_, r.to_json());
  return 0;
}

// `dangerfield fake-ur`: the simulated UR controller with its faults.
int CellCommands::fake_ur() const {
  const RobotModel model = io::load_robot(ur_robot_);
  if (model.dof() != 6)
    throw CLI::ValidationError("--robot", model.name() + " has " + std::to_string(model.dof()) +
                                              " joints; a UR arm has 6");
  peers::FakeUrParams p;
  p.rtde = endpoint("--rtde", ur_rtde_);
  p.script = endpoint("--script", ur_script_);
  p.duration_s = ur_duration_s_;
  p.q0 = start_joints(ur_q0_deg_, model);
  p.protective_stop_at_s = ur_protective_at_s_;
  p.protective_stop_s = ur_protective_s_;
  p.speed_scaling = ur_speed_scaling_;
  p.speed_scaling_at_s = ur_speed_scaling_at_s_;
  p.drop_at_s = ur_drop_at_s_;
  p.stall_at_s = ur_stall_at_s_;
  p.stall_s = ur_stall_s_;
  p.garbage_at_s = ur_garbage_at_s_;
  p.registers_in_use_below = ur_in_use_below_;
  install_signal_handlers();
  std::fprintf(stderr, "fake-ur: %s, RTDE on %s:%u, script port %u, for %.1f s\n",
               model.name().c_str(), p.rtde.address.c_str(), p.rtde.port, p.script.port,
               p.duration_s);
  const peers::FakeUrReport r = peers::run_fake_ur(model, p, &g_stop);
  std::printf("%s\n", r.to_json().c_str());
  if (!ur_report_.empty()) write_file(ur_report_, r.to_json());
  return 0;
}

// `dangerfield fake-ft`: the simulated Net F/T with its offset, pushes and faults.
int CellCommands::fake_ft() const {
  peers::FakeFtParams p;
  p.bind = endpoint("--bind", ft_bind_);
  p.rate_hz = ft_rate_hz_;
  p.duration_s = ft_duration_s_;
  p.calibration = {counts_per_force_, counts_per_torque_};
  if (!ft_offset_.empty()) p.offset = Eigen::Map<const drivers::Wrench>(ft_offset_.data());
  for (const std::vector<double>& v : pushes_) {
    // CLI11 split the numbers; their count and order are ours to check.
    std::ostringstream joined;
    for (std::size_t i = 0; i < v.size(); ++i) joined << (i > 0 ? "," : "") << v[i];
    const std::string text = joined.str();
    if (v.size() != 5 ||
        !std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); }))
      throw CLI::ValidationError("--push", "'" + text + "': expected FROM_S,TO_S,fx,fy,fz");
    if (!(v[1] > v[0]))
      throw CLI::ValidationError(
          "--push", "'" + text + "': expected FROM_S,TO_S,fx,fy,fz with TO_S > FROM_S");
    peers::FtPush push;
    push.from_s = v[0];
    push.to_s = v[1];
    push.wrench.head<3>() = Vec3(v[2], v[3], v[4]);
    p.pushes.push_back(push);
  }
  p.loss = ft_loss_;
  p.truncate = ft_truncate_;
  p.status_error = ft_status_error_;
  p.out_of_range = ft_out_of_range_;
  peers::FakeFtSensor sensor(p);
  install_signal_handlers();
  std::fprintf(stderr, "fake-ft: RDT on %s:%u for %.1f s\n", p.bind.address.c_str(), sensor.port(),
               p.duration_s);
  std::printf("%s\n", sensor.run(&g_stop).to_json().c_str());
  return 0;
}

// `dangerfield fake-person`: a tracker streaming a scenario's person, a recording or nobody.
int CellCommands::fake_person() const {
  peers::FakePersonParams p;
  p.to = endpoint("--to", person_to_);
  p.bind = endpoint("--bind", person_bind_);
  p.loop = person_loop_;
  p.duration_s = person_duration_s_;
  const std::filesystem::path source = person_source_;
  if (source.empty()) {
    if (person_duration_s_ <= 0.0 && !person_loop_)
      std::fprintf(stderr, "fake-person: nobody in view, until Ctrl-C\n");
  } else if (source.extension() == ".yaml" || source.extension() == ".yml") {
    const sim::Scenario sc = sim::load_scenario(source.string());
    if (!sc.replay.empty()) {
      p.layout = sc.replay_layout;
      p.frames = sc.replay;
    } else if (!sc.people.empty()) {
      // The scenario's people as their trackers deliver them, without the
      // robot (a real cell's arm moves as it will), in capture order.
      p.layout = sim::SyntheticPerson::layout();
      p.frames = sim::people_frames(sc);
    } else {
      throw CLI::ValidationError("source", source.string() + ": the scenario has no person");
    }
  } else {
    p.layout = io::skeleton_layout(person_layout_);
    p.frames = io::read_tracker_file(source.string(), p.layout, PeopleTracks::kMaxPeople);
  }
  install_signal_handlers();
  std::fprintf(stderr, "fake-person: %zu frames to %s:%u\n", p.frames.size(), p.to.address.c_str(),
               p.to.port);
  const peers::FakePersonReport r = peers::run_fake_person(p, &g_stop);
  std::printf("%s\n", r.to_json().c_str());
  return 0;
}

}  // namespace dangerfield::app
