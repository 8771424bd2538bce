#include "dangerfield/drivers/egm.hpp"

#include <cmath>

#include "egm.pb.h"

namespace dangerfield::drivers {

constexpr double kDeg = M_PI / 180.0;

struct EgmCodec::Messages {
  abb::egm::EgmRobot robot;
  abb::egm::EgmSensor sensor;
  abb::egm::EgmMeasuredForce force;
  abb::egm::EgmMeasuredForceLegacy force_legacy;
};

const char* to_string(EgmParse p) noexcept {
  switch (p) {
    case EgmParse::kOk:
      return "ok";
    case EgmParse::kMalformed:
      return "malformed datagram";
    case EgmParse::kNoHeader:
      return "no header or seqno";
    case EgmParse::kNoJoints:
      return "no feedback joints";
    case EgmParse::kTooManyJoints:
      return "too many joints";
    case EgmParse::kNonFinite:
      return "non-finite value";
  }
  return "unknown";
}

EgmCodec::EgmCodec(EgmForceLayout force) : force_(force), m_(std::make_unique<Messages>()) {}
EgmCodec::~EgmCodec() = default;

EgmParse EgmCodec::parse(const std::uint8_t* data, std::size_t size, EgmRobotState& out) {
  abb::egm::EgmRobot& r = m_->robot;
  r.Clear();
  if (size == 0 || size > (1u << 16) || !r.ParseFromArray(data, static_cast<int>(size)))
    return EgmParse::kMalformed;
  if (!r.has_header() || !r.header().has_seqno()) return EgmParse::kNoHeader;
  if (!r.has_feedback() || !r.feedback().has_joints() || r.feedback().joints().joints_size() == 0)
    return EgmParse::kNoJoints;
  const auto& joints = r.feedback().joints().joints();
  if (joints.size() > kEgmMaxJoints) return EgmParse::kTooManyJoints;
  EgmRobotState s;
  s.seqno = r.header().seqno();
  s.tm_ms = r.header().tm();
  s.joints = joints.size();
  for (int k = 0; k < joints.size(); ++k) {
    if (!std::isfinite(joints[k])) return EgmParse::kNonFinite;
    s.q_rad[static_cast<std::size_t>(k)] = joints[k] * kDeg;
  }
  using abb::egm::EgmMCIState;
  using abb::egm::EgmMotorState;
  using abb::egm::EgmRapidCtrlExecState;
  s.motors_on = r.has_motorstate() && r.motorstate().state() == EgmMotorState::MOTORS_ON;
  s.mci_running = r.has_mcistate() && r.mcistate().state() == EgmMCIState::MCI_RUNNING;
  s.rapid_running = r.has_rapidexecstate() &&
                    (r.rapidexecstate().state() == EgmRapidCtrlExecState::RAPID_RUNNING ||
                     r.rapidexecstate().state() == EgmRapidCtrlExecState::RAPID_UNDEFINED);
  if (r.has_utilizationrate()) {
    if (!std::isfinite(r.utilizationrate())) return EgmParse::kNonFinite;
    s.has_utilization = true;
    s.utilization = r.utilizationrate();
  }
  if (force_ != EgmForceLayout::kIgnore && r.has_measuredforce()) {
    const std::string& bytes = r.measuredforce();
    const google::protobuf::RepeatedField<double>* f = nullptr;
    if (force_ == EgmForceLayout::kCurrent) {
      m_->force.Clear();
      if (!m_->force.ParseFromString(bytes)) return EgmParse::kMalformed;
      f = &m_->force.force();
    } else {
      m_->force_legacy.Clear();
      if (!m_->force_legacy.ParseFromString(bytes)) return EgmParse::kMalformed;
      f = &m_->force_legacy.force();
    }
    if (f->size() >= 6) {
      for (int k = 0; k < 6; ++k) {
        if (!std::isfinite((*f)[k])) return EgmParse::kNonFinite;
        s.force[static_cast<std::size_t>(k)] = (*f)[k];
      }
      s.has_force = true;
    }
  }
  out = s;
  return EgmParse::kOk;
}

std::size_t EgmCodec::write_reply(std::uint32_t seqno, std::uint32_t tm_ms,
                                  const Eigen::Ref<const VecX>& q_ref_rad, std::uint8_t* buffer,
                                  std::size_t capacity) {
  if (!q_ref_rad.allFinite() || q_ref_rad.size() > kEgmMaxJoints) return 0;
  abb::egm::EgmSensor& s = m_->sensor;
  auto* header = s.mutable_header();
  header->set_seqno(seqno);
  header->set_tm(tm_ms);
  header->set_mtype(abb::egm::EgmHeader::MSGTYPE_CORRECTION);
  auto* joints = s.mutable_planned()->mutable_joints()->mutable_joints();
  joints->Clear();
  for (int k = 0; k < q_ref_rad.size(); ++k) joints->Add(q_ref_rad[k] / kDeg);
  const std::size_t size = s.ByteSizeLong();
  if (size > capacity) return 0;
  if (!s.SerializeToArray(buffer, static_cast<int>(size))) return 0;
  return size;
}

}  // namespace dangerfield::drivers
