// Load test: the three real processes on the real clock at twice their normal rates (servo and
// every node's tick at 2 kHz, --period-us 500; camera and vision at 60 fps, --camera-period-us
// 16667) for minutes, inside a private network namespace (scripts/in_netns.sh), with the stage
// kept busy by moves (rrr::system::MoveDriver, one after another with 0.3 s at each target)
// between four targets. What it checks:
//   - memory: VmRSS (its largest value) and VmHWM of each process grow by less than
//     kMaxGrowthKiB (1 MiB) from the first sample after the warm-up to the end;
//   - the setpoint, feedback, scene, pose and status streams as this process receives them:
//     no sequence gap, nothing repeated or reordered, nothing undecodable, the first scene and
//     the first pose (seq 1) seen, and no datagram dropped by the kernel for a full socket
//     buffer (RcvbufErrors of the namespace);
//   - the vision service measured every scene except at most those its late ticks explain (a
//     tick late by L leaves at most floor((L + period) / camera period) scenes unmeasured, from
//     its lateness histogram);
//   - the controller: one boot id; measurements_rejected equal to the poses published NO_POSE;
//     no message dropped (messages_dropped), no inbox overflow, no request refused or without
//     feedback, no encoder reading rejected; a status after the last pose and, if no pose was
//     NO_POSE, its last accepted capture stamp the last pose's; every OK or two-marker pose used
//     by a setpoint, or superseded by a later one at a controller tick late by more than two
//     periods;
//   - the moves: at least 4, at least one converged, every converged one within 10 um (truth) of
//     its target, and none ended otherwise, except a move failed by a stall beyond the
//     controller's limits (docs/running.md, "Stalls of a process during a move"): the encoder or
//     pose stream silent for its time-out plus the 2 s hold limit, or the setpoints for the 1 s
//     stall limit (each less two controller periods). A move that timed out (20 s), was refused
//     or failed for any other reason fails the test;
//   - every process ran to the end, exits with status 0 and prints its realtime report;
//   - each process runs with its real-time defaults (started without real-time options): under
//     SCHED_FIFO at its priority (controller 30, vision 10, stage 20), pinned (CPU 0, 1, 0) and
//     with locked memory, except a setting its log warns the system refused.
// Late ticks (a general-purpose kernel on a loaded 2-core machine) are reported, not failed:
// a late tick is a scheduling delay, not a message lost by our software. Beside the run, a stall
// monitor (rrr::tools::StallMonitor, as rrr-stall-probe) measures what could cause one: a
// SCHED_FIFO 99 thread per CPU woken every 1 ms (its lateness is the CPU's), the steal and other
// CPU times, the machine's page faults, and each process's faults, switches and run delay every
// 100 ms. The report gives them, and puts each late tick the streams show (a gap of 2 ms in a
// 2 kHz stream, of 25 ms in the poses) and each watchdog stop to a cause where one was measured:
// the CPU stalled under every process, page faults, run delay (others ran), steal, or none.
//
// Duration: RRR_LOAD_DURATION_S or --duration-s N (default 180 s, at least 10), warm-up
// RRR_LOAD_WARMUP_S or --warmup-s N (default 30 s, at most a third of the duration). The long
// run: scripts/load-test.sh 600.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <numeric>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "loopback_support.hpp"

#include "rrr/core/service.hpp"
#include "rrr/convert/convert.hpp"
#include "rrr/kinematics.hpp"
#include "rrr/runtime/channels.hpp"
#include "rrr/runtime/inbox.hpp"
#include "rrr/runtime/realtime.hpp"
#include "rrr/system/move_driver.hpp"
#include "rrr/tools/stall_monitor.hpp"
#include "rrr_msgs/camera_scene_t.hpp"
#include "rrr_msgs/controller_status_t.hpp"
#include "rrr_msgs/encoder_feedback_t.hpp"
#include "rrr_msgs/move_request_t.hpp"
#include "rrr_msgs/pose_measurement_t.hpp"
#include "rrr_msgs/servo_setpoint_t.hpp"
#include "rrr_msgs/stage_truth_t.hpp"

namespace rrr::system {
namespace {

// Every process's socket receives the whole multicast group (~6,500 packets/s at these rates).
// The kernel's default receive buffer (rmem_default, 208 KiB, ~200 such packets once the skb
// overhead is counted) holds 30 ms of it: less than the scheduling gaps seen on a loaded
// 2-core VM (100 ms). 2 MiB holds ~300 ms. The kernel's own count of what it dropped for a
// full buffer (/proc/net/snmp, per namespace) is checked below.
const char* kLoadUrl = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=2097152";

// Twice the normal rates: the servo period of runtime::kBasePeriodUs / 2, 60 fps.
constexpr int64_t kPeriodUs = runtime::kBasePeriodUs / 2;
constexpr int64_t kCameraPeriodUs = 16667;

// Growth bound after the warm-up. Over the >= 150 s that follow it in the default run, 1 MiB
// is 7 kB/s: a leak of 110 bytes per frame at 60 fps, or 3.5 bytes per tick at 2 kHz, would
// exceed it. Well above the noise of a process that allocates nothing per message in steady
// state (glibc keeps freed blocks; page-granular RSS moves in 4 KiB steps).
constexpr int64_t kMaxGrowthKiB = 1024;
constexpr int64_t kSamplePeriodUs = 5000000;
constexpr int64_t kMoveTimeoutUs = 20000000;
constexpr int64_t kHoldAtTargetUs = 300000;
// A gap in a 2 kHz stream of four periods or more is a publisher that did not run (a late tick
// by more than the processes' own "late" of one period, with room for the extra ticks); in the
// 60 fps poses, a gap of one and a half frames is a frame not measured on time.
constexpr int64_t kLateGapUs = 4 * kPeriodUs;
constexpr int64_t kLatePoseGapUs = kCameraPeriodUs * 3 / 2;
// The stall monitor beside the processes: a SCHED_FIFO 99 wake thread pinned to each CPU, above
// every process, woken each millisecond (its lateness is the CPU's, not a process's), and the
// machine's and each process's counters every 100 ms.
constexpr int kMonitorPriority = 99;
constexpr int64_t kMonitorSampleUs = 100000;

double g_duration_s = 180;
double g_warmup_s = 30;

using loopback::alive;
using loopback::decode;
using loopback::in_private_netns;
using loopback::Proc;
using loopback::pump;

int64_t now_us() { return runtime::wall_clock_us(); }

// Two publication stamps of a stream with nothing between them.
struct StreamGap {
  int64_t from_us, to_us;
};

// A child process whose stderr goes to a file, so its exit report (runtime::format_stats) can
// be read back.
struct Child {
  std::string name;
  std::string log;
  Proc proc{};
  int rc = -2;
};

bool spawn(Child& c, const std::vector<std::string>& a) {
  c.proc = loopback::spawn(a, c.log);
  return c.proc.pid > 0;
}

void stop(Child& c, int timeout_ms) {
  if (c.proc.pid > 0) c.rc = loopback::terminate(c.proc, timeout_ms);
}

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// key=value pairs of the "realtime:" line of a process's exit report.
std::map<std::string, double> realtime_report(const std::string& log) {
  std::map<std::string, double> kv;
  const auto at = log.rfind("realtime:");
  if (at == std::string::npos) return kv;
  std::istringstream ss(log.substr(at + 9, log.find('\n', at) - at - 9));
  std::string tok;
  while (ss >> tok) {
    const auto eq = tok.find('=');
    if (eq != std::string::npos) kv[tok.substr(0, eq)] = std::atof(tok.c_str() + eq + 1);
  }
  return kv;
}

struct MemSample {
  int64_t t_us;
  int64_t rss_kib, hwm_kib;
};

bool read_mem(pid_t pid, MemSample& s) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  s.rss_kib = s.hwm_kib = -1;
  while (std::getline(f, line)) {
    if (line.rfind("VmRSS:", 0) == 0) s.rss_kib = std::atoll(line.c_str() + 6);
    if (line.rfind("VmHWM:", 0) == 0) s.hwm_kib = std::atoll(line.c_str() + 6);
  }
  return s.rss_kib >= 0 && s.hwm_kib >= 0;
}

// Sequence continuity of one stream as this process receives it.
struct SeqTrack {
  int64_t first = -1, last = -1, received = 0, gaps = 0, missing = 0, backwards = 0;
  void see(int64_t seq) {
    ++received;
    if (first < 0) {
      first = last = seq;
      return;
    }
    if (seq <= last) {
      ++backwards;
      return;
    }
    if (seq != last + 1) {
      ++gaps;
      missing += seq - last - 1;
    }
    last = seq;
  }
};

// Datagrams the kernel dropped in this network namespace because a socket's buffer was full.
int64_t udp_rcvbuf_errors() {
  std::ifstream f("/proc/net/snmp");
  std::string head, vals, line;
  while (std::getline(f, line)) {
    if (line.rfind("Udp:", 0) != 0) continue;
    if (head.empty()) {
      head = line;
    } else {
      vals = line;
      break;
    }
  }
  std::istringstream h(head), v(vals);
  std::string k, x;
  while (h >> k && v >> x) {
    if (k == "RcvbufErrors") return std::atoll(x.c_str());
  }
  return -1;
}

struct Probe {
  SeqTrack servo, encoder, scene, pose, status;
  int64_t undecodable = 0;
  // Scenes by seq -> exposure stamp, to find the scene the first pose measured.
  std::vector<std::pair<int64_t, int64_t>> first_scenes;
  int64_t first_pose_utime = 0;
  int64_t poses_flagged_no_pose = 0, poses_two_markers = 0;
  int64_t last_pose_utime = 0, last_pose_rx_us = 0;
  std::vector<int64_t> processing_us;
  rrr_msgs::controller_status_t last_status{};
  int64_t last_status_rx_us = 0;
  int64_t boot_ids_seen = 0, last_boot_id = 0;
  int64_t hold_statuses = 0;
  // Capture stamps of the poses the controller's setpoints say they used: stamp -> the gap in
  // the setpoint stream just before the first setpoint that used it.
  std::map<int64_t, int64_t> used_meas_gap_us;
  int64_t last_servo_utime = 0, last_used_meas = 0;
  std::vector<int64_t> latency_us;  // capture -> first setpoint using it
  std::vector<std::pair<int64_t, int8_t>> poses;  // capture stamp, status
  // Largest gaps in the publishers' stamps since the last reset (at the start of each move):
  // a gap is a publisher that did not run (a scheduling stall), since no sequence is missing.
  int64_t gap_encoder_us = 0, gap_servo_us = 0, gap_pose_us = 0;
  int64_t last_encoder_utime = 0, gap_servo_end_utime = 0, gap_encoder_end_utime = 0, gap_pose_end_utime = 0;
  void reset_gaps() { gap_encoder_us = gap_servo_us = gap_pose_us = 0; }
  // Every late tick as the streams show it, with its time, for the stall monitor to explain.
  std::vector<StreamGap> encoder_gaps, servo_gaps, pose_gaps;
  rrr_msgs::stage_truth_t truth{};
  bool have_truth = false;
  bool running = false;  // between the first move and the end of the last

