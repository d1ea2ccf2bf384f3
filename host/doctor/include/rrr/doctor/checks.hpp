// The judgments of `rrr doctor`: each check's verdict, figure and what to do, as pure functions
// of the figures gathered (doctor.hpp gathers them). No I/O, no clock: the tests give the
// figures, and a failing judgment is checked as such.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace rrr::doctor {

enum class Verdict { ok, warn, fail };

// One line of the report: "ok|FAIL|warn  <name>: <figure>", and on FAIL or warn
// "  -> <todo>".
struct Check {
  Verdict verdict = Verdict::ok;
  std::string name, figure, todo;
};
std::string format_check(const Check& c);
bool any_failed(const std::vector<Check>& checks);

// ---- the bus: the multicast route and the socket buffers -------------------------------------
// What the kernel answers for the group of the LCM URL: the source address it would send from and
// the interface that has it ("" when none matched), or the error (no route: ENETUNREACH).
struct RouteLookup {
  std::string group;       // e.g. 239.255.76.67
  bool routed = false;
  std::string source, interface, error;
  bool ttl0 = true;        // the URL keeps packets on this host
};
Check judge_route(const RouteLookup& r);

// LCM's multicast set-up page: 2 MiB of kernel buffer, so that a descheduled reader loses nothing
// of the 2,000 packets/s of the servo channels (docs/two-machines.md). A GigE camera's stream
// socket asks for its own (acquisition socket_buffer_bytes), which the kernel caps at rmem_max.
inline constexpr int64_t kLcmBufferBytes = 2 * 1024 * 1024;
Check judge_socket_buffers(int64_t rmem_max, int64_t wmem_max, int64_t camera_buffer_bytes = 0);

// ---- real-time limits ------------------------------------------------------------------------
// What one process asks for by default (host/apps/app_common.hpp's RealtimeDefaults).
struct RealtimeNeed {
  std::string process;     // "rrr-controller"
  int rt_priority = 0;     // SCHED_FIFO priority (0: none)
  bool lock_memory = false;
};
// Limits as a process gets them. memlock_bytes < 0: unlimited.
struct Limits {
  int64_t rtprio = 0;
  int64_t memlock_bytes = 0;
  bool cap_sys_nice = false, cap_ipc_lock = false;
};
// The limits of this shell (what a process started from it gets): `fatal` false turns a shortfall
// into a warning (the services run with their units' limits instead).
Check judge_shell_limits(const Limits& l, const std::vector<RealtimeNeed>& needs, bool fatal);
// What an installed unit grants (LimitRTPRIO, LimitMEMLOCK: "" when the unit sets none).
struct UnitGrant {
  std::string unit;        // "rrr-controller.service"
  std::string rtprio, memlock, cpu_affinity;
};
Check judge_unit_grant(const UnitGrant& g, const RealtimeNeed& need, int cpu);

// ---- processes on the bus --------------------------------------------------------------------
// What the doctor saw of one process while it listened. Times are the doctor's wall clock, us.
struct Seen {
  // The heartbeat (RRR_PROCESS).
  int64_t heartbeats = 0;
  int64_t last_heartbeat_us = 0;
  std::string version, hostname, clock;
  int64_t pid = 0, started_utime = 0;
  std::optional<int64_t> min_offset_us;  // lower envelope of (receive time - its utime)
  // Its own status message.
  int64_t statuses = 0;
  int64_t last_status_us = 0;
  std::optional<int64_t> boot_id;
  std::string state;                      // what the status says: state and reason
  bool unhealthy = false;                 // the status says it cannot work (camera lost, fault)
};
struct ProcessRole {
  std::string process;        // heartbeat name, "rrr-controller"
  std::string status_channel; // its own status, "RRR_STATUS"
  int64_t status_period_us;   // the rate it is published at
};
// `listened_us`: how long the doctor listened; `own_version`: rrr::version() of the doctor.
Check judge_process(const ProcessRole& role, const Seen& s, int64_t now_us, int64_t listened_us,
                    const std::string& own_version);

// ---- clocks ----------------------------------------------------------------------------------
struct ClockSample {
  std::string process;
  int64_t offset_us;  // lower envelope of (doctor's receive time - its wall-clock stamp)
};
// Each process's clock against the reference's (the controller's, else the doctor's: offset 0):
// beyond `max_age_us` (ControllerParams::meas_max_age_us) the gate refuses every pose as stale or
// holds it; beyond 1 ms a warning (docs/two-machines.md: keep every machine within 1 ms).
inline constexpr int64_t kClockWarnUs = 1000;
Check judge_clocks(const std::vector<ClockSample>& samples, const std::string& reference, int64_t max_age_us);

// "0.4 s", "12 ms": an age or a span for a figure.
std::string format_duration_us(int64_t us);

}  // namespace rrr::doctor
