#include "rrr/firmware_link/qemu.hpp"

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "rrr/firmware_link/serial_link.hpp"

extern char** environ;

namespace rrr::firmware_link {
namespace {

constexpr int kChildSerialFd = 3;

std::string describe_status(int status) {
  if (WIFEXITED(status)) return "exit status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("signal ") + strsignal(WTERMSIG(status));
  return "status " + std::to_string(status);
}

std::string log_tail(const std::string& path) {
  if (path.empty()) return "";
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string s = ss.str();
  if (s.size() > 2000) s = "..." + s.substr(s.size() - 2000);
  return s.empty() ? "" : "; its log " + path + ":\n" + s;
}

}  // namespace

std::vector<std::string> qemu_command(const QemuOptions& o, int serial_fd) {
  std::string semi = "enable=on,target=native,arg=rrr_firmware,arg=--boot-id=" + std::to_string(o.boot_id);
  if (o.lockstep) semi += ",arg=--lockstep";
  if (o.period_us != 1000) semi += ",arg=--period-us=" + std::to_string(o.period_us);
  if (o.trace_cost) semi += ",arg=--trace-cost";
  std::vector<std::string> argv = {o.qemu,  "-M", kQemuMachine, "-kernel", o.elf,
                                   "-display", "none", "-monitor", "none", "-semihosting-config", semi,
                                   "-chardev", "socket,id=ser0,fd=" + std::to_string(serial_fd),
                                   "-serial", "chardev:ser0"};
  if (o.icount) {
    argv.push_back("-icount");
    argv.push_back("shift=0");
  }
  return argv;
}

QemuProcess::QemuProcess(const QemuOptions& o) {
  struct stat st{};
  if (o.elf.empty() || ::stat(o.elf.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) {
    throw std::runtime_error("firmware image '" + o.elf + "': no such file");
  }
  if (o.boot_id <= 0) throw std::runtime_error("boot id must be > 0, not " + std::to_string(o.boot_id));
  int sv[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) {
    throw std::runtime_error(std::string("socketpair: ") + std::strerror(errno));
  }
  fd_ = sv[0];
  const int child_end = sv[1];
  argv_ = qemu_command(o, kChildSerialFd);

  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  if (!o.log_path.empty()) {
    posix_spawn_file_actions_addopen(&fa, 1, o.log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
  }
  // dup2 onto 3 clears close-on-exec there (child_end is never 3 itself: 0-2 are open and the
  // socketpair's first end took the lowest free descriptor).
  posix_spawn_file_actions_adddup2(&fa, child_end, kChildSerialFd);
  std::vector<char*> args;
  for (std::string& a : argv_) args.push_back(a.data());
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = o.qemu.find('/') == std::string::npos
                     ? posix_spawnp(&pid, o.qemu.c_str(), &fa, nullptr, args.data(), environ)
                     : posix_spawn(&pid, o.qemu.c_str(), &fa, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  ::close(child_end);
  if (rc != 0) {
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error("cannot start '" + o.qemu + "': " + std::strerror(rc));
  }
  pid_ = pid;
  // A bad option or image makes QEMU exit at once: say so here rather than as a silent line.
  for (int i = 0; i < 10; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (reap(false)) {
      ::close(fd_);
      fd_ = -1;
      throw std::runtime_error("QEMU exited at start (" + describe_status(status_) + ")" + log_tail(o.log_path));
    }
  }
  // The firmware's first byte on the line (a frame delimiter, idle filler to every decoder) says
  // its USART is on: QEMU's STM32 USART drops what arrives before that, so nothing is sent
  // before it. Peeked, not read: the line's reader takes it as filler.
  const int64_t deadline = monotonic_ms() + kReadyTimeoutMs;
  for (;;) {
    pollfd p{fd_, POLLIN, 0};
    const int64_t left = deadline - monotonic_ms();
    if (left <= 0 || ::poll(&p, 1, static_cast<int>(std::min<int64_t>(left, 100))) < 0) {
      if (errno == EINTR && left > 0) continue;
      throw std::runtime_error("the firmware sent nothing within " + std::to_string(kReadyTimeoutMs / 1000) +
                               " s of starting (no ready byte on its line)" + log_tail(o.log_path));
    }
    uint8_t b = 0;
    if ((p.revents & POLLIN) != 0 && ::recv(fd_, &b, 1, MSG_PEEK) == 1) break;
    if (reap(false) || (p.revents & (POLLHUP | POLLERR)) != 0) {
      ::close(fd_);
      fd_ = -1;
      throw std::runtime_error("QEMU ended before the firmware was ready (" + describe_status(status_) + ")" +
                               log_tail(o.log_path));
    }
  }
}

QemuProcess::~QemuProcess() {
  if (pid_ > 0 && status_ == -1) {
    ::kill(pid_, SIGKILL);
    reap(true);
  }
  if (fd_ >= 0) ::close(fd_);
}

void QemuProcess::kill(int sig) {
  if (pid_ > 0 && status_ == -1) ::kill(pid_, sig);
}

bool QemuProcess::running() { return pid_ > 0 && !reap(false); }

bool QemuProcess::reap(bool block) {
  if (status_ != -1) return true;
  int st = 0;
  pid_t r;
  do {
    r = ::waitpid(pid_, &st, block ? 0 : WNOHANG);
  } while (r < 0 && errno == EINTR);
  if (r == pid_) {
    status_ = st;
    return true;
  }
  return false;
}

}  // namespace rrr::firmware_link
