// ATI Net F/T, Raw Data Transfer (RDT) over UDP (docs/design.md sec. 7): the
// request we send and the records it streams, big-endian, plus the software
// bias and the tool's gravity compensation that turn counts into the person's
// wrench in the base frame.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "dangerfield/drivers/udp.hpp"
#include "dangerfield/geometry.hpp"
#include "dangerfield/wrench.hpp"

namespace dangerfield::drivers {

enum class RdtCommand : std::uint16_t {
  kStop = 0x0000,
  kStartRealTime = 0x0002,
  kResetLatch = 0x0041,
  kSetSoftwareBias = 0x0042,
};

constexpr std::size_t kRdtRequestSize = 8;
constexpr std::size_t kRdtRecordSize = 36;

/// The 8-byte request: uint16 0x1234, uint16 command, uint32 sample count
/// (0 = endless), big-endian. Real-time safe.
std::array<std::uint8_t, kRdtRequestSize> rdt_request(RdtCommand command,
                                                      std::uint32_t samples = 0) noexcept;

struct RdtRecord {
  std::uint32_t rdt_sequence = 0;
  std::uint32_t ft_sequence = 0;
  std::uint32_t status = 0;              ///< 0 is healthy; anything else is a sensor fault.
  std::array<std::int32_t, 6> counts{};  ///< Fx Fy Fz Tx Ty Tz.
};

/// Parses one 36-byte record; false for any other size. Real-time safe.
bool parse_rdt_record(const std::uint8_t* data, std::size_t size, RdtRecord& out) noexcept;

/// Counts to SI, in the sensor frame: force (N), torque (N m).
struct FtCalibration {
  double counts_per_force = 1e6;
  double counts_per_torque = 1e6;
  void validate() const;  ///< Throws dangerfield::Error naming the value.
};
using dangerfield::Wrench;
Wrench rdt_wrench(const RdtRecord& record, const FtCalibration& calibration) noexcept;

// The gravity compensation of any wrist sensor is the core's (wrench.hpp).
using dangerfield::external_wrench;
using dangerfield::sensor_offset;
using dangerfield::tool_weight;
using dangerfield::ToolLoad;

struct NetFtParams {
  UdpEndpoint sensor{"192.168.1.1", 49152};  ///< The Net F/T box (RDT port 49152).
  /// Our side: loopback unless configured (the cell network's interface
  /// address, e.g. 192.168.1.10:0, to reach a real sensor).
  UdpEndpoint bind{"127.0.0.1", 0};
  FtCalibration calibration;
  double max_age_s = 0.05;  ///< A reading older than this is stale (s), > 0.
  /// While no record arrives for this long, the start request is sent again
  /// at this period: a sensor that was not yet listening, or that rebooted,
  /// streams again (s), > 0.
  double restart_s = 0.25;
};

/// `foreign` counts datagrams not from the sensor's address and port.
struct NetFtCounters : DatagramCounters {
  long records = 0;         ///< Accepted as the newest reading.
  long malformed = 0;       ///< Not 36 bytes.
  long reordered = 0;       ///< rdt_sequence not newer than the newest.
  long lost = 0;            ///< rdt_sequence gaps.
  long status_errors = 0;   ///< status != 0: the sensor reports a fault; reading not used.
  long restarts = 0;        ///< The record counter started again (see NetFtClient).
  long start_requests = 0;  ///< Start requests sent (the first and the repeats).
};

/// The RDT client: asks the sensor to stream, reads its records, keeps the
/// newest healthy one. Only records from the sensor's address and port are
/// read. A record counter that restarts (a sensor reboot) is followed once
/// kRestartRecords increasing records in a row are older than the newest.
class NetFtClient {
 public:
  static constexpr int kRestartRecords = 3;
  /// Setup: binds our socket (throws naming the address).
  explicit NetFtClient(const NetFtParams& params);
  /// Sends the start request at now_s (monotonic); poll() repeats it while
  /// the sensor is silent. Real-time safe.
  bool start(double now_s) noexcept;
  bool stop() noexcept {
    started_ = false;
    return send(RdtCommand::kStop);
  }
  bool bias() noexcept { return send(RdtCommand::kSetSoftwareBias); }

  /// Reads every waiting record at now_s (monotonic); returns how many were
  /// accepted. A reading's age counts from its arrival in the kernel. Real-time safe.
  int poll(double now_s) noexcept;
  /// A healthy reading younger than max_age_s exists.
  bool fresh(double now_s) const noexcept {
    return have_ && now_s - received_s_ <= params_.max_age_s;
  }
  /// No record at all (healthy or not) arrived within max_age_s: the sensor is
  /// silent, not faulty.
  bool silent(double now_s) const noexcept { return now_s - last_record_s_ > params_.max_age_s; }
  /// When the newest reading arrived (monotonic s, the clock of poll()).
  double received_s() const noexcept { return received_s_; }
  const Wrench& wrench() const noexcept { return wrench_; }  ///< Sensor frame, SI.
  const RdtRecord& record() const noexcept { return record_; }
  const NetFtCounters& counters() const noexcept { return counters_; }
  std::uint16_t port() const noexcept { return socket_.port(); }

 private:
  bool send(RdtCommand command) noexcept;
  NetFtParams params_;
  sockaddr_in sensor_;
  UdpSocket socket_;
  Allowlist allow_;
  RdtRecord record_;
  Wrench wrench_ = Wrench::Zero();
  bool have_ = false;  // a healthy record
  double received_s_ = 0.0;
  bool have_sequence_ = false;  // any record, for the order
  std::uint32_t last_sequence_ = 0;
  int older_in_a_row_ = 0;  // increasing records older than the newest: a restart?
  std::uint32_t older_sequence_ = 0;
  bool started_ = false;       // start() was called (and stop() not since)
  double last_start_s_ = 0.0;  // the last start request
  double last_record_s_ = 0.0;
  NetFtCounters counters_;
};

}  // namespace dangerfield::drivers
