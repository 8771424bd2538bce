#include "dangerfield/peers/fake_sensors.hpp"

#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>

#include "dangerfield/error.hpp"
#include "dangerfield/io/skeleton_json.hpp"

namespace dangerfield::peers {
namespace {

using Clock = std::chrono::steady_clock;

Clock::time_point at(Clock::time_point start, double seconds) {
  return start +
         std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

void put_u32(std::uint8_t* p, std::uint32_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 24);
  p[1] = static_cast<std::uint8_t>(v >> 16);
  p[2] = static_cast<std::uint8_t>(v >> 8);
  p[3] = static_cast<std::uint8_t>(v);
}

}  // namespace

std::string FakeFtReport::to_json() const {
  return nlohmann::json{{"requests", requests}, {"records_sent", records_sent}}.dump(2);
}

std::string FakePersonReport::to_json() const {
  return nlohmann::json{{"frames_sent", frames_sent}}.dump(2);
}

FakeFtSensor::FakeFtSensor(const FakeFtParams& params)
    : params_((params.calibration.validate(), params)), socket_(params.bind) {
  if (!(params.rate_hz > 0.0)) throw Error("rate_hz", "expected a value > 0");
}

FakeFtReport FakeFtSensor::run(const std::atomic<bool>* stop) {
  const FakeFtParams& p = params_;
  drivers::UdpSocket& socket = socket_;
  std::mt19937_64 rng(p.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  FakeFtReport report;
  bool streaming = false;
  sockaddr_in client{};
  drivers::Wrench bias = drivers::Wrench::Zero();
  double stream_start = 0.0;
  std::uint32_t sequence = 0;
  const double dt = 1.0 / p.rate_hz;
  const auto start = Clock::now();
  const auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  // The reading at time t of the stream: offset + pushes - software bias.
  const auto reading = [&](double t) {
    drivers::Wrench w = p.offset;
    for (const FtPush& push : p.pushes)
      if (t >= push.from_s && t < push.to_s) w += push.wrench;
    return drivers::Wrench(w - bias);
  };
  bool rebooted = false;
  for (long k = 0; !(stop != nullptr && stop->load()); ++k) {
    const double t = static_cast<double>(k) * dt;
    if (t >= p.duration_s) break;
    // A reboot forgets the client and the counter; requests meanwhile are lost.
    const bool down = t < p.listen_after_s || (p.reboot_at_s >= 0.0 && t >= p.reboot_at_s &&
                                               t < p.reboot_at_s + p.reboot_s);
    if (!rebooted && p.reboot_at_s >= 0.0 && t >= p.reboot_at_s) {
      rebooted = true;
      streaming = false;
      sequence = 0;
      bias = drivers::Wrench::Zero();
    }
    // Requests: start, stop, bias.
    std::uint8_t in[64];
    std::size_t size = 0;
    sockaddr_in from{};
    while (socket.receive(in, sizeof in, &size, &from) == drivers::UdpSocket::Receive::kOk) {
      if (down) continue;
      if (size != drivers::kRdtRequestSize || in[0] != 0x12 || in[1] != 0x34) continue;
      ++report.requests;
      const int command = (in[2] << 8) | in[3];
      if (command == static_cast<int>(drivers::RdtCommand::kStartRealTime)) {
        if (!streaming) stream_start = elapsed();
        streaming = true;
        client = from;
      } else if (command == static_cast<int>(drivers::RdtCommand::kStop)) {
        streaming = false;
      } else if (command == static_cast<int>(drivers::RdtCommand::kSetSoftwareBias)) {
        bias += reading(elapsed() - stream_start);
      }
    }
    if (streaming && !(u(rng) < p.loss)) {
      std::uint8_t rec[drivers::kRdtRecordSize];
      put_u32(rec, ++sequence);
      put_u32(rec + 4, sequence);
      put_u32(rec + 8, u(rng) < p.status_error ? 0x80000000u : 0u);
      drivers::Wrench w = reading(elapsed() - stream_start);
      if (u(rng) < p.out_of_range) w[0] = 1e5;
      for (int i = 0; i < 6; ++i) {
        const double scale =
            i < 3 ? p.calibration.counts_per_force : p.calibration.counts_per_torque;
        const double counts = std::clamp(std::round(w[i] * scale), -2147483647.0, 2147483647.0);
        put_u32(rec + 12 + 4 * i, static_cast<std::uint32_t>(static_cast<std::int32_t>(counts)));
      }
      const std::size_t n = u(rng) < p.truncate ? 20 : sizeof rec;
      if (socket.send_to(rec, n, client)) ++report.records_sent;
    }
    std::this_thread::sleep_until(at(start, t + dt));
  }
  return report;
}

FakePersonReport run_fake_person(const FakePersonParams& p, const std::atomic<bool>* stop) {
  drivers::UdpSocket socket(p.bind);
  const sockaddr_in to = drivers::to_sockaddr(p.to);
  FakePersonReport report;
  const auto start = Clock::now();
  const auto send = [&](TrackerFrame frame, double t) {
    frame.t_s = t;  // the sender's clock: strictly increasing, also when looping
    for (Skeleton& body : frame.bodies) body.t_s = t;
    const std::string text = io::tracker_frame_line(frame, p.layout);
    if (socket.send_to(reinterpret_cast<const std::uint8_t*>(text.data()), text.size(), to))
      ++report.frames_sent;
  };
  const auto stopped = [&](double t) {
    return (stop != nullptr && stop->load()) || (p.duration_s > 0.0 && t >= p.duration_s);
  };
  if (p.frames.empty()) {
    TrackerFrame nobody;
    nobody.lists_everyone = true;
    for (long k = 0;; ++k) {
      const double t = static_cast<double>(k) / p.nobody_rate_hz;
      if (stopped(t) || (p.duration_s <= 0.0 && stop == nullptr)) break;
      std::this_thread::sleep_until(at(start, t));
      nobody.frame = k;
      send(nobody, t);
    }
    return report;
  }
  const double first = p.frames.front().t_s;
  const double length = p.frames.back().t_s - first + 1.0 / p.nobody_rate_hz;
  for (int pass = 0;; ++pass) {
    for (const TrackerFrame& frame : p.frames) {
      const double t = static_cast<double>(pass) * length + frame.t_s - first;
      if (stopped(t)) return report;
      std::this_thread::sleep_until(at(start, t));
      send(frame, t);
    }
    if (!p.loop) return report;
  }
}

}  // namespace dangerfield::peers
