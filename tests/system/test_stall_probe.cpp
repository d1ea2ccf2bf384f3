// rrr-stall-probe's report parses and its figures agree with each other and with what this test
// makes happen while it runs: two child processes pinned to CPU 0 spin for a second each at once
// (each must show at least 250 ms of run delay and an involuntary switch), and one of them first
// touches 64 MiB of fresh memory without huge pages (at least 16,384 minor faults of 4 KiB, and
// the machine's pgfault at least as many); a third is found by its name. Not a test of how fast the machine is: no bound on
// the wake-up latency itself.
#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/utsname.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace {

using Fields = std::map<std::string, std::string>;

struct Line {
  std::string kind;
  Fields f;
  std::string rest;  // after ": " (late lines), or the whole text (warnings)
};

// "stall-probe: KIND k=v k="v w" ...[: text]"
bool parse_line(const std::string& s, Line& l) {
  static const std::string prefix = "stall-probe: ";
  if (s.rfind(prefix, 0) != 0) return false;
  size_t i = prefix.size();
  const size_t sp = s.find(' ', i);
  l.kind = s.substr(i, sp == std::string::npos ? std::string::npos : sp - i);
  if (!l.kind.empty() && l.kind.back() == ':') l.kind.pop_back();  // "warning: text"
  if (sp == std::string::npos) return true;
  i = sp + 1;
  l.rest = s.substr(i);
  if (l.kind == "warning") return true;
  while (i < s.size()) {
    if (s[i] == ' ') {
      ++i;
      continue;
    }
    const size_t eq = s.find('=', i);
    const size_t next_sp = s.find(' ', i);
    if (eq == std::string::npos || (next_sp != std::string::npos && next_sp < eq)) break;
    const std::string key = s.substr(i, eq - i);
    std::string val;
    if (eq + 1 < s.size() && s[eq + 1] == '"') {
      const size_t close = s.find('"', eq + 2);
      if (close == std::string::npos) return false;
      val = s.substr(eq + 2, close - eq - 2);
      i = close + 1;
    } else {
      const size_t e = s.find(' ', eq + 1);
      val = s.substr(eq + 1, e == std::string::npos ? std::string::npos : e - eq - 1);
      i = e == std::string::npos ? s.size() : e + 1;
    }
    if (!val.empty() && val.back() == ':') {  // "cause=run-delay: text"
      val.pop_back();
      l.f[key] = val;
      l.rest = i < s.size() ? s.substr(i) : "";
      return true;
    }
    l.f[key] = val;
  }
  return true;
}

double num(const Fields& f, const char* k) {
  const auto it = f.find(k);
  if (it == f.end()) {
    ADD_FAILURE() << "no field " << k;
    return 0;
  }
  char* end = nullptr;
  const double v = std::strtod(it->second.c_str(), &end);
  EXPECT_TRUE(end != it->second.c_str() && *end == 0) << k << "=" << it->second << " is not a number";
  return v;
}

// A child that waits for SIGUSR1, then touches `touch_bytes` of fresh memory (if any), spins
// pinned to CPU 0 for `spin_s`, then sleeps until killed.
pid_t child(size_t touch_bytes, double spin_s, const char* name) {
  sigset_t usr1;
  sigemptyset(&usr1);
  sigaddset(&usr1, SIGUSR1);
  sigprocmask(SIG_BLOCK, &usr1, nullptr);  // before the fork: the signal cannot come too early
  const pid_t pid = fork();
  if (pid != 0) {
    sigprocmask(SIG_UNBLOCK, &usr1, nullptr);
    return pid;
  }
  prctl(PR_SET_NAME, name);
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(0, &set);
  sched_setaffinity(0, sizeof set, &set);
  int sig = 0;
  sigwait(&usr1, &sig);
  if (touch_bytes > 0) {
    void* p = mmap(nullptr, touch_bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) _exit(3);
    madvise(p, touch_bytes, MADV_NOHUGEPAGE);  // one fault per 4 KiB page, not per 2 MiB
    const long page = sysconf(_SC_PAGESIZE);
    for (size_t o = 0; o < touch_bytes; o += static_cast<size_t>(page)) static_cast<volatile char*>(p)[o] = 1;
  }
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(spin_s);
  volatile unsigned x = 0;
  while (std::chrono::steady_clock::now() < end) x = x + 1;
  for (;;) pause();
}

