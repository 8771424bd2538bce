// The simulator behind `dangerfield sim`: a scenario (robot, gains, field,
// thresholds, task, person timeline, tracker, arm and hand models) run
// faster than real time through the same Supervisor a real cell uses.
#pragma once

#include <array>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "dangerfield/io/mesh_loader.hpp"
#include "dangerfield/people.hpp"
#include "dangerfield/person.hpp"
#include "dangerfield/sim/synthetic_person.hpp"
#include "dangerfield/supervisor.hpp"

namespace dangerfield::sim {

/// The simulated arm: tracks the joint references like the robot controller
/// does, with a pure delay and a second-order lag, inside its own limits.
struct ArmParams {
  double delay_s = 0.012;             ///< 10-20 ms on an IRC5.
  double natural_frequency_hz = 8.0;  ///< Of the lag.
  double damping_ratio = 0.9;
  /// How late the arm's stop is behind its reference's (s): the pure delay,
  /// the lag of the second-order follower behind a ramp (2 zeta / omega)
  /// and the coast past the reference's stop (its overshoot per unit of
  /// speed, exp(-zeta pi / sqrt(1 - zeta^2)) / omega for zeta < 1). The
  /// default of ssm.stop_delay_s (docs/ssm.md); tests measure it.
  double stop_delay_s() const noexcept;
};

class SimulatedArm {
 public:
  SimulatedArm(const RobotModel& model, ArmParams params, double period_s, const VecX& q0);
  /// One period with the reference just sent.
  void step(const VecX& q_ref);
  const VecX& q() const noexcept { return q_; }
  const VecX& qd() const noexcept { return qd_; }

