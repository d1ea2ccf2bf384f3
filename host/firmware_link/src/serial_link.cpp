#include "rrr/firmware_link/serial_link.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <string>

namespace rrr::firmware_link {

int64_t monotonic_ms() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000 + ts.tv_nsec / 1000000;
}

SerialLink::SerialLink(int fd) : fd_(fd) {
  const int flags = fcntl(fd_, F_GETFL);
  if (flags < 0 || fcntl(fd_, F_SETFL, flags | O_NONBLOCK) < 0) {
    throw std::runtime_error(std::string("serial link: fcntl(O_NONBLOCK): ") + std::strerror(errno));
  }
}

bool SerialLink::send(const char* channel, const uint8_t* msg, size_t n) {
  uint8_t frame[wire::kMaxFrame];
  const size_t len = wire::frame_encode(channel, msg, n, frame, sizeof frame);
  return len != 0 && write_all(frame, len);
}

bool SerialLink::send_bytes(const uint8_t* p, size_t n) { return write_all(p, n); }

bool SerialLink::write_all(const uint8_t* p, size_t n) {
  constexpr int kStallMs = 30000;
  int64_t stalled_since = monotonic_ms();
  while (n > 0 && !closed_) {
    ssize_t k = ::send(fd_, p, n, MSG_NOSIGNAL);
    if (k < 0 && errno == ENOTSOCK) k = ::write(fd_, p, n);
    if (k > 0) {
      p += k;
      n -= static_cast<size_t>(k);
      bytes_out_ += static_cast<uint64_t>(k);
      stalled_since = monotonic_ms();
      continue;
    }
    if (k < 0 && errno == EINTR) continue;
    if (k < 0 && errno != EAGAIN && errno != EWOULDBLOCK) {
      closed_ = true;
      return false;
    }
    // Full: wait for room, and take what the peer sends meanwhile (it may be waiting on us).
    pollfd pfd{fd_, POLLOUT | POLLIN, 0};
    if (::poll(&pfd, 1, 100) > 0 && (pfd.revents & POLLIN) != 0) read_some(0);
    if (monotonic_ms() - stalled_since > kStallMs) {
      throw std::runtime_error("serial link: the peer has taken no byte for 30 s");
    }
  }
  return n == 0;
}

size_t SerialLink::read_some(int timeout_ms) {
  if (closed_) return 0;
  pollfd pfd{fd_, POLLIN, 0};
  int r = ::poll(&pfd, 1, timeout_ms);
  if (r < 0 && errno == EINTR) return 0;
  if (r <= 0) return 0;
  size_t total = 0;
  uint8_t buf[4096];
  for (;;) {
    const ssize_t k = ::read(fd_, buf, sizeof buf);
    if (k > 0) {
      rx_.insert(rx_.end(), buf, buf + k);
      total += static_cast<size_t>(k);
      bytes_in_ += static_cast<uint64_t>(k);
      continue;
    }
    if (k < 0 && errno == EINTR) continue;
    if (k == 0 || (errno != EAGAIN && errno != EWOULDBLOCK)) closed_ = true;
    return total;
  }
}

}  // namespace rrr::firmware_link
