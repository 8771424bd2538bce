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

namespace {

// The controller's side of EGM, period by period: its message, the faulty
// link it goes through, the replies until the end of the period and what
// they did to the arm.
class FakeController {
 public:
  using Clock = std::chrono::steady_clock;
  FakeController(const RobotModel& model, const FakeRobotParams& p)
      : p_(p),
        n_(model.dof()),
        q0_(p.q0.size() == n_ ? p.q0 : VecX::Zero(n_)),
        arm_(model, p.arm, p.period_s, q0_),
        socket_(p.bind),
        pc_(drivers::to_sockaddr(p.pc)),
        rng_(p.seed),
        lo_(model.lower_limits()),
        hi_(model.upper_limits()),
        vmax_(model.velocity_limits()),
        q_ref_(q0_),
        last_ref_(q0_),
        q_sent_(q0_) {}

  FakeRobotReport run(const std::atomic<bool>* stop) {
    start_ = Clock::now();
    const long steps = static_cast<long>(std::ceil(p_.duration_s / p_.period_s));
    for (long k = 0; k < steps && !(stop != nullptr && stop->load()); ++k) {
      const double t = static_cast<double>(k) * p_.period_s;
      const bool ready = ready_at(t);
      transmit(k, message(k, t, ready));
      take_replies(k, ready);
      // Motors off: the arm holds where it is.
      arm_.step(have_ref_ && ready ? q_ref_ : arm_.q());
    }
    report_.final_q = arm_.q();
    return report_;
  }

 private:
  // The motors are off in [not_ready_from_s, + not_ready_s).
  bool ready_at(double t) const {
    return !(p_.not_ready_from_s >= 0.0 && t >= p_.not_ready_from_s &&
             t < p_.not_ready_from_s + p_.not_ready_s);
  }

  // The controller's message: header, measured joints (deg), states.
  std::string message(long k, double t, bool ready) {
    msg_.Clear();
    msg_.mutable_header()->set_seqno(static_cast<std::uint32_t>(k));
    msg_.mutable_header()->set_tm(static_cast<std::uint32_t>(std::lround(t * 1000.0)));
    msg_.mutable_header()->set_mtype(abb::egm::EgmHeader::MSGTYPE_DATA);
    for (int j = 0; j < n_; ++j)
      msg_.mutable_feedback()->mutable_joints()->add_joints(arm_.q()[j] * 180.0 / M_PI);
    msg_.mutable_motorstate()->set_state(ready ? abb::egm::EgmMotorState::MOTORS_ON
                                               : abb::egm::EgmMotorState::MOTORS_OFF);
    msg_.mutable_mcistate()->set_state(abb::egm::EgmMCIState::MCI_RUNNING);
    msg_.mutable_rapidexecstate()->set_state(abb::egm::EgmRapidCtrlExecState::RAPID_RUNNING);
    msg_.set_utilizationrate(20.0);
    return msg_.SerializeAsString();
  }

  void send(const std::string& bytes) {
    if (socket_.send_to(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(), pc_))
      ++report_.packets_sent;
  }

  // Through the faulty link of the parameters: silence, loss, corruption,
  // reordering, delay, duplicates; held-back messages go out when due.
  void transmit(long k, std::string bytes) {
    const double t = static_cast<double>(k) * p_.period_s;
    const bool silent = p_.silence_every_s > 0.0 &&
                        std::fmod(t, p_.silence_every_s) > p_.silence_every_s - p_.silence_s;
    if (!silent && !(u_(rng_) < p_.loss)) {
      if (u_(rng_) < p_.corrupt)
        for (int i = 0; i < 3; ++i)
          bytes[static_cast<std::size_t>(rng_() % bytes.size())] = static_cast<char>(rng_());
      q_sent_ = arm_.q();
      if (u_(rng_) < p_.reorder) {
        pending_.emplace_back(k + 1, bytes);  // goes out after the next message
      } else if (u_(rng_) < p_.delay) {
        pending_.emplace_back(k + std::max(1L, std::lround(p_.delay_s / p_.period_s)), bytes);
      } else {
        send(bytes);
        if (u_(rng_) < p_.duplicate) send(bytes);
      }
    }
    for (auto it = pending_.begin(); it != pending_.end();) {
      if (it->first <= k) {
        send(it->second);
        it = pending_.erase(it);
      } else {
        ++it;
      }
    }
  }