 private:
  ArmParams params_;
  double period_;
  std::vector<VecX> delay_line_;
  std::size_t head_ = 0;
  VecX q_, qd_;
  VecX lower_, upper_, v_max_;  // the arm's own limits
};

/// The guiding hand: a spring-damper from the hand's anchor to the tool.
struct HandParams {
  double stiffness = 300.0;  ///< N/m.
  double damping = 40.0;     ///< N s/m.
  double max_force = 150.0;  ///< N: a person lets go beyond this.
};

/// One synthetic person of a scenario.
struct ScenarioPerson {
  int id = 0;  ///< The tracker's id: the person's index in `people:`.
  PersonParams motion;
  TrackerParams tracker;
  BodyRadii radii;
  double min_confidence = 0.5;
};

struct Scenario {
  std::string file;  ///< Where it was read from (for messages and the summary).
  std::string name;
  std::string robot = kDefaultRobot;  ///< As the file names it (`robot:`).
  /// The robot, loaded once by the reader and shared by every copy of the
  /// scenario (a campaign's episodes, the baseline, `with_controller`).
  std::shared_ptr<const RobotModel> model;
  double duration_s = 0.0;
  /// The run ends when the task is done, before duration_s (`end_when_done`;
  /// a campaign's case files set it, as its episodes end there).
  bool end_when_done = false;
  std::uint64_t seed = 1;
  /// The floor's height in the base frame (`floor_z_m`, m): the synthetic
  /// people stand on it (a robot on a bench: minus the bench's height).
  double floor_z_m = 0.0;
  GeneratorParams generator;
  SupervisorParams supervisor;
  Task task;
  VecX start_q;
  ArmParams arm;
  HandParams hand;
  /// The synthetic people (`people:`, or `person:` for one), each with its own
  /// timeline, tracker and body; none and no replay: an empty cell.
  std::vector<ScenarioPerson> people;
  /// Or a recording of one or several people (frames of replay_layout, in
  /// either form of the stream: a full list says who left), with the body
  /// every recorded person is given.
  std::vector<TrackerFrame> replay;
  SkeletonLayout replay_layout;
  double replay_latency_s = 0.0;  ///< Added to each recorded frame's time.
  BodyRadii replay_radii;
  double replay_min_confidence = 0.5;
  /// > 0: the tracked people reach the generator as a cloud sampled over the
  /// primitives' surfaces this far apart (m), each primitive weighing 1; 0:
  /// as their primitives.
  double surface_cloud_m = 0.0;
  /// Sizes the tracking: at most this many people at once (PeopleTracks).
  int max_people = PeopleTracks::kDefaultMaxPeople;
  /// The body everyone is tracked with (one for all: the tracks hold people
  /// of one size); the truth is always the whole body, legs included.
  BodyParts body_parts = BodyParts::kFull;
  /// What the file allows but a careful user should know (ISO 13855's
  /// speeds, a sensor error below the tracker's noise): printed by `sim`.
  std::vector<std::string> warnings;
  io::StaticObstacles statics;  ///< The cell's fixed obstacles (`static_obstacles:`).
};

/// Loads and validates a scenario; io::ConfigError names the file, line and
/// key of anything wrong (unknown keys, wrong types, missing required keys).
Scenario load_scenario(const std::string& path);
/// The same from text already read; `path` names it and anchors relative files.
Scenario parse_scenario(const std::string& text, const std::string& path);
/// The same, sharing `like`'s robot model when the text names the same
/// robot (`robot:` equal as text; a campaign's episodes): the URDF is not
/// read again.
Scenario parse_scenario(const std::string& text, const std::string& path, const Scenario& like);
/// `scenario` with these synthetic people instead of its people or recording,
/// as its file with them in `people:` and no `max_obstacle_age_s` reads: ids
/// are their indices, the stale-data bound follows their trackers (the
/// default with nobody), the warnings are those of the new people; the body
/// model and cloud spacing stay the scenario's. The values are taken as given
/// (a campaign draws them in checked ranges). Throws Error (the scenario's
/// file, the person's key) for more than `max_people`, two layouts, a
/// timeline out of order or longer than a file's, or a tracker whose data
/// are never fresh. Setup only.
Scenario with_people(Scenario scenario, std::vector<ScenarioPerson> people);

/// One row of log.csv.
struct CycleRecord {
  double t;
  SupervisorState state;
  double gamma;
  int cycle, waypoint;
  VecX q, qd, q_ref;
  Vec3 tool;
  double tool_speed;
  double sdf, ddf, df;
  double clearance;          ///< True: the arm (actual q) to the true person's surface (m).
  double tracked_clearance;  ///< What the generator saw (reference q, tracked person).
  double person_age_s;       ///< Age of the person data the supervisor used.
  double static_clearance;   ///< True: the arm to the nearest static obstacle (m); +inf if none.
  Vec3 force;                ///< Hand force on the tool (N).
  /// SSM of the commanded motion whatever the controller (docs/ssm.md): S,
  /// the least over links and primitives between the reference and the
  /// person as the tracker delivered them (m; +inf nobody), and S_p and
  /// S - S_p of the pair with the least margin at the reference's velocity,
  /// T_r counted from the data's capture (NaN nobody). `clearance` is the
  /// true arm's to the true person.
  double separation, ssm_required, ssm_margin;
  double speed_scale;  ///< The controller's (SupervisorOutput::speed_scale).
  /// The tracker id of the person nearest the arm (true clearance), and of
  /// the person of the SSM pair with the least margin; -1: nobody.
  int nearest_person, ssm_person;
  /// SSM's truth (docs/ssm.md, "Ground truth"): S between the measured arm
  /// and the true people (the guide apart; m, +inf nobody), S_p_true and
  /// S - S_p_true of the pair with the least margin (NaN nobody).
  double true_separation, true_ssm_required, true_ssm_margin;
  double compute_us;  ///< Wall time of Supervisor::update (not in log.csv: not deterministic).
};

/// The summary of a run, in memory bounded whatever the run's length: its
/// lists keep their first kMaxListed entries (the totals count all), the
/// compute-time percentiles come from a fixed log-spaced histogram.
struct SimSummary {
  static constexpr std::size_t kMaxListed = 10000;
  int cycles_completed = 0;
  std::vector<double> cycle_times_s;  ///< The first kMaxListed task cycles (s).
  double cycle_time_mean_s = 0.0;     ///< Over all completed task cycles; 0 if none.
  std::vector<std::pair<double, double>> suspensions;  ///< [t_start, t_end]; end = -1 if open.
  long suspensions_total = 0;
  double max_df = 0.0;
  double min_clearance_m = 0.0;
  int min_clearance_person = -1;  ///< Whose it was (tracker id); -1: nobody.
  /// Cycles with true clearance <= 0 between the arm and anyone but the
  /// person guiding it by hand (whose hand on the tool is on purpose).
  long contacts = 0;
  /// Of those, the cycles with the arm at rest (neither commanded to move nor
  /// coasting): a person walked into a stopped arm.
  long contacts_standstill = 0;
  double min_static_clearance_m = 0.0;  ///< The arm to the static obstacles (m); +inf if none.
  long static_contacts = 0;             ///< Cycles with a link touching a static obstacle.
  long guided_contact_cycles =
      0;  ///< Cycles the guide (a hand grabbing or holding the tool) touches.
  long hand_on_tool_cycles = 0;   ///< Cycles with a hand holding the tool.
  double max_hand_force_n = 0.0;  ///< The largest hand force on the tool (N).
  int missed_grabs = 0;           ///< Guide actions whose tool was out of the person's reach.
  int lost_grips = 0;             ///< Tools that slipped out of the hand (further than kLoseGrip).
  long limit_violations = 0;
  int protective_stops = 0;
  /// Stalls (TransitionReason::kStalled): the first one's time and what it
  /// found ("stalled 0.52 rad from waypoint 2 (place): joint_1 at its upper
  /// limit"); empty if none.
  int stalls = 0;
  std::string goal_not_reached;
  double goal_not_reached_at_s = -1.0;
  /// Wall time of Supervisor::update: median and p99 to 0.3 % (histogram
  /// bins), the maximum exact (us).
  double compute_median_us = 0.0, compute_p99_us = 0.0, compute_max_us = 0.0;
  bool done = false;
  double done_at_s = -1.0;  ///< When the task was done; -1: never.
  double duration_s = 0.0;
  std::vector<Transition> transitions;  ///< The first kMaxListed.
  long transitions_total = 0;
  std::string controller;          ///< Its name (SupervisorParams::controller).
  double min_separation_m = 0.0;   ///< Least S (CycleRecord::separation; m); +inf nobody.
  int min_separation_person = -1;  ///< The person of that cycle's least-margin pair; -1: nobody.
  /// Time with S < S_p while the arm moves (s), and its intervals; the time
  /// with S < S_p at standstill apart (a person may walk up to a stopped
  /// arm: SSM then only asks it to stay stopped). Hand guiding excluded.
  double ssm_violation_s = 0.0;
  long ssm_violations = 0;
  double ssm_violation_standstill_s = 0.0;
  /// SSM's truth (docs/ssm.md, "Ground truth"), while the measured arm
  /// moves: the least S between the arm and the true people (m; +inf
  /// nobody), the least S - S_p_true and whose, the time and intervals with
  /// S < S_p_true, that time by reason (0 the person came faster than v_h,
  /// 1 they were unseen within T_r + T_s, 2 neither: within SSM's
  /// assumptions), and the cycles in true contact.
  double true_min_separation_m = 0.0;
  double true_min_ssm_margin_m = 0.0;
  int true_min_ssm_margin_person = -1;
  double true_ssm_violation_s = 0.0;
  long true_ssm_violations = 0;
  std::array<double, 3> true_ssm_violation_by_reason_s{};
  long true_contacts_moving = 0;
  long identity_jumps = 0;  ///< Tracker ids that jumped between bodies (PeopleTracks).
  /// Intervals the arm was held for people (a protective stop for stale data
  /// or a person first seen inside S_p, or a controller's hold at rest short
  /// of its waypoint), and of them the false stops: those an oracle SSM,
  /// seeing the true people with no latency, would have let the arm move
  /// throughout (docs/ssm.md, "False stops"), and their time (s).
  long holds = 0;
  long false_stops = 0;
  double false_stop_s = 0.0;
  /// Where the run's time went (s): moving in RUNNING, dwelling at a
  /// waypoint, held in RUNNING short of it (a controller's hold at rest),
  /// SUSPENDED, PROTECTIVE_STOP, and the rest (STARTING, DONE); and the
  /// dwell time thrown away by dwells started anew (Supervisor::dwell_lost_s).
  double moving_s = 0.0, dwelling_s = 0.0, held_s = 0.0, suspended_s = 0.0, stopped_s = 0.0,
         other_s = 0.0;
  double dwell_lost_s = 0.0;
  /// What SSM's speed rule cost (s) and which part of the arm set it: the
  /// sum of (1 - sigma) x period over RUNNING off a dwell, by the link of the
  /// least S - S_p of the commanded motion (each of RobotModel::links() by
  /// name, in order; 0 for a controller that never slows). A hold costs its
  /// whole period.
  std::vector<std::pair<std::string, double>> ssm_slowdown_by_link_s;
  /// The controller's mean speed scale (SupervisorOutput::speed_scale) over
  /// the task's time in RUNNING off a dwell (moving or held): for SSM
  /// controllers the guard's mean sigma (1: never slowed; NaN: no such time).
  double mean_speed_scale = std::numeric_limits<double>::quiet_NaN();
  double throughput_cycles_per_h = 0.0;  ///< Task cycles completed per hour of the run.
  /// Mean cycle time less the same scenario's with nobody (s); NaN unless
  /// the caller ran that baseline (dangerfield sim does).
  double cycle_time_loss_s = std::numeric_limits<double>::quiet_NaN();
};

struct SimResult {
  std::vector<CycleRecord> records;  ///< Every cycle, unless RunOptions::keep_records is false.
  SimSummary summary;
};

/// What one cycle of the simulation saw, for observers such as the replay.
struct CycleView {
  const CycleRecord& record;
  std::span<const Obstacle> tracked;  ///< What the supervisor was given.
  std::span<const Obstacle> truth;    ///< The person where they are (empty: nobody).
  const SupervisorOutput& output;     ///< Incl. the field's per-pair detail.
  const Eigen::Isometry3d& target;    ///< The waypoint of output.waypoint.
  /// SSM of the commanded motion (CycleRecord::separation's): its worst pair.
  const SsmResult& ssm;
};

/// What a run reports as it goes, and whether it keeps every cycle.
struct RunOptions {
  std::function<void(double)> progress;  ///< Called now and then with the fraction done.
  /// Every tracker frame delivered to the supervisor (to record the person
  /// in the skeleton stream format).
  std::function<void(const TrackerFrame&)> on_frame;
  std::function<void(const CycleView&)> on_cycle;  ///< Every cycle.
  /// false: SimResult::records stays empty and the run's memory does not
  /// grow with its length (stream the log through on_cycle and LogWriter).
  bool keep_records = true;
  /// End the run in the cycle the task is done (campaigns: nothing happens
  /// after it but the people); SimSummary::duration_s is then the run's.
  bool stop_when_done = false;
  /// false: the cell's mesh queries start from their last nearest triangle
  /// only, not from the bounds the last cycles left (Supervisor::make_output
  /// with the static obstacles). The results are the same, bit for bit; a
  /// benchmark's baseline.
  bool mesh_query_bounds = true;
  /// true: a path controller's field (which its motion does not use) is
  /// exact only in the cycles where its bound exceeds the run's max_df so far
  /// (GeneratorInput::field_exact_above), the summary's one use of it; the
  /// records, on_cycle and the transitions' DF then show bounds in the other
  /// cycles. The summary is otherwise the same, bit for bit, at less work:
  /// campaign episodes (whose lines have no transitions) set it.
  bool field_only_for_max_df = false;
};

/// A scenario's run, one control period at a time (MuJoCo's mj_step): each
/// step() moves the people, runs their trackers into the tracks, gives the
/// supervisor its input, moves the arm after its reference, and then
/// measures the truth (clearances, SSM's truth, the oracle of false stops),
/// adds the cycle to the summary and hands its record to the observers
/// (RunOptions::on_cycle, on_frame). run_scenario() is a loop over step().
/// Setup allocates and may throw; step() allocates only what the records
/// and the summary's lists keep, and for a scenario whose number of
/// obstacles changes. Not copyable; one thread at a time.
class Simulation {
 public:
  /// The run of `scenario` on `model` (the scenario's own, normally). Throws
  /// std::invalid_argument for a null model or one of another dof than the
  /// scenario's start_q.
  Simulation(std::shared_ptr<const RobotModel> model, const Scenario& scenario,
             RunOptions options = {});
  /// The same on scenario.model (loaded by the scenario's reader).
  explicit Simulation(const Scenario& scenario, RunOptions options = {});
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  /// One control period (the scenario's period_s). Returns false, doing
  /// nothing, once the run is over: its duration reached, or the task done
  /// with stop_when_done or end_when_done. Throws std::logic_error on an
  /// internal inconsistency (a synthetic person the model refuses).
  bool step();
  bool finished() const noexcept;
  /// The time of the next step (s): steps() x period_s.
  double t_s() const noexcept;
  long steps() const noexcept;
  /// The last step's record; precondition: steps() > 0.
  const CycleRecord& last() const;
  const Scenario& scenario() const noexcept;
  const RobotModel& model() const noexcept;
  /// The parts as they are after the last step.
  const Supervisor& supervisor() const noexcept;
  const SimulatedArm& arm() const noexcept;
  const PeopleTracks& tracks() const noexcept;
  /// The people where they truly are (a recording: as tracked); empty: nobody.
  std::span<const Obstacle> people() const;
  /// SSM of the last step's commanded motion (CycleRecord::separation's).
  const SsmResult& commanded_ssm() const noexcept;
  /// Ends the run (the summary's open intervals closed, its totals set) and
  /// hands over its records and summary; step() then does nothing.
  SimResult finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Runs a scenario to its duration: a Simulation stepped to its end. Throws
/// std::logic_error on an internal inconsistency (a synthetic person the
/// model refuses).
SimResult run_scenario(const Scenario& scenario, const RunOptions& options);
/// The same, keeping every cycle's record.
SimResult run_scenario(const Scenario& scenario,
                       const std::function<void(double)>& progress = nullptr,
                       const std::function<void(const TrackerFrame&)>& on_frame = nullptr,
                       const std::function<void(const CycleView&)>& on_cycle = nullptr);

/// The frames the scenario's synthetic people's trackers deliver over its
/// duration (a frame per person, in capture order, the second before the
/// start included), without the robot: the arm stays at start_q, so people
/// who react to the tool see it there. What `dangerfield fake-person` streams
/// for a scenario of synthetic people; a fraction of a run_scenario's cost.
/// Empty for a scenario without synthetic people (a replay has its frames).
std::vector<TrackerFrame> people_frames(const Scenario& scenario);

/// log.csv written a row at a time (columns: docs/formats.md): a run of any length in
/// fixed memory. Throws std::runtime_error naming the file if it cannot be
/// written (also from close()).
class LogWriter {
 public:
  LogWriter(const std::string& path, const RobotModel& model);
  ~LogWriter();
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;
  void write(const CycleRecord& record);
  void close();
  long rows() const noexcept { return rows_; }

