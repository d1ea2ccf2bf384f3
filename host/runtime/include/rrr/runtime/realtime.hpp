// The real clock for a node in its own process: tick() at a fixed period on the wall clock
// (utime = microseconds since the epoch, as LCM tools expect), LCM traffic handled between
// ticks. Stops on SIGINT / SIGTERM. Never bursts to catch up: a late tick is counted, the
// periods it missed are skipped.
#pragma once

#include <cstdint>
#include <string>

#include <lcm/lcm-cpp.hpp>

#include "rrr/runtime/node.hpp"

namespace rrr::runtime {

int64_t wall_clock_us();

// Installs SIGINT/SIGTERM handlers that make stop_requested() true.
void install_stop_handlers();
bool stop_requested();

struct RealtimeOptions {
  int64_t period_us = kBasePeriodUs;  // the tick period; the system's normal rate is kBasePeriodUs
  int64_t duration_us = 0;            // stop after this long (0: until signalled)
};

// What the clock did, for the exit report (and the load test, which reads that report).
struct RealtimeStats {
  int64_t period_us = 0;
  int64_t ticks = 0;          // periodic ticks
  int64_t extra_ticks = 0;    // ticks on arrival (Node::wants_tick)
  int64_t late = 0;           // periodic ticks that started more than one period late
  int64_t missed_periods = 0; // periods skipped after those late ticks
  int64_t max_late_us = 0;    // the worst start delay of a periodic tick
  int64_t run_us = 0;
};

// Runs the node on the wall clock until stop_requested() or the duration is over.
RealtimeStats run_realtime(lcm::LCM& lcm, Node& node, const RealtimeOptions& o);
// At the base period; returns the number of ticks that started late by more than one period.
int64_t run_realtime(lcm::LCM& lcm, Node& node, int64_t duration_us = 0);

// One line, stable format (tests parse it): "realtime: period_us=500 ticks=... extra_ticks=...
// late=... missed_periods=... max_late_us=... run_s=...".
std::string format_stats(const RealtimeStats& s);

// Pins the calling process to one CPU (0-based); returns false if the kernel refused.
bool pin_to_cpu(int cpu);
// Puts the calling process under SCHED_FIFO at `priority`; false if the kernel refused.
bool set_realtime_priority(int priority);

}  // namespace rrr::runtime
