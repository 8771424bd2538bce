#include "dangerfield/cell/robot_link.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <thread>

#include "dangerfield/cell/cell.hpp"

namespace dangerfield::cell {

bool EgmLink::receive(RobotState& out, double timeout_s, double now_s) noexcept {
  if (!server_.receive(incoming_, timeout_s, now_s)) return false;
  const drivers::EgmRobotState& s = incoming_.state;
  out.seqno = s.seqno;
  out.age_s = incoming_.age_s;
  out.joints = s.joints;
  out.q_rad = s.q_rad;
  out.may_move = s.may_move();
  out.new_session = incoming_.event == drivers::EgmSession::Event::kNewSession;
  out.robot_stop = false;  // EGM reports motors off, which may_move covers
  out.speed_scaling = 1.0;
  return true;
}

void EgmLink::report(RunStats& stats) const {
  const drivers::EgmServerCounters& e = server_.counters();
  const drivers::EgmSessionCounters& s = server_.session_counters();
  stats.link.protocol = "egm";
  stats.link.counts = {{"datagrams", e.datagrams},
                       {"foreign", e.foreign},
                       {"oversized", e.oversized},
                       {"malformed", e.malformed},
                       {"superseded", e.superseded},
                       {"replies", e.replies},
                       {"send_errors", e.send_errors},
                       {"other_peer", e.other_peer},
                       {"messages", s.messages},
                       {"sessions", s.sessions},
                       {"duplicates", s.duplicates},
                       {"reordered", s.reordered},
                       {"lost", s.lost},
                       {"not_ready", s.not_ready},
                       {"high_utilization", s.high_utilization}};
  stats.link.missed = s.lost + e.superseded + e.malformed;
  stats.missed_cycles += stats.link.missed;
}

}  // namespace dangerfield::cell

namespace dangerfield::cell {

double DeliveryAge::operator()(double now_s, double stamp_s) noexcept {
  const double offset = now_s - stamp_s;
  if (!started_ || now_s - window_start_s_ >= window_s_) {
    previous_min_s_ = started_ ? window_min_s_ : offset;
    window_min_s_ = offset;
    window_start_s_ = now_s;
    started_ = true;
  } else {
    window_min_s_ = std::min(window_min_s_, offset);
  }
  return offset - std::min(previous_min_s_, window_min_s_);
}

namespace {

drivers::RtdeClientParams client_params(const RtdeConfig& c, double period_s) {
  drivers::RtdeClientParams p = c.client;
  p.frequency_hz = 1.0 / period_s;
  return p;
}

}  // namespace

RtdeLink::RtdeLink(const RtdeConfig& c, double period_s)
    : client_(client_params(c, period_s)),
      period_s_(period_s),
      reconnect_s_(c.reconnect_s),
      script_resend_s_(c.script_resend_s) {
  const drivers::RtdeConnect r = client_.connect();
  if (r == drivers::RtdeConnect::kOk || r == drivers::RtdeConnect::kRefused) {
    session_pending_ = r == drivers::RtdeConnect::kOk;
    return;  // a controller not up yet: receive() retries
  }
  const std::string detail = client_.detail();
  throw std::runtime_error("rtde: " + c.client.controller.address + ":" +
                           std::to_string(c.client.controller.port) + ": " + to_string(r) +
                           (detail.empty() ? "" : " (" + detail + ")"));
}

bool RtdeLink::receive(RobotState& out, double timeout_s, double now_s) noexcept {
  const auto called = std::chrono::steady_clock::now();
  if (!client_.connected()) {
    acting_ = false;
    if (now_s >= next_attempt_s_) {
      next_attempt_s_ = now_s + reconnect_s_;
      if (client_.connect() == drivers::RtdeConnect::kOk) {
        ++reconnects_;
        session_pending_ = true;
        age_.reset();  // another connection: offsets of their own
      }
    }
    if (!client_.connected()) {
      // Nothing to read: wait as a silent robot would.
      std::this_thread::sleep_for(std::chrono::duration<double>(timeout_s));
      return false;
    }
  }
  if (!client_.poll(state_, timeout_s)) return false;
  // The loop's clock when the state was read (now_s is the call's, before the wait).
  now_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - called).count();
  const drivers::rtde::State& s = state_;
  out.seqno = static_cast<std::uint32_t>(std::llround(s.timestamp_s / period_s_));
  out.age_s = age_(now_s, s.timestamp_s);
  out.joints = drivers::rtde::kJoints;
  for (int k = 0; k < drivers::rtde::kJoints; ++k)
    out.q_rad[static_cast<std::size_t>(k)] = s.actual_q[static_cast<std::size_t>(k)];
  const bool safe = s.safety_mode == drivers::rtde::kSafetyNormal ||
                    s.safety_mode == drivers::rtde::kSafetyReduced;
  const bool playing = s.runtime_state == drivers::rtde::kRuntimePlaying;
  out.robot_stop = !safe;
  if (out.robot_stop && !was_stopped_) ++robot_stops_;
  was_stopped_ = out.robot_stop;
  // The program has acted on one of our targets since it started.
  const bool acting = playing && s.keepalive_echo >= 0;
  out.speed_scaling = std::clamp(s.speed_scaling, 0.0, 1.0);
  out.may_move = safe && s.robot_mode == drivers::rtde::kRobotModeRunning && acting &&
                 out.speed_scaling >= 0.01;
  if (!out.may_move) ++not_ready_;
  if (out.speed_scaling < 1.0) ++speed_scaled_;
  // A new connection, or the program began following us: a new session.
  // The connection sent the program: it has script_resend_s to start.
  if (session_pending_) next_script_s_ = now_s + script_resend_s_;
  out.new_session = session_pending_ || (acting && !acting_);
  session_pending_ = false;
  acting_ = acting;
  // The program ended (the keep-alive stop, a protective stop cleared):
  // sent again, so that motion resumes by the supervisor's rules.
  if (!playing && safe && s.robot_mode == drivers::rtde::kRobotModeRunning &&
      now_s >= next_script_s_) {
    next_script_s_ = now_s + script_resend_s_;
    (void)client_.send_script();
  }
  return true;
}

bool RtdeLink::reply(const Eigen::Ref<const VecX>& q_rad) noexcept {
  if (q_rad.size() != drivers::rtde::kJoints) return false;
  keepalive_ = keepalive_ == std::numeric_limits<std::int32_t>::max() ? 1 : keepalive_ + 1;
  return client_.send_inputs(keepalive_, q_rad.data());
}

void RtdeLink::report(RunStats& stats) const {
  const drivers::RtdeCounters& c = client_.counters();
  stats.link.protocol = "rtde";
  stats.link.counts = {{"connections", c.connections},
                       {"reconnections", reconnects_},
                       {"connect_failures", c.connect_failures},
                       {"disconnects", c.disconnects},
                       {"packages", c.packages},
                       {"states", c.states},
                       {"superseded", c.superseded},
                       {"malformed", c.malformed},
                       {"out_of_order", c.out_of_order},
                       {"unknown_type", c.unknown_type},
                       {"oversized", c.oversized},
                       {"text_messages", c.text_messages},
                       {"inputs_sent", c.inputs_sent},
                       {"send_errors", c.send_errors},
                       {"scripts_sent", c.scripts_sent},
                       {"robot_stops", robot_stops_},
                       {"not_ready", not_ready_},
                       {"speed_scaled", speed_scaled_}};
  stats.link.last_message = client_.last_text();
  stats.link.missed = c.superseded + c.malformed + c.out_of_order;
  stats.missed_cycles += stats.link.missed;
}

}  // namespace dangerfield::cell
