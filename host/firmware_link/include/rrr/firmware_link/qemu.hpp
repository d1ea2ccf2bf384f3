// The controller firmware (rrr_mcu_firmware.elf, the STM32F405 image) in QEMU's netduinoplus2 (its
// STM32F405 model), as a child process whose USART1 is a connected socket in this process: what tests and the serial bridge use to run the
// firmware without a board. Host code: may throw (std::runtime_error, with what went wrong).
//
// The serial line is one end of a socketpair(AF_UNIX, SOCK_STREAM) that QEMU inherits as
// "-chardev socket,id=ser0,fd=3" (QEMU >= 5 takes a connected socket by descriptor). Against the
// protocol note's "-chardev socket,path=SOCK" with the host listening, this needs no directory,
// no socket file to clean up, no accept() with a time-out and no race with QEMU's connect; the
// line is connected before QEMU runs its first instruction, and QEMU's end closes when it dies.
#pragma once

#include <sys/types.h>

#include <csignal>
#include <cstdint>
#include <string>
#include <vector>

namespace rrr::firmware_link {

struct QemuOptions {
  std::string elf;                       // the firmware image
  std::string qemu = "qemu-system-arm";  // looked up in PATH unless it holds a '/'
  int64_t boot_id = 1;                   // --boot-id=N on the semihosting command line, > 0
  bool lockstep = true;                  // --lockstep: step on RRR_SIM_TICK frames
  uint32_t period_us = 1000;             // --period-us=P: the servo tick on the real clock
  bool trace_cost = false;               // --trace-cost: a "# cost T N" line per tick in the log
  bool icount = true;                    // -icount shift=0: one instruction = 1 ns of virtual time
  std::string log_path;                  // QEMU's stdout + stderr (the '#' diagnostics); "" = inherit
};

// QEMU's machine for the image: the STM32F405 of the Netduino Plus 2 (QEMU has no Olimex H405).
inline constexpr const char* kQemuMachine = "netduinoplus2";

// How long QemuProcess waits for the firmware's ready byte (QEMU can take seconds to start on a
// busy host).
inline constexpr int64_t kReadyTimeoutMs = 30000;

// The argument vector for these options, the serial line being descriptor `serial_fd` in QEMU.
std::vector<std::string> qemu_command(const QemuOptions& options, int serial_fd);

class QemuProcess {
 public:
  // Starts QEMU (posix_spawn with an argument vector, no shell). Throws std::runtime_error when
  // the image does not exist, QEMU cannot be started, or it exits within its first 100 ms
  // (a bad option or image: the message has its exit status and the end of its log).
  explicit QemuProcess(const QemuOptions& options);
  ~QemuProcess();  // kills QEMU (SIGKILL) if it still runs and reaps it
  QemuProcess(const QemuProcess&) = delete;
  QemuProcess& operator=(const QemuProcess&) = delete;

  int fd() const { return fd_; }  // the connected serial line, nonblocking
  pid_t pid() const { return pid_; }
  void kill(int sig = SIGKILL);   // sends sig (no-op once reaped)
  bool running();                 // false once QEMU has exited (it is then reaped)
  int wait_status() const { return status_; }  // waitpid() status once reaped, else -1
  const std::vector<std::string>& command() const { return argv_; }

 private:
  bool reap(bool block);

  pid_t pid_ = -1;
  int fd_ = -1;
  int status_ = -1;
  std::vector<std::string> argv_;
};

}  // namespace rrr::firmware_link
