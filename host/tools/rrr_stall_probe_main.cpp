// rrr-stall-probe: how late this machine wakes a thread, and why. Like cyclictest, threads wake
// every --period-us at absolute deadlines (clock_nanosleep TIMER_ABSTIME on CLOCK_MONOTONIC)
// and the lateness of each wake-up is recorded; over the same interval it samples the steal and
// other CPU times (/proc/stat), the machine's page faults (/proc/vmstat), its own faults and
// switches (getrusage) and run delay (schedstat), and those of the processes it is told to watch
// (--pid, --comm), and it names the kernel's preemption model. Options that need a right
// (--rt-priority, --lock-memory, --cpus) fall back with a warning.
//
// Output: lines "stall-probe: KIND key=value ..." (values without spaces, except version= and
// preempt_source=, which are quoted and come last), in this order:
//   kernel    release machine cpus_online preempt preempt_dynamic realtime hz config version preempt_source
//   settings  period_us duration_s wake_threads rt_priority lock_memory sample_ms
//   warning   one per refused setting (free text)
//   wakeup    thread cpu sched n missed covered_us p50_us p99_us p999_us max_us mean_us over_period
//             run_delay_us exec_us nvcsw nivcsw minflt majflt (the thread's own, over its run)
//   hist      thread, then EDGE:COUNT,... (upper edges in us, the last "inf"; counts sum to n)
//   cpu       cpu (all or N) interval_ms user_ms nice_ms system_ms idle_ms iowait_ms irq_ms softirq_ms
//             steal_ms guest_ms total_ms steal_pct       (one for all CPUs, then one per CPU)
//   vmstat    interval_ms pgfault pgmajfault             (the machine's, over the interval)
//   self      minflt majflt nvcsw nivcsw (getrusage) run_delay_us exec_us threads (schedstat)
//   task      name pid comm observed_ms minflt majflt nvcsw nivcsw run_delay_us exec_us threads sched
//             cpus vmlck_kib                             (each watched process, over the time seen)
//   late      thread cpu at_us late_us run_delay_us cause, then ": " and why (the worst wake-ups
//             over --report-over-us, worst first; stall_monitor.hpp's explain_wake)
//   summary   wakeups p99_us p999_us max_us over_period steal_ms steal_pct pgmajfault over_report (wake-ups later
//             than --report-over-us; the late lines are the worst --max-reports of them)
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "rrr/version.hpp"
#include "rrr/tools/machine_stats.hpp"
#include "rrr/tools/stall_monitor.hpp"

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

using rrr::tools::CpuTimes;
using rrr::tools::TaskCounters;

long long ll(int64_t v) { return static_cast<long long>(v); }
const char* yes(bool b) { return b ? "yes" : "no"; }
int64_t us_or_unknown(int64_t ns) { return ns < 0 ? -1 : ns / 1000; }

void print_cpu(const CpuTimes& c, int64_t interval_ms) {
  const int64_t total = c.total_ms();
  std::printf("stall-probe: cpu cpu=%s interval_ms=%lld user_ms=%lld nice_ms=%lld system_ms=%lld idle_ms=%lld "
              "iowait_ms=%lld irq_ms=%lld softirq_ms=%lld steal_ms=%lld guest_ms=%lld total_ms=%lld steal_pct=%.2f\n",
              c.cpu < 0 ? "all" : std::to_string(c.cpu).c_str(), ll(interval_ms), ll(c.user_ms), ll(c.nice_ms),
              ll(c.system_ms), ll(c.idle_ms), ll(c.iowait_ms), ll(c.irq_ms), ll(c.softirq_ms), ll(c.steal_ms),
              ll(c.guest_ms), ll(total), total > 0 ? 100.0 * static_cast<double>(c.steal_ms) / static_cast<double>(total) : 0.0);
}

struct ProbeOptions {
  double duration_s = 10;
  int64_t period_us = 1000, sample_ms = 100, report_over_us = 2000;
  int rt_priority = 0, max_reports = 20;
  bool lock_memory = false;
  std::string cpus_arg;
  std::vector<int> pids;
  std::vector<std::string> comms;
};

