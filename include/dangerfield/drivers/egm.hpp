// ABB Externally Guided Motion (EGM), PC side (docs/design.md sec. 7): the robot
// controller sends EgmRobot every 4 ms; we answer each with one EgmSensor
// carrying the joint references. This header is the message codec and the
// session rules; the UDP socket is separate.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "dangerfield/robot_model.hpp"

namespace dangerfield::drivers {

/// Where EgmRobot.measuredForce puts the force: newer RobotWare (fcActive = 1,
/// force = 2), older (force = 1), or ignore it.
enum class EgmForceLayout { kIgnore, kCurrent, kLegacy };

constexpr int kEgmMaxJoints = 12;

/// The parts of an EgmRobot message the loop uses, in SI units.
struct EgmRobotState {
  std::uint32_t seqno = 0;
  std::uint32_t tm_ms = 0;
  int joints = 0;                             ///< Number of feedback joints.
  std::array<double, kEgmMaxJoints> q_rad{};  ///< Feedback joints (rad).
  bool motors_on = false;
  bool mci_running = false;
  bool rapid_running =
      false;  ///< RUNNING, or UNDEFINED (RobotWare also reports that while running).
  bool has_utilization = false;
  double utilization = 0.0;  ///< utilizationRate (%).
  bool has_force = false;
  std::array<double, 6> force{};  ///< measuredForce as sent (N, N m), if present.
  /// Motors on, MCI running, RAPID running: the robot follows references.
  bool may_move() const noexcept { return motors_on && mci_running && rapid_running; }
};

enum class EgmParse { kOk, kMalformed, kNoHeader, kNoJoints, kTooManyJoints, kNonFinite };
const char* to_string(EgmParse p) noexcept;

/// Parses EgmRobot datagrams and writes EgmSensor replies. Holds reusable
/// protobuf messages: after the first messages of a session, parse() and
/// write_reply() do not allocate (tests/test_egm.cpp checks it).
class EgmCodec {
 public:
  explicit EgmCodec(EgmForceLayout force = EgmForceLayout::kIgnore);
  ~EgmCodec();
  EgmCodec(const EgmCodec&) = delete;
  EgmCodec& operator=(const EgmCodec&) = delete;

  /// Parses one datagram. Everything is checked: the protobuf framing, the
  /// header, the joints (count and finiteness), the force. Real-time safe
  /// after warm-up.
  [[nodiscard]] EgmParse parse(const std::uint8_t* data, std::size_t size, EgmRobotState& out);

  /// EgmSensor with our seqno, mtype CORRECTION and the joint references in
  /// degrees (planned.joints). Returns the size written, or 0 if `capacity` is
  /// too small or q_ref is not finite. Real-time safe after warm-up.
  std::size_t write_reply(std::uint32_t seqno, std::uint32_t tm_ms,
                          const Eigen::Ref<const VecX>& q_ref_rad, std::uint8_t* buffer,
                          std::size_t capacity);

 private:
  struct Messages;
  EgmForceLayout force_;
  std::unique_ptr<Messages> m_;
};

}  // namespace dangerfield::drivers
