// A non-blocking IPv4 UDP socket (POSIX) and a sender allowlist: the
// transport of the EGM, Net F/T and skeleton stream drivers.
#pragma once

#include <netinet/in.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace dangerfield::drivers {

/// An IPv4 address and port ("127.0.0.1", 6511).
struct UdpEndpoint {
  std::string address = "127.0.0.1";
  std::uint16_t port = 0;  ///< 0: any free port (for binding).
};

/// Parses "a.b.c.d:port" (port 0-65535); throws dangerfield::Error naming
/// the text and what was expected.
UdpEndpoint parse_endpoint(const std::string& text);

/// Parses "a.b.c.d" and a port; throws dangerfield::Error naming the address.
sockaddr_in to_sockaddr(const UdpEndpoint& endpoint);
std::string to_string(const sockaddr_in& address);

/// Who may send to a driver: datagrams from anyone else are ignored and counted.
/// An entry is "ADDRESS:PORT" (that peer only) or "ADDRESS" (any port of that
/// address: weaker, since any process on that host may then send).
class Allowlist {
 public:
  /// Throws dangerfield::Error naming an entry that does not parse.
  explicit Allowlist(const std::vector<std::string>& peers);
  bool allows(const sockaddr_in& sender) const noexcept;

 private:
  struct Entry {
    std::uint32_t address;  // network byte order
    std::uint16_t port;     // network byte order; 0: any port
  };
  std::vector<Entry> entries_;
};

/// Parses an allowlist entry, "ADDRESS" or "ADDRESS:PORT" (port 1-65535);
/// throws dangerfield::Error naming the text and what was expected.
UdpEndpoint parse_peer(const std::string& text);

/// Same address and port. Real-time safe.
inline bool same_peer(const sockaddr_in& a, const sockaddr_in& b) noexcept {
  return a.sin_addr.s_addr == b.sin_addr.s_addr && a.sin_port == b.sin_port;
}

class UdpSocket {
 public:
  /// Binds to `local` (setup: throws std::system_error naming the address).
  explicit UdpSocket(const UdpEndpoint& local);
  ~UdpSocket();
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  std::uint16_t port() const noexcept { return port_; }
  int fd() const noexcept { return fd_; }

  enum class Receive { kNone, kOk, kOversized, kError };
  /// One datagram if there is one (never blocks). A datagram longer than
  /// `capacity` is consumed and reported as kOversized. Real-time safe.
  Receive receive(std::uint8_t* buffer, std::size_t capacity, std::size_t* size,
                  sockaddr_in* sender) noexcept;
  /// How long the last datagram received had waited in the kernel (s), from
  /// its arrival stamp; 0 when the kernel gave none.
  double last_age_s() const noexcept { return last_age_s_; }
  /// Real-time safe; false if the datagram was not sent whole.
  bool send_to(const std::uint8_t* data, std::size_t size, const sockaddr_in& to) noexcept;
  /// Waits until a datagram is readable or the timeout (s, to 1 ns) passes.
  bool wait_readable(double timeout_s) noexcept;

 private:
  int fd_ = -1;
  std::uint16_t port_ = 0;
  double last_age_s_ = 0.0;
};

/// What next_allowed_datagram() read and dropped.
struct DatagramCounters {
  long datagrams = 0;  ///< Read from the socket.
  long foreign = 0;    ///< From a sender not on the allowlist: ignored.
  long oversized = 0;  ///< Longer than the buffer: dropped.
};

/// The next datagram from an allowed sender that fits the buffer, if one is
/// waiting (never blocks). Datagrams from others and oversized ones are
/// consumed and counted. Real-time safe.
bool next_allowed_datagram(UdpSocket& socket, const Allowlist& allow, std::uint8_t* buffer,
                           std::size_t capacity, std::size_t* size, sockaddr_in* from,
                           DatagramCounters& counters) noexcept;

}  // namespace dangerfield::drivers
