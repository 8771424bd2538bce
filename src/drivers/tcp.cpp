#include "dangerfield/drivers/tcp.hpp"

#include <fcntl.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <system_error>

namespace dangerfield::drivers {
namespace {

int to_ms(double timeout_s) noexcept {
  if (!(timeout_s > 0.0)) return 0;
  return static_cast<int>(std::min(std::ceil(timeout_s * 1000.0), 3.6e6));
}

bool wait_for(int fd, short events, double timeout_s) noexcept {
  pollfd p{fd, events, 0};
  for (;;) {
    const int r = ::poll(&p, 1, to_ms(timeout_s));
    if (r < 0 && errno == EINTR) continue;
    return r > 0;
  }
}

void set_nonblocking(int fd) noexcept {
  const int flags = ::fcntl(fd, F_GETFL, 0);
  (void)::fcntl(fd, F_SETFL, flags | O_NONBLOCK);
  const int one = 1;
  (void)::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
}

}  // namespace

TcpStream::TcpStream(int fd) noexcept : fd_(fd) {
  if (fd_ >= 0) set_nonblocking(fd_);
}

TcpStream& TcpStream::operator=(TcpStream&& o) noexcept {
  if (this != &o) {
    close();
    fd_ = o.fd_;
    o.fd_ = -1;
  }
  return *this;
}

void TcpStream::close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

bool TcpStream::connect(const sockaddr_in& to, double timeout_s) noexcept {
  close();
  fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) return false;
  set_nonblocking(fd_);
  if (::connect(fd_, reinterpret_cast<const sockaddr*>(&to), sizeof to) == 0) return true;
  if (errno != EINPROGRESS || !wait_for(fd_, POLLOUT, timeout_s)) {
    close();
    return false;
  }
  int error = 0;
  socklen_t len = sizeof error;
  if (::getsockopt(fd_, SOL_SOCKET, SO_ERROR, &error, &len) != 0 || error != 0) {
    close();
    errno = error;
    return false;
  }
  return true;
}

TcpStream::Read TcpStream::read(std::uint8_t* buffer, std::size_t capacity, std::size_t* size,
                                double timeout_s) noexcept {
  *size = 0;
  if (fd_ < 0) return Read::kClosed;
  for (;;) {
    const ssize_t n = ::recv(fd_, buffer, capacity, 0);
    if (n > 0) {
      *size = static_cast<std::size_t>(n);
      return Read::kData;
    }
    if (n == 0) return Read::kClosed;
    if (errno == EINTR) continue;
    if (errno != EAGAIN && errno != EWOULDBLOCK) return Read::kError;
    if (!(timeout_s > 0.0) || !wait_for(fd_, POLLIN, timeout_s)) return Read::kNone;
    timeout_s = 0.0;  // readable now: one more try, no second wait
  }
}

bool TcpStream::write_all(const std::uint8_t* data, std::size_t size, double timeout_s) noexcept {
  if (fd_ < 0) return false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (size > 0) {
    const ssize_t n = ::send(fd_, data, size, MSG_NOSIGNAL);
    if (n > 0) {
      data += n;
      size -= static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) return false;
    const double left =
        std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0.0 || !wait_for(fd_, POLLOUT, left)) return false;
  }
  return true;
}

sockaddr_in TcpStream::peer() const noexcept {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  if (fd_ >= 0) (void)::getpeername(fd_, reinterpret_cast<sockaddr*>(&a), &len);
  return a;
}

TcpListener::TcpListener(const UdpEndpoint& local) {
  const sockaddr_in a = to_sockaddr(local);
  fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw std::system_error(errno, std::generic_category(), "tcp socket");
  const int one = 1;
  (void)::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0 || ::listen(fd_, 4) != 0) {
    const int e = errno;
    ::close(fd_);
    throw std::system_error(e, std::generic_category(),
                            "cannot listen on " + local.address + ":" + std::to_string(local.port));
  }
  sockaddr_in bound{};
  socklen_t len = sizeof bound;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&bound), &len);
  port_ = ntohs(bound.sin_port);
  set_nonblocking(fd_);
}

TcpListener::~TcpListener() {
  if (fd_ >= 0) ::close(fd_);
}

TcpStream TcpListener::accept(double timeout_s, sockaddr_in* from) noexcept {
  if (!wait_for(fd_, POLLIN, timeout_s)) return TcpStream();
  sockaddr_in a{};
  socklen_t len = sizeof a;
  const int fd = ::accept4(fd_, reinterpret_cast<sockaddr*>(&a), &len, SOCK_CLOEXEC);
  if (fd < 0) return TcpStream();
  if (from != nullptr) *from = a;
  return TcpStream(fd);
}

}  // namespace dangerfield::drivers
