// What the three processes share: the LCM URL, the clock (real or lockstep, and the real clock's
// period), CPU pinning, and one-line errors.
#pragma once

#include <functional>
#include <iostream>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <lcm/lcm-cpp.hpp>

#include "rrr/runtime/channels.hpp"
#include "rrr/runtime/lockstep.hpp"
#include "rrr/runtime/realtime.hpp"
#include "rrr/stage_model.hpp"

namespace rrr::apps {

struct CommonOptions {
  std::string lcm_url = channels::kDefaultUrl;
  bool lockstep = false;
  int cpu = -1;
  double duration_s = 0;
  int idle_timeout_ms = 10000;
  int rt_priority = 0;
  bool lock_memory = false;
  // Real clock only: the tick period. Lockstep follows the clock master's ticks instead.
  int64_t period_us = runtime::kBasePeriodUs;
};

// Bounds of --period-us: below 100 us a general-purpose kernel cannot keep the period at all;
// above 10 ms the stage's setpoint watchdog (20 ms) would see a silent controller.
inline constexpr int64_t kMinPeriodUs = 100;
inline constexpr int64_t kMaxPeriodUs = 10000;

inline void add_common_options(CLI::App& app, CommonOptions& o) {
  app.add_option("--lcm-url", o.lcm_url, "LCM provider URL (keep ttl=0: host only)")->capture_default_str();
  app.add_flag("--lockstep", o.lockstep, "Follow the simulated clock on RRR_SIM_TICK instead of the wall clock");
  app.add_option("--cpu", o.cpu, "Pin the process to this CPU");
  app.add_option("--duration", o.duration_s, "Stop after this many seconds (real clock; 0: run until signalled)");
  app.add_option("--rt-priority", o.rt_priority, "Run under SCHED_FIFO at this priority (1-99; needs the right)");
  app.add_flag("--lock-memory", o.lock_memory, "Lock all pages in RAM (mlockall): no page faults on the real clock");
  app.add_option("--period-us", o.period_us,
                 "Real clock: tick period in us (the servo rate; 500 = twice the normal 1 kHz)")
      ->capture_default_str()
      ->check(CLI::Range(kMinPeriodUs, kMaxPeriodUs));
  app.add_option("--idle-timeout-ms", o.idle_timeout_ms, "Lockstep: exit when no tick arrives for this long")
      ->capture_default_str();
  app.failure_message([](const CLI::App* a, const CLI::Error& e) {
    return a->get_name() + ": error: " + e.what() + " (see --help)\n";
  });
}

template <class Make>
int run_app(CLI::App& app, int argc, char** argv, const CommonOptions& o, Make&& make) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (o.lockstep && o.period_us != runtime::kBasePeriodUs) {
    std::cerr << app.get_name() << ": error: --period-us applies to the real clock only; lockstep "
              << "follows the clock master's " << runtime::kBasePeriodUs << " us ticks\n";
    return 1;
  }
  try {
    if (o.lcm_url.find("udpm://") == 0 && o.lcm_url.find("ttl=0") == std::string::npos) {
      std::cerr << app.get_name() << ": warning: " << o.lcm_url
                << " may send packets off this host (no ttl=0); LCM has no authentication\n";
    }
    if (o.cpu >= 0 && !runtime::pin_to_cpu(o.cpu)) {
      std::cerr << app.get_name() << ": warning: cannot pin to CPU " << o.cpu << "\n";
    }
    if (o.rt_priority > 0 && !runtime::set_realtime_priority(o.rt_priority)) {
      std::cerr << app.get_name() << ": warning: cannot run under SCHED_FIFO " << o.rt_priority << "\n";
    }
    if (o.lock_memory && !runtime::lock_memory()) {
      std::cerr << app.get_name() << ": warning: cannot lock memory (mlockall)\n";
    }
    lcm::LCM lcm(o.lcm_url);
    if (!lcm.good()) {
      std::cerr << app.get_name() << ": error: cannot open LCM at " << o.lcm_url << "\n";
      return 1;
    }
    auto node = make(lcm);
    runtime::install_stop_handlers();
    if (o.lockstep) return runtime::follow_lockstep(lcm, *node, o.idle_timeout_ms);
    runtime::RealtimeOptions ro;
    ro.period_us = o.period_us;
    ro.duration_us = static_cast<int64_t>(o.duration_s * 1e6);
    const runtime::RealtimeStats st = runtime::run_realtime(lcm, *node, ro);
    std::cerr << app.get_name() << ": " << runtime::format_stats(st) << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << app.get_name() << ": error: " << e.what() << "\n";
    return 2;
  }
}

}  // namespace rrr::apps
