// The loop of `dangerfield run`. One cycle per EgmRobot message: read the
// newest message, the newest force reading and the newest person, step the
// supervisor, answer. The tracker's JSON is parsed in its own thread; the
// cycle log is written by another; the loop only copies into fixed buffers.
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "dangerfield/cell/cell.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "spsc_ring.hpp"

namespace dangerfield::cell {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kInf = std::numeric_limits<double>::infinity();

// The newest person as primitives, handed from the tracker thread.
struct PersonSlot {
  std::array<Obstacle, PersonModel::kPrimitives> primitives{};
  int count = 0;           // 0: nobody in view
  double stamp_s = -kInf;  // arrival minus the tracker's latency (loop clock)
  bool any = false;        // a frame has arrived
  drivers::SkeletonReceiverCounters counters;
  long unknown = 0;
};

class PersonFeed {
 public:
  PersonFeed(const TrackerConfig& c, Clock::time_point t0)
      : receiver_(c.bind, c.allowed, c.layout),
        model_(c.layout, c.joints, c.radii, c.min_confidence),
        latency_s_(c.latency_s),
        t0_(t0),
        thread_([this] { loop(); }) {}
  ~PersonFeed() {
    quit_ = true;
    thread_.join();
  }
  std::uint16_t port() const noexcept { return receiver_.port(); }
  // The newest slot, unless the tracker thread holds it right now. Real-time safe.
  bool take(PersonSlot& out) noexcept {
    std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return false;
    out = slot_;
    return true;
  }

 private:
  void loop() {
    PersonSlot next;
    while (!quit_) {
      if (!receiver_.wait(0.02) || receiver_.poll() == 0) {
        const std::lock_guard<std::mutex> lock(mutex_);
        slot_.counters = receiver_.counters();
        continue;
      }
      const double now = std::chrono::duration<double>(Clock::now() - t0_).count();
      const Skeleton& frame = *receiver_.newest();
      bool known = true;
      if (frame.person < 0)
        next.count = 0;  // the tracker sees nobody
      else if (model_.to_primitives(frame, next.primitives))
        next.count = PersonModel::kPrimitives;
      else
        known = false;  // unknown person: the age keeps growing
      const std::lock_guard<std::mutex> lock(mutex_);
      if (known) {
        slot_.primitives = next.primitives;
        slot_.count = next.count;
        slot_.stamp_s = now - latency_s_;
        slot_.any = true;
      } else {
        ++slot_.unknown;
      }
      slot_.counters = receiver_.counters();
    }
  }

  drivers::SkeletonReceiver receiver_;
  PersonModel model_;
  double latency_s_;
  Clock::time_point t0_;
  std::mutex mutex_;
  PersonSlot slot_;
  std::atomic<bool> quit_{false};
  std::thread thread_;
};

// One row of the cycle log.
struct CycleRow {
  double t_s, gamma, df, person_age_s, message_age_us, compute_us, period_us;
  std::uint32_t seqno;
  SupervisorState state;
  int waypoint, joints;
  std::array<double, drivers::kEgmMaxJoints> q_ref, q;
};

// Writes the cycle rows and hands the transitions to the caller, off the loop.
class LogWriter {
 public:
  LogWriter(const std::string& path, int dof, std::function<void(const Transition&)> on_transition)
      : rows_(8192), transitions_(1024), on_transition_(std::move(on_transition)) {
    if (!path.empty()) {
      file_.open(path);
      if (!file_) throw std::runtime_error(path + ": cannot write the cycle log");
      file_ << "t_s,seqno,state,gamma,waypoint,df,person_age_s,message_age_us,compute_us,"
               "period_us";
      for (int k = 1; k <= dof; ++k) file_ << ",q_ref_" << k;
      for (int k = 1; k <= dof; ++k) file_ << ",q_" << k;
      file_ << "\n";
    }
    thread_ = std::thread([this] { loop(); });
  }
  ~LogWriter() {
    quit_ = true;
    thread_.join();
  }
  bool logging() const { return file_.is_open(); }
  bool push(const CycleRow& r) noexcept { return rows_.push(r); }
  bool push(const Transition& t) noexcept { return transitions_.push(t); }