  void on_servo(const lcm::ReceiveBuffer* rb, const std::string&) {
    rrr_msgs::servo_setpoint_t m;
    if (!decode(rb, m)) return void(++undecodable);
    servo.see(m.seq);
    const int64_t gap = last_servo_utime ? m.utime - last_servo_utime : 0;
    if (gap > gap_servo_us) {
      gap_servo_us = gap;
      gap_servo_end_utime = m.utime;
    }
    if (running && gap >= kLateGapUs) servo_gaps.push_back({last_servo_utime, m.utime});
    if (m.measurement_utime != 0 && m.measurement_utime != last_used_meas) {
      last_used_meas = m.measurement_utime;
      used_meas_gap_us[m.measurement_utime] = gap;
      latency_us.push_back(m.utime - m.measurement_utime);
    }
    // Ticks on arrival are stamped with the wall clock, so a stamp can trail the one before.
    last_servo_utime = std::max(last_servo_utime, m.utime);
  }
  void on_encoder(const lcm::ReceiveBuffer* rb, const std::string&) {
    rrr_msgs::encoder_feedback_t m;
    if (!decode(rb, m)) return void(++undecodable);
    encoder.see(m.seq);
    const int64_t gap = last_encoder_utime ? m.utime - last_encoder_utime : 0;
    if (gap > gap_encoder_us) {
      gap_encoder_us = gap;
      gap_encoder_end_utime = m.utime;
    }
    if (running && gap >= kLateGapUs) encoder_gaps.push_back({last_encoder_utime, m.utime});
    last_encoder_utime = m.utime;
  }
  void on_truth(const lcm::ReceiveBuffer* rb, const std::string&) {
    if (!decode(rb, truth)) return void(++undecodable);
    have_truth = true;
  }
  void on_scene(const lcm::ReceiveBuffer* rb, const std::string&) {
    rrr_msgs::camera_scene_t m;
    if (!decode(rb, m)) return void(++undecodable);
    scene.see(m.seq);
    if (first_scenes.size() < 256) first_scenes.emplace_back(m.seq, m.utime);
  }
  void on_pose(const lcm::ReceiveBuffer* rb, const std::string&) {
    rrr_msgs::pose_measurement_t m;
    if (!decode(rb, m)) return void(++undecodable);
    pose.see(m.seq);
    if (m.seq == 1) first_pose_utime = m.utime;
    using P = rrr_msgs::pose_measurement_t;
    if (m.status != P::STATUS_OK && m.status != P::STATUS_TWO_MARKERS) ++poses_flagged_no_pose;
    if (m.status == P::STATUS_TWO_MARKERS) ++poses_two_markers;
    const int64_t gap = last_pose_utime ? m.utime - last_pose_utime : 0;
    if (gap > gap_pose_us) {
      gap_pose_us = gap;
      gap_pose_end_utime = m.utime;
    }
    if (running && gap >= kLatePoseGapUs) pose_gaps.push_back({last_pose_utime, m.utime});
    poses.emplace_back(m.utime, m.status);
    last_pose_utime = m.utime;
    last_pose_rx_us = now_us();
    processing_us.push_back(m.processing_us);
  }
  void on_status(const lcm::ReceiveBuffer* rb, const std::string&) {
    rrr_msgs::controller_status_t m;
    if (!decode(rb, m)) return void(++undecodable);
    status.see(m.seq);
    if (m.boot_id != last_boot_id) {
      ++boot_ids_seen;
      last_boot_id = m.boot_id;
    }
    if (m.state == rrr_msgs::controller_status_t::STATE_HOLD && running) ++hold_statuses;
    last_status = m;
    last_status_rx_us = now_us();
  }

