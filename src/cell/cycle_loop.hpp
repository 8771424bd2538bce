// The loop of `dangerfield run`, one robot message at a time: CycleLoop.
// cycle() runs top-down: the stop requests, the robot's newest message, its
// joints checked, readiness, the force sensor's bias, the supervisor's
// cycle, the answer and the record. The robot is a RobotLink, the joints'
// checks and the force channel are units of their own (joint_filter.hpp,
// force_channel.hpp). Everything is allocated by the constructor; cycle()
// only copies into fixed buffers. Only the loop thread touches it.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

#include "dangerfield/cell/cell.hpp"
#include "dangerfield/cell/force_channel.hpp"
#include "dangerfield/cell/joint_filter.hpp"
#include "dangerfield/cell/robot_link.hpp"
#include "person_feed.hpp"
#include "recorder.hpp"

namespace dangerfield::cell {

// The generator's parameters with room for `obstacles` primitives.
inline GeneratorParams sized(GeneratorParams p, int obstacles) {
  p.max_obstacles = obstacles;
  return p;
}

// The pieces of one run, allocated before the first message; cycle() is one
// robot message's path through the loop, top-down.
class CycleLoop {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  /// Setup: allocates, applies the realtime settings, sends the F/T start request (throws).
  CycleLoop(const CellConfig& c, const RobotModel& model, RobotLink& robot,
            drivers::NetFtClient* ft, PersonFeed* person, const RobotChecks& checks,
            const std::string& log_path, const CellHooks& hooks, Clock::time_point t0)
      : c_(c),
        model_(model),
        checks_(checks),
        robot_(robot),
        ft_(ft),
        feed_(person),
        hooks_(hooks),
        t0_(t0),
        sup_(model, sized(c.generator, obstacle_capacity(c)), c.supervisor, c.task),
        in_(sup_.make_input()),
        out_(sup_.make_output(c.statics.obstacles)),
        data_(model),
        joints_(model, c.generator.period_s, checks.joint_tolerance_rad,
                checks.max_consecutive_invalid),
        recorder_(log_path, model.dof(), c.generator.period_s, hooks.on_transition),
        person_(person != nullptr ? person->max_people() : 1,
                person != nullptr ? person->per_person() : PersonModel::kMaxPrimitives),
        q_meas_(VecX::Zero(model.dof())),
        q_send_(VecX::Zero(model.dof())),
        v_max_(model.velocity_limits()) {
    in_.static_obstacles = c.statics.obstacles;
    if (ft_) force_.emplace(*c.force);
    stats_.realtime = apply_realtime(c.realtime);
    start_t_ = now();
    if (ft_ && !ft_->start(now())) throw std::runtime_error("netft: cannot send the start request");
  }

  /// One robot message (or a wait for one); false: leave the loop.
  bool cycle(const std::atomic<bool>& stop) {
    // 1. Stop requests: SIGINT, the duration, the task's end.
    note_stop_requests(stop);

    // 2. The robot's newest message (the force sensor drained meanwhile).
    if (!robot_.receive(msg_, 0.02, now())) {
      poll_force(now());
      // Nothing to answer: leave once stopping and the robot is gone.
      return !(stopping_ && (!had_message_ || now() - last_message_t_ > c_.robot_silence_s));
    }
    const double t = now();
    if (!accept_message(t)) return true;

    // 3. The measured joints (joint_filter.hpp); a rejected state holds the
    // last reference (nothing sent yet: nothing to hold).
    const MeasuredJointFilter::Verdict v = check_joints(t);
    if (!v.ok && !v.fault) {
      if (have_sent_) reply(q_send_, true);
      return true;
    }

    // 4. The robot's own safety stop: a protective stop of ours, made and
    // logged when it begins (not when the robot may move again).
    if (v.ok && msg_.robot_stop && !robot_stopped_) {
      sup_.protective_stop(TransitionReason::kRobotStop);
      supervise(t, v);
      log_transitions();
    }
    robot_stopped_ = v.ok && msg_.robot_stop;

    // 5. A robot that may not move: hold, and restart from its joints later.
    if (v.ok && !msg_.may_move) {
      ++stats_.not_ready;
      sup_.restart();
      reply(q_meas_, true);
      return !stopping_;  // nothing moves: nothing to brake
    }

    // 6. The force sensor's bias (force_channel.hpp): the arm held meanwhile.
    if (force_ && force_->biasing()) {
      if (stopping_) return false;  // nothing has moved yet
      reply(q_meas_, true);
      bias(t, v.ok);
      return true;
    }

    // 7. The supervisor's cycle.
    supervise(t, v);

    // 8. The answer, the statistics and the log.
    reply(out_.reference_valid ? out_.generator.q : q_meas_, !out_.reference_valid);
    if (out_.reference_valid) ++stats_.cycles;
    recorder_.reply(t, now(), msg_, in_, out_, q_send_, q_meas_, stats_);
    log_transitions();
    if (stopping_ && sup_.stopped()) return false;
    if (hooks_.after_cycle) hooks_.after_cycle(stats_.cycles);
    return true;
  }

