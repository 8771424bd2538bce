// ATI Net F/T RDT: the request bytes, record parsing, counts to SI, and the
// bias and gravity compensation that leave the person's wrench.
#include <gtest/gtest.h>

#include <chrono>
#include <optional>
#include <thread>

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

using namespace std::chrono_literals;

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
  ASSERT_TRUE(client.start(0.0));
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
  // The age counts from the kernel's arrival stamp, before poll() read it.
  EXPECT_LE(client.received_s(), 0.0);
  EXPECT_TRUE(client.fresh(client.received_s() + 0.04));
  EXPECT_FALSE(client.fresh(client.received_s() + 0.06));  // older than max_age_s: stale
  NetFtParams bad = p;
  bad.max_age_s = 0.0;
  EXPECT_THROW(NetFtClient{bad}, std::invalid_argument);
}

// A sensor on loopback and our client, with the sensor's records sent by hand.
struct SensorPair {
  UdpSocket sensor{{"127.0.0.1", 0}};
  NetFtParams params;
  std::optional<NetFtClient> client;
  sockaddr_in to_client{};
  SensorPair() {
    params.sensor = {"127.0.0.1", sensor.port()};
    params.bind = {"127.0.0.1", 0};
    client.emplace(params);
    to_client = to_sockaddr({"127.0.0.1", client->port()});
  }
  void send(std::uint32_t seq, std::int32_t fx) {
    const auto r = record(seq, 0, fx);
    ASSERT_TRUE(sensor.send_to(r.data(), r.size(), to_client));
  }
  // Polls until `datagrams` have been read (or 1 s).
  void poll_until(long datagrams, double now_s = 0.0) {
    for (int i = 0; i < 100 && client->counters().datagrams < datagrams; ++i) {
      (void)client->poll(now_s);
      if (client->counters().datagrams < datagrams) std::this_thread::sleep_for(10ms);
    }
  }
  long requests_seen() {
    std::uint8_t buf[64];
    std::size_t size = 0;
    sockaddr_in from{};
    long n = 0;
    while (sensor.receive(buf, sizeof buf, &size, &from) == UdpSocket::Receive::kOk)
      n += size == kRdtRequestSize && buf[3] == 0x02;
    return n;
  }
};

// The attack: another process on the sensor's host, from another port, sends
// 500 N records with higher counters. They are foreign: never read as forces,
// and the sensor's own records are not made "out of order" by them.
TEST(NetFtClient, RecordsFromAnotherPortOfTheSensorsAddressAreForeign) {
  SensorPair s;
  UdpSocket stranger({"127.0.0.1", 0});
  ASSERT_NE(stranger.port(), s.sensor.port());
  long sent = 0;
  for (std::uint32_t k = 1; k <= 50; ++k) {
    s.send(k, 1000000);                                 // 1 N
    const auto spoof = record(1000 + k, 0, 500000000);  // 500 N
    ASSERT_TRUE(stranger.send_to(spoof.data(), spoof.size(), s.to_client));
    sent += 2;
    if (k % 10 == 0) s.poll_until(sent);
  }
  s.poll_until(sent);
  const auto& c = s.client->counters();
  EXPECT_EQ(c.foreign, 50);
  EXPECT_EQ(c.records, 50);
  EXPECT_EQ(c.reordered, 0);
  EXPECT_EQ(c.lost, 0);
  EXPECT_EQ(s.client->record().rdt_sequence, 50u);
  EXPECT_DOUBLE_EQ(s.client->wrench()[0], 1.0);
}

// A sensor that reboots counts from 1 again: after kRestartRecords increasing
// records below the newest, the client follows the new counter.
TEST(NetFtClient, FollowsARestartedRecordCounter) {
  SensorPair s;
  for (std::uint32_t k = 100; k <= 102; ++k) s.send(k, 1000000);
  s.poll_until(3);
  s.send(1, 2000000);
  s.send(2, 3000000);
  s.poll_until(5);
  EXPECT_EQ(s.client->counters().reordered, 2);  // not yet: could be late duplicates
  EXPECT_EQ(s.client->record().rdt_sequence, 102u);
  s.send(3, 4000000);
  s.send(4, 5000000);
  s.poll_until(7);
  const auto& c = s.client->counters();
  EXPECT_EQ(c.restarts, 1);
  EXPECT_EQ(c.records, 5);  // 100-102, then 3 and 4
  EXPECT_EQ(s.client->record().rdt_sequence, 4u);
  EXPECT_DOUBLE_EQ(s.client->wrench()[0], 5.0);
  // A single late record is still reordered, not a restart.
  s.send(2, 6000000);
  s.poll_until(8);
  EXPECT_EQ(s.client->counters().reordered, 3);
  EXPECT_EQ(s.client->counters().restarts, 1);
}

// While no record arrives, the start request is sent again every restart_s:
// a sensor that was not yet listening, or rebooted, streams again.
TEST(NetFtClient, RepeatsTheStartRequestWhileTheSensorIsSilent) {
  SensorPair s;
  ASSERT_TRUE(s.client->start(0.0));
  ASSERT_TRUE(s.sensor.wait_readable(1.0));
  EXPECT_EQ(s.requests_seen(), 1);
  (void)s.client->poll(0.2);  // within restart_s (0.25): no repeat
  (void)s.client->poll(0.3);  // silent for longer: repeated
  (void)s.client->poll(0.4);  // not again within restart_s of the repeat
  (void)s.client->poll(0.6);  // restart_s after the repeat: again
  ASSERT_TRUE(s.sensor.wait_readable(1.0));
  std::this_thread::sleep_for(20ms);
  EXPECT_EQ(s.requests_seen(), 2);
  EXPECT_EQ(s.client->counters().start_requests, 3);
  // Streaming again: no more requests while records arrive.
  s.send(1, 1000000);
  s.poll_until(1, 0.7);
  (void)s.client->poll(0.8);
  EXPECT_EQ(s.client->counters().start_requests, 3);
  EXPECT_TRUE(s.client->silent(1.0));
  (void)s.client->poll(1.0);  // 0.3 s without a record: asked again
  EXPECT_EQ(s.client->counters().start_requests, 4);
  // stop() ends the repeats.
  ASSERT_TRUE(s.client->stop());
  (void)s.client->poll(2.0);
  EXPECT_EQ(s.client->counters().start_requests, 4);
}

}  // namespace
}  // namespace dangerfield::drivers