struct ProbeRun {
  std::vector<Line> lines;
  int status = -1;
  std::vector<const Line*> of(const std::string& kind) const {
    std::vector<const Line*> v;
    for (const Line& l : lines) {
      if (l.kind == kind) v.push_back(&l);
    }
    return v;
  }
};

// Runs the probe; `on_started` is called when it says it has started.
template <class F>
ProbeRun run_probe(const std::string& args, F&& on_started) {
  ProbeRun r;
  const std::string cmd = std::string(RRR_STALL_PROBE_BIN) + " " + args;
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p) != nullptr) {
    std::string s(buf);
    if (!s.empty() && s.back() == '\n') s.pop_back();
    Line l;
    EXPECT_TRUE(parse_line(s, l)) << "not a probe line: " << s;
    if (l.kind == "started") on_started();
    r.lines.push_back(l);
  }
  r.status = pclose(p);
  return r;
}

// One run of the probe while the children make their faults and run delay (the fixture's
// set-up, once), and a test per part of its report.
class StallProbeReport : public ::testing::Test {
 protected:
  static constexpr double duration_s = 4, period_us = 1000, report_over_us = 1000;
  static constexpr int max_reports = 5;

  struct Shown {
    bool complete = false;
    pid_t a = 0, b = 0, c = 0;  // 64 MiB touched and a second of spinning; a second of spinning; found by name
    int64_t pages = 0;          // of a's 64 MiB
    ProbeRun r;
  };

  static void SetUpTestSuite() {
    shown_ = new Shown;
    run(*shown_);
  }
  static void TearDownTestSuite() {
    delete shown_;
    shown_ = nullptr;
  }
  void SetUp() override {
    ASSERT_TRUE(shown_->complete) << "the probe's run did not get to its end (the failures before the first test say why)";
  }

  static void run(Shown& sh) {
    const long page = sysconf(_SC_PAGESIZE);
    const size_t touch = 64u << 20;
    sh.pages = static_cast<int64_t>(touch) / page;
    const pid_t a = sh.a = child(touch, 1.0, "stallprobe-kid");
    const pid_t b = sh.b = child(0, 1.0, "stallprobe-kid2");
    const pid_t c = sh.c = child(0, 0, "stallprobe-kid3");  // watched by name only
    ASSERT_GT(a, 0);
    ASSERT_GT(b, 0);
    ASSERT_GT(c, 0);
    char args[256];
    std::snprintf(args, sizeof args,
                  "--duration %g --period-us %g --cpus all --pid %d --pid %d --comm stallprobe-kid3 --sample-ms 50 "
                  "--report-over-us %g --max-reports %d",
                  duration_s, period_us, a, b, report_over_us, max_reports);
    sh.r = run_probe(args, [&] {
      kill(a, SIGUSR1);
      kill(b, SIGUSR1);
      kill(c, SIGUSR1);
    });
    for (const pid_t k : {a, b, c}) {
      kill(k, SIGKILL);
      waitpid(k, nullptr, 0);
    }
    ASSERT_EQ(sh.r.status, 0);
    for (const Line* w : sh.r.of("warning")) std::printf("probe warning: %s\n", w->rest.c_str());
    sh.complete = true;
  }
  static Shown* shown_;
};

StallProbeReport::Shown* StallProbeReport::shown_ = nullptr;

// Kernel: what uname says, and a known preemption model.
TEST_F(StallProbeReport, TheKernelIsWhatUnameSaysWithAKnownPreemptionModel) {
  const ProbeRun& r = shown_->r;
  ASSERT_EQ(r.of("kernel").size(), 1u);
  const Fields& k = r.of("kernel")[0]->f;
  utsname u{};
  ASSERT_EQ(uname(&u), 0);
  EXPECT_EQ(k.at("release"), u.release);
  EXPECT_EQ(k.at("version"), u.version);
  EXPECT_EQ(num(k, "cpus_online"), sysconf(_SC_NPROCESSORS_ONLN));
  const std::vector<std::string> models = {"none", "voluntary", "full", "lazy", "rt", "unknown"};
  EXPECT_NE(std::find(models.begin(), models.end(), k.at("preempt")), models.end()) << k.at("preempt");
  if (k.at("realtime") == "yes") {
    EXPECT_EQ(k.at("preempt"), "rt");
  }
  std::printf("kernel %s %s: preempt=%s (%s)\n", u.release, u.version, k.at("preempt").c_str(),
              k.at("preempt_source").c_str());
}

