#include "rrr/tools/machine_stats.hpp"

#include <dirent.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include <zlib.h>

namespace rrr::tools {
namespace {

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  if (!f) return {};
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

int64_t to_i64(const std::string& s) { return std::strtoll(s.c_str(), nullptr, 10); }

// The value after "key:" on the line that starts with it, or empty.
std::string field(const std::string& text, const char* key) {
  const std::string k = std::string("\n") + key + ":";
  const std::string t = "\n" + text;
  const auto at = t.find(k);
  if (at == std::string::npos) return {};
  auto b = at + k.size();
  while (b < t.size() && (t[b] == ' ' || t[b] == '\t')) ++b;
  const auto e = t.find('\n', b);
  return t.substr(b, e == std::string::npos ? std::string::npos : e - b);
}

std::string read_gz(const char* path) {
  gzFile f = gzopen(path, "rb");
  if (f == nullptr) return {};
  std::string out;
  char buf[16384];
  int n;
  while ((n = gzread(f, buf, sizeof buf)) > 0) out.append(buf, static_cast<size_t>(n));
  gzclose(f);
  return out;
}

}  // namespace

CpuTimes operator-(const CpuTimes& a, const CpuTimes& b) {
  CpuTimes d;
  d.cpu = a.cpu;
  d.user_ms = a.user_ms - b.user_ms;
  d.nice_ms = a.nice_ms - b.nice_ms;
  d.system_ms = a.system_ms - b.system_ms;
  d.idle_ms = a.idle_ms - b.idle_ms;
  d.iowait_ms = a.iowait_ms - b.iowait_ms;
  d.irq_ms = a.irq_ms - b.irq_ms;
  d.softirq_ms = a.softirq_ms - b.softirq_ms;
  d.steal_ms = a.steal_ms - b.steal_ms;
  d.guest_ms = a.guest_ms - b.guest_ms;
  d.guest_nice_ms = a.guest_nice_ms - b.guest_nice_ms;
  return d;
}

std::vector<CpuTimes> parse_proc_stat(const std::string& text, int64_t ticks_per_s) {
  std::vector<CpuTimes> out;
  if (ticks_per_s <= 0) return out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("cpu", 0) != 0) continue;
    std::istringstream ls(line);
    std::string name;
    ls >> name;
    CpuTimes c;
    c.cpu = name == "cpu" ? -1 : std::atoi(name.c_str() + 3);
    int64_t* f[] = {&c.user_ms, &c.nice_ms,  &c.system_ms, &c.idle_ms,  &c.iowait_ms,
                    &c.irq_ms,  &c.softirq_ms, &c.steal_ms, &c.guest_ms, &c.guest_nice_ms};
    for (int64_t* p : f) {
      int64_t ticks = 0;
      if (!(ls >> ticks)) break;  // older kernels have fewer columns
      *p = ticks * 1000 / ticks_per_s;
    }
    out.push_back(c);
  }
  if (!out.empty() && out.front().cpu != -1) out.clear();  // the sum comes first, or the text is not /proc/stat
  return out;
}

std::vector<CpuTimes> read_cpu_times() { return parse_proc_stat(slurp("/proc/stat"), sysconf(_SC_CLK_TCK)); }

VmEvents parse_vmstat(const std::string& text) {
  VmEvents v;
  std::istringstream in(text);
  std::string k;
  int64_t x;
  while (in >> k >> x) {
    if (k == "pgfault") v.pgfault = x;
    if (k == "pgmajfault") v.pgmajfault = x;
  }
  return v;
}

VmEvents read_vmstat() { return parse_vmstat(slurp("/proc/vmstat")); }

TaskCounters operator-(const TaskCounters& b, const TaskCounters& a) {
  TaskCounters d = b;
  d.valid = a.valid && b.valid && a.pid == b.pid && a.start_ticks == b.start_ticks;
  d.minflt = b.minflt - a.minflt;
  d.majflt = b.majflt - a.majflt;
  d.nvcsw = b.nvcsw - a.nvcsw;
  d.nivcsw = b.nivcsw - a.nivcsw;
  d.exec_ns = a.exec_ns >= 0 && b.exec_ns >= 0 ? b.exec_ns - a.exec_ns : -1;
  d.run_delay_ns = a.run_delay_ns >= 0 && b.run_delay_ns >= 0 ? b.run_delay_ns - a.run_delay_ns : -1;
  return d;
}

bool parse_pid_stat(const std::string& text, TaskCounters& t) {
  const auto open = text.find('('), close = text.rfind(')');
  if (open == std::string::npos || close == std::string::npos || close < open) return false;
  t.pid = std::atoi(text.c_str());
  t.comm = text.substr(open + 1, close - open - 1);
  std::istringstream in(text.substr(close + 1));
  std::vector<std::string> f{"", "", ""};  // fields 1-2 (pid, comm) are above; f[k] is field k
  for (std::string s; in >> s;) f.push_back(s);
  if (f.size() <= 41) return false;
  t.minflt = to_i64(f[10]);
  t.majflt = to_i64(f[12]);
  t.threads = std::atoi(f[20].c_str());
  t.start_ticks = to_i64(f[22]);
  t.rt_priority = std::atoi(f[40].c_str());
  t.policy = std::atoi(f[41].c_str());
  return true;
}

void parse_pid_status(const std::string& text, TaskCounters& t) {
  t.cpus_allowed = field(text, "Cpus_allowed_list");
  const std::string lck = field(text, "VmLck");
  t.vmlck_kib = lck.empty() ? -1 : to_i64(lck);
}

void add_thread_status(const std::string& text, TaskCounters& t) {
  t.nvcsw += to_i64(field(text, "voluntary_ctxt_switches"));
  t.nivcsw += to_i64(field(text, "nonvoluntary_ctxt_switches"));
}