  /// The run's statistics, once the loop has left: every unit's counters.
  RunStats finish() {
    if (ft_) (void)ft_->stop();
    stats_.duration_s = now() - start_t_;
    recorder_.finish(stats_);
    robot_.report(stats_);
    if (ft_) stats_.force = ft_->counters();
    if (force_) stats_.force_out_of_range = force_->out_of_range();
    if (feed_) {
      (void)feed_->take(person_);
      stats_.tracker = person_.counters;
      stats_.person_unknown = person_.unknown;
      stats_.identity_jumps = person_.people.identity_jumps();
    }
    stats_.robot_rejected = joints_.rejected();
    stats_.missed_cycles += stats_.late + stats_.robot_rejected;
    stats_.faults = sup_.faults();
    stats_.transitions = sup_.transitions_total();
    stats_.final_state = sup_.state();
    stats_.cycles_completed = out_.cycles_completed;
    return stats_;
  }

 private:
  double now() const {
    return hooks_.clock ? hooks_.clock()
                        : std::chrono::duration<double>(Clock::now() - t0_).count();
  }

  void note_stop_requests(const std::atomic<bool>& stop) {
    const double t = now();
    if (!stopping_ && (stop.load() || (c_.duration_s > 0.0 && t - start_t_ >= c_.duration_s) ||
                       (c_.stop_when_done && sup_.state() == SupervisorState::kDone))) {
      stopping_ = true;
      sup_.request_stop();
    }
  }

  // Counts a message; false if it is too old to answer (a reference for a
  // state this old is stale).
  bool accept_message(double t) {
    poll_force(t);
    had_message_ = true;
    if (first_message_t_ < 0.0) first_message_t_ = t;
    last_message_t_ = t;
    recorder_.message(msg_.age_s);
    joints_.note_malformed(robot_.malformed());
    // A new session restarts the references from the measured joints, at the
    // supervisor's next cycle (whatever happens to this message).
    if (msg_.new_session) sup_.restart();
    if (msg_.age_s <= checks_.reply_deadline_s) return true;
    ++stats_.late;
    return false;
  }

  // The measured joints into q_meas_, and a new session's start: where the
  // last reference left the arm, within what the speed limits allow over the
  // silence, or a protective stop, whatever it is.
  MeasuredJointFilter::Verdict check_joints(double t) {
    const MeasuredJointFilter::Verdict v = joints_.check(msg_, q_meas_);
    if (!(v.ok && msg_.new_session && have_sent_)) return v;
    const double silence = std::max(t - last_sent_t_, c_.generator.period_s);
    bool near = true;
    for (int k = 0; k < model_.dof() && near; ++k)
      near = std::abs(q_meas_[k] - q_send_[k]) <= v_max_[k] * silence + checks_.joint_tolerance_rad;
    if (!near) {
      ++stats_.session_mismatch;
      sup_.protective_stop(TransitionReason::kSessionMismatch);
    }
    return v;
  }

  void bias(double t, bool robot_ok) {
    const bool done = force_->bias_sample(t, robot_ok);
    if (force_->start_timed_out(t, first_message_t_))
      throw std::runtime_error("netft: no reading from " + c_.force->netft.sensor.address + ":" +
                               std::to_string(c_.force->netft.sensor.port) + " within " +
                               std::to_string(c_.force->start_timeout_s) + " s (" +
                               std::to_string(ft_->counters().start_requests) +
                               " start requests sent); is it on, and streaming to us?");
    if (done) force_->finish_bias(sensor_rotation(q_meas_));
  }

