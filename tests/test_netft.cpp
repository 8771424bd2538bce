// ATI Net F/T RDT: the request bytes, record parsing, counts to SI, and the
// bias and gravity compensation that leave the person's wrench.
#include <gtest/gtest.h>

#include "dangerfield/drivers/netft.hpp"
#include "test_util.hpp"

namespace dangerfield::drivers {
namespace {

using testing::Rng;

void put_be32(std::uint8_t* p, std::uint32_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 24);
  p[1] = static_cast<std::uint8_t>(v >> 16);
  p[2] = static_cast<std::uint8_t>(v >> 8);
  p[3] = static_cast<std::uint8_t>(v);
}

TEST(NetFt, RequestsAreTheDocumentedBytes) {
  using A = std::array<std::uint8_t, 8>;
  EXPECT_EQ(rdt_request(RdtCommand::kStartRealTime), (A{0x12, 0x34, 0x00, 0x02, 0, 0, 0, 0}));
  EXPECT_EQ(rdt_request(RdtCommand::kStop), (A{0x12, 0x34, 0x00, 0x00, 0, 0, 0, 0}));
  EXPECT_EQ(rdt_request(RdtCommand::kSetSoftwareBias), (A{0x12, 0x34, 0x00, 0x42, 0, 0, 0, 0}));
  EXPECT_EQ(rdt_request(RdtCommand::kResetLatch), (A{0x12, 0x34, 0x00, 0x41, 0, 0, 0, 0}));
  EXPECT_EQ(rdt_request(RdtCommand::kStartRealTime, 0x01020304u),
            (A{0x12, 0x34, 0x00, 0x02, 0x01, 0x02, 0x03, 0x04}));
}

TEST(NetFt, ParsesBigEndianRecordsAndConvertsCounts) {
  std::uint8_t b[36];
  put_be32(b, 7);
  put_be32(b + 4, 1000);
  put_be32(b + 8, 0);
  const std::int32_t counts[6] = {1000000, -2500000, 3, -4, 5000000, -6000000};
  for (int k = 0; k < 6; ++k) put_be32(b + 12 + 4 * k, static_cast<std::uint32_t>(counts[k]));
  RdtRecord r;
  ASSERT_TRUE(parse_rdt_record(b, 36, r));
  EXPECT_EQ(r.rdt_sequence, 7u);
  EXPECT_EQ(r.ft_sequence, 1000u);
  EXPECT_EQ(r.status, 0u);
  for (int k = 0; k < 6; ++k) EXPECT_EQ(r.counts[static_cast<std::size_t>(k)], counts[k]);
  const Wrench w = rdt_wrench(r, FtCalibration{});
  EXPECT_DOUBLE_EQ(w[0], 1.0);
  EXPECT_DOUBLE_EQ(w[1], -2.5);
  EXPECT_DOUBLE_EQ(w[5], -6.0);
  const Wrench w2 = rdt_wrench(r, FtCalibration{1e5, 2e6});
  EXPECT_DOUBLE_EQ(w2[0], 10.0);
  EXPECT_DOUBLE_EQ(w2[4], 2.5);
  // Truncated or oversized datagrams are not records.
  EXPECT_FALSE(parse_rdt_record(b, 35, r));
  EXPECT_FALSE(parse_rdt_record(b, 0, r));
  std::uint8_t big[37] = {};
  EXPECT_FALSE(parse_rdt_record(big, 37, r));
  EXPECT_FALSE(parse_rdt_record(nullptr, 36, r));
  EXPECT_THROW((FtCalibration{0.0, 1.0}.validate()), std::invalid_argument);
}

TEST(NetFt, CompensationLeavesThePersonsWrench) {
  // A sensor with an offset, a 2.5 kg tool with its centre of gravity off
  // axis, random orientations and a random push at the tool point: what the
  // sensor reads is offset + weight + the push moved to the sensor origin;
  // external_wrench must give the push back.
  Rng rng(41);
  const ToolLoad load{2.5, Vec3(0.01, -0.02, 0.08), Vec3(0, 0, -9.81)};
  const Vec3 tool_offset(0.0, 0.03, 0.15);
  Wrench offset;
  offset << 1.5, -0.7, 3.0, 0.05, -0.02, 0.01;
  for (int i = 0; i < testing::test_count(1000); ++i) {
    const Eigen::Matrix3d R0 =
        Eigen::AngleAxisd(rng.uniform(0, M_PI), rng.unit()).toRotationMatrix();
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(rng.uniform(0, M_PI), rng.unit()).toRotationMatrix();
    // Bias taken at rest at R0.
    const Wrench est_offset = sensor_offset(offset + tool_weight(load, R0), load, R0);
    ASSERT_LT((est_offset - offset).norm(), 1e-12);
    // A push (base frame, at the tool point) at R.
    Wrench push;
    push.head<3>() = rng.vec3(40.0);
    push.tail<3>() = rng.vec3(3.0);
    const Vec3 f_s = R.transpose() * push.head<3>();
    const Vec3 m_s = R.transpose() * push.tail<3>() + tool_offset.cross(f_s);
    Wrench reading = offset + tool_weight(load, R);
    reading.head<3>() += f_s;
    reading.tail<3>() += m_s;
    const Wrench h = external_wrench(reading, est_offset, load, R, tool_offset);
    ASSERT_LT((h - push).norm(), 1e-9) << "case " << i;
  }
  // At rest and untouched, at any orientation, the person's wrench is zero.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(1.0, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  EXPECT_LT(external_wrench(offset + tool_weight(load, R), offset, load, R, tool_offset).norm(),
            1e-12);
}

}  // namespace
}  // namespace dangerfield::drivers

