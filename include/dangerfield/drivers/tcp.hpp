// A non-blocking IPv4 TCP stream (POSIX): the transport of the RTDE driver
// and of its fake controller. Setup (listen) throws; connecting, reading and
// writing return a status and never allocate.
#pragma once

#include <netinet/in.h>

#include <cstddef>
#include <cstdint>

#include "dangerfield/drivers/udp.hpp"

namespace dangerfield::drivers {

class TcpStream {
 public:
  TcpStream() = default;
  /// Takes an accepted descriptor (made non-blocking here).
  explicit TcpStream(int fd) noexcept;
  ~TcpStream() { close(); }
  TcpStream(TcpStream&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  TcpStream& operator=(TcpStream&& o) noexcept;
  TcpStream(const TcpStream&) = delete;
  TcpStream& operator=(const TcpStream&) = delete;

  /// Connects to `to` within timeout_s (s); false on refusal, timeout or
  /// error (errno kept). TCP_NODELAY on. Real-time safe (no allocation;
  /// blocks at most timeout_s).
  bool connect(const sockaddr_in& to, double timeout_s) noexcept;
  bool open() const noexcept { return fd_ >= 0; }
  void close() noexcept;
  int fd() const noexcept { return fd_; }

  enum class Read { kData, kNone, kClosed, kError };
  /// Reads what is waiting, up to capacity bytes, waiting up to timeout_s
  /// for the first byte (0: never waits). Real-time safe.
  Read read(std::uint8_t* buffer, std::size_t capacity, std::size_t* size,
            double timeout_s) noexcept;
  /// Writes all `size` bytes within timeout_s (s); false (and the stream
  /// left as it is) if the peer is gone or too slow. Real-time safe.
  bool write_all(const std::uint8_t* data, std::size_t size, double timeout_s) noexcept;
  /// The peer's address (zeros if not connected).
  sockaddr_in peer() const noexcept;

 private:
  int fd_ = -1;
};

/// A listening socket on `local` (setup: throws std::system_error naming
/// the address); accept() never blocks beyond its timeout.
class TcpListener {
 public:
  explicit TcpListener(const UdpEndpoint& local);
  ~TcpListener();
  TcpListener(const TcpListener&) = delete;
  TcpListener& operator=(const TcpListener&) = delete;
  std::uint16_t port() const noexcept { return port_; }
  /// A connection if one arrives within timeout_s (s); an unopened stream if not.
  TcpStream accept(double timeout_s, sockaddr_in* from = nullptr) noexcept;

 private:
  int fd_ = -1;
  std::uint16_t port_ = 0;
};

}  // namespace dangerfield::drivers
