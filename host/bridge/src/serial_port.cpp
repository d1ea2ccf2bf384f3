#include "rrr/bridge/serial_port.hpp"
#include "rrr/bridge/baud_rates.hpp"

#include <fcntl.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace rrr::bridge {
namespace {

// One case per rate of kBaudRates (termios names each rate by its own constant).
speed_t speed_of(int baud) {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 500000: return B500000;
    case 921600: return B921600;
    case 1000000: return B1000000;
    case 1500000: return B1500000;
    case 2000000: return B2000000;
    case 3000000: return B3000000;
    case 4000000: return B4000000;
    default: {
      std::string known;
      for (const int b : kBaudRates) known += (known.empty() ? "" : ", ") + std::to_string(b);
      throw std::runtime_error("baud rate " + std::to_string(baud) + " is not one termios knows (" + known + ")");
    }
  }
}

std::runtime_error os_error(const std::string& what, const std::string& path) {
  return std::runtime_error(what + " '" + path + "': " + std::strerror(errno));
}

}  // namespace

int open_tty(const std::string& path, int baud) {
  const speed_t speed = speed_of(baud);
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw os_error("cannot open", path);
  termios t{};
  if (::tcgetattr(fd, &t) != 0) {
    const auto e = os_error("not a terminal", path);
    ::close(fd);
    throw e;
  }
  ::cfmakeraw(&t);
  t.c_cflag |= CLOCAL | CREAD;
  t.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | CRTSCTS | PARENB);
  t.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  if (::cfsetispeed(&t, speed) != 0 || ::cfsetospeed(&t, speed) != 0 || ::tcsetattr(fd, TCSANOW, &t) != 0) {
    const auto e = os_error("cannot set raw mode at " + std::to_string(baud) + " baud on", path);
    ::close(fd);
    throw e;
  }
  ::tcflush(fd, TCIOFLUSH);  // nothing left from before this start
  return fd;
}

int connect_unix_socket(const std::string& path) {
  sockaddr_un addr{};
  if (path.size() >= sizeof addr.sun_path) throw std::runtime_error("socket path too long: '" + path + "'");
  addr.sun_family = AF_UNIX;
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw os_error("cannot create a socket for", path);
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const auto e = os_error("cannot connect to", path);
    ::close(fd);
    throw e;
  }
  return fd;
}

Fd::~Fd() {
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace rrr::bridge