// Wake-ups: one thread per CPU allowed; counts, percentiles and histogram agree.
TEST_F(StallProbeReport, EachCpusWakeUpCountsPercentilesAndHistogramAgree) {
  const ProbeRun& r = shown_->r;
  cpu_set_t mine;
  ASSERT_EQ(sched_getaffinity(0, sizeof mine, &mine), 0);
  const auto wake = r.of("wakeup");
  const auto hist = r.of("hist");
  ASSERT_EQ(wake.size(), static_cast<size_t>(CPU_COUNT(&mine)));
  ASSERT_EQ(hist.size(), wake.size());
  for (size_t i = 0; i < wake.size(); ++i) {
    const Fields& w = wake[i]->f;
    const double n = num(w, "n"), missed = num(w, "missed"), covered_us = num(w, "covered_us");
    // Every deadline from the first to the last was either a wake-up or skipped.
    EXPECT_NEAR(n + missed, covered_us / period_us, 1.0) << "thread " << i;
    EXPECT_GE(covered_us, (duration_s - 0.2) * 1e6);
    EXPECT_LE(covered_us, (duration_s + 1.0) * 1e6);
    const double p50 = num(w, "p50_us"), p99 = num(w, "p99_us"), p999 = num(w, "p999_us"), mx = num(w, "max_us");
    EXPECT_LE(p50, p99);
    EXPECT_LE(p99, p999);
    EXPECT_LE(p999, mx);
    EXPECT_LE(num(w, "mean_us"), mx);
    EXPECT_GE(p50, 0);
    // Each wake-up follows a sleep: about one voluntary switch each (2 % for wake-ups whose
    // deadline had passed before they slept).
    EXPECT_LE(num(w, "nvcsw"), n + 10);
    EXPECT_GE(num(w, "nvcsw"), 0.98 * n - 10);
    if (num(w, "exec_us") >= 0) {
      EXPECT_LE(num(w, "exec_us"), covered_us + 1e6);
    }
    // Histogram: counts sum to n, the maximum lies in the last bucket that is not empty.
    std::istringstream hs(hist[i]->rest.substr(hist[i]->rest.find(' ') + 1));
    std::vector<std::pair<double, double>> buckets;  // upper edge (inf: 1e18), count
    for (std::string item; std::getline(hs, item, ',');) {
      const auto colon = item.find(':');
      ASSERT_NE(colon, std::string::npos) << item;
      const std::string edge = item.substr(0, colon);
      buckets.emplace_back(edge == "inf" ? 1e18 : std::atof(edge.c_str()), std::atof(item.c_str() + colon + 1));
    }
    ASSERT_EQ(buckets.size(), 14u);
    double sum = 0, over_lo = 0, over_hi = 0;
    size_t last = 0;
    for (size_t j = 0; j < buckets.size(); ++j) {
      sum += buckets[j].second;
      if (buckets[j].second > 0) last = j;
      if (buckets[j].first > period_us) over_hi += buckets[j].second;  // [1000, ...) and up
      if (j > 0 && buckets[j - 1].first > period_us) over_lo += buckets[j].second;  // [2000, ...) and up
    }
    EXPECT_EQ(sum, n) << "histogram of thread " << i;
    EXPECT_LT(mx, buckets[last].first + 0.05);
    if (last > 0) {
      EXPECT_GE(mx, buckets[last - 1].first - 0.05);
    }
    EXPECT_GE(num(w, "over_period"), over_lo);
    EXPECT_LE(num(w, "over_period"), over_hi);
    std::printf("thread %zu cpu %s: n %g p50 %g p99 %g p99.9 %g max %g us, run delay %g us\n", i, w.at("cpu").c_str(),
                n, p50, p99, p999, mx, num(w, "run_delay_us"));
  }
}

