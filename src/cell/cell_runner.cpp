// The loop of `dangerfield run`. One cycle per robot message, top-down in
// run(): the stop requests, the robot's newest message, its joints checked,
// readiness, the force sensor's bias, the supervisor's cycle, the answer and
// the record. The robot is a RobotLink (EGM here), the joints' checks and the
// force channel are units of their own (joint_filter.hpp, force_channel.hpp).
// The tracker's JSON is parsed in its own thread; the cycle log is written by
// another; the loop only copies into fixed buffers.
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "dangerfield/cell/cell.hpp"
#include "dangerfield/cell/force_channel.hpp"
#include "dangerfield/cell/joint_filter.hpp"
#include "dangerfield/cell/robot_link.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "recorder.hpp"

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

}  // namespace

struct CellRunner::Impl {
  CellConfig config;
  RobotModel model;
  Clock::time_point t0 = Clock::now();
  std::unique_ptr<RobotLink> robot;
  std::optional<drivers::NetFtClient> ft;
  std::unique_ptr<PersonFeed> person;
  std::string log_path;

  Impl(const CellConfig& c, const std::string& log)
      : config(c),
        model(io::load_robot(c.robot)),
        robot(std::make_unique<EgmLink>(c.egm.server)),
        log_path(log) {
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

std::uint16_t CellRunner::egm_port() const noexcept { return impl_->robot->port(); }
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
  RobotLink& robot = *m.robot;

  // Setup: everything the cycle touches is allocated here.
  Supervisor sup(model, c.generator, c.supervisor, c.task);
  SupervisorInput in = sup.make_input();
  in.static_obstacles = c.statics.obstacles;
  SupervisorOutput out = sup.make_output();
  RobotData data(model);
  MeasuredJointFilter joints(model, period, c.egm.joint_tolerance_rad,
                             c.egm.max_consecutive_invalid);
  std::optional<ForceChannel> force;
  if (m.ft) force.emplace(*c.force);
  CycleRecorder recorder(m.log_path, n, period, hooks.on_transition);
  PersonSlot person;
  RunStats stats;
  stats.realtime = apply_realtime(c.realtime);
  VecX q_meas = VecX::Zero(n), q_send = VecX::Zero(n);
  const VecX v_max = model.velocity_limits();
  bool have_sent = false, stopping = false, had_message = false;
  double first_message_t = -1.0, last_message_t = 0.0, last_sent_t = 0.0;
  RobotState msg;
  const double start_t = m.now();
  if (m.ft && !m.ft->start(m.now()))
    throw std::runtime_error("netft: cannot send the start request");

  // Reads every waiting F/T record, whatever the robot's message: the queue
  // never fills, and the newest reading is the sensor's newest.
  long last_ft_records = 0;
  const auto poll_force = [&](double now) {
    if (!m.ft) return;
    (void)m.ft->poll(now);
    force->note_bad_records(m.ft->counters().malformed + m.ft->counters().status_errors);
    if (m.ft->counters().records == last_ft_records) return;
    last_ft_records = m.ft->counters().records;
    force->add_record(m.ft->wrench(), m.ft->received_s());
  };
  // The sensor's orientation at measured joints q.
  const auto sensor_rotation = [&](const VecX& q) {
    forward_kinematics(model, data, q);
    return Eigen::Matrix3d(tool_pose(model, data).linear() * c.force->sensor_in_tool.linear());
  };
  const auto reply = [&](const VecX& q, bool hold) {
    if (!robot.reply(q)) return;
    if (hold) ++stats.hold_replies;
    q_send = q;
    have_sent = true;
    last_sent_t = m.now();
  };

  for (;;) {
    // 1. Stop requests: SIGINT, the duration, the task's end.
    const double loop_t = m.now();
    if (!stopping && (stop.load() || (c.duration_s > 0.0 && loop_t - start_t >= c.duration_s) ||
                      (c.stop_when_done && sup.state() == SupervisorState::kDone))) {
      stopping = true;
      sup.request_stop();
    }

    // 2. The robot's newest message (the force sensor drained meanwhile).
    if (!robot.receive(msg, 0.02, m.now())) {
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
    recorder.message(msg.age_s);
    joints.note_malformed(robot.malformed());
    // A new session restarts the references from the measured joints, at the
    // supervisor's next cycle (whatever happens to this message).
    if (msg.new_session) sup.restart();
    if (msg.age_s > c.egm.reply_deadline_s) {
      ++stats.late;  // a reference for a state this old is stale: no answer
      continue;
    }

    // 3. The measured joints (joint_filter.hpp), and a new session's start:
    // where the last reference left the arm, within what the speed limits
    // allow over the silence, or a protective stop, whatever it is.
    const MeasuredJointFilter::Verdict joint_check = joints.check(msg, q_meas);
    const bool robot_ok = joint_check.ok, robot_fault = joint_check.fault;
    if (robot_ok && msg.new_session && have_sent) {
      const double silence = std::max(t - last_sent_t, period);
      bool near = true;
      for (int k = 0; k < n && near; ++k)
        near = std::abs(q_meas[k] - q_send[k]) <= v_max[k] * silence + c.egm.joint_tolerance_rad;
      if (!near) {
        ++stats.session_mismatch;
        sup.protective_stop(TransitionReason::kSessionMismatch);
      }
    }
    if (!robot_ok && !robot_fault) {
      // Skipped: hold the last reference (nothing sent yet: nothing to hold).
      if (have_sent) reply(q_send, true);
      continue;
    }

    // 4. A robot that may not move: hold, and restart from its joints later.
    if (robot_ok && !msg.may_move) {
      ++stats.not_ready;
      sup.restart();
      reply(q_meas, true);
      if (stopping) break;  // nothing moves: nothing to brake
      continue;
    }

    // 5. The force sensor's bias (force_channel.hpp): the arm held meanwhile.
    if (force && force->biasing()) {
      if (stopping) break;  // nothing has moved yet
      reply(q_meas, true);
      const bool done = force->bias_sample(t, robot_ok);
      if (force->start_timed_out(t, first_message_t))
        throw std::runtime_error("netft: no reading from " + c.force->netft.sensor.address + ":" +
                                 std::to_string(c.force->netft.sensor.port) + " within " +
                                 std::to_string(c.force->start_timeout_s) + " s (" +
                                 std::to_string(m.ft->counters().start_requests) +
                                 " start requests sent); is it on, and streaming to us?");
      if (done) force->finish_bias(sensor_rotation(q_meas));
      continue;
    }

    // 6. The supervisor's cycle: measured joints, the person's wrench, the
    // newest person and its age.
    in.t_s = t;
    in.has_measured = true;
    if (robot_fault) {
      in.measured_q.setConstant(nan);  // reported as invalid input: protective stop
      joints.fault_handled();
    } else {
      in.measured_q = q_meas;
    }
    in.measured_qd.setZero();  // EGM joint feedback carries no velocities
    if (force) {
      // No usable reading for max_age_s: stale (a silent sensor), or invalid
      // input (an unknown push) after kBadRecords bad records.
      const bool fresh = force->fresh(t);
      in.h_ext_stale = force->stale(t);
      in.h_ext = fresh ? force->external_wrench(sensor_rotation(robot_ok ? q_meas : q_send))
                       : Vec6::Constant(in.h_ext_stale ? 0.0 : nan);
      if (fresh)
        stats.max_external_force_n =
            std::max(stats.max_external_force_n, in.h_ext.head<3>().norm());
    }
    if (m.person) {
      (void)m.person->take(person);
      in.obstacles = std::span<const Obstacle>(person.primitives.data(),
                                               static_cast<std::size_t>(person.count));
      in.obstacles_age_s = person.any ? t - person.stamp_s : kInf;
    }
    (void)sup.update(in, out);

    // 7. The answer, the statistics and the log.
    reply(out.reference_valid ? out.generator.q : q_meas, !out.reference_valid);
    if (out.reference_valid) ++stats.cycles;
    recorder.reply(t, m.now(), msg, in, out, q_send, q_meas, stats);
    Transition tr;
    while (sup.pop_transition(tr)) recorder.transition(tr);
    if (stopping && sup.stopped()) break;
    if (hooks.after_cycle) hooks.after_cycle(stats.cycles);
  }
  if (m.ft) (void)m.ft->stop();

  stats.duration_s = m.now() - start_t;
  recorder.finish(stats);
  robot.report(stats);
  if (m.ft) stats.force = m.ft->counters();
  if (force) stats.force_out_of_range = force->out_of_range();
  if (m.person) {
    (void)m.person->take(person);
    stats.tracker = person.counters;
    stats.person_unknown = person.unknown;
  }
  stats.robot_rejected = joints.rejected();
  stats.missed_cycles += stats.late + stats.robot_rejected;
  stats.faults = sup.faults();
  stats.transitions = sup.transitions_total();
  stats.final_state = sup.state();
  stats.cycles_completed = out.cycles_completed;
  return stats;
}

}  // namespace dangerfield::cell