void add_thread_schedstat(const std::string& text, TaskCounters& t) {
  std::istringstream in(text);
  int64_t exec = 0, delay = 0;
  if (!(in >> exec >> delay)) return;
  t.exec_ns = (t.exec_ns < 0 ? 0 : t.exec_ns) + exec;
  t.run_delay_ns = (t.run_delay_ns < 0 ? 0 : t.run_delay_ns) + delay;
}

TaskCounters read_task(int pid) {
  TaskCounters t;
  const std::string dir = "/proc/" + std::to_string(pid);
  if (!parse_pid_stat(slurp(dir + "/stat"), t)) return t;
  parse_pid_status(slurp(dir + "/status"), t);
  if (DIR* d = opendir((dir + "/task").c_str())) {
    while (const dirent* e = readdir(d)) {
      if (e->d_name[0] < '0' || e->d_name[0] > '9') continue;
      const std::string td = dir + "/task/" + e->d_name;
      add_thread_status(slurp(td + "/status"), t);
      add_thread_schedstat(slurp(td + "/schedstat"), t);
    }
    closedir(d);
  }
  // The process may have exited between the reads: then its stat is gone, and so is the sample.
  TaskCounters again;
  t.valid = parse_pid_stat(slurp(dir + "/stat"), again) && again.start_ticks == t.start_ticks;
  return t;
}

std::vector<int> pids_named(const std::string& comm) {
  std::vector<int> pids;
  DIR* d = opendir("/proc");
  if (d == nullptr) return pids;
  while (const dirent* e = readdir(d)) {
    if (e->d_name[0] < '0' || e->d_name[0] > '9') continue;
    std::string c = slurp(std::string("/proc/") + e->d_name + "/comm");
    if (!c.empty() && c.back() == '\n') c.pop_back();
    if (!c.empty() && c == comm.substr(0, 15)) pids.push_back(std::atoi(e->d_name));
  }
  closedir(d);
  return pids;
}

std::string policy_name(int policy, int rt_priority) {
  switch (policy) {
    case 0: return "other";
    case 1: return "fifo:" + std::to_string(rt_priority);
    case 2: return "rr:" + std::to_string(rt_priority);
    case 3: return "batch";
    case 5: return "idle";
    case 6: return "deadline";
    default: return "unknown";
  }
}

std::vector<int> parse_cpu_list(const std::string& list) {
  std::vector<int> cpus;
  std::istringstream in(list);
  for (std::string part; std::getline(in, part, ',');) {
    if (part.empty() || part[0] < '0' || part[0] > '9') continue;
    const auto dash = part.find('-');
    const int lo = std::atoi(part.c_str());
    const int hi = dash == std::string::npos ? lo : std::atoi(part.c_str() + dash + 1);
    for (int c = lo; c <= hi && c - lo < 4096; ++c) cpus.push_back(c);
  }
  return cpus;
}

KernelInfo read_kernel_info() {
  KernelInfo k;
  utsname u{};
  if (uname(&u) == 0) {
    k.release = u.release;
    k.version = u.version;
    k.machine = u.machine;
  }
  k.cpus_online = static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN));
  k.preempt_dynamic = k.version.find("PREEMPT_DYNAMIC") != std::string::npos;
  std::string rt = slurp("/sys/kernel/realtime");
  k.realtime = rt.rfind("1", 0) == 0 || k.version.find("PREEMPT_RT") != std::string::npos;

  std::string config = slurp("/boot/config-" + k.release);
  if (!config.empty()) {
    k.config = "/boot/config-" + k.release;
  } else if (!(config = read_gz("/proc/config.gz")).empty()) {
    k.config = "/proc/config.gz";
  }
  auto set = [&](const char* opt) { return config.find(std::string("\n") + opt + "=y") != std::string::npos; };
  if (const auto at = config.find("\nCONFIG_HZ="); at != std::string::npos) k.hz = std::atoi(config.c_str() + at + 11);

  if (k.realtime) {
    k.preempt = "rt";
    k.preempt_source = rt.empty() ? "uname -v" : "/sys/kernel/realtime";
    return k;
  }
  // debugfs names every model and brackets the one in force: "none voluntary (full) lazy".
  const std::string dbg = slurp("/sys/kernel/debug/sched/preempt");
  if (const auto o = dbg.find('('), c = dbg.find(')'); o != std::string::npos && c != std::string::npos && c > o) {
    k.preempt = dbg.substr(o + 1, c - o - 1);
    k.preempt_source = "/sys/kernel/debug/sched/preempt";
    return k;
  }
  if (k.preempt_dynamic) {
    const std::string cmdline = slurp("/proc/cmdline");
    if (const auto at = cmdline.find("preempt="); at != std::string::npos) {
      const auto e = cmdline.find_first_of(" \n", at);
      k.preempt = cmdline.substr(at + 8, e == std::string::npos ? std::string::npos : e - at - 8);
      k.preempt_source = "preempt= on the kernel command line";
      return k;
    }
  }
  const char* from = k.preempt_dynamic ? "the build's default (PREEMPT_DYNAMIC, no preempt= on the command line), "
                                       : "the build, ";
  if (set("CONFIG_PREEMPT_NONE")) k.preempt = "none";
  if (set("CONFIG_PREEMPT_VOLUNTARY")) k.preempt = "voluntary";
  if (set("CONFIG_PREEMPT")) k.preempt = "full";
  if (set("CONFIG_PREEMPT_LAZY")) k.preempt = "lazy";
  if (k.preempt != "unknown") {
    k.preempt_source = from + k.config;
  } else if (k.version.find(" PREEMPT ") != std::string::npos) {
    k.preempt = "full";
    k.preempt_source = "uname -v";
  }
  return k;
}

}  // namespace rrr::tools