 private:
  void drain() {
    CycleRow r;
    while (rows_.pop(r)) {
      char line[128];
      std::snprintf(line, sizeof line, "%.4f,%u,%s,%.4f,%d,%.4f,%.4f,%.1f,%.1f,%.1f", r.t_s,
                    r.seqno, to_string(r.state), r.gamma, r.waypoint, r.df, r.person_age_s,
                    r.message_age_us, r.compute_us, r.period_us);
      file_ << line;
      for (int k = 0; k < r.joints; ++k) file_ << "," << r.q_ref[static_cast<std::size_t>(k)];
      for (int k = 0; k < r.joints; ++k) file_ << "," << r.q[static_cast<std::size_t>(k)];
      file_ << "\n";
    }
    Transition t;
    while (transitions_.pop(t))
      if (on_transition_) on_transition_(t);
  }
  void loop() {
    while (!quit_) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      drain();
    }
    drain();
    if (file_.is_open()) file_.flush();
  }

  SpscRing<CycleRow> rows_;
  SpscRing<Transition> transitions_;
  std::function<void(const Transition&)> on_transition_;
  std::ofstream file_;
  std::atomic<bool> quit_{false};
  std::thread thread_;
};

}  // namespace

struct CellRunner::Impl {
  CellConfig config;
  RobotModel model;
  Clock::time_point t0 = Clock::now();
  drivers::EgmServer server;
  std::optional<drivers::NetFtClient> ft;
  std::unique_ptr<PersonFeed> person;
  std::string log_path;

  Impl(const CellConfig& c, const std::string& log)
      : config(c), model(io::load_robot(c.robot)), server(c.egm.server), log_path(log) {
    if (c.force) {
      c.force->netft.calibration.validate();
      ft.emplace(c.force->netft);
    }
    if (c.tracker) person = std::make_unique<PersonFeed>(*c.tracker, t0);
  }
  double now() const { return std::chrono::duration<double>(Clock::now() - t0).count(); }
};

CellRunner::CellRunner(const CellConfig& config, const std::string& log_path)
    : impl_(std::make_unique<Impl>(config, log_path)) {}
CellRunner::~CellRunner() = default;

std::uint16_t CellRunner::egm_port() const noexcept { return impl_->server.port(); }
std::uint16_t CellRunner::tracker_port() const noexcept {
  return impl_->person ? impl_->person->port() : 0;
}
std::uint16_t CellRunner::force_port() const noexcept { return impl_->ft ? impl_->ft->port() : 0; }

