// The EGM codec against messages built with the protobuf API (what an IRC5
// sends), and against truncated, random and oversized datagrams.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "dangerfield/drivers/egm.hpp"
#include "egm.pb.h"
#include "test_util.hpp"

namespace dangerfield::drivers {
namespace {

using testing::Rng;
using testing::test_count;

std::string robot_message(std::uint32_t seqno, const std::vector<double>& joints_deg,
                          bool motors_on = true,
                          abb::egm::EgmRapidCtrlExecState::RapidCtrlExecStateType rapid =
                              abb::egm::EgmRapidCtrlExecState::RAPID_RUNNING) {
  abb::egm::EgmRobot r;
  r.mutable_header()->set_seqno(seqno);
  r.mutable_header()->set_tm(4 * seqno);
  r.mutable_header()->set_mtype(abb::egm::EgmHeader::MSGTYPE_DATA);
  for (double j : joints_deg) r.mutable_feedback()->mutable_joints()->add_joints(j);
  r.mutable_motorstate()->set_state(motors_on ? abb::egm::EgmMotorState::MOTORS_ON
                                              : abb::egm::EgmMotorState::MOTORS_OFF);
  r.mutable_mcistate()->set_state(abb::egm::EgmMCIState::MCI_RUNNING);
  r.mutable_rapidexecstate()->set_state(rapid);
  r.set_utilizationrate(37.5);
  return r.SerializeAsString();
}

EgmParse parse(EgmCodec& codec, const std::string& bytes, EgmRobotState& out) {
  return codec.parse(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(), out);
}

TEST(Egm, ParsesWhatTheControllerSends) {
  EgmCodec codec;
  EgmRobotState s;
  ASSERT_EQ(parse(codec, robot_message(17, {10, -20, 30, 0, 45, 90}), s), EgmParse::kOk);
  EXPECT_EQ(s.seqno, 17u);
  EXPECT_EQ(s.tm_ms, 68u);
  ASSERT_EQ(s.joints, 6);
  EXPECT_NEAR(s.q_rad[1], -20 * M_PI / 180, 1e-15);
  EXPECT_NEAR(s.q_rad[5], M_PI / 2, 1e-15);
  EXPECT_TRUE(s.may_move());
  EXPECT_TRUE(s.has_utilization);
  EXPECT_EQ(s.utilization, 37.5);
  // RAPID UNDEFINED also means running; motors off does not.
  ASSERT_EQ(parse(codec,
                  robot_message(18, {0, 0, 0, 0, 0, 0}, true,
                                abb::egm::EgmRapidCtrlExecState::RAPID_UNDEFINED),
                  s),
            EgmParse::kOk);
  EXPECT_TRUE(s.may_move());
  ASSERT_EQ(parse(codec, robot_message(19, {0, 0, 0, 0, 0, 0}, false), s), EgmParse::kOk);
  EXPECT_FALSE(s.may_move());
  ASSERT_EQ(parse(codec,
                  robot_message(20, {0, 0, 0, 0, 0, 0}, true,
                                abb::egm::EgmRapidCtrlExecState::RAPID_STOPPED),
                  s),
            EgmParse::kOk);
  EXPECT_FALSE(s.may_move());
}

TEST(Egm, ReadsTheMeasuredForceInEitherLayout) {
  abb::egm::EgmRobot r;
  r.ParseFromString(robot_message(1, {0, 0, 0, 0, 0, 0}));
  abb::egm::EgmMeasuredForce current;
  current.set_fcactive(true);
  abb::egm::EgmMeasuredForceLegacy legacy;
  for (double f : {1.0, -2.0, 3.0, 0.1, -0.2, 0.3}) {
    current.add_force(f);
    legacy.add_force(f);
  }
  EgmRobotState s;
  for (auto [layout, bytes] : {std::pair{EgmForceLayout::kCurrent, current.SerializeAsString()},
                               std::pair{EgmForceLayout::kLegacy, legacy.SerializeAsString()}}) {
    r.set_measuredforce(bytes);
    EgmCodec codec(layout);
    ASSERT_EQ(parse(codec, r.SerializeAsString(), s), EgmParse::kOk);
    ASSERT_TRUE(s.has_force);
    EXPECT_EQ(s.force[1], -2.0);
    EXPECT_EQ(s.force[5], 0.3);
  }
  // Read with the other layout, the same bytes give no force or a malformed field.
  r.set_measuredforce(current.SerializeAsString());
  EgmCodec wrong(EgmForceLayout::kLegacy);
  const EgmParse p = parse(wrong, r.SerializeAsString(), s);
  EXPECT_TRUE(p != EgmParse::kOk || !s.has_force);
  EgmCodec ignore(EgmForceLayout::kIgnore);
  ASSERT_EQ(parse(ignore, r.SerializeAsString(), s), EgmParse::kOk);
  EXPECT_FALSE(s.has_force);
}

TEST(Egm, RepliesWithOurSeqnoCorrectionAndDegrees) {
  EgmCodec codec;
  VecX q(6);
  q << 0.1, -0.2, 0.3, 0.0, M_PI / 2, -M_PI;
  std::uint8_t buffer[512];
  const std::size_t n = codec.write_reply(99, 396, q, buffer, sizeof buffer);
  ASSERT_GT(n, 0u);
  abb::egm::EgmSensor s;
  ASSERT_TRUE(s.ParseFromArray(buffer, static_cast<int>(n)));
  EXPECT_EQ(s.header().seqno(), 99u);
  EXPECT_EQ(s.header().tm(), 396u);
  EXPECT_EQ(s.header().mtype(), abb::egm::EgmHeader::MSGTYPE_CORRECTION);
  ASSERT_EQ(s.planned().joints().joints_size(), 6);
  EXPECT_NEAR(s.planned().joints().joints(4), 90.0, 1e-12);
  EXPECT_NEAR(s.planned().joints().joints(5), -180.0, 1e-12);
  // Too small a buffer or a NaN reference: nothing is written.
  EXPECT_EQ(codec.write_reply(1, 0, q, buffer, 8), 0u);
  q[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(codec.write_reply(1, 0, q, buffer, sizeof buffer), 0u);
}

TEST(Egm, RejectsBadContent) {
  EgmCodec codec;
  EgmRobotState s;
  EXPECT_EQ(parse(codec, robot_message(1, {0, std::numeric_limits<double>::quiet_NaN(), 0}), s),
            EgmParse::kNonFinite);
  EXPECT_EQ(parse(codec, robot_message(1, {0, std::numeric_limits<double>::infinity(), 0}), s),
            EgmParse::kNonFinite);
  EXPECT_EQ(parse(codec, robot_message(1, {}), s), EgmParse::kNoJoints);
  EXPECT_EQ(parse(codec, robot_message(1, std::vector<double>(13, 0.0)), s),
            EgmParse::kTooManyJoints);
  abb::egm::EgmRobot no_header;
  no_header.mutable_feedback()->mutable_joints()->add_joints(1.0);
  EXPECT_EQ(parse(codec, no_header.SerializeAsString(), s), EgmParse::kNoHeader);
  EXPECT_EQ(parse(codec, "", s), EgmParse::kMalformed);
  EXPECT_EQ(parse(codec, std::string(70000, 'x'), s), EgmParse::kMalformed);  // oversized
}

TEST(Egm, SurvivesTruncatedAndRandomDatagrams) {
  EgmCodec codec;
  EgmRobotState s;
  const std::string good = robot_message(5, {1, 2, 3, 4, 5, 6});
  int ok = 0;
  for (std::size_t n = 0; n < good.size(); ++n) {
    const EgmParse p = parse(codec, good.substr(0, n), s);
    if (p == EgmParse::kOk) {
      ++ok;
      EXPECT_LE(s.joints, 6);
    }
  }
  EXPECT_LT(ok, static_cast<int>(good.size()));  // most prefixes are not whole messages
  Rng rng(31);
  int accepted = 0;
  const int n = test_count(20000);
  for (int i = 0; i < n; ++i) {
    std::string bytes(static_cast<std::size_t>(rng.integer(1, 200)), '\0');
    for (char& c : bytes) c = static_cast<char>(rng.integer(0, 255));
    if (rng.chance(0.3))
      bytes.replace(0, std::min(bytes.size(), good.size() / 2), good, 0, good.size() / 2);
    if (parse(codec, bytes, s) == EgmParse::kOk) {
      ++accepted;
      EXPECT_GT(s.joints, 0);
      for (int k = 0; k < s.joints; ++k)
        EXPECT_TRUE(std::isfinite(s.q_rad[static_cast<std::size_t>(k)]));
    }
  }
  RecordProperty("random_accepted", accepted);
}

// ABB's egm.proto: EgmSpeedRef.cartesians (field 2) is EgmCartesianSpeed
// {repeated double value = 1}, never EgmCartesian {x, y, z}.
TEST(Egm, SpeedRefCartesiansHasAbbsType) {
  const auto* field = abb::egm::EgmSpeedRef::descriptor()->FindFieldByNumber(2);
  ASSERT_NE(field, nullptr);
  EXPECT_EQ(field->name(), "cartesians");
  ASSERT_NE(field->message_type(), nullptr);
  EXPECT_EQ(field->message_type()->full_name(), "abb.egm.EgmCartesianSpeed");
  const auto* value = field->message_type()->FindFieldByNumber(1);
  ASSERT_NE(value, nullptr);
  EXPECT_EQ(value->name(), "value");
  EXPECT_TRUE(value->is_repeated());
  EXPECT_EQ(value->type(), google::protobuf::FieldDescriptor::TYPE_DOUBLE);
  EXPECT_EQ(field->message_type()->field_count(), 1);
}

}  // namespace
}  // namespace dangerfield::drivers
