#include "rrr/runtime/realtime.hpp"

#include <sched.h>
#include <sys/select.h>

#include <atomic>
#include <chrono>
#include <csignal>

namespace rrr::runtime {
namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }
}  // namespace

int64_t wall_clock_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

void install_stop_handlers() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

bool stop_requested() { return g_stop.load(); }

int64_t run_realtime(lcm::LCM& lcm, Node& node, int64_t duration_us) {
  const int fd = lcm.getFileno();
  const int64_t t0 = wall_clock_us();
  int64_t next = t0 + kBasePeriodUs;
  int64_t late = 0;
  while (!stop_requested()) {
    // Handle traffic until the next tick is due.
    while (true) {
      const int64_t now = wall_clock_us();
      if (now >= next) break;
      fd_set fds;
      FD_ZERO(&fds);
      FD_SET(fd, &fds);
      timeval tv{0, static_cast<suseconds_t>(next - now)};
      if (select(fd + 1, &fds, nullptr, nullptr, &tv) > 0) {
        lcm.handle();
        if (node.wants_tick()) node.tick(wall_clock_us());
      }
    }
    const int64_t now = wall_clock_us();
    if (now - next > kBasePeriodUs) {
      ++late;
      next = now;  // skip missed ticks rather than bursting
    }
    node.tick(next);
    next += kBasePeriodUs;
    if (duration_us > 0 && now - t0 >= duration_us) break;
  }
  return late;
}

bool pin_to_cpu(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  return sched_setaffinity(0, sizeof set, &set) == 0;
}

bool set_realtime_priority(int priority) {
  sched_param sp{};
  sp.sched_priority = priority;
  return sched_setscheduler(0, SCHED_FIFO, &sp) == 0;
}

}  // namespace rrr::runtime