RunStats CellRunner::run(const std::atomic<bool>& stop, const CellHooks& hooks) {
  Impl& m = *impl_;
  const CellConfig& c = m.config;
  const RobotModel& model = m.model;
  const int n = model.dof();
  const double period = c.generator.period_s;
  const double nan = std::numeric_limits<double>::quiet_NaN();

  // Setup: everything the cycle touches is allocated here.
  Supervisor sup(model, c.generator, c.supervisor, c.task);
  SupervisorInput in = sup.make_input();
  in.static_obstacles = c.statics.obstacles;
  SupervisorOutput out = sup.make_output();
  RobotData data(model);
  const VecX lower = model.lower_limits(), upper = model.upper_limits();
  VecX q_meas = VecX::Zero(n), q_send = VecX::Zero(n);
  bool have_sent = false;
  LatencyHistogram compute_h, jitter_h, age_h;
  LogWriter log(m.log_path, n, hooks.on_transition);
  PersonSlot person;
  RunStats stats;
  stats.realtime = apply_realtime(c.realtime);

  // Force sensor: the bias phase holds the arm and averages the readings.
  const bool with_force = m.ft.has_value();
  bool biasing = with_force;
  double bias_start = -1.0, first_message_t = -1.0;
  int bias_samples = 0;
  long last_ft_records = 0, good_readings = 0, bias_seen = 0;
  drivers::Wrench bias_sum = drivers::Wrench::Zero(), offset = drivers::Wrench::Zero();
  drivers::Wrench good_wrench = drivers::Wrench::Zero();
  double good_wrench_t = -kInf;
  Vec3 tool_point = Vec3::Zero();
  if (with_force) {
    tool_point = c.force->sensor_in_tool.inverse().translation();
    if (!m.ft->start(m.now())) throw std::runtime_error("netft: cannot send the start request");
  }
  // Bad records (malformed, faulty, out of range) since the last good reading:
  // a sensor that streams only those is faulty, one that streams nothing is silent.
  long bad_records_at_good = 0;
  const auto bad_records = [&] {
    return m.ft->counters().malformed + m.ft->counters().status_errors + stats.force_out_of_range;
  };
  // Reads every waiting record, whatever the robot's message: the queue never
  // fills, and the newest reading is the sensor's newest. Keeps the newest
  // reading inside the rated range.
  const auto poll_force = [&](double now) {
    if (!with_force) return;
    (void)m.ft->poll(now);
    if (m.ft->counters().records == last_ft_records) return;
    last_ft_records = m.ft->counters().records;
    const drivers::Wrench& w = m.ft->wrench();
    if (w.head<3>().norm() <= c.force->max_force_n &&
        w.tail<3>().norm() <= c.force->max_torque_nm) {
      good_wrench = w;
      good_wrench_t = m.ft->received_s();
      ++good_readings;
      bad_records_at_good = bad_records();
    } else {
      ++stats.force_out_of_range;
    }
  };

  drivers::EgmServer::Incoming msg;
  long last_malformed = 0;
  int bad_in_a_row = 0;
  bool stopping = false, had_message = false;
  double last_message_t = 0.0, last_reply_t = -1.0;
  std::uint32_t last_reply_seqno = 0;
  VecX q_last_ok = VecX::Zero(n);  // the last plausible measured joints
  std::uint32_t last_ok_seqno = 0;
  bool have_ok = false;
  const VecX v_max = model.velocity_limits();
  const double start_t = m.now();

  // The sensor orientation and the person's wrench at measured joints q.
  const auto sensor_rotation = [&](const VecX& q) {
    forward_kinematics(model, data, q);
    return Eigen::Matrix3d(tool_pose(model, data).linear() * c.force->sensor_in_tool.linear());
  };
  double last_sent_t = 0.0;
  const auto reply = [&](const VecX& q, bool hold) {
    if (!m.server.reply(q, msg.state.tm_ms)) return;
    if (hold) ++stats.hold_replies;
    q_send = q;
    have_sent = true;
    last_sent_t = m.now();
  };

  for (;;) {
    // Stop requests: SIGINT, the duration, the task's end.
    const double loop_t = m.now();
    if (!stopping && (stop.load() || (c.duration_s > 0.0 && loop_t - start_t >= c.duration_s) ||
                      (c.stop_when_done && sup.state() == SupervisorState::kDone))) {
      stopping = true;
      sup.request_stop();
    }
    if (!m.server.receive(msg, 0.02, m.now())) {
      poll_force(m.now());
      // Nothing to answer: leave once stopping and the robot is gone.
      if (stopping && (!had_message || m.now() - last_message_t > c.robot_silence_s)) break;
      continue;
    }
    const double t = m.now();
    poll_force(t);
    had_message = true;
    if (first_message_t < 0.0) first_message_t = t;
    last_message_t = t;
    age_h.add(msg.age_s * 1e6);
    // Rejected datagrams from the controller since the last message.
    const long malformed = m.server.counters().malformed;
    bad_in_a_row += static_cast<int>(malformed - last_malformed);
    last_malformed = malformed;
    // A new session restarts the references from the measured joints, at the
    // supervisor's next cycle (whatever happens to this message).
    if (msg.event == drivers::EgmSession::Event::kNewSession) sup.restart();
    if (msg.age_s > c.egm.reply_deadline_s) {
      ++stats.late;  // a reference for a state this old is stale: no answer
      continue;
    }

    // The measured joints: the right count, inside the limits (with tolerance).
    // Within a session, no joint may have moved faster than twice its
    // speed limit since the last plausible message (a corrupted value).
    if (msg.event == drivers::EgmSession::Event::kNewSession) have_ok = false;
    const double since =
        static_cast<double>(static_cast<std::int32_t>(msg.state.seqno - last_ok_seqno)) * period;
    bool robot_ok = msg.state.joints == n;
    for (int k = 0; k < n && robot_ok; ++k) {
      q_meas[k] = msg.state.q_rad[static_cast<std::size_t>(k)];
      robot_ok =
          q_meas[k] >= lower[k] - c.egm.joint_tolerance_rad &&
          q_meas[k] <= upper[k] + c.egm.joint_tolerance_rad &&
          (!have_ok || std::abs(q_meas[k] - q_last_ok[k]) <=
                           2.0 * v_max[k] * std::max(since, period) + c.egm.joint_tolerance_rad);
    }
    if (robot_ok) {
      q_last_ok = q_meas;
      last_ok_seqno = msg.state.seqno;
      have_ok = true;
    }
    // A new session (a new peer, or the same after a timeout) must start
    // where the last reference left the arm, within what the speed limits
    // allow over the silence: otherwise a protective stop, whatever it is.
    if (robot_ok && msg.event == drivers::EgmSession::Event::kNewSession && have_sent) {
      const double silence = std::max(t - last_sent_t, period);
      bool near = true;
      for (int k = 0; k < n && near; ++k)
        near = std::abs(q_meas[k] - q_send[k]) <= v_max[k] * silence + c.egm.joint_tolerance_rad;
      if (!near) {
        ++stats.session_mismatch;
        sup.protective_stop(TransitionReason::kSessionMismatch);
      }
    }
    if (!robot_ok) {
      ++stats.robot_rejected;
      ++bad_in_a_row;
    }
    const bool robot_fault = bad_in_a_row >= c.egm.max_consecutive_invalid;
    if (robot_ok) bad_in_a_row = 0;
    if (!robot_ok && !robot_fault) {
      // Skipped: hold the last reference (nothing sent yet: nothing to hold).
      if (have_sent) reply(q_send, true);
      continue;
    }

    // A robot that may not move: hold, and restart from its joints later.
    if (robot_ok && !msg.state.may_move()) {
      ++stats.not_ready;
      sup.restart();
      reply(q_meas, true);
      if (stopping) break;  // nothing moves: nothing to brake
      continue;
    }

    if (biasing) {
      if (stopping) break;  // nothing has moved yet
      reply(q_meas, true);
      // Average bias_s of readings from the first one; wait for the sensor meanwhile.
      if (good_readings != bias_seen && robot_ok) {
        bias_seen = good_readings;
        if (bias_start < 0.0) bias_start = t;
        bias_sum += good_wrench;
        ++bias_samples;
      }
      if (bias_start < 0.0 && t - first_message_t > c.force->start_timeout_s)
        throw std::runtime_error("netft: no reading from " + c.force->netft.sensor.address + ":" +
                                 std::to_string(c.force->netft.sensor.port) + " within " +
                                 std::to_string(c.force->start_timeout_s) + " s (" +
                                 std::to_string(m.ft->counters().start_requests) +
                                 " start requests sent); is it on, and streaming to us?");
      if (bias_start < 0.0 || t - bias_start < c.force->bias_s) continue;
      offset =
          drivers::sensor_offset(bias_sum / bias_samples, c.force->tool, sensor_rotation(q_meas));
      biasing = false;
      continue;
    }

    // The person: the newest primitives, and their age.
    if (m.person) (void)m.person->take(person);

    // The supervisor's cycle.
    in.t_s = t;
    in.has_measured = true;
    if (robot_fault) {
      in.measured_q.setConstant(nan);  // reported as invalid input: protective stop
      bad_in_a_row = 0;
    } else {
      in.measured_q = q_meas;
    }
    in.measured_qd.setZero();  // EGM joint feedback carries no velocities
    if (with_force) {
      // No usable reading for max_age_s: invalid input (an unknown push) if the
      // sensor sent kBadRecords or more bad records since its last good one,
      // else stale (silent, or a record or two after a silence).
      constexpr long kBadRecords = 3;
      const bool good = t - good_wrench_t <= c.force->netft.max_age_s;
      in.h_ext_stale = !good && bad_records() - bad_records_at_good < kBadRecords;
      in.h_ext =
          good ? drivers::external_wrench(good_wrench, offset, c.force->tool,
                                          sensor_rotation(robot_ok ? q_meas : q_send), tool_point)
               : Vec6::Constant(in.h_ext_stale ? 0.0 : nan);
      if (good)
        stats.max_external_force_n =
            std::max(stats.max_external_force_n, in.h_ext.head<3>().norm());
    }
    if (m.person) {
      in.obstacles = std::span<const Obstacle>(person.primitives.data(),
                                               static_cast<std::size_t>(person.count));
      in.obstacles_age_s = person.any ? t - person.stamp_s : kInf;
    }
    (void)sup.update(in, out);
    reply(out.reference_valid ? out.generator.q : q_meas, !out.reference_valid);
    if (out.reference_valid) ++stats.cycles;

    // Statistics and the log (copies into preallocated buffers).
    const double sent = m.now();
    // Jitter: against the robot's own spacing (seqnos), so that its losses
    // do not count as ours.
    const double interval = last_reply_t >= 0.0 ? sent - last_reply_t : 0.0;
    compute_h.add((sent - t) * 1e6);
    if (last_reply_t >= 0.0) {
      const auto spacing = static_cast<std::int32_t>(msg.state.seqno - last_reply_seqno);
      if (spacing > 0) jitter_h.add(std::abs(interval - spacing * period) * 1e6);
    }
    last_reply_t = sent;
    last_reply_seqno = msg.state.seqno;
    if (log.logging()) {
      CycleRow row{};
      row.t_s = t;
      row.gamma = out.gamma;
      row.df = out.generator.df;
      row.person_age_s = in.obstacles_age_s;
      row.message_age_us = msg.age_s * 1e6;
      row.compute_us = (sent - t) * 1e6;
      row.period_us = interval * 1e6;
      row.seqno = msg.state.seqno;
      row.state = out.state;
      row.waypoint = out.waypoint;
      row.joints = n;
      for (int k = 0; k < n; ++k) {
        row.q_ref[static_cast<std::size_t>(k)] = q_send[k];
        row.q[static_cast<std::size_t>(k)] = q_meas[k];
      }
      if (!log.push(row)) ++stats.log_dropped;
    }
    Transition tr;
    while (sup.pop_transition(tr)) (void)log.push(tr);
    if (stopping && sup.stopped()) break;
    if (hooks.after_cycle) hooks.after_cycle(stats.cycles);
  }
  if (with_force) (void)m.ft->stop();

  stats.duration_s = m.now() - start_t;
  stats.compute = compute_h.stats();
  stats.jitter = jitter_h.stats();
  stats.message_age = age_h.stats();
  stats.egm = m.server.counters();
  stats.session = m.server.session_counters();
  if (with_force) stats.force = m.ft->counters();
  if (m.person) {
    (void)m.person->take(person);
    stats.tracker = person.counters;
    stats.person_unknown = person.unknown;
  }
  stats.missed_cycles = stats.session.lost + stats.egm.superseded + stats.late +
                        stats.egm.malformed + stats.robot_rejected;
  stats.faults = sup.faults();
  stats.transitions = sup.transitions_total();
  stats.final_state = sup.state();
  stats.cycles_completed = out.cycles_completed;
  return stats;
}

}  // namespace dangerfield::cell