  // The scene the vision service measured first: the newest one exposed before that pose's
  // capture stamp (the synthetic camera stamps a frame when it has delivered it). Its seq - 1
  // scenes went out before the vision service listened.
  int64_t scenes_before_vision() const {
    int64_t seq = 0;
    for (const auto& [s, t] : first_scenes) {
      if (t <= first_pose_utime) seq = s;
    }
    return seq > 0 ? seq - 1 : -1;
  }
};

// A move as the driver saw it, with the largest gaps of the streams while it ran.
struct MoveRecord {
  MoveJob job;
  MoveResult result;
  int64_t duration_us = 0;      // from the request to the end the driver saw
  int64_t gap_encoder_us = 0, gap_servo_us = 0, gap_pose_us = 0;
  int64_t servo_gap_at_us = 0;  // when, after the request, the largest setpoint gap ended
  int64_t gap_encoder_end_us = 0, gap_servo_end_us = 0, gap_pose_end_us = 0;  // wall clock
};

// The limits of the controller's stall handling, from the core's configuration that
// rrr-controller runs: lost feedback (50 ms without a new reading) and lost measurements (90 ms)
// hold the cycle, which fails only after 2 s of holding; a stall of the controller itself fails
// the cycle only beyond 1 s. A shorter stall of any process is ridden out and the move goes on,
// so a move that did not converge is put down to a stall only if the streams show a publisher
// silent for (nearly) the time-out plus the hold limit, or the controller silent beyond its
// stall limit; the margin is two periods of the controller's tick.
// Why a move that did not converge ended, if a stall explains it; nullptr if nothing does.
const char* stall_explanation(const MoveRecord& m) {
  using S = rrr_msgs::controller_status_t;
  static const int64_t kFeedbackTimeoutUs = core::IntakeLimits{}.feedback_timeout_us;
  static const core::ControllerParams kParams =
      core::default_service_config(convert::to_fixed(load_model("modified-1"))).fuzzy_params;
  const int64_t hold_us = kParams.hold_give_up_us, margin_us = 2 * kPeriodUs;
  const MoveResult& r = m.result;
  if (r.converged || r.timed_out) return nullptr;
  if (r.reason == S::REASON_FEEDBACK_LOST && m.gap_encoder_us >= kFeedbackTimeoutUs + hold_us - margin_us) {
    return "feedback lost: the stage did not run for longer than the hold limit";
  }
  if (r.reason == S::REASON_CONTROLLER_STALLED && m.gap_servo_us >= int64_t{kParams.stall_limit_us} - margin_us) {
    return "the controller did not run for longer than its stall limit";
  }
  if ((r.reason == S::REASON_MEASUREMENT_STALE || r.reason == S::REASON_NO_POSE) &&
      m.gap_pose_us >= int64_t{kParams.meas_timeout_us} + hold_us - margin_us) {
    return "measurements lost: the vision service did not run for longer than the hold limit";
  }
  return nullptr;
}

// A move to `target` as the load test sends it: fuzzy PI, 10 um, at most 50 adjustments, given
// up after kMoveTimeoutUs; the controller already has the model (--model modified-1).
MoveJob load_job(const Pose& target, int32_t request_id, int64_t t_us) {
  MoveJob job;
  job.target = target;
  job.controller = rrr_msgs::move_request_t::CONTROLLER_FUZZY_PI;
  job.request_id = request_id;
  job.start_us = t_us;
  job.timeout_us = kMoveTimeoutUs;
  job.trajectory_period_us = 0;
  return job;
}

// How the move ended (at t_us), with the largest gaps of the streams since it started.
MoveRecord record(const MoveJob& job, const MoveResult& r, const Probe& probe, int64_t t_us) {
  MoveRecord rec{job, r};
  rec.duration_us = t_us - job.start_us;
  rec.gap_encoder_us = probe.gap_encoder_us;
  rec.gap_servo_us = probe.gap_servo_us;
  rec.gap_pose_us = probe.gap_pose_us;
  rec.servo_gap_at_us = probe.gap_servo_end_utime - job.start_us;
  rec.gap_encoder_end_us = probe.gap_encoder_end_utime;
  rec.gap_servo_end_us = probe.gap_servo_end_utime;
  rec.gap_pose_end_us = probe.gap_pose_end_utime;
  return rec;
}

// --- What the stall monitor saw, beside the streams' late ticks and the moves' watchdog stops.

// The real-time defaults the processes take on the real clock (docs/running.md, "Stalls and
// real-time settings", host/apps/app_common.hpp), by kids' order: controller, vision, stage.
struct RtExpected {
  const char* cpus;
  const char* sched;
};
constexpr RtExpected kRtDefaults[] = {{"0", "fifo:30"}, {"1", "fifo:10"}, {"0", "fifo:20"}};

// Each process's settings as the kernel has them (its last sample in the run): what it was
// given by default, except what its log says the system refused.
void check_realtime_defaults(const tools::StallMonitor& mon, const std::vector<Child>& kids, int64_t t_end_us) {
  for (size_t i = 0; i < kids.size(); ++i) {
    const tools::TaskCounters* t = nullptr;
    for (const auto& smp : mon.samples()) {
      if (smp.t_us <= t_end_us && i < smp.tasks.size() && smp.tasks[i].valid) t = &smp.tasks[i];
    }
    ASSERT_NE(t, nullptr) << kids[i].name << ": never sampled";
    const std::string log = slurp(kids[i].log);
    const std::string sched = tools::policy_name(t->policy, t->rt_priority);
    std::printf("  %-10s real-time settings in force: %s, CPUs %s, locked %lld KiB\n", kids[i].name.c_str(),
                sched.c_str(), t->cpus_allowed.c_str(), static_cast<long long>(t->vmlck_kib));
    if (log.find("warning: cannot run under SCHED_FIFO") == std::string::npos) {
      EXPECT_EQ(sched, kRtDefaults[i].sched) << kids[i].name << ": not its default priority, and no warning";
    }
    if (log.find("warning: cannot pin") == std::string::npos) {
      EXPECT_EQ(t->cpus_allowed, kRtDefaults[i].cpus) << kids[i].name << ": not on its default CPU, and no warning";
    }
    if (log.find("warning: cannot lock memory") == std::string::npos) {
      EXPECT_GT(t->vmlck_kib, 0) << kids[i].name << ": memory not locked, and no warning";
    }
  }
}

std::string ms_text(int64_t us) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f ms", static_cast<double>(us) * 1e-3);
  return b;
}

// Cause counts of one stream's gaps, and the worst few with the figures that explain them.
struct GapCauses {
  int64_t n = 0, by_cause[5] = {}, worst_us = 0;
  std::string line() const {
    std::string out = std::to_string(n);
    if (n == 0) return out;
    out += " (";
    for (int c = 0; c < 5; ++c) {
      out += std::string(c ? ", " : "") + tools::cause_name(static_cast<tools::StallCause>(c)) + " " +
             std::to_string(by_cause[c]);
    }
    return out + "; worst " + ms_text(worst_us) + ")";
  }
};

GapCauses explain_gaps(const tools::StallMonitor& mon, const std::vector<StreamGap>& gaps, int task,
                       const std::string& cpus, bool top, const char* stream, const char* who) {
  GapCauses g;
  std::vector<StreamGap> sorted = gaps;
  std::sort(sorted.begin(), sorted.end(),
            [](const StreamGap& a, const StreamGap& b) { return a.to_us - a.from_us > b.to_us - b.from_us; });
  for (size_t k = 0; k < sorted.size(); ++k) {
    const StreamGap& gp = sorted[k];
    const int64_t silent = gp.to_us - gp.from_us;
    const tools::Explanation ex = tools::explain_silence(mon.window(gp.from_us, gp.to_us), task, silent, cpus, top);
    ++g.n;
    ++g.by_cause[static_cast<int>(ex.cause)];
    g.worst_us = std::max(g.worst_us, silent);
    if (k < 3) {
      std::printf("    %s gap of %s at +%.3f s (%s): %s: %s\n", stream, ms_text(silent).c_str(),
                  static_cast<double>(gp.from_us - mon.started_us()) * 1e-6, who, tools::cause_name(ex.cause),
                  ex.text.c_str());
    }
  }
  return g;
}

std::string fmt_seq(const char* name, const SeqTrack& s) {
  char b[200];
  std::snprintf(b, sizeof b, "%s %lld..%lld received %lld, gaps %lld (missing %lld), backwards %lld", name,
                static_cast<long long>(s.first), static_cast<long long>(s.last),
                static_cast<long long>(s.received), static_cast<long long>(s.gaps),
                static_cast<long long>(s.missing), static_cast<long long>(s.backwards));
  return b;
}

// --- One run of the load (its minutes happen once, in SetUpTestSuite), the figures taken of it,
// and a test per property it must have.

// VmRSS (its largest value) and VmHWM growth from the first sample after the warm-up (`base`,
// nullptr if there is none) to the end.
struct MemGrowth {
  const MemSample* base = nullptr;
  int64_t rss_growth = 0, hwm_growth = 0;
};

MemGrowth mem_growth(const std::vector<MemSample>& v, int64_t warmup_us) {
  MemGrowth g;
  const auto base = std::find_if(v.begin(), v.end(), [&](const MemSample& s) { return s.t_us >= warmup_us; });
  if (base == v.end()) return g;
  g.base = &*base;
  int64_t max_rss = base->rss_kib;
  for (auto it = base; it != v.end(); ++it) max_rss = std::max(max_rss, it->rss_kib);
  g.rss_growth = max_rss - base->rss_kib;
  g.hwm_growth = v.back().hwm_kib - base->hwm_kib;
  return g;
}

// The streams this process takes, each with its message's name.
std::vector<std::pair<const char*, const SeqTrack*>> streams(const Probe& probe) {
  return {{"servo_setpoint", &probe.servo},
          {"encoder_feedback", &probe.encoder},
          {"camera_scene", &probe.scene},
          {"pose_measurement", &probe.pose},
          {"controller_status", &probe.status}};
}

