#include "rrr/doctor/checks.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>

namespace rrr::doctor {

namespace {

Check make(Verdict v, std::string name, std::string figure, std::string todo = {}) {
  return Check{v, std::move(name), std::move(figure), std::move(todo)};
}

std::string bytes_text(int64_t b) {
  if (b < 0) return "unlimited";
  if (b >= 1024 * 1024 && b % (1024 * 1024) == 0) return std::to_string(b / (1024 * 1024)) + " MiB";
  if (b >= 1024 && b % 1024 == 0) return std::to_string(b / 1024) + " KiB";
  return std::to_string(b) + " bytes";
}

// A clock's offset (receive time - its stamp) as its lead: "-200.0 ms" when it is behind.
std::string lead_text(int64_t offset_us) {
  return (offset_us >= 0 ? "-" : "+") + format_duration_us(std::llabs(offset_us));
}

}  // namespace

std::string format_check(const Check& c) {
  const char* word = c.verdict == Verdict::ok ? "ok  " : c.verdict == Verdict::warn ? "warn" : "FAIL";
  std::string line = std::string(word) + "  " + c.name + ": " + c.figure + "\n";
  if (c.verdict != Verdict::ok && !c.todo.empty()) line += "  -> " + c.todo + "\n";
  return line;
}

bool any_failed(const std::vector<Check>& checks) {
  return std::any_of(checks.begin(), checks.end(), [](const Check& c) { return c.verdict == Verdict::fail; });
}

std::string format_duration_us(int64_t us) {
  char buf[32];
  const double a = static_cast<double>(std::llabs(us));
  if (a < 1000) std::snprintf(buf, sizeof buf, "%lld us", static_cast<long long>(us));
  else if (a < 1e6) std::snprintf(buf, sizeof buf, "%.1f ms", static_cast<double>(us) / 1e3);
  else std::snprintf(buf, sizeof buf, "%.1f s", static_cast<double>(us) / 1e6);
  return buf;
}

Check judge_route(const RouteLookup& r) {
  const std::string name = "multicast route";
  if (!r.routed) {
    return make(Verdict::fail, name, "no route to " + r.group + " (" + r.error + "): LCM cannot send",
                "add one on the stage's interface: ip route add 224.0.0.0/4 dev lo (this host only; the "
                "NIC of the stage network for two machines, docs/two-machines.md)");
  }
  std::string figure = r.group + " goes out on " + (r.interface.empty() ? "an unknown interface" : r.interface);
  if (r.source != "0.0.0.0" && !r.source.empty()) figure += " (source " + r.source + ")";
  if (!r.ttl0) {
    return make(Verdict::warn, name, figure + "; the URL has no ttl=0: packets may leave this host",
                "add ?ttl=0 to the LCM URL unless the processes run on two machines");
  }
  return make(Verdict::ok, name, figure);
}

Check judge_socket_buffers(int64_t rmem_max, int64_t wmem_max, int64_t camera_buffer_bytes) {
  const std::string name = "socket buffers";
  std::string figure = "rmem_max " + bytes_text(rmem_max) + ", wmem_max " + bytes_text(wmem_max) + " (LCM needs " +
                       bytes_text(kLcmBufferBytes);
  if (camera_buffer_bytes > 0) figure += ", the camera's stream " + bytes_text(camera_buffer_bytes);
  figure += ")";
  const int64_t need_r = std::max(kLcmBufferBytes, camera_buffer_bytes);
  if (rmem_max < need_r || wmem_max < kLcmBufferBytes) {
    return make(Verdict::warn, name, figure,
                "sysctl -w net.core.rmem_max=" + std::to_string(need_r) + " net.core.wmem_max=" +
                    std::to_string(kLcmBufferBytes) + " (and in /etc/sysctl.d/); else bursts are dropped");
  }
  return make(Verdict::ok, name, figure);
}

Check judge_shell_limits(const Limits& l, const std::vector<RealtimeNeed>& needs, bool fatal) {
  const std::string name = "real-time limits here";
  std::string figure = "RLIMIT_RTPRIO " + std::to_string(l.rtprio) + (l.cap_sys_nice ? " (CAP_SYS_NICE)" : "") +
                       ", RLIMIT_MEMLOCK " + bytes_text(l.memlock_bytes) + (l.cap_ipc_lock ? " (CAP_IPC_LOCK)" : "");
  std::string short_of;
  for (const RealtimeNeed& n : needs) {
    const bool fifo = n.rt_priority == 0 || l.cap_sys_nice || l.rtprio >= n.rt_priority;
    const bool lock = !n.lock_memory || l.cap_ipc_lock || l.memlock_bytes < 0;
    if (fifo && lock) continue;
    short_of += std::string(short_of.empty() ? "" : ", ") + n.process + " needs" +
                (fifo ? "" : " SCHED_FIFO " + std::to_string(n.rt_priority)) + (fifo || lock ? "" : " and") +
                (lock ? "" : std::string(" unlimited memlock"));
  }
  if (short_of.empty()) return make(Verdict::ok, name, figure + ": enough for every process's defaults");
  return make(fatal ? Verdict::fail : Verdict::warn, name, figure + ": " + short_of,
              fatal ? "start the processes from the systemd units (they grant the limits: docs/services.md), or "
                      "raise them for this user (/etc/security/limits.d: rtprio 30, memlock unlimited)"
                    : "only processes started by hand from here are refused; the services get their units' limits");
}

Check judge_unit_grant(const UnitGrant& g, const RealtimeNeed& need, int cpu) {
  const std::string name = "real-time limits of " + g.unit;
  auto shown = [](const std::string& v) { return v.empty() ? std::string("(none)") : v; };
  const std::string figure = "LimitRTPRIO " + shown(g.rtprio) + ", LimitMEMLOCK " + shown(g.memlock) +
                             ", CPUAffinity " + shown(g.cpu_affinity);
  std::string wrong;
  const long rtprio = g.rtprio.empty() ? 0 : std::strtol(g.rtprio.c_str(), nullptr, 10);
  if (rtprio < need.rt_priority) wrong += "; " + need.process + " runs SCHED_FIFO " + std::to_string(need.rt_priority);
  if (need.lock_memory && g.memlock != "infinity") wrong += "; mlockall needs LimitMEMLOCK=infinity";
  if (cpu >= 0 && !g.cpu_affinity.empty() && g.cpu_affinity != std::to_string(cpu)) {
    wrong += "; it pins itself to CPU " + std::to_string(cpu);
  }
  if (wrong.empty()) return make(Verdict::ok, name, figure);
  return make(Verdict::fail, name, figure + wrong,
              "reinstall the package's unit, or fix the drop-in: systemctl cat " + g.unit);
}

Check judge_process(const ProcessRole& role, const Seen& s, int64_t now_us, int64_t listened_us,
                    const std::string& own_version) {
  const std::string name = role.process;
  if (s.heartbeats == 0 && s.statuses == 0) {
    return make(Verdict::fail, name,
                "not on the bus: no " + std::string("RRR_PROCESS heartbeat nor ") + role.status_channel + " in " +
                    format_duration_us(listened_us),
                "start it: systemctl start " + role.process + ".service (journalctl -u " + role.process +
                    " says why it stopped), or check the LCM URL");
  }
  std::string figure;
  if (s.heartbeats > 0) {
    figure = (s.version.empty() ? "version unknown" : s.version) + ", pid " + std::to_string(s.pid) +
             (s.hostname.empty() ? "" : " on " + s.hostname) + ", heartbeat " +
             format_duration_us(now_us - s.last_heartbeat_us) + " ago" +
             (s.min_offset_us ? ", clock " + lead_text(*s.min_offset_us) + " from this host's" : "");
  } else {
    figure = "no heartbeat on RRR_PROCESS";
  }
  if (s.statuses > 0) {
    figure += "; " + role.status_channel + " " + format_duration_us(now_us - s.last_status_us) + " ago" +
              (s.boot_id ? ", boot id " + std::to_string(*s.boot_id) : "") + (s.state.empty() ? "" : ", " + s.state);
  } else {
    figure += "; no " + role.status_channel;
  }
  if (s.statuses == 0) {
    return make(Verdict::fail, name, figure,
                "it runs but publishes no " + role.status_channel + ": journalctl -u " + role.process);
  }
  if (s.unhealthy) {
    return make(Verdict::fail, name, figure, "its status says why; journalctl -u " + role.process);
  }
  // Three periods without a status (and never less than half a second): it stalls.
  const int64_t stale_us = std::max<int64_t>(3 * role.status_period_us, 500000);
  if (now_us - s.last_status_us > stale_us) {
    return make(Verdict::warn, name, figure + " (published every " + format_duration_us(role.status_period_us) + ")",
                "it stalls or stopped: journalctl -u " + role.process);
  }
  if (s.heartbeats == 0) {
    return make(Verdict::warn, name, figure, "an older version without the heartbeat: upgrade it");
  }
  if (s.version != own_version) {
    return make(Verdict::warn, name, figure + " (this rrr is " + own_version + ")",
                "restart it on the installed version: systemctl restart " + role.process + ".service");
  }
  return make(Verdict::ok, name, figure);
}

Check judge_clocks(const std::vector<ClockSample>& samples, const std::string& reference, int64_t max_age_us) {
  const std::string name = "clocks";
  if (samples.empty()) {
    return make(Verdict::warn, name, "no heartbeat on the real clock to compare", "start the processes");
  }
  int64_t ref = 0;
  for (const ClockSample& s : samples) {
    if (s.process == reference) ref = s.offset_us;
  }
  const bool have_ref = std::any_of(samples.begin(), samples.end(),
                                    [&](const ClockSample& s) { return s.process == reference; });
  std::string figure;
  int64_t worst = 0;
  for (const ClockSample& s : samples) {
    if (have_ref && s.process == reference) continue;
    // Positive: its clock behind the reference's (its stamps look older).
    const int64_t d = s.offset_us - ref;
    worst = std::max<int64_t>(worst, std::llabs(d));
    figure += std::string(figure.empty() ? "" : ", ") + s.process + " " + lead_text(d);
  }
  figure = (figure.empty() ? std::string("only ") + reference : figure) + " against " +
           (have_ref ? reference : std::string("this host")) + " (the gate refuses poses beyond " +
           format_duration_us(max_age_us) + ": meas_max_age_us)";
  if (worst > max_age_us) {
    return make(Verdict::fail, name, figure,
                "synchronise the clocks (chrony or ptp4l/phc2sys, docs/two-machines.md): the controller refuses "
                "every pose as stale or holds it");
  }
  if (worst > kClockWarnUs) {
    return make(Verdict::warn, name, figure, "keep every machine within 1 ms of the controller: chrony or PTP");
  }
  return make(Verdict::ok, name, figure);
}

}  // namespace rrr::doctor
