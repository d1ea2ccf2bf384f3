// What the processes share: the LCM URL, the clock (real or lockstep, and the real clock's
// period), the real-time settings (pinning, SCHED_FIFO, mlockall: defaults on the real clock),
// one-line errors, and the one line on stdout that says a process is ready. A real-time setting
// the system refuses is a warning, never a failure.
#pragma once

#include <functional>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <lcm/lcm-cpp.hpp>

#include "rrr/runtime/channels.hpp"
#include "rrr/runtime/heartbeat.hpp"
#include "rrr/runtime/lockstep.hpp"
#include "rrr/runtime/realtime.hpp"
#include "rrr/site/site_options.hpp"
#include "rrr/stage_model.hpp"
#include "rrr/version.hpp"

namespace rrr::apps {

// The real-time settings a process takes on the real clock unless told otherwise. In lockstep
// (and with --no-rt) it takes none of them, only those asked for by option.
struct RealtimeDefaults {
  int cpu;            // pinned to this CPU; -1: not pinned
  int rt_priority;    // SCHED_FIFO priority; 0: SCHED_OTHER
  bool lock_memory;   // mlockall
};
// The system's processes: the 2 kHz stage and controller share CPU 0, the controller above the
// stage (its setpoint follows a measurement's arrival at once); the vision service has CPU 1, so
// that measuring a frame never holds off a servo tick. These are the loopback tests' settings.
inline constexpr RealtimeDefaults kControllerRealtime{0, 30, true};
inline constexpr RealtimeDefaults kStageRealtime{0, 20, true};
inline constexpr RealtimeDefaults kVisionRealtime{1, 10, true};
inline constexpr RealtimeDefaults kNoRealtime{-1, 0, false};

struct CommonOptions {
  std::string lcm_url = channels::kDefaultUrl;
  bool lockstep = false;
  double duration_s = 0;
  int idle_timeout_ms = 10000;
  // The real-time settings as given; realtime_settings() resolves those not given to the defaults.
  int cpu = -1;
  int rt_priority = 0;
  bool lock_memory = false;
  bool no_rt = false;
  RealtimeDefaults rt_defaults = kNoRealtime;
  bool cpu_given = false, rt_priority_given = false, lock_memory_given = false;
  // Real clock only: the tick period. Lockstep follows the clock master's ticks instead.
  int64_t period_us = runtime::kBasePeriodUs;
  // --site as given ("": $RRR_SITE, else /etc/rrr/site.yaml if it exists); after parsing, the
  // site read (its path "" when none) and every option it filled.
  std::string site_given;
  site::Site site;
};

// Bounds of --period-us: below 100 us a general-purpose kernel cannot keep the period at all;
// above 10 ms the stage's setpoint watchdog (20 ms) would see a silent controller.
inline constexpr int64_t kMinPeriodUs = 100;
inline constexpr int64_t kMaxPeriodUs = 10000;

// The settings to apply: each one given by option, else the process's default on the real clock,
// else (lockstep, --no-rt) off.
inline runtime::RealtimeSettings realtime_settings(const CommonOptions& o) {
  const RealtimeDefaults d = o.lockstep || o.no_rt ? kNoRealtime : o.rt_defaults;
  runtime::RealtimeSettings s;
  s.cpu = o.cpu_given ? o.cpu : d.cpu;
  s.fifo_priority = o.rt_priority_given ? o.rt_priority : d.rt_priority;
  s.lock_memory = o.lock_memory_given ? o.lock_memory : d.lock_memory;
  return s;
}

// `rt` is the process's real-time defaults on the real clock (kNoRealtime: only what is asked).
inline void add_common_options(CLI::App& app, CommonOptions& o, const RealtimeDefaults& rt = kNoRealtime) {
  o.rt_defaults = rt;
  app.set_version_flag("--version", [&app] { return version_line(app.get_name()); });
  const std::string on_real_clock = " on the real clock; lockstep and --no-rt: ";
  app.add_option("--lcm-url", o.lcm_url, "LCM provider URL (keep ttl=0: host only)")->capture_default_str();
  app.add_flag("--lockstep", o.lockstep, "Follow the simulated clock on RRR_SIM_TICK instead of the wall clock");
  app.add_option("--duration", o.duration_s, "Stop after this many seconds (real clock; 0: run until signalled)");
  app.add_option("--cpu", o.cpu,
                 "Pin the process to this CPU (-1: not pinned; default " + std::to_string(rt.cpu) + on_real_clock +
                     "not pinned)")
      ->each([&o](const std::string&) { o.cpu_given = true; });
  app.add_option("--rt-priority", o.rt_priority,
                 "Run under SCHED_FIFO at this priority (1-99, needs CAP_SYS_NICE or RLIMIT_RTPRIO; 0: SCHED_OTHER; "
                 "default " + std::to_string(rt.rt_priority) + on_real_clock + "0)")
      ->check(CLI::Range(0, 99))
      ->each([&o](const std::string&) { o.rt_priority_given = true; });
  app.add_flag("--lock-memory,!--no-lock-memory", o.lock_memory,
               std::string("Lock all pages in RAM (mlockall): no page faults on the real clock (default ") +
                   (rt.lock_memory ? "on" : "off") + on_real_clock + "off)")
      ->each([&o](const std::string&) { o.lock_memory_given = true; });
  app.add_flag("--no-rt", o.no_rt,
               "None of the real-time defaults (no pin, SCHED_OTHER, no mlockall); --cpu, --rt-priority and "
               "--lock-memory still apply");
  app.add_option("--period-us", o.period_us,
                 "Real clock: tick period in us (the servo rate; 500 = twice the normal 1 kHz)")
      ->capture_default_str()
      ->check(CLI::Range(kMinPeriodUs, kMaxPeriodUs));
  app.add_option("--idle-timeout-ms", o.idle_timeout_ms, "Lockstep: exit when no tick arrives for this long")
      ->capture_default_str();
  app.add_option("--site", o.site_given,
                 std::string("Site file: fills every option not given here (default $RRR_SITE, else ") +
                     site::kDefaultSitePath + " if it exists; docs/site.md)");
  app.failure_message([](const CLI::App* a, const CLI::Error& e) {
    return a->get_name() + ": error: " + e.what() + " (see --help)\n";
  });
}

// The program's name: CLI11 names the app by argv[0], which may be a path.
inline std::string program_name(const std::string& argv0) {
  const size_t slash = argv0.rfind('/');
  return argv0.substr(slash == std::string::npos ? 0 : slash + 1);
}

// What a process tells a person who started it, once its node is up: the channels it takes and
// publishes and what it runs (a model, a source, a serial line). The main fills it in while it
// makes its node; run_app() adds the lockstep clock's channels and prints it.
struct ReadyInfo {
  std::vector<std::string> in, out;
  std::string what;  // e.g. "model theoretical"; empty: nothing to say
};

// One real-time setting as the ready line gives it: "<setting> taken", "<setting> refused (why)",
// or `off` when it was not asked for. `why` is the warning apply_realtime_settings() gave, of
// which the line keeps the cause in its first parenthesis ("Operation not permitted").
inline std::string realtime_outcome(bool asked, const std::string& setting, const std::string& off,
                                    const std::vector<std::string>& refused) {
  if (!asked) return off;
  if (refused.empty()) return setting + " taken";
  const std::string& why = refused.front();
  const size_t open = why.find('(');
  const size_t close = why.find_first_of(";)", open == std::string::npos ? 0 : open + 1);
  const std::string cause = open == std::string::npos || close == std::string::npos
                                ? why
                                : why.substr(open + 1, close - open - 1);
  return setting + " refused (" + cause + ")";
}

// "rrr-controller ready: lcm URL, in A B, out C D, model M, clock real 1000 us, real-time:
// SCHED_FIFO 30 taken, cpu 0 refused (Invalid argument), mlockall taken, site none": one line, the whole
// of what the process writes on stdout.
inline std::string ready_line(const std::string& name, const CommonOptions& o, const ReadyInfo& r,
                              const runtime::RealtimeSettings& rs,
                              const std::vector<std::string> (&refused)[3]) {
  auto join = [](const std::vector<std::string>& v) {
    std::string s;
    for (const std::string& c : v) s += (s.empty() ? "" : " ") + c;
    return s.empty() ? std::string("none") : s;
  };
  std::vector<std::string> in = r.in, out = r.out;
  out.push_back(channels::kProcess);
  if (o.lockstep) {
    in.push_back(channels::kSimTick);
    out.push_back(channels::kSimAck);
  }
  std::string line = program_name(name) + " ready: lcm " + o.lcm_url + ", in " + join(in) + ", out " + join(out);
  if (!r.what.empty()) line += ", " + r.what;
  line += o.lockstep ? std::string(", clock lockstep") : ", clock real " + std::to_string(o.period_us) + " us";
  line += ", real-time: " +
          realtime_outcome(rs.fifo_priority > 0, "SCHED_FIFO " + std::to_string(rs.fifo_priority), "SCHED_OTHER",
                           refused[1]) +
          ", " + realtime_outcome(rs.cpu >= 0, "cpu " + std::to_string(rs.cpu), "cpu not pinned", refused[0]) +
          ", " + realtime_outcome(rs.lock_memory, "mlockall", "no mlockall", refused[2]);
  line += ", site " + (o.site.path.empty() ? std::string("none") : o.site.path);
  return line;
}

// After parsing: reads the site (--site, $RRR_SITE, /etc/rrr/site.yaml) and fills from it every
// option not given. 0, or the status to exit with (a refused site, or a value its option refuses).
inline int read_site(CLI::App& app, CommonOptions& o) {
  const std::string name = app.get_name();
  const size_t slash = name.rfind('/');
  std::string process = name.substr(slash == std::string::npos ? 0 : slash + 1);
  if (process.rfind("rrr-", 0) == 0) process = process.substr(4);
  try {
    o.site = site::find_site(o.site_given);
    site::fill_options(app, o.site, site::process_fills(process));
  } catch (const site::SiteError& e) {
    std::cerr << name << ": error: " << e.what() << "\n";
    return 1;
  } catch (const CLI::ParseError& e) {
    std::cerr << name << ": error: the site file " << o.site.path << " gives " << e.what() << "\n";
    return 1;
  }
  return 0;
}

// Parses the options, reads the site, takes the real-time settings, opens LCM, makes the node (make(lcm), which
// may fill `ready`), prints the ready line and runs the node on its clock.
template <class Make>
int run_app(CLI::App& app, int argc, char** argv, CommonOptions& o, ReadyInfo& ready, Make&& make) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (const int status = read_site(app, o); status != 0) return status;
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
    // Each setting on its own, so that a refused one names the option that stops asking for it.
    const runtime::RealtimeSettings rs = realtime_settings(o);
    std::vector<std::string> refused[3];  // cpu, SCHED_FIFO, mlockall
    auto apply = [&](runtime::RealtimeSettings one, const char* not_asked, std::vector<std::string>& why_not) {
      why_not = runtime::apply_realtime_settings(one);
      for (const std::string& why : why_not) {
        std::cerr << app.get_name() << ": warning: " << why << " (" << not_asked << " not to ask)\n";
      }
    };
    apply({.cpu = rs.cpu}, "--cpu -1", refused[0]);
    apply({.fifo_priority = rs.fifo_priority}, "--rt-priority 0", refused[1]);
    apply({.lock_memory = rs.lock_memory}, "--no-lock-memory", refused[2]);
    lcm::LCM lcm(o.lcm_url);
    if (!lcm.good()) {
      std::cerr << app.get_name() << ": error: cannot open LCM at " << o.lcm_url << "\n";
      return 1;
    }
    // Every process's heartbeat on RRR_PROCESS: who it is and which software it runs.
    auto node = std::make_unique<runtime::HeartbeatNode>(
        lcm,
        runtime::HeartbeatParams{program_name(app.get_name()), version(), o.lockstep ? "lockstep" : "real",
                                 channels::kProcess, runtime::wall_clock_us},
        make(lcm));
    runtime::install_stop_handlers();
    std::cout << ready_line(app.get_name(), o, ready, rs, refused) << std::endl;  // flushed: a pipe reads it now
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