struct LoadRun {
  bool complete = false;       // the run got to its end (its set-up's failures say why not)
  int64_t duration_us = 0, warmup_us = 0;
  Probe probe;
  std::vector<Child> kids;     // controller, vision, stage
  tools::MonitorOptions mo;
  std::unique_ptr<tools::StallMonitor> monitor;
  std::vector<std::vector<MemSample>> mem;  // by kid
  std::vector<MoveRecord> moves;
  std::vector<bool> alive_at_end;           // by kid, when the moves had ended
  int64_t t0 = 0, t_run_end = 0;
  int64_t rcvbuf_errors = 0;
  rrr_msgs::controller_status_t final_status{};
  bool status_after_last_pose = false;
  // The figures taken of it (take_figures).
  std::map<std::string, std::map<std::string, double>> rt;     // each process's realtime report
  std::map<std::string, std::vector<int64_t>> late_hist;      // ... and its lateness histogram
  int64_t explainable_skips = 0, scenes_not_measured = 0;
  std::vector<int64_t> proc;                                   // vision processing times, sorted
  int64_t proc_p50 = 0, proc_p99 = 0, proc_max = 0, slower_than_a_frame = 0;
  int64_t poses_used = 0, poses_superseded = 0, poses_lost = 0;
  int converged = 0, timed_out = 0, adjustments = 0, stalled = 0, failed = 0;
  double worst_err_um = 0, worst_s = 0, sum_s = 0;
};

// The run: the stall monitor, the three processes, moves one after another for the duration,
// then the processes stopped in turn.
void run_load(LoadRun& r) {
  const int64_t duration_us = r.duration_us = static_cast<int64_t>(g_duration_s * 1e6);
  const int64_t warmup_us = r.warmup_us = static_cast<int64_t>(std::min(g_warmup_s, g_duration_s / 3) * 1e6);
  std::printf("load test: %.0f s at period %lld us (2 kHz servo and ticks), camera %lld us (60 fps), "
              "warm-up %.0f s\n",
              g_duration_s, static_cast<long long>(kPeriodUs), static_cast<long long>(kCameraPeriodUs),
              static_cast<double>(warmup_us) * 1e-6);

  // This process takes every stream as well; above the compilers of a shared machine, below the
  // three processes.
  if (!runtime::set_realtime_priority(5)) std::printf("warning: test process not under SCHED_FIFO\n");
  if (!runtime::lock_memory()) std::printf("warning: test process memory not locked\n");
  const int64_t rcvbuf_errors_before = udp_rcvbuf_errors();
  lcm::LCM lcm(kLoadUrl);
  ASSERT_TRUE(lcm.good());
  Probe& probe = r.probe;
  // LCM's default queue of 30 messages a subscription would drop after a 15 ms stall of this
  // process (see runtime::kLcmQueueMessages).
  for (lcm::Subscription* sub : {lcm.subscribe(channels::kServo, &Probe::on_servo, &probe),
                                 lcm.subscribe(channels::kEncoder, &Probe::on_encoder, &probe),
                                 lcm.subscribe(channels::kSimTruth, &Probe::on_truth, &probe),
                                 lcm.subscribe(channels::kSimScene, &Probe::on_scene, &probe),
                                 lcm.subscribe(channels::kPose, &Probe::on_pose, &probe),
                                 lcm.subscribe(channels::kStatus, &Probe::on_status, &probe)}) {
    sub->setQueueCapacity(runtime::kLcmQueueMessages);
  }

  const std::string dir = ::testing::TempDir();
  const std::string period = std::to_string(kPeriodUs);
  r.kids = {{"controller", dir + "rrr_load_controller.log"},
                             {"vision", dir + "rrr_load_vision.log"},
                             {"stage", dir + "rrr_load_stage.log"}};
  std::vector<Child>& kids = r.kids;
  Child& controller = kids[0];
  Child& vision = kids[1];
  Child& stage = kids[2];
  struct Cleanup {
    std::vector<Child>& k;
    ~Cleanup() {
      for (auto& c : k) stop(c, 3000);
    }
  } cleanup{kids};
  // The stall monitor first, so that its wake threads run before the processes start.
  tools::MonitorOptions& mo = r.mo;
  mo.period_us = 1000;
  mo.fifo_priority = kMonitorPriority;
  mo.sample_period_us = kMonitorSampleUs;
  mo.expected_duration_us = duration_us + kMoveTimeoutUs + 10000000;
  for (int c : tools::parse_cpu_list(tools::read_task(getpid()).cpus_allowed)) mo.cpus.push_back(c);
  r.monitor = std::make_unique<tools::StallMonitor>(mo);
  tools::StallMonitor& monitor = *r.monitor;
  for (const std::string& why : monitor.start()) std::printf("warning: stall monitor: %s\n", why.c_str());
  // The processes' real-time defaults on the real clock (pinned, SCHED_FIFO, memory locked):
  // the 2 kHz stage and controller share CPU 0, the vision service has CPU 1; checked below.
  // The controller and the vision service first, so that the vision service listens before the
  // first scene and the controller before the first feedback.
  ASSERT_TRUE(spawn(controller, {RRR_CONTROLLER_BIN, "--lcm-url", kLoadUrl, "--period-us", period, "--model",
                                 "modified-1"}));
  monitor.watch(controller.name, controller.proc.pid);
  ASSERT_TRUE(spawn(vision, {RRR_VISION_BIN, "--lcm-url", kLoadUrl, "--period-us", period}));
  monitor.watch(vision.name, vision.proc.pid);
  // The controller publishes its status from its first tick; the vision service publishes
  // nothing before a scene, so it gets time to load its calibration (checked below: the first
  // pose says which scene it measured first).
  pump(lcm, now_us() + 3000000);
  ASSERT_GT(probe.status.received, 0) << "no status from the controller";
  ASSERT_TRUE(alive(vision.proc)) << "vision service exited: " << slurp(vision.log);
  ASSERT_TRUE(spawn(stage, {RRR_STAGE_BIN, "--lcm-url", kLoadUrl, "--period-us", period, "--camera-period-us",
                            std::to_string(kCameraPeriodUs)}));
  monitor.watch(stage.name, stage.proc.pid);
  const int64_t t0 = r.t0 = now_us();
  // The controller takes the stage's encoders, then moves start.
  pump(lcm, t0 + 1000000);
  ASSERT_GT(probe.encoder.received, 0) << "no feedback from the stage: " << slurp(stage.log);

  std::vector<std::vector<MemSample>>& mem = r.mem;
  mem.assign(kids.size(), {});
  auto sample = [&](int64_t t) {
    for (size_t i = 0; i < kids.size(); ++i) {
      MemSample s{t - t0, 0, 0};
      if (kids[i].proc.pid > 0 && read_mem(kids[i].proc.pid, s)) mem[i].push_back(s);
    }
  };
  // Moves one after another, each followed to its end by a MoveDriver, with a pause at the target.
  const std::vector<Pose> targets = {{30, 60, 0}, {-60, 30, 0}, {0, -60, 0}, {-30, 0, 0.05}};
  std::vector<MoveRecord>& moves = r.moves;
  MoveJob job;
  std::optional<MoveDriver> driver;
  int64_t next_sample = t0, next_move = t0;
  const int64_t t_end = t0 + duration_us;
  probe.running = true;
  pump(lcm, t_end + kMoveTimeoutUs, [&](int64_t t) {
    if (t >= next_sample) {
      sample(t);
      next_sample += kSamplePeriodUs;
    }
    if (!driver && t < t_end && t >= next_move) {
      job = load_job(targets[moves.size() % targets.size()], static_cast<int32_t>(moves.size() + 1), t);
      probe.reset_gaps();
      driver.emplace(lcm, job);
    }
    if (driver) {
      driver->tick(t);
      if (driver->done()) {
        moves.push_back(record(job, driver->result(), probe, t));
        driver.reset();
        next_move = t + kHoldAtTargetUs;
      }
    }
    return t >= t_end && !driver;
  });
  probe.running = false;
  // Every move has ended (or timed out); a last memory sample, then the stage stops first and
  // the vision service drains what it received.
  sample(now_us());
  r.t_run_end = now_us();
  monitor.stop();
  for (const Child& c : kids) r.alive_at_end.push_back(alive(c.proc));
  stop(stage, 3000);
  pump(lcm, now_us() + 1000000);
  stop(vision, 3000);
  pump(lcm, now_us() + 300000);
  r.final_status = probe.last_status;
  r.status_after_last_pose = probe.last_status_rx_us > probe.last_pose_rx_us + 100000;
  stop(controller, 3000);
  pump(lcm, now_us() + 100000);
  r.rcvbuf_errors = udp_rcvbuf_errors() - rcvbuf_errors_before;
  r.complete = true;
}