// CPU times: the sum line is the sum of the per-CPU lines, and the CPUs existed for the interval.
TEST_F(StallProbeReport, TheCpuSumLineIsThePerCpuLinesSummedOverTheInterval) {
  const ProbeRun& r = shown_->r;
  const auto cpu = r.of("cpu");
  ASSERT_EQ(cpu.size(), 1 + static_cast<size_t>(sysconf(_SC_NPROCESSORS_ONLN)));
  ASSERT_EQ(cpu[0]->f.at("cpu"), "all");
  const double ncpu = static_cast<double>(cpu.size() - 1);
  for (const char* f : {"user_ms", "nice_ms", "system_ms", "idle_ms", "iowait_ms", "irq_ms", "softirq_ms", "steal_ms",
                        "total_ms"}) {
    double sum = 0;
    for (size_t c = 1; c < cpu.size(); ++c) sum += num(cpu[c]->f, f);
    // Tick-counted times differ by at most one 10 ms unit per CPU. Idle time (so the total too)
    // is read live under NO_HZ, separately for the sum line and for each CPU's line, at instants
    // that differ by the time the kernel takes to write the file between them: 30 ms apart over
    // the two CPUs once in 20 runs on this VM. Allowed: 25 ms per CPU.
    const bool live = std::string(f) == "idle_ms" || std::string(f) == "total_ms";
    EXPECT_NEAR(num(cpu[0]->f, f), sum, (live ? 25 : 10) * ncpu) << f;
  }
  for (const Line* c : cpu) {
    const double interval_ms = num(c->f, "interval_ms"), total = num(c->f, "total_ms");
    // The interval is the probe's own clock: the report's, over the run it was asked for. The
    // CPU times are the kernel's accounting (/proc/stat), reported as read: on this VM it is not
    // the wall clock times the CPUs (one CPU once 17 % over, and the sum over both 19.6 % over:
    // 9,690 ms in 4,052 ms on 2 CPUs, during a clean-clone ctest), so it is printed, not
    // asserted; the per-CPU lines must still add up to the sum (above).
    EXPECT_NEAR(interval_ms, duration_s * 1e3, 0.15 * duration_s * 1e3) << "cpu " << c->f.at("cpu");
    if (c->f.at("cpu") == "all") {
      EXPECT_GT(total, 0) << "cpu all";
      std::printf("kernel CPU time over the interval: %.0f ms in %.0f ms on %d CPUs (%.3f x)\n", total, interval_ms,
                  static_cast<int>(ncpu), total / (interval_ms * ncpu));
    } else {
      EXPECT_GT(total, 0) << "cpu " << c->f.at("cpu");
    }
    EXPECT_LE(num(c->f, "steal_ms"), total);
    if (total > 0) {
      EXPECT_NEAR(num(c->f, "steal_pct"), 100 * num(c->f, "steal_ms") / total, 0.01);
    }
  }
}

// The children: the faults and the run delay made for the probe to see.
TEST_F(StallProbeReport, TheChildrenShowTheFaultsAndTheRunDelayMadeForIt) {
  const ProbeRun& r = shown_->r;
  const pid_t a = shown_->a, b = shown_->b, c = shown_->c;
  const int64_t pages = shown_->pages;
  const Line* ta = nullptr;
  const Line* tb = nullptr;
  const Line* tcomm = nullptr;
  for (const Line* t : r.of("task")) {
    if (t->f.at("name") == "pid" && t->f.at("pid") == std::to_string(a)) ta = t;
    if (t->f.at("name") == "pid" && t->f.at("pid") == std::to_string(b)) tb = t;
    if (t->f.at("name") == "stallprobe-kid3[" + std::to_string(c) + "]") tcomm = t;
  }
  ASSERT_NE(ta, nullptr);
  ASSERT_NE(tb, nullptr);
  EXPECT_NE(tcomm, nullptr) << "--comm stallprobe-kid3 did not find the child";
  // Nothing else: the name is matched whole, not as a prefix.
  EXPECT_EQ(r.of("task").size(), 3u);
  for (const Line* t : {ta, tb}) {
    EXPECT_EQ(t->f.at("comm"), t == ta ? "stallprobe-kid" : "stallprobe-kid2");
    EXPECT_GE(num(t->f, "observed_ms"), (duration_s - 0.5) * 1e3);
    EXPECT_EQ(t->f.at("sched"), "other");
    EXPECT_EQ(t->f.at("cpus"), "0");
    EXPECT_GE(num(t->f, "nivcsw"), 1);
    if (num(t->f, "run_delay_us") >= 0) {
      // Two spinners on one CPU for a second: each waits about half of it.
      EXPECT_GE(num(t->f, "run_delay_us"), 250000) << t->f.at("comm");
      EXPECT_GE(num(t->f, "exec_us"), 250000) << t->f.at("comm");
      EXPECT_LE(num(t->f, "exec_us"), num(t->f, "observed_ms") * 1e3 + 100000) << t->f.at("comm");
    }
  }
  EXPECT_GE(num(ta->f, "minflt"), pages);
  EXPECT_LT(num(ta->f, "minflt"), pages + 2000);
  EXPECT_LT(num(tb->f, "minflt"), 2000);
  ASSERT_EQ(r.of("vmstat").size(), 1u);
  EXPECT_GE(num(r.of("vmstat")[0]->f, "pgfault"), num(ta->f, "minflt") + num(tb->f, "minflt"));
  std::printf("children: %g and %g minor faults, run delay %g and %g us\n", num(ta->f, "minflt"),
              num(tb->f, "minflt"), num(ta->f, "run_delay_us"), num(tb->f, "run_delay_us"));
}