void add_options(CLI::App& app, ProbeOptions& o) {
  app.add_option("--duration", o.duration_s, "Seconds to run (0: until SIGINT or SIGTERM)")->capture_default_str();
  app.add_option("--period-us", o.period_us, "Wake-up period")->capture_default_str()->check(CLI::Range(100, 1000000));
  app.add_option("--cpus", o.cpus_arg, "One wake thread pinned to each of these CPUs (\"all\", or a list: 0,1 or 0-1); "
                                       "default: one thread, not pinned");
  app.add_option("--rt-priority", o.rt_priority, "Wake threads under SCHED_FIFO at this priority (0: SCHED_OTHER)")
      ->capture_default_str()
      ->check(CLI::Range(0, 99));
  app.add_flag("--lock-memory", o.lock_memory, "mlockall before starting");
  app.add_option("--pid", o.pids, "Also watch this process (faults, switches, run delay)");
  app.add_option("--comm", o.comms, "Also watch every process of this name, as it appears (e.g. rrr-controller)");
  app.add_option("--sample-ms", o.sample_ms, "Sampling period of the machine's figures")
      ->capture_default_str()
      ->check(CLI::Range(10, 10000));
  app.add_option("--report-over-us", o.report_over_us, "Report wake-ups later than this, with the figures around each")
      ->capture_default_str();
  app.add_option("--max-reports", o.max_reports, "At most this many such reports (the worst)")->capture_default_str();
}

// The CPUs of --cpus: "all" is this process's affinity; empty: one unpinned thread. False if a
// list names no CPU.
bool wake_cpus(const std::string& cpus_arg, std::vector<int>& cpus) {
  if (cpus_arg == "all") {
    cpu_set_t set;
    CPU_ZERO(&set);
    if (sched_getaffinity(0, sizeof set, &set) == 0) {
      for (int c = 0; c < CPU_SETSIZE; ++c) {
        if (CPU_ISSET(c, &set)) cpus.push_back(c);
      }
    }
  } else if (!cpus_arg.empty()) {
    cpus = rrr::tools::parse_cpu_list(cpus_arg);
    if (cpus.empty()) return false;
  }
  return true;
}

rrr::tools::MonitorOptions monitor_options(const ProbeOptions& o) {
  rrr::tools::MonitorOptions mo;
  mo.period_us = o.period_us;
  mo.fifo_priority = o.rt_priority;
  mo.sample_period_us = o.sample_ms * 1000;
  mo.expected_duration_us = o.duration_s > 0 ? static_cast<int64_t>(o.duration_s * 1e6) : 600000000;
  mo.event_threshold_us = std::min<int64_t>(o.report_over_us, 200);
  return mo;
}

void print_kernel_and_settings(const ProbeOptions& o, const rrr::tools::MonitorOptions& mo) {
  const rrr::tools::KernelInfo k = rrr::tools::read_kernel_info();
  std::printf("stall-probe: kernel release=%s machine=%s cpus_online=%d preempt=%s preempt_dynamic=%s realtime=%s "
              "hz=%d config=%s version=\"%s\" preempt_source=\"%s\"\n",
              k.release.c_str(), k.machine.c_str(), k.cpus_online, k.preempt.c_str(), yes(k.preempt_dynamic),
              yes(k.realtime), k.hz, k.config.empty() ? "none" : k.config.c_str(), k.version.c_str(),
              k.preempt_source.c_str());
  std::printf("stall-probe: settings period_us=%lld duration_s=%g wake_threads=%zu rt_priority=%d lock_memory=%s "
              "sample_ms=%lld\n",
              ll(o.period_us), o.duration_s, mo.cpus.empty() ? size_t{1} : mo.cpus.size(), o.rt_priority,
              yes(o.lock_memory), ll(o.sample_ms));
}