 private:
  std::string path_;
  int dof_;
  std::FILE* file_ = nullptr;
  long rows_ = 0;
};

/// The scenario with another controller (by its name; "" keeps the
/// scenario's), checked for its task at once: an Error at `key` names what
/// keeps it from running (a path controller's Cartesian waypoint).
Scenario with_controller(Scenario scenario, const std::string& controller,
                         const std::string& key = "controller");

/// Where a run's time went (s), in order, by the names summary.json's
/// `state_s` gives them: moving, dwelling, held, suspended, protective_stop,
/// other. The one list summary.json, the campaign's lines and its report use.
constexpr int kStateCount = 6;
std::array<std::pair<const char*, double>, kStateCount> state_seconds(const SimSummary& summary);

/// Sets summary.cycle_time_loss_s: the mean cycle time less that of the same
/// scenario with nobody, run here without outputs (nothing for a scenario
/// with nobody). What `dangerfield sim` reports.
void add_cycle_time_loss(const Scenario& scenario, SimSummary& summary);

/// summary.json's document (keys: docs/formats.md).
nlohmann::json summary_json(const RobotModel& model, const Scenario& scenario,
                            const SimResult& result);

/// Writes DIR/log.csv and DIR/summary.json (columns and keys: docs/formats.md).
void write_log_csv(const std::string& path, const RobotModel& model, const SimResult& result);
void write_summary_json(const std::string& path, const RobotModel& model, const Scenario& scenario,
                        const SimResult& result);

}  // namespace dangerfield::sim