// Late wake-ups: the worst first, each over the threshold and within its thread's maximum.
TEST_F(StallProbeReport, LateWakeUpsComeWorstFirstOverTheThresholdEachWithACause) {
  const ProbeRun& r = shown_->r;
  ASSERT_EQ(r.of("summary").size(), 1u);
  const Fields& s = r.of("summary")[0]->f;
  const auto wake = r.of("wakeup");
  const auto late = r.of("late");
  EXPECT_EQ(static_cast<double>(late.size()), std::min<double>(num(s, "over_report"), max_reports));
  double prev = 1e18;
  const std::vector<std::string> causes = {"cpu-stalled", "page-faults", "run-delay", "steal", "not-measured"};
  for (const Line* l : late) {
    const double lu = num(l->f, "late_us");
    EXPECT_GT(lu, report_over_us);
    EXPECT_LE(lu, prev);
    prev = lu;
    const size_t th = static_cast<size_t>(num(l->f, "thread"));
    ASSERT_LT(th, wake.size());
    EXPECT_LE(lu, num(wake[th]->f, "max_us") + 1);
    EXPECT_NE(std::find(causes.begin(), causes.end(), l->f.at("cause")), causes.end()) << l->f.at("cause");
    EXPECT_FALSE(l->rest.empty());
  }
}

// Summary: the threads' figures together.
TEST_F(StallProbeReport, TheSummaryIsTheThreadsFiguresTogether) {
  const ProbeRun& r = shown_->r;
  ASSERT_EQ(r.of("summary").size(), 1u);
  const Fields& s = r.of("summary")[0]->f;
  const auto cpu = r.of("cpu");
  ASSERT_FALSE(cpu.empty());
  ASSERT_EQ(r.of("vmstat").size(), 1u);
  double n_all = 0, max_all = 0, over_all = 0, p99_lo = 1e18, p99_hi = 0;
  for (const Line* l : r.of("wakeup")) {
    n_all += num(l->f, "n");
    max_all = std::max(max_all, num(l->f, "max_us"));
    over_all += num(l->f, "over_period");
    p99_lo = std::min(p99_lo, num(l->f, "p99_us"));
    p99_hi = std::max(p99_hi, num(l->f, "p99_us"));
  }
  EXPECT_EQ(num(s, "wakeups"), n_all);
  EXPECT_NEAR(num(s, "max_us"), max_all, 0.05);
  EXPECT_EQ(num(s, "over_period"), over_all);
  EXPECT_GE(num(s, "p99_us"), p99_lo - 0.05);
  EXPECT_LE(num(s, "p99_us"), p99_hi + 0.05);
  EXPECT_EQ(num(s, "steal_ms"), num(cpu[0]->f, "steal_ms"));
  EXPECT_EQ(num(s, "pgmajfault"), num(r.of("vmstat")[0]->f, "pgmajfault"));
}

TEST(StallProbe, ACpuThatDoesNotExistIsAWarningAndTheThreadRunsUnpinned) {
  const ProbeRun r = run_probe("--duration 0.3 --cpus 4095", [] {});
  ASSERT_EQ(r.status, 0);
  const auto warn = r.of("warning");
  ASSERT_EQ(warn.size(), 1u);
  EXPECT_NE(warn[0]->rest.find("cannot pin to CPU 4095"), std::string::npos) << warn[0]->rest;
  ASSERT_EQ(r.of("wakeup").size(), 1u);
  EXPECT_EQ(r.of("wakeup")[0]->f.at("cpu"), "-1");
  EXPECT_GT(num(r.of("wakeup")[0]->f, "n"), 100);
}

TEST(StallProbe, ACpuListThatNamesNoCpuIsRefused) {
  const ProbeRun r = run_probe("--cpus x 2>/dev/null", [] {});
  EXPECT_TRUE(WIFEXITED(r.status) && WEXITSTATUS(r.status) == 1) << r.status;
  EXPECT_TRUE(r.lines.empty());
}

}  // namespace
