// The UDP transport and the skeleton stream over real loopback sockets.
#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>

#include "dangerfield/drivers/skeleton_receiver.hpp"
#include "dangerfield/io/skeleton_json.hpp"
#include "test_util.hpp"

namespace dangerfield::drivers {
namespace {

void send(UdpSocket& from, std::uint16_t port, const std::string& text) {
  ASSERT_TRUE(from.send_to(reinterpret_cast<const std::uint8_t*>(text.data()), text.size(),
                           to_sockaddr({"127.0.0.1", port})));
}

std::string frame(double t) {
  Skeleton s = Skeleton::for_layout(SkeletonLayout::nite15());
  s.t_s = t;
  for (std::size_t i = 0; i < s.position.size(); ++i) {
    s.position[i] = Vec3(1.0 + t, 0.1 * static_cast<double>(i), 1.0);
    s.confidence[i] = 0.9;
  }
  return io::skeleton_json(s, SkeletonLayout::nite15());
}

// Polls until `datagrams` have been read (or 1 s has passed).
void poll_until(SkeletonReceiver& rx, long datagrams) {
  for (int i = 0; i < 100 && rx.counters().datagrams < datagrams; ++i) {
    (void)rx.poll();
    if (rx.counters().datagrams < datagrams)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

TEST(Udp, SendsAndReceivesOnLoopbackAndReportsOversizedDatagrams) {
  UdpSocket a({"127.0.0.1", 0}), b({"127.0.0.1", 0});
  ASSERT_GT(b.port(), 0);
  std::uint8_t buf[16];
  std::size_t n = 0;
  sockaddr_in from{};
  EXPECT_EQ(b.receive(buf, sizeof buf, &n, &from), UdpSocket::Receive::kNone);  // never blocks
  send(a, b.port(), "hello");
  ASSERT_TRUE(b.wait_readable(1.0));
  ASSERT_EQ(b.receive(buf, sizeof buf, &n, &from), UdpSocket::Receive::kOk);
  EXPECT_EQ(std::string(reinterpret_cast<char*>(buf), n), "hello");
  EXPECT_EQ(ntohs(from.sin_port), a.port());
  send(a, b.port(), std::string(100, 'x'));
  ASSERT_TRUE(b.wait_readable(1.0));
  EXPECT_EQ(b.receive(buf, sizeof buf, &n, &from), UdpSocket::Receive::kOversized);
  EXPECT_EQ(n, 100u);
  EXPECT_EQ(b.receive(buf, sizeof buf, &n, &from), UdpSocket::Receive::kNone);  // consumed
  EXPECT_THROW(UdpSocket({"not an address", 0}), std::invalid_argument);
  EXPECT_THROW(UdpSocket({"127.0.0.1", b.port()}), std::system_error);  // in use
}

TEST(Udp, EndpointsParseAndBadOnesAreNamed) {
  const UdpEndpoint e = parse_endpoint("192.168.125.1:6511");
  EXPECT_EQ(e.address, "192.168.125.1");
  EXPECT_EQ(e.port, 6511);
  EXPECT_EQ(parse_endpoint("0.0.0.0:0").port, 0);
  for (const char* bad : {"192.168.125.1", "192.168.125.1:", ":6511", "host:6511", "1.2.3.4:65536",
                          "1.2.3.4:-1", "1.2.3.4:6a", "1.2.3.4:123456"}) {
    try {
      parse_endpoint(bad);
      ADD_FAILURE() << bad;
    } catch (const std::invalid_argument& err) {
      EXPECT_NE(std::string(err.what()).find(bad), std::string::npos) << err.what();
    }
  }
}

TEST(SkeletonReceiver, NewestValidFrameWinsAndEverythingElseIsCounted) {
  SkeletonReceiver rx({"127.0.0.1", 0}, {"127.0.0.1"}, SkeletonLayout::nite15(), 4096);
  UdpSocket tx({"127.0.0.1", 0});
  send(tx, rx.port(), frame(1.0));
  send(tx, rx.port(), frame(3.0));
  send(tx, rx.port(), frame(2.0));                                          // reordered
  send(tx, rx.port(), "{\"t\": 4, \"layout\": \"nite15\"");                 // truncated
  send(tx, rx.port(), R"({"t":5,"layout":"azure_kinect32","joints":{}})");  // other layout
  send(tx, rx.port(), std::string(5000, '{'));                              // oversized
  ASSERT_TRUE(rx.port() > 0);
  poll_until(rx, 6);
  const auto& c = rx.counters();
  EXPECT_EQ(c.datagrams, 6);
  EXPECT_EQ(c.accepted, 2);
  EXPECT_EQ(c.reordered, 1);
  EXPECT_EQ(c.malformed, 2);
  EXPECT_EQ(c.oversized, 1);
  ASSERT_TRUE(rx.newest().has_value());
  EXPECT_EQ(rx.newest()->t_s, 3.0);
  EXPECT_NE(rx.last_error().find("layout"), std::string::npos) << rx.last_error();
}

TEST(SkeletonReceiver, FollowsATrackerThatRestartsItsClock) {
  SkeletonReceiver rx({"127.0.0.1", 0}, {"127.0.0.1"}, SkeletonLayout::nite15());
  UdpSocket tx({"127.0.0.1", 0});
  for (const double t : {10.0, 11.0, 1.0, 0.5, 2.0, 3.0, 4.0, 3.5}) send(tx, rx.port(), frame(t));
  poll_until(rx, 8);
  // 1 and 0.5: reordered; 0.5, 2, 3: three increasing older frames, a
  // restart at 3; then 4 is newer, 3.5 reordered.
  EXPECT_EQ(rx.counters().restarts, 1);
  EXPECT_EQ(rx.counters().reordered, 4);
  ASSERT_TRUE(rx.newest().has_value());
  EXPECT_EQ(rx.newest()->t_s, 4.0);
}

TEST(SkeletonReceiver, IgnoresSendersNotOnTheAllowlist) {
  SkeletonReceiver rx({"127.0.0.1", 0}, {"10.1.2.3"}, SkeletonLayout::nite15());
  UdpSocket tx({"127.0.0.1", 0});
  send(tx, rx.port(), frame(1.0));
  poll_until(rx, 1);
  EXPECT_EQ(rx.counters().foreign, 1);
  EXPECT_FALSE(rx.newest().has_value());
  EXPECT_THROW(SkeletonReceiver({"127.0.0.1", 0}, {"10.1.2"}, SkeletonLayout::nite15()),
               std::invalid_argument);
}

}  // namespace
}  // namespace dangerfield::drivers