// The figures of the run, printed in the order the tests check them.
void memory_figures(const LoadRun& r) {
  // --- Memory: flat after the warm-up.
  std::printf("memory (VmRSS / VmHWM KiB, every %lld s):\n", static_cast<long long>(kSamplePeriodUs / 1000000));
  for (size_t i = 0; i < r.kids.size(); ++i) {
    const auto& v = r.mem[i];
    std::printf("  %-10s", r.kids[i].name.c_str());
    for (const auto& s : v) {
      std::printf(" %lld:%lld/%lld", static_cast<long long>(s.t_us / 1000000), static_cast<long long>(s.rss_kib),
                  static_cast<long long>(s.hwm_kib));
    }
    std::printf("\n");
    const MemGrowth g = mem_growth(v, r.warmup_us);
    if (g.base == nullptr) continue;
    std::printf("  %-10s after %lld s: VmRSS %lld -> %lld KiB (max growth %+lld), VmHWM %lld -> %lld KiB (%+lld)\n",
                r.kids[i].name.c_str(), static_cast<long long>(g.base->t_us / 1000000),
                static_cast<long long>(g.base->rss_kib), static_cast<long long>(v.back().rss_kib),
                static_cast<long long>(g.rss_growth), static_cast<long long>(g.base->hwm_kib),
                static_cast<long long>(v.back().hwm_kib), static_cast<long long>(g.hwm_growth));
  }
}

void stream_figures(const LoadRun& r) {
  const Probe& probe = r.probe;
  const int64_t rcvbuf_errors = r.rcvbuf_errors;
  // --- Streams as this process received them: no sequence gaps.
  for (const auto& [name, s] : streams(probe)) {
    std::printf("  %s\n", fmt_seq(name, *s).c_str());
  }
  std::printf("  UDP datagrams the kernel dropped for a full socket buffer (all sockets): %lld\n",
              static_cast<long long>(rcvbuf_errors));
}

void vision_figures(LoadRun& r) {
  const Probe& probe = r.probe;
  const std::vector<Child>& kids = r.kids;
  auto& rt = r.rt;
  auto& late_hist = r.late_hist;
  // --- The vision service measured every scene, except those a late tick explains: when more
  // than one scene waits at a tick it measures only the newest (a frame that old is of no use
  // to the controller). A tick late by L leaves at most floor((L + period) / camera period)
  // scenes unmeasured; the vision service's exit report has its late ticks by delay.
  for (const Child& c : kids) {
    const std::string log = slurp(c.log);
    rt[c.name] = realtime_report(log);
    const auto at = log.rfind("late_hist_us=");
    if (at != std::string::npos) {
      std::istringstream hs(log.substr(at + 13, log.find(' ', at) - at - 13));
      std::string item;
      while (std::getline(hs, item, ',')) late_hist[c.name].push_back(std::atoll(item.c_str() + item.find(':') + 1));
    }
  }
  int64_t& explainable_skips = r.explainable_skips;
  const auto& vh = late_hist["vision"];
  for (size_t b = 0; b < vh.size(); ++b) {
    const int64_t upper = b < std::size(runtime::kLateEdgesUs) ? runtime::kLateEdgesUs[b]
                                                                : static_cast<int64_t>(rt["vision"]["max_late_us"]);
    explainable_skips += vh[b] * ((upper + kPeriodUs) / kCameraPeriodUs);
  }
  // The vision service listened 3 s before the stage started: it should have had every scene.
  const int64_t before_vision = probe.scenes_before_vision();
  const int64_t scenes_not_measured = r.scenes_not_measured = probe.scene.last - probe.pose.last;
  std::printf("  vision: scenes %lld, poses %lld, not measured %lld (late ticks explain at most %lld); the first "
              "pose was captured after scene %lld\n",
              static_cast<long long>(probe.scene.last), static_cast<long long>(probe.pose.last),
              static_cast<long long>(scenes_not_measured), static_cast<long long>(explainable_skips),
              static_cast<long long>(before_vision + 1));
  std::vector<int64_t>& proc = r.proc;
  proc = probe.processing_us;
  std::sort(proc.begin(), proc.end());
  r.proc_p50 = proc.empty() ? 0 : proc[proc.size() / 2];
  r.proc_p99 = proc.empty() ? 0 : proc[std::min(proc.size() - 1, proc.size() * 99 / 100)];
  r.proc_max = proc.empty() ? 0 : proc.back();
  r.slower_than_a_frame = std::count_if(proc.begin(), proc.end(), [](int64_t p) { return p > kCameraPeriodUs; });
}

void controller_figures(LoadRun& r) {
  const Probe& probe = r.probe;
  const rrr_msgs::controller_status_t& final_status = r.final_status;
  // --- Every pose reached the controller: rejected only those flagged NO_POSE, none dropped, and
  // the last one accepted is the last one published.
  std::printf("  controller: boot ids %lld, measurements_rejected %d (NO_POSE poses published %lld), "
              "messages_dropped %d, inbox_overflows %d, requests_refused %d, requests_without_feedback %d, "
              "encoder_readings_rejected %d, last accepted capture %lld, last pose %lld\n",
              static_cast<long long>(probe.boot_ids_seen), final_status.measurements_rejected,
              static_cast<long long>(probe.poses_flagged_no_pose), final_status.messages_dropped,
              final_status.inbox_overflows, final_status.requests_refused, final_status.requests_without_feedback,
              final_status.encoder_readings_rejected, static_cast<long long>(final_status.last_measurement_utime),
              static_cast<long long>(probe.last_pose_utime));
  // Nothing else lost or refused either (one counter per cause).
  if (probe.poses_flagged_no_pose == 0) {
  }
  // Each pose the controller should accept shows up in the setpoint stream as the measurement a
  // setpoint uses, unless a later pose arrived at the same tick (a controller tick late by more
  // than two periods: both are accepted, the later one is used). Any other is lost.
  int64_t &poses_used = r.poses_used, &poses_superseded = r.poses_superseded, &poses_lost = r.poses_lost;
  for (const auto& [utime, st] : probe.poses) {
    using P = rrr_msgs::pose_measurement_t;
    if (st != P::STATUS_OK && st != P::STATUS_TWO_MARKERS) continue;
    if (probe.used_meas_gap_us.count(utime)) {
      ++poses_used;
      continue;
    }
    const auto next = probe.used_meas_gap_us.upper_bound(utime);
    if (next != probe.used_meas_gap_us.end() && next->second > 2 * kPeriodUs) {
      ++poses_superseded;
    } else {
      ++poses_lost;
    }
  }
  std::vector<int64_t> lat = probe.latency_us;
  std::sort(lat.begin(), lat.end());
  const int64_t lat_p50 = lat.empty() ? 0 : lat[lat.size() / 2];
  const int64_t lat_p99 = lat.empty() ? 0 : lat[std::min(lat.size() - 1, lat.size() * 99 / 100)];
  std::printf("  poses used by a setpoint %lld, superseded at a late controller tick %lld, lost %lld; capture -> "
              "first setpoint using it: p50 %lld us, p99 %lld us, max %lld us\n",
              static_cast<long long>(poses_used), static_cast<long long>(poses_superseded),
              static_cast<long long>(poses_lost), static_cast<long long>(lat_p50), static_cast<long long>(lat_p99),
              static_cast<long long>(lat.empty() ? 0 : lat.back()));
}

void move_figures(LoadRun& r) {
  const std::vector<MoveRecord>& moves = r.moves;
  // --- Moves converge.
  int &converged = r.converged, &timed_out = r.timed_out, &adjustments = r.adjustments, &stalled = r.stalled,
      &failed = r.failed;
  double &worst_err_um = r.worst_err_um, &worst_s = r.worst_s, &sum_s = r.sum_s;
  for (const auto& m : moves) {
    const MoveResult& r = m.result;
    converged += r.converged ? 1 : 0;
    timed_out += r.timed_out ? 1 : 0;
    adjustments += r.adjustments;
    if (r.converged) worst_err_um = std::max(worst_err_um, std::hypot(r.final_error_x_um, r.final_error_y_um));
    const char* why = stall_explanation(m);
    if (!r.converged) ++(why ? stalled : failed);
    worst_s = std::max(worst_s, static_cast<double>(m.duration_us) * 1e-6);
    sum_s += static_cast<double>(m.duration_us) * 1e-6;
    if (!r.converged) {
      std::printf("  move %d to (%g, %g, %g): not converged, state %d reason %d after %d adjustments%s; largest "
                  "gaps: encoder %lld us, setpoints %lld us (ending %lld us after the request), poses %lld us; ended after %lld "
                  "us: %s\n",
                  m.job.request_id, m.job.target.x_mm, m.job.target.y_mm, m.job.target.phi_rad, r.state, r.reason,
                  r.adjustments, r.timed_out ? " (timed out)" : "", static_cast<long long>(m.gap_encoder_us),
                  static_cast<long long>(m.gap_servo_us), static_cast<long long>(m.servo_gap_at_us),
                  static_cast<long long>(m.gap_pose_us), static_cast<long long>(m.duration_us),
                  why ? why : "NOT EXPLAINED by a stall");
    }
  }
  // A move failed because a process did not run for longer than the controller's limits is the
  // limit working (reported); any other end but convergence is a failure: shorter stalls are
  // ridden out.
}

