#include "dangerfield/drivers/udp.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <system_error>

#include "dangerfield/error.hpp"

namespace dangerfield::drivers {

sockaddr_in to_sockaddr(const UdpEndpoint& e) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(e.port);
  if (inet_pton(AF_INET, e.address.c_str(), &a.sin_addr) != 1)
    throw Error("address '" + e.address + "'", "expected an IPv4 address like 192.168.125.1");
  return a;
}

UdpEndpoint parse_endpoint(const std::string& text) {
  const auto fail = [&] [[noreturn]] {
    throw Error("'" + text + "'", "expected ADDRESS:PORT, like 127.0.0.1:6511");
  };
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon + 1 == text.size()) fail();
  const std::string port = text.substr(colon + 1);
  if (port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos) fail();
  const long value = std::stol(port);
  if (value > 65535) fail();
  UdpEndpoint e{text.substr(0, colon), static_cast<std::uint16_t>(value)};
  try {
    to_sockaddr(e);  // the address must parse
  } catch (const Error&) {
    fail();
  }
  return e;
}

std::string to_string(const sockaddr_in& a) {
  char buf[INET_ADDRSTRLEN] = {};
  inet_ntop(AF_INET, &a.sin_addr, buf, sizeof buf);
  return std::string(buf) + ":" + std::to_string(ntohs(a.sin_port));
}

UdpEndpoint parse_peer(const std::string& text) {
  if (text.find(':') == std::string::npos) {
    try {
      to_sockaddr({text, 0});
    } catch (const Error&) {
      throw Error("'" + text + "'", "expected ADDRESS or ADDRESS:PORT, like 127.0.0.1:6510");
    }
    return {text, 0};
  }
  UdpEndpoint e;
  try {
    e = parse_endpoint(text);
  } catch (const Error&) {
    e.port = 0;
  }
  if (e.port == 0)
    throw Error("'" + text + "'",
                "expected ADDRESS or ADDRESS:PORT with a port 1-65535, like 127.0.0.1:6510");
  return e;
}

Allowlist::Allowlist(const std::vector<std::string>& peers) {
  for (const std::string& s : peers) {
    const sockaddr_in a = to_sockaddr(parse_peer(s));
    entries_.push_back({a.sin_addr.s_addr, a.sin_port});
  }
}

bool Allowlist::allows(const sockaddr_in& sender) const noexcept {
  for (const Entry& e : entries_)
    if (e.address == sender.sin_addr.s_addr && (e.port == 0 || e.port == sender.sin_port))
      return true;
  return false;
}

UdpSocket::UdpSocket(const UdpEndpoint& local) {
  const sockaddr_in addr = to_sockaddr(local);
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw std::system_error(errno, std::generic_category(), "socket");
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const int err = errno;
    ::close(fd_);
    throw std::system_error(err, std::generic_category(),
                            "bind " + local.address + ":" + std::to_string(local.port));
  }
  // Kernel arrival stamps (CLOCK_REALTIME), for the age of each datagram.
  const int on = 1;
  ::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);
  sockaddr_in bound{};
  socklen_t len = sizeof bound;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&bound), &len);
  port_ = ntohs(bound.sin_port);
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

UdpSocket::Receive UdpSocket::receive(std::uint8_t* buffer, std::size_t capacity, std::size_t* size,
                                      sockaddr_in* sender) noexcept {
  iovec iov{buffer, capacity};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
  msghdr msg{};
  msg.msg_name = sender;
  msg.msg_namelen = sizeof(sockaddr_in);
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;
  // MSG_TRUNC: the return value is the datagram's real length.
  const ssize_t n = ::recvmsg(fd_, &msg, MSG_TRUNC);
  if (n < 0) return errno == EAGAIN || errno == EWOULDBLOCK ? Receive::kNone : Receive::kError;
  *size = static_cast<std::size_t>(n);
  last_age_s_ = 0.0;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level != SOL_SOCKET || c->cmsg_type != SCM_TIMESTAMPNS) continue;
    timespec stamp{}, now{};
    std::memcpy(&stamp, CMSG_DATA(c), sizeof stamp);
    ::clock_gettime(CLOCK_REALTIME, &now);
    const double age = static_cast<double>(now.tv_sec - stamp.tv_sec) +
                       1e-9 * static_cast<double>(now.tv_nsec - stamp.tv_nsec);
    last_age_s_ = age > 0.0 ? age : 0.0;  // a clock step backwards reads as fresh
  }
  return *size > capacity ? Receive::kOversized : Receive::kOk;
}

bool UdpSocket::send_to(const std::uint8_t* data, std::size_t size,
                        const sockaddr_in& to) noexcept {
  const ssize_t n = ::sendto(fd_, data, size, 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
  return n == static_cast<ssize_t>(size);
}

bool next_allowed_datagram(UdpSocket& socket, const Allowlist& allow, std::uint8_t* buffer,
                           std::size_t capacity, std::size_t* size, sockaddr_in* from,
                           DatagramCounters& counters) noexcept {
  for (;;) {
    const UdpSocket::Receive r = socket.receive(buffer, capacity, size, from);
    if (r == UdpSocket::Receive::kNone || r == UdpSocket::Receive::kError) return false;
    ++counters.datagrams;
    if (!allow.allows(*from)) {
      ++counters.foreign;
    } else if (r == UdpSocket::Receive::kOversized) {
      ++counters.oversized;
    } else {
      return true;
    }
  }
}

bool UdpSocket::wait_readable(double timeout_s) noexcept {
  pollfd p{fd_, POLLIN, 0};
  const double t = timeout_s > 0.0 ? timeout_s : 0.0;
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t);
  ts.tv_nsec = static_cast<long>((t - static_cast<double>(ts.tv_sec)) * 1e9);
  return ::ppoll(&p, 1, &ts, nullptr) > 0;
}

}  // namespace dangerfield::drivers