  // Replies until the end of period k; the newest reference is used.
  void take_replies(long k, bool ready) {
    const auto deadline = start_ + std::chrono::duration_cast<Clock::duration>(
                                       std::chrono::duration<double>((k + 1) * p_.period_s));
    for (;;) {
      const double left = std::chrono::duration<double>(deadline - Clock::now()).count();
      if (left <= 0.0) break;
      if (!socket_.wait_readable(left)) continue;
      std::size_t size = 0;
      sockaddr_in from{};
      while (socket_.receive(buf_, sizeof buf_, &size, &from) == drivers::UdpSocket::Receive::kOk) {
        reply_.Clear();
        if (!reply_.ParseFromArray(buf_, static_cast<int>(size)) ||
            reply_.planned().joints().joints_size() != n_) {
          ++report_.malformed_replies;
          continue;
        }
        check_reply(ready);
      }
    }
  }

  // One reply: its latency, a move while the motors are off, its step and
  // speed against the last one followed, the limits.
  void check_reply(bool ready) {
    ++report_.replies_received;
    for (int j = 0; j < n_; ++j) q_ref_[j] = reply_.planned().joints().joints(j) * M_PI / 180.0;
    const double now = std::chrono::duration<double>(Clock::now() - start_).count();
    report_.max_reply_latency_s = std::max(
        report_.max_reply_latency_s, now - static_cast<double>(reply_.header().tm()) / 1000.0);
    // A reply to a message that said the motors are off (its tm echoes that
    // message's) must hold the arm; a late reply to the last ready one may not.
    const bool answered_ready = ready_at(static_cast<double>(reply_.header().tm()) / 1000.0);
    if (!ready && !answered_ready && (q_ref_ - q_sent_).cwiseAbs().maxCoeff() > 1e-9)
      ++report_.moved_while_not_ready;
    // Jumps count where the arm follows: with the motors off it ignores
    // the references and holds, so the next followed one starts from it.
    if (have_ref_ && ready) {
      // dt: at least one period (replies may arrive back to back after a burst).
      const double dt = std::max(p_.period_s, now - last_reply_t_);
      for (int j = 0; j < n_; ++j) {
        const double step = std::abs(q_ref_[j] - last_ref_[j]);
        report_.max_step_rad = std::max(report_.max_step_rad, step);
        report_.max_speed_ratio = std::max(report_.max_speed_ratio, step / (vmax_[j] * dt));
      }
    }
    for (int j = 0; j < n_; ++j)
      if (q_ref_[j] < lo_[j] || q_ref_[j] > hi_[j]) ++report_.limit_violations;
    last_ref_ = ready ? q_ref_ : arm_.q();
    last_reply_t_ = now;
    have_ref_ = true;
  }

  const FakeRobotParams& p_;
  const int n_;
  const VecX q0_;
  sim::SimulatedArm arm_;
  drivers::UdpSocket socket_;
  const sockaddr_in pc_;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> u_{0.0, 1.0};
  const VecX lo_, hi_, vmax_;
  FakeRobotReport report_;
  VecX q_ref_, last_ref_;
  VecX q_sent_;  // joints in the last message sent
  bool have_ref_ = false;
  double last_reply_t_ = 0.0;
  std::vector<std::pair<long, std::string>> pending_;  // (period due, bytes): held back
  abb::egm::EgmRobot msg_;
  abb::egm::EgmSensor reply_;
  std::uint8_t buf_[2048];
  Clock::time_point start_;
};

}  // namespace

FakeRobotReport run_fake_robot(const RobotModel& model, const FakeRobotParams& p,
                               const std::atomic<bool>* stop) {
  return FakeController(model, p).run(stop);
}

}  // namespace dangerfield::peers