void take_figures(LoadRun& r) {
  memory_figures(r);
  stream_figures(r);
  vision_figures(r);
  controller_figures(r);
  move_figures(r);
}

// What the stall monitor saw beside the streams' late ticks and the moves' watchdog stops, for
// the summary lines.
struct StallFigures {
  bool top = true;  // every wake thread above every process
  std::string wake_summary, proc_summary;
  int64_t wake_late_2ms = 0, wake_late_run_delay = 0, wake_late_timer = 0, wake_late_together = 0;
  tools::Window whole{};
  tools::CpuTimes all_cpu{};
  std::vector<std::string> cpus_of;  // by kid
  GapCauses gc_servo, gc_pose, gc_enc;
  int stops = 0, stops_attributed = 0;
};

// The CPUs' own wake-up latency, each wake thread's, and its wake-ups over 2 ms.
void report_wake_ups(const LoadRun& r, StallFigures& sf) {
  const tools::StallMonitor& monitor = *r.monitor;
  const tools::MonitorOptions& mo = r.mo;
  // --- The stall monitor: the CPUs' own wake-up latency, the machine's and each process's
  // figures, and a cause for each late tick and watchdog stop.
  bool& top = sf.top;
  top = true;
  for (const auto& w : monitor.wake_threads()) top = top && w.sched == "fifo:" + std::to_string(kMonitorPriority);
  std::printf("stall monitor (a wake thread per CPU, %s, every %lld us; figures every %lld ms):\n",
              top ? "SCHED_FIFO above every process" : "NOT above every process", static_cast<long long>(mo.period_us),
              static_cast<long long>(kMonitorSampleUs / 1000));
  std::string& wake_summary = sf.wake_summary;
  int64_t &wake_late_2ms = sf.wake_late_2ms, &wake_late_run_delay = sf.wake_late_run_delay,
          &wake_late_timer = sf.wake_late_timer, &wake_late_together = sf.wake_late_together;
  const auto& wts = monitor.wake_threads();
  for (size_t i = 0; i < wts.size(); ++i) {
    const tools::LatencySummary ls = tools::summarize(wts[i].late_ns);
    std::printf("  CPU %d wake-ups %lld (missed %lld): p50 %.0f us, p99 %.0f us, p99.9 %.0f us, max %.0f us; hist",
                wts[i].cpu, static_cast<long long>(ls.n), static_cast<long long>(wts[i].missed_periods),
                static_cast<double>(ls.p50_ns) * 1e-3, static_cast<double>(ls.p99_ns) * 1e-3,
                static_cast<double>(ls.p999_ns) * 1e-3, static_cast<double>(ls.max_ns) * 1e-3);
    for (int b = 0; b < tools::kWakeHistBuckets; ++b) {
      std::printf("%s%s:%lld", b ? "," : " ",
                  b < tools::kWakeHistBuckets - 1 ? std::to_string(tools::kWakeHistEdgesUs[b]).c_str() : "inf",
                  static_cast<long long>(ls.hist[b]));
    }
    std::printf("\n");
    char b[96];
    std::snprintf(b, sizeof b, "%scpu%d p99 %.0f us max %.1f ms", i ? ", " : "", wts[i].cpu,
                  static_cast<double>(ls.p99_ns) * 1e-3, static_cast<double>(ls.max_ns) * 1e-6);
    wake_summary += b;
    // Its wake-ups over 2 ms: held off once woken (a kernel section that does not preempt), or
    // woken late (the timer's interrupt, or the virtual CPU); and late with another CPU's at once.
    for (const tools::WakeEvent& e : wts[i].events) {
      if (e.late_us < 2000) continue;
      ++wake_late_2ms;
      ++(e.run_delay_us * 2 >= e.late_us ? wake_late_run_delay : wake_late_timer);
      for (size_t j = 0; j < wts.size(); ++j) {
        if (j == i) continue;
        const bool overlap = std::any_of(wts[j].events.begin(), wts[j].events.end(), [&](const tools::WakeEvent& o) {
          return o.late_us >= e.late_us / 2 && o.t_us - o.late_us < e.t_us && o.t_us > e.t_us - e.late_us;
        });
        if (overlap) {
          ++wake_late_together;
          break;
        }
      }
    }
  }
  std::printf("  wake-ups over 2 ms: %lld; held off after waking (run delay: the kernel did not preempt) %lld, "
              "woken late (timer interrupt or virtual CPU) %lld; late on another CPU at the same time %lld\n",
              static_cast<long long>(wake_late_2ms), static_cast<long long>(wake_late_run_delay),
              static_cast<long long>(wake_late_timer), static_cast<long long>(wake_late_together));
}

// The machine's figures over the run, and each process's.
void report_machine_and_processes(const LoadRun& r, StallFigures& sf) {
  const std::vector<Child>& kids = r.kids;
  sf.whole = r.monitor->window(r.t0, r.t_run_end);
  const tools::Window& whole = sf.whole;
  sf.all_cpu = whole.cpu.empty() ? tools::CpuTimes{} : whole.cpu.front();
  const tools::CpuTimes& all_cpu = sf.all_cpu;
  std::printf("  machine over %.0f s: steal %lld ms (%.2f %%), iowait %lld ms, irq %lld ms, softirq %lld ms, "
              "idle %lld ms of %lld ms; page faults %lld, major %lld\n",
              static_cast<double>(whole.sampled_to_us - whole.sampled_from_us) * 1e-6,
              static_cast<long long>(all_cpu.steal_ms),
              all_cpu.total_ms() > 0 ? 100.0 * static_cast<double>(all_cpu.steal_ms) / static_cast<double>(all_cpu.total_ms())
                                     : 0.0,
              static_cast<long long>(all_cpu.iowait_ms), static_cast<long long>(all_cpu.irq_ms),
              static_cast<long long>(all_cpu.softirq_ms), static_cast<long long>(all_cpu.idle_ms),
              static_cast<long long>(all_cpu.total_ms()), static_cast<long long>(whole.vm.pgfault),
              static_cast<long long>(whole.vm.pgmajfault));
  std::string& proc_summary = sf.proc_summary;
  std::vector<std::string>& cpus_of = sf.cpus_of;
  cpus_of.assign(kids.size(), {});
  for (size_t i = 0; i < kids.size() && i < whole.tasks.size(); ++i) {
    const tools::TaskCounters& d = whole.tasks[i];
    cpus_of[i] = d.cpus_allowed;
    std::printf("  %-10s faults %lld minor, %lld major; switches %lld voluntary, %lld involuntary; run delay %s, "
                "on CPU %s%s\n",
                kids[i].name.c_str(), static_cast<long long>(d.minflt), static_cast<long long>(d.majflt),
                static_cast<long long>(d.nvcsw), static_cast<long long>(d.nivcsw),
                ms_text(d.run_delay_ns / 1000).c_str(), ms_text(d.exec_ns / 1000).c_str(),
                d.valid ? "" : " (not sampled over the whole run)");
    char b[160];
    std::snprintf(b, sizeof b, "%s%s majflt %lld nivcsw %lld run delay %.0f ms", i ? ", " : "", kids[i].name.c_str(),
                  static_cast<long long>(d.majflt), static_cast<long long>(d.nivcsw),
                  static_cast<double>(d.run_delay_ns) * 1e-6);
    proc_summary += b;
  }
}

