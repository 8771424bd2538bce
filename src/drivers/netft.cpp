#include "dangerfield/drivers/netft.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "../require.hpp"

namespace dangerfield::drivers {
namespace {

std::uint32_t be32(const std::uint8_t* p) noexcept {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}

}  // namespace

std::array<std::uint8_t, kRdtRequestSize> rdt_request(RdtCommand command,
                                                      std::uint32_t samples) noexcept {
  const auto c = static_cast<std::uint16_t>(command);
  return {0x12,
          0x34,
          static_cast<std::uint8_t>(c >> 8),
          static_cast<std::uint8_t>(c & 0xff),
          static_cast<std::uint8_t>(samples >> 24),
          static_cast<std::uint8_t>((samples >> 16) & 0xff),
          static_cast<std::uint8_t>((samples >> 8) & 0xff),
          static_cast<std::uint8_t>(samples & 0xff)};
}

bool parse_rdt_record(const std::uint8_t* data, std::size_t size, RdtRecord& out) noexcept {
  if (data == nullptr || size != kRdtRecordSize) return false;
  out.rdt_sequence = be32(data);
  out.ft_sequence = be32(data + 4);
  out.status = be32(data + 8);
  for (std::size_t k = 0; k < 6; ++k)
    out.counts[k] = static_cast<std::int32_t>(be32(data + 12 + 4 * k));
  return true;
}

void FtCalibration::validate() const {
  detail::require(std::isfinite(counts_per_force) && counts_per_force > 0.0, "counts_per_force",
                  "a finite value > 0", counts_per_force);
  detail::require(std::isfinite(counts_per_torque) && counts_per_torque > 0.0, "counts_per_torque",
                  "a finite value > 0", counts_per_torque);
}

Wrench rdt_wrench(const RdtRecord& r, const FtCalibration& c) noexcept {
  Wrench w;
  for (int k = 0; k < 3; ++k) {
    w[k] = r.counts[static_cast<std::size_t>(k)] / c.counts_per_force;
    w[k + 3] = r.counts[static_cast<std::size_t>(k + 3)] / c.counts_per_torque;
  }
  return w;
}

NetFtClient::NetFtClient(const NetFtParams& p)
    : params_(p),
      sensor_(to_sockaddr(p.sensor)),
      socket_(p.bind),
      allow_({p.sensor.address + ":" + std::to_string(p.sensor.port)}) {
  p.calibration.validate();
  detail::require(std::isfinite(p.max_age_s) && p.max_age_s > 0.0, "max_age_s",
                  "a finite value > 0", p.max_age_s);
  detail::require(std::isfinite(p.restart_s) && p.restart_s > 0.0, "restart_s",
                  "a finite value > 0", p.restart_s);
}

bool NetFtClient::send(RdtCommand command) noexcept {
  const auto request = rdt_request(command);
  return socket_.send_to(request.data(), request.size(), sensor_);
}

bool NetFtClient::start(double now_s) noexcept {
  started_ = true;
  last_start_s_ = now_s;
  last_record_s_ = now_s;
  ++counters_.start_requests;
  return send(RdtCommand::kStartRealTime);
}

int NetFtClient::poll(double now_s) noexcept {
  int accepted = 0;
  std::uint8_t buf[64];
  std::size_t size = 0;
  sockaddr_in from{};
  while (next_allowed_datagram(socket_, allow_, buf, sizeof buf, &size, &from, counters_)) {
    RdtRecord rec;
    if (!parse_rdt_record(buf, size, rec)) {
      ++counters_.malformed;
      continue;
    }
    last_record_s_ = now_s - socket_.last_age_s();
    if (have_sequence_) {
      const auto ahead = static_cast<std::int32_t>(rec.rdt_sequence - last_sequence_);
      if (ahead <= 0) {
        // Older: reordered, unless it is the kRestartRecords-th increasing one in a row.
        older_in_a_row_ =
            older_in_a_row_ > 0 && static_cast<std::int32_t>(rec.rdt_sequence - older_sequence_) > 0
                ? older_in_a_row_ + 1
                : 1;
        older_sequence_ = rec.rdt_sequence;
        if (older_in_a_row_ < kRestartRecords) {
          ++counters_.reordered;
          continue;
        }
        ++counters_.restarts;
      } else {
        counters_.lost += ahead - 1;
      }
    }
    older_in_a_row_ = 0;
    have_sequence_ = true;
    last_sequence_ = rec.rdt_sequence;
    if (rec.status != 0) {  // a sensor fault: keep the order, not the reading
      ++counters_.status_errors;
      continue;
    }
    record_ = rec;
    wrench_ = rdt_wrench(rec, params_.calibration);
    have_ = true;
    received_s_ = now_s - socket_.last_age_s();  // it arrived before it was read
    ++counters_.records;
    ++accepted;
  }
  // A silent sensor is asked again: it may not have been listening, or rebooted.
  if (started_ && now_s - last_record_s_ > params_.restart_s &&
      now_s - last_start_s_ > params_.restart_s) {
    last_start_s_ = now_s;
    ++counters_.start_requests;
    (void)send(RdtCommand::kStartRealTime);
  }
  return accepted;
}

}  // namespace dangerfield::drivers
