// The real clock for a node in its own process: tick() at the base rate on the wall clock
// (utime = microseconds since the epoch, as LCM tools expect), LCM traffic handled between
// ticks. Stops on SIGINT / SIGTERM.
#pragma once

#include <cstdint>

#include <lcm/lcm-cpp.hpp>

#include "rrr/runtime/node.hpp"

namespace rrr::runtime {

int64_t wall_clock_us();

// Installs SIGINT/SIGTERM handlers that make stop_requested() true.
void install_stop_handlers();
bool stop_requested();

// Runs the node on the wall clock until stop_requested() or, if duration_us > 0, for that long.
// Returns the number of ticks that started late by more than one period.
int64_t run_realtime(lcm::LCM& lcm, Node& node, int64_t duration_us = 0);

// Pins the calling process to one CPU (0-based); returns false if the kernel refused.
bool pin_to_cpu(int cpu);
// Puts the calling process under SCHED_FIFO at `priority`; false if the kernel refused.
bool set_realtime_priority(int priority);

}  // namespace rrr::runtime