// A cause for each late tick the streams show and for each watchdog stop.
void report_late_ticks_and_stops(LoadRun& r, StallFigures& sf) {
  const tools::StallMonitor& monitor = *r.monitor;
  const Probe& probe = r.probe;
  const std::vector<Child>& kids = r.kids;
  const std::vector<MoveRecord>& moves = r.moves;
  auto& rt = r.rt;
  auto& late_hist = r.late_hist;
  const bool top = sf.top;
  const std::vector<std::string>& cpus_of = sf.cpus_of;
  // Late ticks as the streams show them (gaps of four periods or more in a 2 kHz stream, of a
  // frame and a half in the poses), each put to a cause if the monitor measured one.
  std::printf("  late ticks in the streams, by cause (the worst three each):\n");
  const GapCauses& gc_servo = sf.gc_servo = explain_gaps(monitor, probe.servo_gaps, 0, cpus_of[0], top, "setpoint", "controller");
  const GapCauses& gc_pose = sf.gc_pose = explain_gaps(monitor, probe.pose_gaps, 1, cpus_of[1], top, "pose", "vision");
  const GapCauses& gc_enc = sf.gc_enc = explain_gaps(monitor, probe.encoder_gaps, 2, cpus_of[2], top, "encoder", "stage");
  // The processes' own counts of late ticks, all and those 2 ms late or more (their histograms).
  auto late_counts = [&](const char* name) {
    const auto& h = late_hist[name];
    const int64_t over_2ms = std::accumulate(h.begin() + std::min<size_t>(1, h.size()), h.end(), int64_t{0});
    return std::to_string(static_cast<long long>(rt[name]["late"])) + " late ticks, " + std::to_string(over_2ms) +
           " of them 2 ms or more";
  };
  std::printf("  setpoint gaps >= %s: %s; the controller counted %s\n", ms_text(kLateGapUs).c_str(),
              gc_servo.line().c_str(), late_counts("controller").c_str());
  std::printf("  encoder gaps >= %s: %s; the stage counted %s\n", ms_text(kLateGapUs).c_str(), gc_enc.line().c_str(),
              late_counts("stage").c_str());
  std::printf("  pose gaps >= %s: %s; the vision service counted %s\n", ms_text(kLatePoseGapUs).c_str(),
              gc_pose.line().c_str(), late_counts("vision").c_str());
  // Each move a watchdog stopped, with the cause of the stream gap that set it off.
  int &stops_attributed = sf.stops_attributed, &stops = sf.stops;
  for (const auto& m : moves) {
    if (m.result.converged || m.result.timed_out) continue;
    ++stops;
    struct {
      const char* stream;
      int task;
      int64_t gap_us, end_us;
    } const gaps[] = {{"encoder", 2, m.gap_encoder_us, m.gap_encoder_end_us},
                      {"setpoint", 0, m.gap_servo_us, m.gap_servo_end_us},
                      {"pose", 1, m.gap_pose_us, m.gap_pose_end_us}};
    const auto* worst = &gaps[0];
    for (const auto& g : gaps) {
      // Relative to each stream's period: a 100 ms pose gap is six frames, a 100 ms encoder gap 200 ticks.
      const int64_t per = g.task == 1 ? kCameraPeriodUs : kPeriodUs;
      const int64_t wper = worst->task == 1 ? kCameraPeriodUs : kPeriodUs;
      if (g.gap_us / per > worst->gap_us / wper) worst = &g;
    }
    const size_t t = static_cast<size_t>(worst->task);
    const tools::Explanation ex =
        tools::explain_silence(monitor.window(worst->end_us - worst->gap_us, worst->end_us), worst->task,
                               worst->gap_us, cpus_of[t], top);
    stops_attributed += ex.cause != tools::StallCause::kNotMeasured ? 1 : 0;
    std::printf("  move %d stopped (reason %d): its %s gap of %s (%s) ending %.3f s after the request: %s: %s\n",
                m.job.request_id, m.result.reason, worst->stream, ms_text(worst->gap_us).c_str(), kids[t].name.c_str(),
                static_cast<double>(worst->end_us - m.job.start_us) * 1e-6, tools::cause_name(ex.cause),
                ex.text.c_str());
  }


}

// The processes' reports, and the two summary lines.
void print_summary(LoadRun& r, const StallFigures& sf) {
  const Probe& probe = r.probe;
  const std::vector<std::vector<MemSample>>& mem = r.mem;
  const std::vector<MoveRecord>& moves = r.moves;
  const rrr_msgs::controller_status_t& final_status = r.final_status;
  const int64_t rcvbuf_errors = r.rcvbuf_errors, t0 = r.t0, t_run_end = r.t_run_end;
  auto& rt = r.rt;
  const int converged = r.converged, timed_out = r.timed_out, adjustments = r.adjustments, stalled = r.stalled,
            failed = r.failed;
  const double worst_err_um = r.worst_err_um, worst_s = r.worst_s, sum_s = r.sum_s;
  const int64_t scenes_not_measured = r.scenes_not_measured, explainable_skips = r.explainable_skips;
  const int64_t poses_used = r.poses_used, poses_superseded = r.poses_superseded, poses_lost = r.poses_lost;
  // The first or the last VmRSS sample (0 without one: the memory test says so).
  auto rss_kib_at = [](const std::vector<MemSample>& v, bool last) { return v.empty() ? 0 : (last ? v.back() : v.front()).rss_kib; };
  // --- Late ticks: reported, not failed.
  auto rv = [&](const char* n, const char* k) { return static_cast<long long>(rt[n][k]); };
  std::printf("  vision processing capture -> publication: p50 %lld us, p99 %lld us, max %lld us, "
              "%lld of %zu longer than a frame period\n",
              static_cast<long long>(r.proc_p50), static_cast<long long>(r.proc_p99),
              static_cast<long long>(r.proc_max),
              static_cast<long long>(r.slower_than_a_frame), r.proc.size());
  std::printf("  controller HOLD statuses during the run (watchdog: measurement late): %lld\n",
              static_cast<long long>(probe.hold_statuses));
  std::printf(
      "LOAD SUMMARY: %.0f s at %lld us / %lld us; moves %zu converged %d stopped-by-stall %d failed %d timed out %d "
      "(adjustments %d, mean %.2f s, worst %.2f s, worst truth error %.2f um); scenes %lld poses %lld not "
      "measured %lld (late explains <= %lld); poses used %lld superseded %lld lost %lld; kernel drops %lld; "
      "rejected %d (NO_POSE %lld) dropped %d; gaps servo %lld encoder %lld scene %lld pose %lld status %lld; "
      "late ticks stage %lld (max %lld us) vision %lld (max %lld us) controller %lld (max %lld us); "
      "RSS KiB stage %lld->%lld vision %lld->%lld controller %lld->%lld\n",
      static_cast<double>(t_run_end - t0) * 1e-6, static_cast<long long>(kPeriodUs),
      static_cast<long long>(kCameraPeriodUs), moves.size(), converged, stalled, failed, timed_out, adjustments,
      moves.empty() ? 0.0 : sum_s / static_cast<double>(moves.size()), worst_s, worst_err_um,
      static_cast<long long>(probe.scene.last), static_cast<long long>(probe.pose.last),
      static_cast<long long>(scenes_not_measured), static_cast<long long>(explainable_skips),
      static_cast<long long>(poses_used), static_cast<long long>(poses_superseded), static_cast<long long>(poses_lost),
      static_cast<long long>(rcvbuf_errors), final_status.measurements_rejected,
      static_cast<long long>(probe.poses_flagged_no_pose), final_status.messages_dropped,
      static_cast<long long>(probe.servo.missing), static_cast<long long>(probe.encoder.missing),
      static_cast<long long>(probe.scene.missing), static_cast<long long>(probe.pose.missing),
      static_cast<long long>(probe.status.missing), rv("stage", "late"), rv("stage", "max_late_us"),
      rv("vision", "late"), rv("vision", "max_late_us"), rv("controller", "late"), rv("controller", "max_late_us"),
      static_cast<long long>(rss_kib_at(mem[2], false)), static_cast<long long>(rss_kib_at(mem[2], true)),
      static_cast<long long>(rss_kib_at(mem[1], false)), static_cast<long long>(rss_kib_at(mem[1], true)),
      static_cast<long long>(rss_kib_at(mem[0], false)), static_cast<long long>(rss_kib_at(mem[0], true)));
  std::printf("LOAD STALLS: monitor %s; wake-ups over 2 ms %lld (held off after waking %lld, woken late %lld, "
              "with another CPU %lld); steal %lld ms; major faults %lld; %s; gaps setpoint %s; encoder %s; pose %s; "
              "watchdog stops %d, put to a measured stall %d\n",
              sf.wake_summary.c_str(), static_cast<long long>(sf.wake_late_2ms), static_cast<long long>(sf.wake_late_run_delay),
              static_cast<long long>(sf.wake_late_timer), static_cast<long long>(sf.wake_late_together),
              static_cast<long long>(sf.all_cpu.steal_ms), static_cast<long long>(sf.whole.vm.pgmajfault),
              sf.proc_summary.c_str(), sf.gc_servo.line().c_str(), sf.gc_enc.line().c_str(), sf.gc_pose.line().c_str(), sf.stops,
              sf.stops_attributed);
}