  // The supervisor's input (measured joints, the person's wrench, the newest
  // person and its age) and its cycle.
  void supervise(double t, const MeasuredJointFilter::Verdict& v) {
    in_.t_s = t;
    in_.has_measured = true;
    if (v.fault) {
      in_.measured_q.setConstant(kNaN);  // reported as invalid input: protective stop
      joints_.fault_handled();
    } else {
      in_.measured_q = q_meas_;
    }
    in_.measured_qd.setZero();  // the links' joint feedback carries no velocities
    // The robot's speed slider scales the velocity limits (never to 0: it holds then).
    in_.velocity_limit_scale = std::clamp(msg_.speed_scaling, 0.01, 1.0);
    if (force_) {
      // No usable reading for max_age_s: stale (a silent sensor), or invalid
      // input (an unknown push) after kBadRecords bad records.
      const bool fresh = force_->fresh(t);
      in_.h_ext_stale = force_->stale(t);
      in_.h_ext = fresh ? force_->external_wrench(sensor_rotation(v.ok ? q_meas_ : q_send_))
                        : Vec6::Constant(in_.h_ext_stale ? 0.0 : kNaN);
      if (fresh)
        stats_.max_external_force_n =
            std::max(stats_.max_external_force_n, in_.h_ext.head<3>().norm());
    }
    if (feed_) {
      (void)feed_->take(person_);
      in_.obstacles = person_.people.obstacles();
      in_.obstacles_age_s = person_.people.age(t);  // +inf before the first frame
      // The tracks' obstacles: each person's DF.
      in_.person_primitives = person_.people.primitives_per_person();
      note_guide(v);
      in_.obstacle_info = person_.people.obstacle_info(t, {&guide_, guide_ >= 0 ? 1u : 0u});
    }
    (void)sup_.update(in_, out_);
  }

  // Who guides the tool: when a push appears, the person whose tracked hand
  // is nearest the tool (within guide_distance_m); kept while it lasts.
  void note_guide(const MeasuredJointFilter::Verdict& v) {
    const bool push = force_ && std::isfinite(in_.h_ext.head<3>().norm()) &&
                      in_.h_ext.head<3>().norm() > c_.supervisor.stall_force_n;
    if (!push) {
      guide_ = -1;
      pushing_ = false;
      return;
    }
    if (pushing_) return;
    pushing_ = true;
    forward_kinematics(model_, data_, v.ok ? q_meas_ : q_send_);
    guide_ = person_.people.nearest_hand(tool_pose(model_, data_).translation(),
                                         c_.tracker->guide_distance_m);
    if (guide_ < 0) ++stats_.unknown_pushes;
  }

  // Reads every waiting F/T record, whatever the robot's message: the queue
  // never fills, and the newest reading is the sensor's newest.
  void poll_force(double t) {
    if (!ft_) return;
    (void)ft_->poll(t);
    force_->note_bad_records(ft_->counters().malformed + ft_->counters().status_errors);
    if (ft_->counters().records == last_ft_records_) return;
    last_ft_records_ = ft_->counters().records;
    force_->add_record(ft_->wrench(), ft_->received_s());
  }

  // The sensor's orientation at measured joints q.
  Eigen::Matrix3d sensor_rotation(const VecX& q) {
    forward_kinematics(model_, data_, q);
    return tool_pose(model_, data_).linear() * c_.force->sensor_in_tool.linear();
  }

  // The supervisor's transitions since the last call, to the recorder.
  void log_transitions() {
    Transition tr;
    while (sup_.pop_transition(tr)) recorder_.transition(tr);
  }

  void reply(const VecX& q, bool hold) {
    if (!robot_.reply(q)) return;
    if (hold) ++stats_.hold_replies;
    q_send_ = q;
    have_sent_ = true;
    last_sent_t_ = now();
  }

  const CellConfig& c_;
  const RobotModel& model_;
  const RobotChecks& checks_;
  RobotLink& robot_;
  drivers::NetFtClient* ft_;
  PersonFeed* feed_;
  const CellHooks& hooks_;
  Clock::time_point t0_;
  Supervisor sup_;
  SupervisorInput in_;
  SupervisorOutput out_;
  RobotData data_;
  MeasuredJointFilter joints_;
  std::optional<ForceChannel> force_;
  CycleRecorder recorder_;
  PersonSlot person_;
  RunStats stats_;
  VecX q_meas_, q_send_;
  const VecX v_max_;
  RobotState msg_;
  bool have_sent_ = false, stopping_ = false, had_message_ = false, robot_stopped_ = false;
  int guide_ = -1;        // the tracker id of the person guiding the tool; -1: nobody known
  bool pushing_ = false;  // a push above stall_force_n is on
  double start_t_ = 0.0, first_message_t_ = -1.0, last_message_t_ = 0.0, last_sent_t_ = 0.0;
  long last_ft_records_ = 0;
};

}  // namespace dangerfield::cell
