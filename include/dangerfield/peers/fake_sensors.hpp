// Simulated sensors for running `dangerfield run` without hardware: an ATI
// Net F/T answering RDT requests, and a body tracker streaming the skeleton
// format (docs/skeleton_stream.md). Both run in real time until their
// duration or *stop; setup errors throw.
#pragma once

#include <atomic>
#include <string>
#include <vector>

#include "dangerfield/drivers/netft.hpp"
#include "dangerfield/person.hpp"

namespace dangerfield::peers {

/// A push of the person's hand, in the sensor frame (N, N m), between two
/// times counted from the start of streaming (s).
struct FtPush {
  double from_s = 0.0, to_s = 0.0;
  drivers::Wrench wrench = drivers::Wrench::Zero();
};

struct FakeFtParams {
  drivers::UdpEndpoint bind{"127.0.0.1", 49152};
  double rate_hz = 1000.0;
  double duration_s = 10.0;
  drivers::FtCalibration calibration;
  drivers::Wrench offset = drivers::Wrench::Zero();  ///< The sensor's own offset (sensor frame).
  std::vector<FtPush> pushes;
  double loss = 0.0;          ///< Probability that a record is not sent.
  double truncate = 0.0;      ///< ... is sent cut short (malformed).
  double status_error = 0.0;  ///< ... carries a non-zero status (a sensor fault).
  double out_of_range = 0.0;  ///< ... reads 100 kN (beyond any rated range).
  /// Requests before this time (s from run()) are not heard: a sensor that is
  /// not yet listening.
  double listen_after_s = 0.0;
  /// A reboot at this time (s from run(); negative: never): it stops streaming,
  /// hears nothing for reboot_s, then waits for a new start request and counts
  /// its records from 1 again.
  double reboot_at_s = -1.0;
  double reboot_s = 0.0;
  std::uint64_t seed = 1;
};

struct FakeFtReport {
  long requests = 0;      ///< RDT requests received.
  long records_sent = 0;  ///< Records streamed.
  std::string to_json() const;
};

/// The fake sensor: binds at construction (port 0: any free port, see
/// port()), streams from run() after a start request, to the requester.
class FakeFtSensor {
 public:
  explicit FakeFtSensor(const FakeFtParams& params);
  std::uint16_t port() const noexcept { return socket_.port(); }
  FakeFtReport run(const std::atomic<bool>* stop = nullptr);

 private:
  FakeFtParams params_;
  drivers::UdpSocket socket_;
};

struct FakePersonParams {
  drivers::UdpEndpoint to{"127.0.0.1", 5005};
  drivers::UdpEndpoint bind{"127.0.0.1", 0};
  SkeletonLayout layout = SkeletonLayout::nite15();
  /// Frames sent at their times (relative to the first), each in its own form
  /// (io::tracker_frame_line). Empty: frames saying that nobody is in view
  /// (person -1), at nobody_rate_hz.
  std::vector<TrackerFrame> frames;
  bool loop = false;  ///< Start again after the last frame.
  double nobody_rate_hz = 30.0;
  double duration_s = 0.0;  ///< 0: until the last frame (or *stop when looping / nobody).
};

struct FakePersonReport {
  long frames_sent = 0;
  std::string to_json() const;
};

FakePersonReport run_fake_person(const FakePersonParams& params,
                                 const std::atomic<bool>* stop = nullptr);

}  // namespace dangerfield::peers