// Starts the monitor, waits out --duration (or a signal), stops it. `self` is the probe's own
// task index; ru0, ru1 its getrusage around the run.
void run_monitor(rrr::tools::StallMonitor& mon, const ProbeOptions& o, int& self, rusage& ru0, rusage& ru1) {
  self = mon.watch("self", static_cast<int>(getpid()));
  for (const int pid : o.pids) mon.watch("pid", pid);
  for (const std::string& c : o.comms) mon.watch_named(c);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  getrusage(RUSAGE_SELF, &ru0);
  for (const std::string& why : mon.start()) std::printf("stall-probe: warning: %s\n", why.c_str());
  std::printf("stall-probe: started t_us=%lld\n", ll(mon.started_us()));
  std::fflush(stdout);
  const auto t_end =
      std::chrono::steady_clock::now() + std::chrono::microseconds(static_cast<int64_t>(o.duration_s * 1e6));
  while (!g_stop && (o.duration_s <= 0 || std::chrono::steady_clock::now() < t_end)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  mon.stop();
  getrusage(RUSAGE_SELF, &ru1);
}

// The wakeup and hist lines of each wake thread; every lateness goes into `all`. Returns the
// wake-ups later than one period, over all threads.
int64_t print_wakeups(const rrr::tools::StallMonitor& mon, int64_t period_us, std::vector<uint32_t>& all) {
  const auto& wt = mon.wake_threads();
  int64_t over_period_all = 0;
  for (size_t i = 0; i < wt.size(); ++i) {
    const auto& w = wt[i];
    const rrr::tools::LatencySummary s = rrr::tools::summarize(w.late_ns);
    const int64_t over = std::count_if(w.late_ns.begin(), w.late_ns.end(),
                                       [&](uint32_t v) { return static_cast<int64_t>(v) > period_us * 1000; });
    over_period_all += over;
    all.insert(all.end(), w.late_ns.begin(), w.late_ns.end());
    std::printf("stall-probe: wakeup thread=%zu cpu=%d sched=%s n=%lld missed=%lld covered_us=%lld p50_us=%.1f "
                "p99_us=%.1f p999_us=%.1f max_us=%.1f mean_us=%.1f over_period=%lld run_delay_us=%lld exec_us=%lld "
                "nvcsw=%lld nivcsw=%lld minflt=%lld majflt=%lld\n",
                i, w.cpu, w.sched.c_str(), ll(s.n), ll(w.missed_periods),
                ll(w.last_deadline_us - w.first_deadline_us + period_us), static_cast<double>(s.p50_ns) * 1e-3,
                static_cast<double>(s.p99_ns) * 1e-3, static_cast<double>(s.p999_ns) * 1e-3,
                static_cast<double>(s.max_ns) * 1e-3, static_cast<double>(s.mean_ns) * 1e-3, ll(over),
                ll(us_or_unknown(w.run_delay_ns)), ll(us_or_unknown(w.exec_ns)), ll(w.nvcsw), ll(w.nivcsw),
                ll(w.minflt), ll(w.majflt));
    std::printf("stall-probe: hist thread=%zu ", i);
    for (int b = 0; b < rrr::tools::kWakeHistBuckets; ++b) {
      if (b < rrr::tools::kWakeHistBuckets - 1) {
        std::printf("%s%lld:%lld", b ? "," : "", ll(rrr::tools::kWakeHistEdgesUs[b]), ll(s.hist[b]));
      } else {
        std::printf(",inf:%lld\n", ll(s.hist[b]));
      }
    }
  }
  return over_period_all;
}

// The cpu, vmstat and self lines: the machine and the probe over the whole run.
void print_machine(const rrr::tools::Window& whole, int self, const rusage& ru0, const rusage& ru1) {
  const int64_t interval_ms = (whole.sampled_to_us - whole.sampled_from_us) / 1000;
  for (const CpuTimes& c : whole.cpu) print_cpu(c, interval_ms);
  std::printf("stall-probe: vmstat interval_ms=%lld pgfault=%lld pgmajfault=%lld\n", ll(interval_ms),
              ll(whole.vm.pgfault), ll(whole.vm.pgmajfault));
  const TaskCounters& me = whole.tasks[static_cast<size_t>(self)];
  std::printf("stall-probe: self minflt=%ld majflt=%ld nvcsw=%ld nivcsw=%ld run_delay_us=%lld exec_us=%lld threads=%d\n",
              ru1.ru_minflt - ru0.ru_minflt, ru1.ru_majflt - ru0.ru_majflt, ru1.ru_nvcsw - ru0.ru_nvcsw,
              ru1.ru_nivcsw - ru0.ru_nivcsw, ll(us_or_unknown(me.valid ? me.run_delay_ns : -1)),
              ll(us_or_unknown(me.valid ? me.exec_ns : -1)), me.threads);
}

// The task lines: each watched process over the samples in which it was the same process.
void print_tasks(const rrr::tools::StallMonitor& mon, int self) {
  const auto& samples = mon.samples();
  const std::vector<std::string> names = mon.task_names();
  for (size_t t = 0; t < names.size(); ++t) {
    if (static_cast<int>(t) == self) continue;
    const TaskCounters* first = nullptr;
    const TaskCounters* last = nullptr;
    int64_t t_first = 0, t_last = 0;
    for (const auto& s : samples) {
      if (t >= s.tasks.size() || !s.tasks[t].valid) continue;
      if (first != nullptr && s.tasks[t].start_ticks != first->start_ticks) break;
      if (first == nullptr) {
        first = &s.tasks[t];
        t_first = s.t_us;
      }
      last = &s.tasks[t];
      t_last = s.t_us;
    }
    if (first == nullptr) {
      std::printf("stall-probe: task name=%s pid=- comm=- observed_ms=0 (never read)\n", names[t].c_str());
      continue;
    }
    const TaskCounters d = *last - *first;
    std::printf("stall-probe: task name=%s pid=%d comm=%s observed_ms=%lld minflt=%lld majflt=%lld nvcsw=%lld "
                "nivcsw=%lld run_delay_us=%lld exec_us=%lld threads=%d sched=%s cpus=%s vmlck_kib=%lld\n",
                names[t].c_str(), last->pid, last->comm.c_str(), ll((t_last - t_first) / 1000), ll(d.minflt),
                ll(d.majflt), ll(d.nvcsw), ll(d.nivcsw), ll(us_or_unknown(d.run_delay_ns)),
                ll(us_or_unknown(d.exec_ns)), last->threads, rrr::tools::policy_name(last->policy, last->rt_priority).c_str(),
                last->cpus_allowed.empty() ? "-" : last->cpus_allowed.c_str(), ll(last->vmlck_kib));
  }
}

// The late lines: the worst wake-ups over --report-over-us, each beside the figures of the
// samples around it, at most --max-reports. Returns how many were over --report-over-us.
size_t print_worst_wakeups(const rrr::tools::StallMonitor& mon, const ProbeOptions& o) {
  struct Late {
    size_t thread;
    rrr::tools::WakeEvent e;
  };
  const auto& wt = mon.wake_threads();
  std::vector<Late> late;
  for (size_t i = 0; i < wt.size(); ++i) {
    for (const auto& e : wt[i].events) {
      if (e.late_us > o.report_over_us) late.push_back({i, e});
    }
  }
  std::sort(late.begin(), late.end(), [](const Late& a, const Late& b) { return a.e.late_us > b.e.late_us; });
  const size_t reported = std::min(late.size(), static_cast<size_t>(std::max(o.max_reports, 0)));
  for (size_t r = 0; r < reported; ++r) {
    const Late& l = late[r];
    const int cpu = wt[l.thread].cpu;
    const rrr::tools::Window w = mon.window(l.e.t_us - l.e.late_us, l.e.t_us);
    const auto ex = rrr::tools::explain_wake(l.e, w, cpu);
    std::printf("stall-probe: late thread=%zu cpu=%d at_us=%lld late_us=%lld run_delay_us=%lld cause=%s: %s\n",
                l.thread, cpu, ll(l.e.t_us), ll(l.e.late_us), ll(l.e.run_delay_us), rrr::tools::cause_name(ex.cause),
                ex.text.c_str());
  }
  return late.size();
}

void print_summary(const std::vector<uint32_t>& all, int64_t over_period_all, const rrr::tools::Window& whole,
                   size_t over_report) {
  const rrr::tools::LatencySummary sa = rrr::tools::summarize(all);
  const CpuTimes total = whole.cpu.empty() ? CpuTimes{} : whole.cpu.front();
  std::printf("stall-probe: summary wakeups=%lld p99_us=%.1f p999_us=%.1f max_us=%.1f over_period=%lld steal_ms=%lld "
              "steal_pct=%.2f pgmajfault=%lld over_report=%zu\n",
              ll(sa.n), static_cast<double>(sa.p99_ns) * 1e-3, static_cast<double>(sa.p999_ns) * 1e-3,
              static_cast<double>(sa.max_ns) * 1e-3, ll(over_period_all), ll(total.steal_ms),
              total.total_ms() > 0 ? 100.0 * static_cast<double>(total.steal_ms) / static_cast<double>(total.total_ms()) : 0.0,
              ll(whole.vm.pgmajfault), over_report);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rrr-stall-probe: wake-up latency of this machine beside steal time, page faults and run delay"};
  ProbeOptions o;
  add_options(app, o);
  app.set_version_flag("--version", [&app] { return rrr::version_line(app.get_name()); });
  CLI11_PARSE(app, argc, argv);

  rrr::tools::MonitorOptions mo = monitor_options(o);
  if (!wake_cpus(o.cpus_arg, mo.cpus)) {
    std::fprintf(stderr, "rrr-stall-probe: error: --cpus '%s' names no CPU\n", o.cpus_arg.c_str());
    return 1;
  }
  print_kernel_and_settings(o, mo);
  if (o.lock_memory && mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    std::printf("stall-probe: warning: cannot lock memory (mlockall: %s); running unlocked\n", std::strerror(errno));
  }

  rrr::tools::StallMonitor mon(mo);
  int self = -1;
  rusage ru0{}, ru1{};
  run_monitor(mon, o, self, ru0, ru1);

  std::vector<uint32_t> all;
  const int64_t over_period_all = print_wakeups(mon, o.period_us, all);
  const rrr::tools::Window whole = mon.window(mon.started_us(), mon.stopped_us());
  print_machine(whole, self, ru0, ru1);
  print_tasks(mon, self);
  const size_t over_report = print_worst_wakeups(mon, o);
  print_summary(all, over_period_all, whole, over_report);
  return 0;
}
