#include "dangerfield/peers/fake_robot.hpp"

#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <thread>

#include "egm.pb.h"

namespace dangerfield::peers {

std::string FakeRobotReport::to_json() const {
  return nlohmann::json{
      {"packets_sent", packets_sent},
      {"replies_received", replies_received},
      {"malformed_replies", malformed_replies},
      {"limit_violations", limit_violations},
      {"max_step_rad", max_step_rad},
      {"max_speed_ratio", max_speed_ratio},
      {"max_reply_latency_s", max_reply_latency_s},
      {"moved_while_not_ready", moved_while_not_ready},
      {"final_q", std::vector<double>(final_q.data(), final_q.data() + final_q.size())}}
      .dump(2);
}

FakeRobotParams FakeRobotParams::faulty_link() {
  FakeRobotParams p;
  p.loss = 0.3;
  p.duplicate = 0.05;
  p.reorder = 0.05;
  p.corrupt = 0.02;
  p.silence_every_s = 1.0;
  p.silence_s = 0.05;
  return p;
}

FakeRobotReport run_fake_robot(const RobotModel& model, const FakeRobotParams& p,
                               const std::atomic<bool>* stop) {
  using clock = std::chrono::steady_clock;
  // The motors are off in [not_ready_from_s, + not_ready_s).
  const auto ready_at = [&](double t) {
    return !(p.not_ready_from_s >= 0.0 && t >= p.not_ready_from_s &&
             t < p.not_ready_from_s + p.not_ready_s);
  };
  const int n = model.dof();
  const VecX q0 = p.q0.size() == n ? p.q0 : VecX::Zero(n);
  sim::SimulatedArm arm(model, p.arm, p.period_s, q0);
  drivers::UdpSocket socket(p.bind);
  const sockaddr_in pc = drivers::to_sockaddr(p.pc);
  std::mt19937_64 rng(p.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const VecX lo = model.lower_limits(), hi = model.upper_limits(), vmax = model.velocity_limits();

  FakeRobotReport report;
  VecX q_ref = q0, last_ref = q0;
  bool have_ref = false;
  double last_reply_t = 0.0;
  std::vector<std::pair<long, std::string>> pending;  // (period due, bytes): held back
  VecX q_sent = q0;                                   // joints in the last message sent
  abb::egm::EgmRobot msg;
  abb::egm::EgmSensor reply;
  std::uint8_t buf[2048];
  const auto send = [&](const std::string& bytes) {
    if (socket.send_to(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(), pc))
      ++report.packets_sent;
  };

  const auto start = clock::now();
  const long steps = static_cast<long>(std::ceil(p.duration_s / p.period_s));
  for (long k = 0; k < steps && !(stop != nullptr && stop->load()); ++k) {
    const double t = static_cast<double>(k) * p.period_s;
    const bool ready = ready_at(t);
    // The controller's message: header, measured joints (deg), states.
    msg.Clear();
    msg.mutable_header()->set_seqno(static_cast<std::uint32_t>(k));
    msg.mutable_header()->set_tm(static_cast<std::uint32_t>(std::lround(t * 1000.0)));
    msg.mutable_header()->set_mtype(abb::egm::EgmHeader::MSGTYPE_DATA);
    for (int j = 0; j < n; ++j)
      msg.mutable_feedback()->mutable_joints()->add_joints(arm.q()[j] * 180.0 / M_PI);
    msg.mutable_motorstate()->set_state(ready ? abb::egm::EgmMotorState::MOTORS_ON
                                              : abb::egm::EgmMotorState::MOTORS_OFF);
    msg.mutable_mcistate()->set_state(abb::egm::EgmMCIState::MCI_RUNNING);
    msg.mutable_rapidexecstate()->set_state(abb::egm::EgmRapidCtrlExecState::RAPID_RUNNING);
    msg.set_utilizationrate(20.0);
    std::string bytes = msg.SerializeAsString();

    const bool silent = p.silence_every_s > 0.0 &&
                        std::fmod(t, p.silence_every_s) > p.silence_every_s - p.silence_s;
    if (!silent && !(u(rng) < p.loss)) {
      if (u(rng) < p.corrupt)
        for (int i = 0; i < 3; ++i)
          bytes[static_cast<std::size_t>(rng() % bytes.size())] = static_cast<char>(rng());
      q_sent = arm.q();
      if (u(rng) < p.reorder) {
        pending.emplace_back(k + 1, bytes);  // goes out after the next message
      } else if (u(rng) < p.delay) {
        pending.emplace_back(k + std::max(1L, std::lround(p.delay_s / p.period_s)), bytes);
      } else {
        send(bytes);
        if (u(rng) < p.duplicate) send(bytes);
      }
    }
    for (auto it = pending.begin(); it != pending.end();) {
      if (it->first <= k) {
        send(it->second);
        it = pending.erase(it);
      } else {
        ++it;
      }
    }

    // Replies until the end of this period; the newest reference is used.
    const auto deadline = start + std::chrono::duration_cast<clock::duration>(
                                      std::chrono::duration<double>((k + 1) * p.period_s));
    for (;;) {
      const double left = std::chrono::duration<double>(deadline - clock::now()).count();
      if (left <= 0.0) break;
      if (!socket.wait_readable(left)) continue;
      std::size_t size = 0;
      sockaddr_in from{};
      while (socket.receive(buf, sizeof buf, &size, &from) == drivers::UdpSocket::Receive::kOk) {
        reply.Clear();
        if (!reply.ParseFromArray(buf, static_cast<int>(size)) ||
            reply.planned().joints().joints_size() != n) {
          ++report.malformed_replies;
          continue;
        }
        ++report.replies_received;
        for (int j = 0; j < n; ++j) q_ref[j] = reply.planned().joints().joints(j) * M_PI / 180.0;
        const double now = std::chrono::duration<double>(clock::now() - start).count();
        report.max_reply_latency_s = std::max(
            report.max_reply_latency_s, now - static_cast<double>(reply.header().tm()) / 1000.0);
        // A reply to a message that said the motors are off (its tm echoes that
        // message's) must hold the arm; a late reply to the last ready one may not.
        const bool answered_ready = ready_at(static_cast<double>(reply.header().tm()) / 1000.0);
        if (!ready && !answered_ready && (q_ref - q_sent).cwiseAbs().maxCoeff() > 1e-9)
          ++report.moved_while_not_ready;
        // Jumps count where the arm follows: with the motors off it ignores
        // the references and holds, so the next followed one starts from it.
        if (have_ref && ready) {
          // dt: at least one period (replies may arrive back to back after a burst).
          const double dt = std::max(p.period_s, now - last_reply_t);
          for (int j = 0; j < n; ++j) {
            const double step = std::abs(q_ref[j] - last_ref[j]);
            report.max_step_rad = std::max(report.max_step_rad, step);
            report.max_speed_ratio = std::max(report.max_speed_ratio, step / (vmax[j] * dt));
          }
        }
        for (int j = 0; j < n; ++j)
          if (q_ref[j] < lo[j] || q_ref[j] > hi[j]) ++report.limit_violations;
        last_ref = ready ? q_ref : arm.q();
        last_reply_t = now;
        have_ref = true;
      }
    }
    // Motors off: the arm holds where it is.
    arm.step(have_ref && ready ? q_ref : arm.q());
  }
  report.final_q = arm.q();
  return report;
}

}  // namespace dangerfield::peers