namespace dangerfield::drivers {
namespace {

std::array<std::uint8_t, 36> record(std::uint32_t seq, std::uint32_t status, std::int32_t fx) {
  std::array<std::uint8_t, 36> b{};
  const auto put = [&](std::size_t at, std::uint32_t v) {
    b[at] = static_cast<std::uint8_t>(v >> 24);
    b[at + 1] = static_cast<std::uint8_t>(v >> 16);
    b[at + 2] = static_cast<std::uint8_t>(v >> 8);
    b[at + 3] = static_cast<std::uint8_t>(v);
  };
  put(0, seq);
  put(4, seq * 10);
  put(8, status);
  put(12, static_cast<std::uint32_t>(fx));
  return b;
}

TEST(NetFtClient, AsksToStreamAndKeepsTheNewestHealthyRecord) {
  UdpSocket sensor({"127.0.0.1", 0});
  NetFtParams p;
  p.sensor = {"127.0.0.1", sensor.port()};
  p.bind = {"127.0.0.1", 0};
  NetFtClient client(p);
  ASSERT_TRUE(client.start());
  // The sensor sees the start request, from the client.
  std::uint8_t req[16];
  std::size_t n = 0;
  sockaddr_in from{};
  ASSERT_TRUE(sensor.wait_readable(1.0));
  ASSERT_EQ(sensor.receive(req, sizeof req, &n, &from), UdpSocket::Receive::kOk);
  ASSERT_EQ(n, 8u);
  EXPECT_EQ(req[0], 0x12);
  EXPECT_EQ(req[3], 0x02);
  const auto to_client = to_sockaddr({"127.0.0.1", client.port()});
  const auto send = [&](const std::uint8_t* d, std::size_t size) {
    ASSERT_TRUE(sensor.send_to(d, size, to_client));
  };
  auto r1 = record(1, 0, 1000000), r2 = record(2, 0, 2000000), r4 = record(4, 0, 4000000);
  auto r3 = record(3, 0, 3000000), r5 = record(5, 0x80000000u, 5000000);
  send(r1.data(), 36);
  send(r2.data(), 36);
  send(r4.data(), 36);  // 3 lost
  send(r3.data(), 36);  // late: reordered
  send(r5.data(), 36);  // a sensor fault: not used
  send(r1.data(), 35);  // truncated
  UdpSocket stranger({"127.0.0.2", 0});
  ASSERT_TRUE(stranger.send_to(r4.data(), 36, to_client));
  for (int i = 0; i < 100 && client.counters().datagrams < 7; ++i) {
    (void)client.poll(0.0);
    if (client.counters().datagrams < 7) (void)sensor.wait_readable(0.01);
  }
  const auto& c = client.counters();
  EXPECT_EQ(c.datagrams, 7);
  EXPECT_EQ(c.records, 3);
  EXPECT_EQ(c.lost, 1);
  EXPECT_EQ(c.reordered, 1);
  EXPECT_EQ(c.status_errors, 1);
  EXPECT_EQ(c.malformed, 1);
  EXPECT_EQ(c.foreign, 1);
  EXPECT_EQ(client.record().rdt_sequence, 4u);
  EXPECT_DOUBLE_EQ(client.wrench()[0], 4.0);
  EXPECT_TRUE(client.fresh(0.04));
  EXPECT_FALSE(client.fresh(0.06));  // older than max_age_s: stale
  NetFtParams bad = p;
  bad.max_age_s = 0.0;
  EXPECT_THROW(NetFtClient{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace dangerfield::drivers