// What the stall monitor saw, the late ticks and the summary lines: reported, not failed.
void report_stalls(LoadRun& r) {
  StallFigures sf;
  report_wake_ups(r, sf);
  report_machine_and_processes(r, sf);
  report_late_ticks_and_stops(r, sf);
  print_summary(r, sf);
}

class Load : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    run_ = new LoadRun;
    if (!in_private_netns()) return;
    run_load(*run_);
    if (!run_->complete) return;
    take_figures(*run_);
    report_stalls(*run_);
  }
  static void TearDownTestSuite() {
    delete run_;
    run_ = nullptr;
  }
  void SetUp() override {
    if (!in_private_netns()) GTEST_SKIP() << "not inside a private network namespace (run via scripts/in_netns.sh)";
    ASSERT_TRUE(run_->complete) << "the load run did not get to its end (the failures before the first test say why)";
  }
  static LoadRun* run_;
};

LoadRun* Load::run_ = nullptr;

TEST_F(Load, MemoryOfEachProcessIsFlatAfterTheWarmUp) {
  const LoadRun& r = *run_;
  for (size_t i = 0; i < r.kids.size(); ++i) {
    ASSERT_GE(r.mem[i].size(), 3u) << r.kids[i].name;
    const MemGrowth g = mem_growth(r.mem[i], r.warmup_us);
    ASSERT_NE(g.base, nullptr) << r.kids[i].name << ": no sample after the warm-up";
    EXPECT_LT(g.rss_growth, kMaxGrowthKiB) << r.kids[i].name << ": VmRSS grows after the warm-up";
    EXPECT_LT(g.hwm_growth, kMaxGrowthKiB) << r.kids[i].name << ": VmHWM grows after the warm-up";
  }
}

// The setpoint, feedback, scene, pose and status streams as this process received them.
TEST_F(Load, EveryStreamArrivesWithoutAGapARepeatOrAKernelDrop) {
  const Probe& probe = run_->probe;
  for (const auto& [name, s] : streams(probe)) {
    EXPECT_EQ(s->gaps, 0) << name << ": sequence gaps";
    EXPECT_EQ(s->backwards, 0) << name << ": repeated or reordered";
  }
  EXPECT_EQ(probe.undecodable, 0);
  EXPECT_EQ(run_->rcvbuf_errors, 0) << "datagrams lost in a socket buffer";
  EXPECT_EQ(probe.pose.first, 1) << "the first pose of the vision service was not seen";
  EXPECT_EQ(probe.scene.first, 1) << "the first scene of the stage was not seen";
}

// When more than one scene waits at a tick the vision service measures only the newest; a tick
// late by L leaves at most floor((L + period) / camera period) scenes unmeasured.
TEST_F(Load, TheVisionServiceMeasuredEverySceneButThoseItsLateTicksExplain) {
  const LoadRun& r = *run_;
  const auto vh = r.late_hist.find("vision");
  EXPECT_EQ(vh == r.late_hist.end() ? 0 : vh->second.size(), static_cast<size_t>(runtime::kLateBuckets))
      << "no lateness histogram from the vision service";
  EXPECT_GE(r.scenes_not_measured, 0);
  EXPECT_LE(r.scenes_not_measured, r.explainable_skips)
      << "the vision service left more scenes unmeasured than its late ticks explain";
}

TEST_F(Load, TheControllerRejectedOnlyTheNoPosePosesAndLostNothing) {
  const LoadRun& r = *run_;
  const Probe& probe = r.probe;
  const rrr_msgs::controller_status_t& final_status = r.final_status;
  ASSERT_GT(probe.status.received, 0);
  EXPECT_EQ(probe.boot_ids_seen, 1) << "the controller restarted";
  EXPECT_EQ(final_status.measurements_rejected, probe.poses_flagged_no_pose)
      << "the controller refused measurements other than the NO_POSE ones";
  EXPECT_EQ(final_status.messages_dropped, 0);
  // Nothing else lost or refused either (one counter per cause).
  EXPECT_EQ(final_status.inbox_overflows, 0);
  EXPECT_EQ(final_status.requests_refused, 0);
  EXPECT_EQ(final_status.requests_without_feedback, 0);
  EXPECT_EQ(final_status.encoder_readings_rejected, 0);
  EXPECT_TRUE(r.status_after_last_pose) << "no controller status after the last pose";
  if (probe.poses_flagged_no_pose == 0) {
    EXPECT_EQ(final_status.last_measurement_utime, probe.last_pose_utime)
        << "the last pose published is not the last one the controller accepted";
  }
}

// Each OK or two-marker pose shows up in the setpoint stream as the measurement a setpoint uses,
// unless a later pose arrived at the same tick (a controller tick late by more than two periods).
TEST_F(Load, EveryPoseTheControllerShouldTakeIsUsedByASetpoint) {
  EXPECT_EQ(run_->poses_lost, 0) << "poses published that the controller never used";
}

// A move failed because a process did not run for longer than the controller's limits is the
// limit working (reported); any other end but convergence is a failure: shorter stalls are
// ridden out.
TEST_F(Load, MovesConvergeWithinTenMicrometresOrStopForAStallBeyondTheLimits) {
  const LoadRun& r = *run_;
  RecordProperty("moves", static_cast<int>(r.moves.size()));
  ASSERT_GE(r.moves.size(), 4u) << "too few moves to load the stage";
  EXPECT_EQ(r.failed, 0) << "moves that did not converge, not explained by a stall";
  EXPECT_GT(r.converged, 0);
  EXPECT_LT(r.worst_err_um, 10.0) << "a converged move ended farther than 10 um (truth) from its target";
}

TEST_F(Load, EachProcessRunsWithItsRealTimeDefaults) {
  check_realtime_defaults(*run_->monitor, run_->kids, run_->t_run_end);
}

TEST_F(Load, EachProcessRanToTheEndExitedZeroAndReportedItsTicks) {
  const LoadRun& r = *run_;
  for (size_t i = 0; i < r.kids.size(); ++i) {
    const Child& c = r.kids[i];
    EXPECT_TRUE(r.alive_at_end[i]) << c.name << " exited during the run: " << slurp(c.log);
    EXPECT_EQ(c.rc, 0) << c.name << " exit status; its log:\n" << slurp(c.log);
    const auto rt = r.rt.find(c.name);
    EXPECT_FALSE(rt == r.rt.end() || rt->second.empty()) << c.name << ": no realtime report; its log:\n" << slurp(c.log);
    std::printf("  %-10s %s", c.name.c_str(), slurp(c.log).c_str());
  }
  const auto controller = r.rt.find("controller");
  if (controller != r.rt.end() && controller->second.count("late")) {
    RecordProperty("late_ticks_controller", static_cast<int>(controller->second.at("late")));
  }
}

}  // namespace
}  // namespace rrr::system

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  if (const char* e = std::getenv("RRR_LOAD_DURATION_S")) rrr::system::g_duration_s = std::atof(e);
  if (const char* e = std::getenv("RRR_LOAD_WARMUP_S")) rrr::system::g_warmup_s = std::atof(e);
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--duration-s") == 0) rrr::system::g_duration_s = std::atof(argv[i + 1]);
    if (std::strcmp(argv[i], "--warmup-s") == 0) rrr::system::g_warmup_s = std::atof(argv[i + 1]);
  }
  if (rrr::system::g_duration_s < 10) {
    std::fprintf(stderr, "test_load: duration below 10 s is no load test\n");
    return 2;
  }
  const int rc = RUN_ALL_TESTS();
  if (!GTEST_FLAG_GET(list_tests) && ::testing::UnitTest::GetInstance()->test_to_run_count() == 0) {
    std::fprintf(stderr, "test_load: no test selected (--gtest_filter=%s)\n", GTEST_FLAG_GET(filter).c_str());
    return 1;
  }
  return rc;
}
