// The real-time loop of `dangerfield run` (docs/design.md sec. 7 and 8): the robot
// controller clocks it (one EgmRobot every 4 ms); each message is answered
// with one EgmSensor whose joint references come from the supervisor and the
// trajectory generator, fed with the newest force/torque reading and the
// newest tracked person. Setup (config, sockets, threads) allocates and
// throws; the cycle does neither.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dangerfield/drivers/egm_server.hpp"
#include "dangerfield/drivers/netft.hpp"
#include "dangerfield/drivers/rtde.hpp"
#include "dangerfield/drivers/skeleton_receiver.hpp"
#include "dangerfield/io/mesh_loader.hpp"
#include "dangerfield/people.hpp"
#include "dangerfield/supervisor.hpp"

namespace dangerfield::cell {

/// What the loop checks of every robot message, whatever the protocol; the
/// keys sit in the protocol's section of the cell file (`egm:`).
struct RobotChecks {
  /// A message that waited longer than this in the kernel before the loop
  /// read it is not answered: a reference for a state that old is stale (s).
  double reply_deadline_s = 0.002;
  /// Measured joints further than this outside the joint limits, or that moved
  /// by more than twice the speed limit allows plus this since the last
  /// plausible message (a corrupted value), are rejected (rad).
  double joint_tolerance_rad = 1.0 * M_PI / 180.0;
  /// Rejected robot messages in a row (malformed, non-finite, out of range)
  /// that make a protective stop; fewer are skipped and counted.
  int max_consecutive_invalid = 3;
};

/// ABB Externally Guided Motion (`egm:`): the server and the message checks.
struct EgmConfig : RobotChecks {
  drivers::EgmServerParams server;
};

/// Universal Robots' Real-Time Data Exchange (`rtde:`): the client, the servo
/// program's parameters and the message checks.
struct RtdeConfig : RobotChecks {
  drivers::RtdeClientParams client;  ///< Its script: the program with the values below.
  std::string script_file;           ///< The servo program's template (as the file names it).
  double lookahead_s = 0.1;          ///< servoj's lookahead_time, [0.03, 0.2] (s).
  double gain = 300.0;               ///< servoj's gain, [100, 2000].
  double keepalive_timeout_s = 0.1;  ///< The program stops the arm after this long unfed (s).
  double stop_deceleration = 3.0;    ///< stopj's deceleration (rad/s^2).
  double reconnect_s = 1.0;          ///< Between connection attempts while the link is down (s).
  double script_resend_s = 2.0;      ///< Between re-sends of an ended program (s).
};

/// The servo program's text for c: the template with its {{...}} values;
/// throws io::ConfigError naming `file` if a placeholder is left unfilled.
std::string servo_program(const std::string& template_text, const RtdeConfig& c, double period_s,
                          const std::string& file);

/// The robot's protocol, chosen by its section in the cell file. Another
/// protocol adds a value here, its config and its entry in the protocols'
/// table (src/cell/cell_config.cpp: section, reader, link, checks); the loop
/// does not change (docs/architecture.md).
enum class RobotProtocol { kEgm, kRtde };
/// Its section's name in the cell file ("egm").
const char* to_string(RobotProtocol protocol) noexcept;

/// A robot link's counters as it reports them (RobotLink::report): the
/// object named `protocol` in run_stats.json, in the link's order.
struct LinkCounters {
  std::string protocol;  ///< The link's section ("egm"); empty before a report.
  std::vector<std::pair<std::string, long>> counts;
  long missed = 0;  ///< Its share of RunStats::missed_cycles (lost, superseded, malformed).
  /// The robot's last text message, if its protocol has them (RTDE: "source: message").
  std::string last_message;
  /// The count named key; throws std::out_of_range naming it if the link has none.
  long at(std::string_view key) const;
};

struct ForceSensorConfig {
  drivers::NetFtParams netft;
  drivers::ToolLoad tool;
  /// The sensor frame in the robot model's tool frame.
  Eigen::Isometry3d sensor_in_tool = Eigen::Isometry3d::Identity();
  double max_force_n = 0.0;    ///< The sensor's rated range: larger readings are rejected.
  double max_torque_nm = 0.0;  ///< Likewise for the torque.
  double bias_s = 0.2;         ///< Readings averaged at start, arm at rest, nobody touching.
  /// The arm is held until the sensor has streamed for bias_s; if it has not
  /// begun within this long of the robot's first message (the start request
  /// repeated meanwhile), run() fails with a message naming the sensor (s).
  double start_timeout_s = 10.0;
};

struct TrackerConfig {
  drivers::UdpEndpoint bind{"127.0.0.1", 5005};  ///< Loopback unless configured.
  /// The tracker: "ADDRESS:PORT", or "ADDRESS" for any port of it (weaker).
  std::vector<std::string> allowed;
  SkeletonLayout layout;
  PrimitiveJoints joints;
  BodyRadii radii;
  double min_confidence = 0.5;
  double latency_s = 0.0;  ///< Added to each frame's age: the tracker's own delay (s).
  /// Its frame rate (Hz); 0: not given. With it, a cell that leaves
  /// supervisor.max_obstacle_age_s out gets stale_bound_s() of the tracker.
  double rate_hz = 0.0;
  int max_people = PeopleTracks::kDefaultMaxPeople;  ///< People tracked at once.
  BodyParts parts = BodyParts::kFull;                ///< The body everyone is tracked with.
  /// Who guides the tool: when a push appears (above supervisor.stall_force_n),
  /// the person whose tracked hand is nearest the tool, if within this (m);
  /// nobody's within it: a push by someone unknown (docs/drivers.md).
  double guide_distance_m = 0.3;
};

struct RealtimeConfig {
  int fifo_priority = 0;     ///< 1-99: SCHED_FIFO for the loop thread; 0: normal scheduling.
  bool lock_memory = false;  ///< mlockall(MCL_CURRENT | MCL_FUTURE).
  int cpu = -1;              ///< Pin the loop thread to this CPU; -1: no pinning.
};

struct CellConfig {
  std::string file;
  std::string robot;  ///< As the file names it (`robot:`).
  /// The robot, loaded once by the reader (shared by copies of the config).
  std::shared_ptr<const RobotModel> model;
  GeneratorParams generator;
  SupervisorParams supervisor;
  Task task;
  RobotProtocol protocol = RobotProtocol::kEgm;
  EgmConfig egm;    ///< protocol kEgm
  RtdeConfig rtde;  ///< protocol kRtde
  std::optional<ForceSensorConfig> force;
  std::optional<TrackerConfig> tracker;  ///< None: nobody is tracked (an empty cell).
  RealtimeConfig realtime;
  io::StaticObstacles statics;   ///< The cell's fixed obstacles (`static_obstacles:`).
  double duration_s = 0.0;       ///< Stop (braking) after this long; 0: no limit.
  bool stop_when_done = true;    ///< Stop once the task is complete.
  double robot_silence_s = 2.0;  ///< Exit a stop request if the robot stays silent this long.
};

/// Loads and validates a cell file; io::ConfigError names the file, line and
/// key of anything wrong. Keys: docs/formats.md, "Cell files".
CellConfig load_cell_config(const std::string& path);
/// The same from text already read; `path` names it and anchors relative files.
CellConfig parse_cell_config(const std::string& text, const std::string& path);

/// The obstacle primitives the generator must hold for the cell's tracker:
/// generator.max_obstacles, or room for max_people people of the tracker's
/// body and as many ghosts of identity jumps, whichever is more. The loop
/// sizes its generator with it. Real-time safe.
int obstacle_capacity(const CellConfig& config) noexcept;

class RobotLink;
/// The link to the robot of c.protocol. Setup: binds its socket, throws
/// naming the address.
std::unique_ptr<RobotLink> open_robot_link(const CellConfig& c);
/// The message checks of c.protocol's section.
const RobotChecks& robot_checks(const CellConfig& c) noexcept;

/// Percentiles of a quantity recorded every cycle, in microseconds.
struct LatencyStats {
  long count = 0;
  double p50_us = 0.0, p99_us = 0.0, p999_us = 0.0, max_us = 0.0;
};

/// A fixed-resolution histogram (1 us bins up to a bound; beyond it the
/// exact maximum is still kept). add() is real-time safe.
class LatencyHistogram {
 public:
  explicit LatencyHistogram(double max_us = 200000.0);
  void add(double us) noexcept;
  LatencyStats stats() const;

