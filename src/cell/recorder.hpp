// The cell loop's record of its cycles: latency histograms, the jitter
// against the robot's own spacing, and the cycle log, written as CSV by a
// thread of its own from a lock-free ring (the loop only copies a row).
// Internal to dangerfield::cell; tests/test_cell_units.cpp tests it alone.
#pragma once

#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>
#include <thread>

#include "dangerfield/cell/cell.hpp"
#include "dangerfield/cell/robot_link.hpp"
#include "spsc_ring.hpp"

namespace dangerfield::cell {

// One row of the cycle log.
struct CycleRow {
  double t_s, gamma, df, person_age_s, message_age_us, compute_us, period_us, speed_scale;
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
      file_ << ",speed_scale\n";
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
      file_ << "," << r.speed_scale << "\n";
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

// The statistics of the replies and the cycle log (copies into preallocated buffers).
class CycleRecorder {
 public:
  CycleRecorder(const std::string& log_path, int dof, double period_s,
                std::function<void(const Transition&)> on_transition)
      : log_(log_path, dof, std::move(on_transition)), dof_(dof), period_s_(period_s) {}

  void message(double age_s) noexcept { age_h_.add(age_s * 1e6); }
  // A reply sent at `sent` for the message read at t. Real-time safe.
  void reply(double t, double sent, const RobotState& msg, const SupervisorInput& in,
             const SupervisorOutput& out, const VecX& q_send, const VecX& q_meas,
             RunStats& stats) noexcept {
    // Jitter: against the robot's own spacing (seqnos), so that its losses
    // do not count as ours.
    const double interval = last_reply_t_ >= 0.0 ? sent - last_reply_t_ : 0.0;
    compute_h_.add((sent - t) * 1e6);
    if (last_reply_t_ >= 0.0) {
      const auto spacing = static_cast<std::int32_t>(msg.seqno - last_reply_seqno_);
      if (spacing > 0) jitter_h_.add(std::abs(interval - spacing * period_s_) * 1e6);
    }
    last_reply_t_ = sent;
    last_reply_seqno_ = msg.seqno;
    if (!log_.logging()) return;
    CycleRow row{};
    row.t_s = t;
    row.gamma = out.gamma;
    row.df = out.generator.df;
    row.person_age_s = in.obstacles_age_s;
    row.message_age_us = msg.age_s * 1e6;
    row.compute_us = (sent - t) * 1e6;
    row.period_us = interval * 1e6;
    row.speed_scale = out.speed_scale;
    row.seqno = msg.seqno;
    row.state = out.state;
    row.waypoint = out.waypoint;
    row.joints = dof_;
    for (int k = 0; k < dof_; ++k) {
      row.q_ref[static_cast<std::size_t>(k)] = q_send[k];
      row.q[static_cast<std::size_t>(k)] = q_meas[k];
    }
    if (!log_.push(row)) ++stats.log_dropped;
  }
  void transition(const Transition& t) noexcept { (void)log_.push(t); }
  void finish(RunStats& stats) const {
    stats.compute = compute_h_.stats();
    stats.jitter = jitter_h_.stats();
    stats.message_age = age_h_.stats();
  }

 private:
  LogWriter log_;
  int dof_;
  double period_s_;
  LatencyHistogram compute_h_, jitter_h_, age_h_;
  double last_reply_t_ = -1.0;
  std::uint32_t last_reply_seqno_ = 0;
};

}  // namespace dangerfield::cell