 private:
  std::vector<long> bins_;
  long count_ = 0, over_ = 0;
  double max_ = 0.0;
};

/// What SCHED_FIFO, mlockall and pinning did (a warning for each refused).
struct RealtimeReport {
  bool fifo = false, locked = false, pinned = false;
  std::vector<std::string> warnings;
};
/// Applies the real-time settings to the calling thread. Never throws: a
/// setting that is not permitted is a warning that says how to permit it.
RealtimeReport apply_realtime(const RealtimeConfig& config);

struct RunStats {
  double duration_s = 0.0;
  long cycles = 0;              ///< Replies with a reference of the supervisor.
  long hold_replies = 0;        ///< Replies holding the arm (bias, not ready, rejected input).
  long late = 0;                ///< Messages older than reply_deadline_s: not answered.
  long missed_cycles = 0;       ///< Robot messages not answered: lost, superseded, late, rejected.
  long robot_rejected = 0;      ///< Joints of the wrong count, out of range, or implausibly fast.
  long session_mismatch = 0;    ///< New sessions far from the last reference: protective stops.
  long not_ready = 0;           ///< Motors off, MCI or RAPID not running: held.
  long force_out_of_range = 0;  ///< F/T readings beyond the rated range.
  double max_external_force_n = 0.0;  ///< Largest |force| given to the supervisor (N).
  long person_unknown = 0;            ///< Frames giving no primitives (confidence, non-finite).
  long identity_jumps = 0;            ///< Tracker ids that jumped between bodies (PeopleTracks).
  long unknown_pushes = 0;   ///< Pushes with no tracked hand near the tool: guided for no one.
  long log_dropped = 0;      ///< Cycle rows the log writer could not keep up with.
  LatencyStats compute;      ///< Message read to reply sent.
  LatencyStats jitter;       ///< |interval between replies - the robot's (seqno spacing x period)|.
  LatencyStats message_age;  ///< Kernel arrival to read.
  /// The robot link's counters, as it reported them (RobotLink::report).
  LinkCounters link;
  std::optional<drivers::NetFtCounters> force;
  std::optional<drivers::SkeletonReceiverCounters> tracker;
  FaultCounters faults;
  long transitions = 0;
  SupervisorState final_state = SupervisorState::kStarting;
  int cycles_completed = 0;
  RealtimeReport realtime;
  std::string to_json() const;  ///< Keys: docs/formats.md, "Cell files".
  std::string to_text() const;  ///< The table printed at exit.
};

/// Hooks for the caller (all called from the loop thread, outside the timed
/// part of the cycle). For tests and tools; may allocate.
struct CellHooks {
  std::function<void(const Transition&)> on_transition;
  /// After each reply; the argument counts replies from 1.
  std::function<void(long)> after_cycle;
  /// The loop's clock: seconds since the run's start, never decreasing;
  /// empty: the steady clock. A test with a mock robot link drives a
  /// virtual one, its link advancing it a period per message (the tracker's
  /// receiver thread keeps the steady clock). Called in the cycle: it must
  /// not block or allocate.
  std::function<double()> clock;
};

/// The loop. The constructor binds every socket, starts the tracker thread
/// and opens the cycle log (setup: throws). run() returns when stopped.
class CellRunner {
 public:
  /// log_path: a CSV of every cycle (columns: docs/formats.md), or empty.
  /// Opens the link of the config's protocol (open_robot_link).
  CellRunner(const CellConfig& config, const std::string& log_path = "");
  /// The same with a robot link of the caller's (a mock in a test, a
  /// protocol of one's own; libfranka's Robot(std::shared_ptr<Impl>)).
  /// Throws std::invalid_argument for a null link or a config not read by
  /// parse_cell_config (no robot model).
  CellRunner(const CellConfig& config, std::unique_ptr<RobotLink> robot,
             const std::string& log_path = "");
  ~CellRunner();
  CellRunner(const CellRunner&) = delete;
  CellRunner& operator=(const CellRunner&) = delete;

  /// Runs until *stop (SIGINT) is set, the duration passes or the task is
  /// done: then brakes to standstill inside the limits while still answering
  /// the robot, and returns. Throws only for setup failures (e.g. no F/T
  /// reading for the bias).
  RunStats run(const std::atomic<bool>& stop, const CellHooks& hooks = {});

  std::uint16_t robot_port() const noexcept;  ///< Where the robot's link listens.
  std::uint16_t egm_port() const noexcept { return robot_port(); }
  std::uint16_t tracker_port() const noexcept;  ///< 0 without a tracker.
  std::uint16_t force_port() const noexcept;    ///< Our F/T socket; 0 without a sensor.

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dangerfield::cell
