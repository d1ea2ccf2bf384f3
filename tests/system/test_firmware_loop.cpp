// Fault rows with the firmware in the loop: the STM32F405 image under QEMU (netduinoplus2, lockstep,
// -icount shift=0) is the controller, behind a BridgeNode in this test process; rrr-stage and
// rrr-vision run as processes in lockstep over udpm (ttl=0) inside the private network namespace
// of in_netns.sh, as in the other fault tests. The test owns QEMU and puts a tap on the serial line
// (a socket pair between the bridge and QEMU's socket, relayed by a thread) through which it
// injects bytes in either direction, always between two frames, so that only the injected frames
// can be bad.
#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <deque>
#include <functional>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "loopback_support.hpp"
#include "rrr/bridge/bridge_node.hpp"
#include "rrr/controller/wire_inbox.hpp"
#include "rrr/core/intake.hpp"
#include "rrr/core/kinematics.hpp"
#include "rrr/convert/convert.hpp"
#include "rrr/firmware_link/qemu.hpp"
#include "rrr/runtime/channels.hpp"
#include "rrr/runtime/inbox.hpp"
#include "rrr/runtime/lockstep.hpp"
#include "rrr/wire/frame.hpp"
#include "rrr/wire/lcm_codec.hpp"
#include "rrr_msgs/controller_status_t.hpp"
#include "rrr_msgs/move_request_t.hpp"
#include "rrr_msgs/pose_measurement_t.hpp"
#include "rrr_msgs/sim_ack_t.hpp"

namespace rrr::system {
namespace {

using namespace loopback;
using A = rrr_msgs::sim_ack_t;
using S = rrr_msgs::controller_status_t;
using P = rrr_msgs::pose_measurement_t;
using Bytes = std::vector<uint8_t>;

constexpr const char* kRawPose = "RRR_POSE_RAW";  // vision -> proxy

// The serial line with a tap: the bridge gets one end of a socket pair, a thread relays the other
// end to QEMU's socket and back. inject_*() hands bytes to the relay and returns when they are
// written, at a frame boundary (after a delimiter, or with nothing in flight).
class SerialTap {
 public:
  explicit SerialTap(int qemu_fd) : qemu_(qemu_fd) {
    int sv[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) throw std::runtime_error("socketpair");
    bridge_end_ = sv[0];
    relay_end_ = sv[1];
    if (::pipe2(wake_, O_CLOEXEC | O_NONBLOCK) != 0) throw std::runtime_error("pipe2");
    thread_ = std::thread([this] { run(); });
  }
  ~SerialTap() {
    stop_ = true;
    wake();
    thread_.join();
    for (int fd : {bridge_end_, relay_end_, wake_[0], wake_[1]}) ::close(fd);
  }
  SerialTap(const SerialTap&) = delete;
  SerialTap& operator=(const SerialTap&) = delete;

  int bridge_fd() const { return bridge_end_; }
  void inject_to_firmware(const Bytes& b) { inject(0, b); }
  void inject_to_bridge(const Bytes& b) { inject(1, b); }
  bool qemu_gone() const { return qemu_gone_; }

 private:
  struct Dir {
    int from, to;
    bool at_boundary = true;  // the last byte passed on was a delimiter
    std::deque<Bytes> pending;
  };
  void wake() {
    const char c = 1;
    [[maybe_unused]] const ssize_t n = ::write(wake_[1], &c, 1);
  }
  void inject(int d, const Bytes& b) {
    std::unique_lock<std::mutex> lock(mu_);
    dirs_[d].pending.push_back(b);
    ++queued_;
    wake();
    cv_.wait(lock, [&] { return written_ >= queued_ || stop_ || qemu_gone_; });
  }
  static bool write_all(int fd, const uint8_t* p, size_t n) {
    while (n > 0) {
      const ssize_t w = ::write(fd, p, n);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) return false;
      p += w;
      n -= static_cast<size_t>(w);
    }
    return true;
  }
  // Writes what is queued for this direction if it is at a frame boundary.
  void flush_injections(Dir& d) {
    std::lock_guard<std::mutex> lock(mu_);
    while (d.at_boundary && !d.pending.empty()) {
      write_all(d.to, d.pending.front().data(), d.pending.front().size());
      d.pending.pop_front();
      ++written_;
    }
    cv_.notify_all();
  }
  void run() {
    dirs_[0].from = relay_end_;
    dirs_[0].to = qemu_;
    dirs_[1].from = qemu_;
    dirs_[1].to = relay_end_;
    uint8_t buf[4096];
    while (!stop_) {
      pollfd fds[3] = {{relay_end_, POLLIN, 0}, {qemu_, POLLIN, 0}, {wake_[0], POLLIN, 0}};
      if (::poll(fds, 3, 100) < 0 && errno != EINTR) break;
      if (fds[2].revents & POLLIN) {
        char c[64];
        while (::read(wake_[0], c, sizeof c) > 0) {
        }
      }
      for (int k = 0; k < 2; ++k) {
        Dir& d = dirs_[k];
        if (fds[k].revents & (POLLIN | POLLHUP | POLLERR)) {
          const ssize_t n = ::read(d.from, buf, sizeof buf);
          if (n <= 0) {
            if (k == 1) {  // QEMU went away: so does the bridge's line
              qemu_gone_ = true;
              ::shutdown(relay_end_, SHUT_RDWR);
              std::lock_guard<std::mutex> lock(mu_);
              cv_.notify_all();
              return;
            }
            continue;
          }
          // Pass on frame by frame, so that an injection lands between two frames.
          size_t start = 0;
          for (size_t i = 0; i < static_cast<size_t>(n); ++i) {
            if (buf[i] != 0) continue;
            write_all(d.to, buf + start, i + 1 - start);
            start = i + 1;
            d.at_boundary = true;
            flush_injections(d);
          }
          if (start < static_cast<size_t>(n)) {
            write_all(d.to, buf + start, static_cast<size_t>(n) - start);
            d.at_boundary = false;
          }
        }
        flush_injections(d);
      }
    }
  }

  int qemu_;
  int bridge_end_ = -1, relay_end_ = -1;
  int wake_[2] = {-1, -1};
  Dir dirs_[2];
  std::mutex mu_;
  std::condition_variable cv_;
  uint64_t queued_ = 0, written_ = 0;
  std::atomic<bool> stop_{false}, qemu_gone_{false};
  std::thread thread_;
};

// QEMU running the firmware, the tap on its line, and the bridge on the tap.
struct Firmware {
  std::unique_ptr<firmware_link::QemuProcess> qemu;
  std::unique_ptr<SerialTap> tap;
  static firmware_link::QemuOptions options(int64_t boot_id) {
    firmware_link::QemuOptions o;
    o.elf = RRR_FIRMWARE_ELF;
    o.qemu = RRR_QEMU_BIN;
    o.boot_id = boot_id;
    o.lockstep = true;
    o.icount = true;
    o.log_path = ::testing::TempDir() + "firmware_loop_boot" + std::to_string(boot_id) + ".log";
    return o;
  }
  void start(int64_t boot_id) {
    tap.reset();
    qemu = std::make_unique<firmware_link::QemuProcess>(options(boot_id));
    tap = std::make_unique<SerialTap>(qemu->fd());
  }
};

bridge::BridgeParams test_bridge_params() {
  bridge::BridgeParams p;
  p.lockstep = true;
  p.throw_on_link_loss = false;  // the QEMU-killed row reads link_up() instead
  return p;
}

// One frame on the line, as the wire sends it.
Bytes frame(const char* channel, const Bytes& msg) {
  Bytes out(wire::kMaxFrame + 64);
  const size_t n = wire::frame_encode(channel, msg.data(), msg.size(), out.data(), out.size());
  out.resize(n);
  return out;
}

// COBS of a payload and the delimiter (the wire's encoder), so that a frame can be built with a
// wrong CRC.
Bytes cobs(const Bytes& in) {
  Bytes out(wire::cobs_max_encoded(in.size()) + 1);
  out.resize(wire::cobs_encode(in.data(), in.size(), out.data(), out.size()));
  return out;
}

// [channel_len][channel][message][CRC-32 LE] with the CRC's lowest bit flipped, COBS-encoded. The
// same bytes with the right CRC must be the wire's own frame (checked), so only the CRC is wrong.
Bytes frame_with_bad_crc(const char* channel, const Bytes& msg) {
  Bytes payload;
  payload.push_back(static_cast<uint8_t>(std::strlen(channel)));
  payload.insert(payload.end(), channel, channel + std::strlen(channel));
  payload.insert(payload.end(), msg.begin(), msg.end());
  const uint32_t crc = wire::crc32(payload.data(), payload.size());
  Bytes good = payload;
  for (int i = 0; i < 4; ++i) good.push_back(static_cast<uint8_t>(crc >> (8 * i)));
  EXPECT_EQ(cobs(good), frame(channel, msg)) << "the payload is not the wire's frame of this message";
  good[good.size() - 4] ^= 0x01;
  return cobs(good);
}

template <class W>
Bytes encoded(const W& m) {
  Bytes b(wire::kEncodedSize<W>);
  b.resize(wire::encode(m, b.data(), b.size()));
  return b;
}

class FirmwareLoop : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!in_private_netns()) GTEST_SKIP() << "not inside a private network namespace (run via scripts/in_netns.sh)";
  }
};

std::vector<std::string> stage_args() { return args(RRR_STAGE_BIN, {"--lockstep", "--cpu", "0"}); }
std::vector<std::string> vision_args(const std::vector<std::string>& more = {}) {
  std::vector<std::string> a = {"--lockstep", "--cpu", "1"};
  a.insert(a.end(), more.begin(), more.end());
  return args(RRR_VISION_BIN, a);
}

// The stage and the vision service as processes, the firmware and its bridge here.
struct Loop {
  Proc stage, vision;
  lcm::LCM lcm{kUrl};
  runtime::LockstepMaster master{lcm, {A::NODE_STAGE, A::NODE_VISION}};
  Firmware fw;
  std::unique_ptr<bridge::BridgeNode> bridge;
  std::unique_ptr<Watch> watch;
  int64_t t = 0;
  explicit Loop(const std::vector<std::string>& vision_more = {}) {
    std::signal(SIGPIPE, SIG_IGN);  // a write to a killed QEMU's line is an error, not the end of the test
    stage = spawn(stage_args());
    vision = spawn(vision_args(vision_more));
    fw.start(1);
    bridge = std::make_unique<bridge::BridgeNode>(lcm, fw.tap->bridge_fd(), test_bridge_params());
    watch = std::make_unique<Watch>(lcm);
  }
  ~Loop() {
    master.stop();
    for (Proc* p : {&stage, &vision}) {
      if (p->pid > 0) {
        kill(p->pid, SIGTERM);
        wait_exit(*p, 3000);
      }
    }
  }
  // One tick of everything; local nodes after the bridge.
  ::testing::AssertionResult tick(const std::vector<runtime::Node*>& more = {}) {
    t += runtime::kBasePeriodUs;
    std::vector<runtime::Node*> local = {bridge.get()};
    local.insert(local.end(), more.begin(), more.end());
    if (!master.tick(t, local)) return ::testing::AssertionFailure() << "no ack from " << master.missing() << " at t = " << t;
    return ::testing::AssertionSuccess();
  }
};

// Fault row "bytes on the serial line that are not a frame": random bytes, frames with a bad
// CRC, truncated frames and foreign frames (good CRC, unknown channel or a payload of another
// type), injected both ways between the bridge and the firmware during a move; and LCM messages
// on the controller's channels that do not decode. One such move (the fixture's set-up, once),
// and a test per property: each is dropped and counted where it arrives, exactly once; the move
// converges.
class BadFramesOnTheSerialLine : public FirmwareLoop {
 protected:
  struct Sent {
    int random = 0, bad_crc = 0, truncated = 0, unknown_channel = 0, wrong_type = 0;
    int bad() const { return random + bad_crc + truncated; }
  };
  struct Run {
    bool complete = false;
    Sent to_fw, to_bridge;
    int lcm_junk = 0;
    S before{};                // the firmware's counters before the first injection
    bool have_before = false;
    S status{};                // ... and at the end
    rrr_msgs::serial_bridge_status_t bridge{};
    std::vector<int64_t> boot_ids;  // of every status seen
    int fw_link = 0, fw_dropped = 0;  // the firmware's link counters and messages_dropped, since `before`
    MoveResult result{};
  };

  static void SetUpTestSuite() {
    run_ = new Run;
    if (in_private_netns()) move(*run_);
  }
  static void TearDownTestSuite() {
    delete run_;
    run_ = nullptr;
  }
  void SetUp() override {
    FirmwareLoop::SetUp();
    if (IsSkipped()) return;
    ASSERT_TRUE(run_->complete) << "the move did not get to its end (the failures before the first test say why)";
    ASSERT_TRUE(run_->have_before);
  }

  static void move(Run& f) {
    Loop L;
    ASSERT_TRUE(L.master.roll_call(15000)) << L.master.missing();
    MoveJob job = job_to(30, 60);
    job.request_id = 61;
    MoveDriver driver(L.lcm, job);
    std::mt19937 rng(61);
    Sent &to_fw = f.to_fw, &to_bridge = f.to_bridge;
    int& lcm_junk = f.lcm_junk;
    // A well-formed message to corrupt: a pose (what the firmware decodes) or a status.
    auto some_message = [&](bool to_firmware) {
      if (to_firmware) {
        core::msg::PoseMeasurement m{};
        m.utime = L.t;
        return std::make_pair(core::msg::kChannelPose, encoded(m));
      }
      core::msg::ControllerStatus m{};
      m.utime = L.t;
      return std::make_pair(core::msg::kChannelStatus, encoded(m));
    };
    auto inject = [&](int kind, bool to_firmware) {
      Sent& s = to_firmware ? to_fw : to_bridge;
      Bytes b;
      switch (kind) {
        case 0: {  // random bytes without a delimiter among them, then one: one bad frame
          b.resize(1 + rng() % 120);
          for (auto& x : b) x = static_cast<uint8_t>(1 + rng() % 255);
          b.push_back(0);
          ++s.random;
          break;
        }
        case 1: {  // a well-formed frame whose CRC is off by one bit
          const auto [ch, m] = some_message(to_firmware);
          b = frame_with_bad_crc(ch, m);
          ++s.bad_crc;
          break;
        }
        case 2: {  // a good frame cut short, then the delimiter
          const auto [ch, m] = some_message(to_firmware);
          b = frame(ch, m);
          b.resize(b.size() / 2);
          b.push_back(0);
          ++s.truncated;
          break;
        }
        case 3: {  // a good frame on a channel nobody speaks
          core::msg::SimAck m{};
          b = frame("RRR_FOREIGN", encoded(m));
          ++s.unknown_channel;
          break;
        }
        case 4: {  // a good frame on a known channel carrying another type (wrong fingerprint)
          core::msg::SimAck m{};
          b = frame(to_firmware ? core::msg::kChannelPose : core::msg::kChannelStatus, encoded(m));
          ++s.wrong_type;
          break;
        }
      }
      if (to_firmware) {
        L.fw.tap->inject_to_firmware(b);
      } else {
        L.fw.tap->inject_to_bridge(b);
      }
    };
    // Counters before (the firmware's status, the bridge's).
    int k = 0;
    S& before = f.before;
    bool& have_before = f.have_before;
    while (!driver.done() && L.t < 40000000) {
      ASSERT_TRUE(L.tick({&driver}));
      if (!have_before && L.watch->statuses.size() > 0) {
        before = L.watch->status;
        have_before = true;
      }
      if (have_before && L.t >= job.start_us && (L.t / 1000) % 7 == 0 && k < 200) {
        inject(k % 5, (k / 5) % 2 == 0);
        ++k;
      }
      if (have_before && (L.t / 1000) % 53 == 0 && lcm_junk < 20) {  // LCM bytes that are no message
        Bytes junk(1 + rng() % 60);
        for (auto& x : junk) x = static_cast<uint8_t>(rng());
        L.lcm.publish(lcm_junk % 2 ? channels::kPose : channels::kEncoder, junk.data(), static_cast<unsigned>(junk.size()));
        ++lcm_junk;
      }
    }
    for (int i = 0; i < 60; ++i) ASSERT_TRUE(L.tick());
    f.result = driver.result();
    f.status = L.watch->status;
    f.bridge = L.bridge->status();
    for (const S& st : L.watch->statuses) f.boot_ids.push_back(st.boot_id);
    const MoveResult& r = f.result;
    const S& s = f.status;
    const rrr_msgs::serial_bridge_status_t& b = f.bridge;
    const int fw_link = f.fw_link = (s.link_crc_errors - before.link_crc_errors) + (s.link_framing_errors - before.link_framing_errors) +
                        (s.link_overruns - before.link_overruns);
    const int fw_dropped = f.fw_dropped = s.messages_dropped - before.messages_dropped;
    std::printf("to the firmware: %d random, %d bad CRC, %d truncated, %d unknown channel, %d wrong type; firmware "
                "counted crc %d, framing %d, overruns %d (+%d), messages_dropped +%d\n",
                to_fw.random, to_fw.bad_crc, to_fw.truncated, to_fw.unknown_channel, to_fw.wrong_type,
                s.link_crc_errors, s.link_framing_errors, s.link_overruns, fw_link, fw_dropped);
    std::printf("to the bridge: %d random, %d bad CRC, %d truncated, %d unknown channel, %d wrong type; bridge "
                "counted crc %d, framing %d, overruns %d, unknown channel %d, undecodable %d; %d LCM junk messages: "
                "bridge lcm_undecodable %d\n",
                to_bridge.random, to_bridge.bad_crc, to_bridge.truncated, to_bridge.unknown_channel, to_bridge.wrong_type,
                b.crc_errors, b.framing_errors, b.overruns, b.unknown_channel_frames, b.undecodable_frames, lcm_junk,
                b.lcm_undecodable);
    std::printf("move %s after %d adjustments in %.2f s, truth error (%.3f, %.3f) um; frames to the firmware %lld, from "
                "it %lld; worst ack wait %.1f ms\n",
                r.converged ? "converged" : "NOT converged", r.adjustments, r.sim_time_s, r.final_error_x_um,
                r.final_error_y_um, static_cast<long long>(b.frames_to_firmware),
                static_cast<long long>(b.frames_from_firmware), b.worst_ack_us * 1e-3);
    f.complete = true;
  }
  static Run* run_;
};

BadFramesOnTheSerialLine::Run* BadFramesOnTheSerialLine::run_ = nullptr;

// Every bad frame once on its link counters, every foreign frame and every LCM message that
// did not decode once in messages_dropped.
TEST_F(BadFramesOnTheSerialLine, TheFirmwareCountsEachOnceOnItsLinkOrAsDropped) {
  const Run& f = *run_;
  const S& s = f.status;
  EXPECT_GE(f.to_fw.bad(), 30);
  EXPECT_EQ(f.fw_link, f.to_fw.bad());
  EXPECT_GE(s.link_crc_errors - f.before.link_crc_errors, f.to_fw.bad_crc);  // and truncated ones may be CRC errors
  EXPECT_EQ(f.fw_dropped, f.to_fw.unknown_channel + f.to_fw.wrong_type + f.lcm_junk);
}

// The same for what came from the firmware's side; nothing of it on the bus; the link stays up.
TEST_F(BadFramesOnTheSerialLine, TheBridgeCountsEachOnceAndPutsNoneOnTheBus) {
  const Run& f = *run_;
  const rrr_msgs::serial_bridge_status_t& b = f.bridge;
  EXPECT_GE(f.to_bridge.bad(), 30);
  EXPECT_EQ(static_cast<int>(b.crc_errors + b.framing_errors + b.overruns), f.to_bridge.bad());
  EXPECT_GE(b.crc_errors, f.to_bridge.bad_crc);
  EXPECT_EQ(b.unknown_channel_frames, f.to_bridge.unknown_channel);
  EXPECT_EQ(b.undecodable_frames, f.to_bridge.wrong_type);
  EXPECT_EQ(b.lcm_undecodable, f.lcm_junk);
  EXPECT_EQ(b.link_up, 1);
  EXPECT_EQ(b.ack_timeouts, 0);
  for (const int64_t boot_id : f.boot_ids) EXPECT_EQ(boot_id, 1) << "a status that is not the firmware's";
}

TEST_F(BadFramesOnTheSerialLine, TheMoveConvergesWithinTenMicrometres) {
  const MoveResult& r = run_->result;
  ASSERT_TRUE(r.finished);
  EXPECT_TRUE(r.converged);
  EXPECT_LT(std::abs(r.final_error_x_um), 10.0);
  EXPECT_LT(std::abs(r.final_error_y_um), 10.0);
}

// Fault row "stale and out-of-order measurements": a proxy on the pose path holds every third
// pose back by 80 ms (older than 70 ms when it arrives, and behind newer ones) and sends every
// fifth twice. The firmware refuses each of them (measurements_rejected), never uses one out of
// order or older than 70 ms, and the move converges.
TEST_F(FirmwareLoop, StaleAndOutOfOrderMeasurementsAreRefused) {
  Loop L({"--pose-channel", kRawPose});
  ASSERT_TRUE(L.master.roll_call(15000)) << L.master.missing();
  runtime::Inbox<P, controller::pose_published_at> raw(L.lcm, kRawPose, 64);
  std::deque<std::pair<int64_t, P>> later;
  int seen = 0, held = 0, released = 0, doubled = 0;
  bool faults = true;  // off after the move: the tail only lets the held poses out
  struct Proxy : runtime::Node {
    std::function<void(int64_t)> f;
    const char* name() const override { return "pose-proxy"; }
    int8_t id() const override { return 0; }
    void tick(int64_t t) override { f(t); }
  } proxy;
  proxy.f = [&](int64_t t) {
    raw.take_before(t, [&](const P& m) {
      if (!faults) {
        L.lcm.publish(channels::kPose, &m);
        return;
      }
      ++seen;
      if (seen % 3 == 0) {
        later.push_back({t + 80000, m});
        ++held;
        return;
      }
      L.lcm.publish(channels::kPose, &m);
      if (seen % 5 == 0) {
        L.lcm.publish(channels::kPose, &m);
        ++doubled;
      }
    });
    while (!later.empty() && later.front().first <= t) {
      L.lcm.publish(channels::kPose, &later.front().second);
      later.pop_front();
      ++released;
    }
  };
  MoveJob job = job_to(-30, 60);
  job.request_id = 62;
  MoveDriver driver(L.lcm, job);
  while (!driver.done() && L.t < 40000000) ASSERT_TRUE(L.tick({&proxy, &driver}));
  faults = false;
  const int64_t t_done = L.t;
  // Until every held pose is out and refused, and a status has said so (50 Hz).
  for (int i = 0; i < 150; ++i) ASSERT_TRUE(L.tick({&proxy}));
  const MoveResult& r = driver.result();
  int used = 0, out_of_order = 0;
  int64_t prev = 0, oldest_us = 0;
  for (const auto& sp : L.watch->servo) {
    if (sp.measurement_utime == prev) continue;
    if (sp.measurement_utime < prev) ++out_of_order;
    oldest_us = std::max(oldest_us, sp.utime - sp.measurement_utime);
    prev = sp.measurement_utime;
    if (sp.utime <= t_done) ++used;  // during the move, while the proxy was at work
  }
  const S& s = L.watch->status;
  std::printf("proxy: %d poses, %d held back 80 ms (%d sent), %d sent twice. Firmware: %d measurements used, %d out of order, "
              "oldest %.1f ms when used; measurements_rejected %d; move %s after %d adjustments, truth error "
              "(%.3f, %.3f) um\n",
              seen, held, released, doubled, used, out_of_order, oldest_us * 1e-3, s.measurements_rejected,
              r.converged ? "converged" : "NOT converged", r.adjustments, r.final_error_x_um, r.final_error_y_um);
  EXPECT_GT(held, 10);
  EXPECT_GT(doubled, 5);
  EXPECT_EQ(out_of_order, 0);
  EXPECT_LE(oldest_us, 70000 + 1000);
  // Every held-back pose arrives stale (80 ms > 70 ms) and behind a newer one; every copy is
  // not newer than itself. The refusals also count poses without markers, so at least these.
  EXPECT_EQ(released, held);
  EXPECT_GE(s.measurements_rejected, held + doubled);
  EXPECT_LE(used, seen - held);
  ASSERT_TRUE(r.finished);
  EXPECT_TRUE(r.converged);
  EXPECT_LT(std::abs(r.final_error_x_um), 10.0);
  EXPECT_LT(std::abs(r.final_error_y_um), 10.0);
}

// Fault row "drive feedback lost": the stage process is killed during the first movement. The
// firmware sees the encoder gap (50 ms), holds the cycle with REASON_FEEDBACK_LOST and sends only
// disabled setpoints; no reading comes back within the hold limit (2 s), so the cycle fails and
// the host's move ends with that reason.
TEST_F(FirmwareLoop, DriveFeedbackLostStopsMotion) {
  Loop L;
  ASSERT_TRUE(L.master.roll_call(15000)) << L.master.missing();
  MoveJob job = job_to(-60, 60);
  job.request_id = 63;
  MoveDriver driver(L.lcm, job);
  const int64_t kill_at = job.start_us + 300000;
  int64_t last_encoder_us = 0;
  while (L.t < kill_at + 2300000) {
    if (L.t + runtime::kBasePeriodUs == kill_at) {
      EXPECT_EQ(L.watch->status.state, S::STATE_MOVING);
      kill(L.stage.pid, SIGKILL);
      wait_exit(L.stage, 2000);
      L.master.set_nodes({A::NODE_VISION});
      last_encoder_us = L.t;
    }
    ASSERT_TRUE(L.tick({&driver}));
  }
  const S* stop = nullptr;
  for (const S& st : L.watch->statuses) {
    if (st.stop_reason == S::REASON_FEEDBACK_LOST) {
      stop = &st;
      break;
    }
  }
  ASSERT_NE(stop, nullptr) << "no status with REASON_FEEDBACK_LOST";
  int enabled_after = 0;
  for (const auto& sp : L.watch->servo) {
    if (sp.utime > stop->utime && sp.enabled) ++enabled_after;
  }
  const MoveResult& r = driver.result();
  std::printf("stage killed at %.3f s: firmware stopped %.1f ms after the last encoder reading (state %d, reason %d); "
              "%d enabled setpoints after; host's move finished %d, reason %d\n",
              kill_at * 1e-6, (stop->utime - last_encoder_us) * 1e-3, stop->state, stop->stop_reason, enabled_after,
              r.finished, r.reason);
  EXPECT_LE(stop->utime - last_encoder_us, 50000 + 2000);
  EXPECT_EQ(stop->state, S::STATE_HOLD);
  EXPECT_EQ(L.watch->status.state, S::STATE_FAILED);
  EXPECT_EQ(L.watch->status.stop_reason, S::REASON_FEEDBACK_LOST);
  ASSERT_FALSE(L.watch->servo.empty());
  EXPECT_EQ(L.watch->servo.back().enabled, 0);
  EXPECT_EQ(enabled_after, 0);
  EXPECT_TRUE(r.finished);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.reason, S::REASON_FEEDBACK_LOST);
}

// Fault row "a request that breaks a bound": refused by the firmware before any motion, with the
// reason, the limit and its value or chain; no setpoint moves; a sane request afterwards runs.
TEST_F(FirmwareLoop, RequestsBreakingABoundAreRefusedWithTheLimit) {
  // A parallel singularity with every elbow open, near (-168, 0) mm at -0.6 rad on the
  // theoretical model (the firmware's flash): only the condition number refuses it. The core's
  // integer condition number here, to compare with what the firmware reports.
  core::PreparedModel pm;
  ASSERT_EQ(core::prepare_model(convert::to_fixed(load_model("theoretical")), pm), core::ModelStatus::ok);
  core::msg::MoveRequest parallel{};
  int32_t parallel_cond = 0;
  for (double y = -3; y <= 3; y += 0.25) {
    core::msg::MoveRequest mr{};  // the request the firmware will get, in its own conversion
    mr.x_nm = -168000000;
    mr.y_nm = static_cast<int32_t>(std::lround(y * 1e6));
    mr.phi_nrad = -600000000;
    const core::PoseFx q = core::request_target(mr);
    const core::IkFx ik = core::inverse_kinematics(pm, q);
    if (ik.status != core::IkStatus::ok) continue;
    int32_t sine_milli = 1000;
    for (int i = 0; i < 3; ++i) {
      sine_milli = std::min<int32_t>(sine_milli, static_cast<int32_t>(std::llabs(ik.elbow_nm[i]) * 1000 / pm.chains[i].a_nm));
    }
    const int32_t cond = core::condition_milli(pm, q, ik);
    if (sine_milli >= 150 && cond > parallel_cond) {
      parallel = mr;
      parallel_cond = cond;
    }
  }
  ASSERT_GT(parallel_cond, 100000) << "no parallel singularity near (-168, 0, -0.6)";
  Loop L;
  ASSERT_TRUE(L.master.roll_call(15000)) << L.master.missing();
  auto run_ms = [&](int ms) {
    for (int k = 0; k < ms; ++k) ASSERT_TRUE(L.tick());
  };
  run_ms(200);
  ASSERT_FALSE(L.watch->servo.empty());
  const std::vector<int32_t> start_sp(L.watch->servo.back().theta_counts, L.watch->servo.back().theta_counts + 3);
  const size_t servo_before = L.watch->servo.size();
  using M = rrr_msgs::move_request_t;
  auto req = [&](int32_t id, int32_t x_nm, int32_t y_nm) {
    M m{};
    m.utime = L.t;
    m.seq = id;
    m.request_id = id;
    m.command = M::COMMAND_MOVE;
    m.controller = M::CONTROLLER_FUZZY_PI;
    m.x_nm = x_nm;
    m.y_nm = y_nm;
    return m;
  };
  struct Case {
    const char* what;
    M m;
    int8_t reason, limit;
  };
  std::vector<Case> cases;
  std::printf("parallel singularity at (%.3f mm, %.3f mm, -0.6 rad): the core's condition number %.3f\n",
              parallel.x_nm * 1e-6, parallel.y_nm * 1e-6, parallel_cond * 1e-3);
  cases.push_back({"target 1 m away", req(701, 1000000000, 0), S::REASON_UNREACHABLE, S::LIMIT_REACH});
  M tol = req(702, 10000000, 10000000);
  tol.tolerance_xy_nm = INT32_MAX;
  cases.push_back({"tolerance 2.1 m", tol, S::REASON_BAD_REQUEST, S::LIMIT_TOLERANCE});
  M adj = req(703, 10000000, 10000000);
  adj.max_adjustments = INT16_MAX;
  cases.push_back({"32767 adjustments", adj, S::REASON_BAD_REQUEST, S::LIMIT_ADJUSTMENTS});
  M cmd = req(704, 10000000, 10000000);
  cmd.command = 77;
  cases.push_back({"unknown command", cmd, S::REASON_BAD_REQUEST, S::LIMIT_COMMAND});
  M par = req(706, parallel.x_nm, parallel.y_nm);
  par.phi_nrad = -600000000;
  cases.push_back({"parallel singularity", par, S::REASON_SINGULAR, S::LIMIT_CONDITION});
  for (Case& c : cases) {
    L.lcm.publish(channels::kMove, &c.m);
    run_ms(60);
    const S& s = L.watch->status;
    std::printf("%-20s -> refused %d: reason %d, limit %d, chain %d, value %d; state %d; requests_refused %d\n", c.what,
                s.refused_request_id, s.refused_reason, s.refused_limit, s.refused_chain, s.refused_value, s.state,
                s.requests_refused);
    EXPECT_EQ(s.refused_request_id, c.m.request_id) << c.what;
    EXPECT_EQ(s.refused_reason, c.reason) << c.what;
    EXPECT_EQ(s.refused_limit, c.limit) << c.what;
    if (c.limit == S::LIMIT_REACH) {
      EXPECT_GE(s.refused_chain, 1) << c.what;
      EXPECT_LE(s.refused_chain, 3) << c.what;
    }
    if (c.limit == S::LIMIT_TOLERANCE) {
      EXPECT_EQ(s.refused_value, INT32_MAX) << c.what;
    }
    if (c.limit == S::LIMIT_ADJUSTMENTS) {
      EXPECT_EQ(s.refused_value, INT16_MAX) << c.what;
    }
    if (c.limit == S::LIMIT_CONDITION) {  // the same integer arithmetic on both sides
      EXPECT_EQ(s.refused_value, parallel_cond) << c.what;
    }
    EXPECT_EQ(s.state, S::STATE_IDLE) << c.what;
    EXPECT_NE(s.request_id, c.m.request_id) << c.what << ": taken up";
  }
  EXPECT_EQ(L.watch->status.requests_refused, static_cast<int32_t>(cases.size()));
  for (size_t k = servo_before; k < L.watch->servo.size(); ++k) {
    for (int i = 0; i < 3; ++i) ASSERT_EQ(L.watch->servo[k].theta_counts[i], start_sp[static_cast<size_t>(i)]) << "a setpoint moved";
  }
  M ok = req(705, 10000000, 10000000);
  L.lcm.publish(channels::kMove, &ok);
  run_ms(60);
  EXPECT_EQ(L.watch->status.request_id, 705);
  EXPECT_EQ(L.watch->status.state, S::STATE_MOVING);
}

// Fault row "controller restarted": QEMU is killed (SIGKILL) during the first movement and
// started again 0.2 s later with a new boot id. Meanwhile the bridge reports the link down; the
// drives hold on their own. The new firmware takes its setpoints from the encoders and stays
// idle; the host sees the new boot id (its move ends as "controller restarted").
TEST_F(FirmwareLoop, QemuKilledAndStartedAgainStartsFromTheEncodersAndWaits) {
  Loop L;
  ASSERT_TRUE(L.master.roll_call(15000)) << L.master.missing();
  MoveJob job = job_to(60, 60);
  job.request_id = 64;
  MoveDriver driver(L.lcm, job);
  const int64_t kill_at = job.start_us + 300000, back_at = kill_at + 200000;
  rrr_msgs::stage_truth_t at_restart{};
  bool down_seen = false;
  int32_t downs_while_dead = 0;
  while (L.t < back_at + 500000) {
    const int64_t next = L.t + runtime::kBasePeriodUs;
    if (next == kill_at) {
      EXPECT_EQ(L.watch->status.state, S::STATE_MOVING);
      L.fw.qemu->kill(SIGKILL);
    }
    if (next == back_at) {
      down_seen = !L.bridge->link_up();
      downs_while_dead = L.bridge->status().link_downs;
      L.fw.start(2);
      L.bridge->attach(L.fw.tap->bridge_fd());
      at_restart = L.watch->truth;
    }
    ASSERT_TRUE(L.tick({&driver}));
  }
  const rrr_msgs::serial_bridge_status_t& b = L.bridge->status();
  const double moved_um = 1e3 * std::hypot(L.watch->truth.x_mm - at_restart.x_mm, L.watch->truth.y_mm - at_restart.y_mm);
  std::printf("QEMU killed at %.3f s, started again at %.3f s: bridge saw the link down %d (link_downs %d: \"%s\"); "
              "after: boot id %lld (bridge: %lld, %d boot ids seen, link up %d), state %d; stage moved %.4f um in "
              "0.5 s; host saw the restart: %d\n",
              kill_at * 1e-6, back_at * 1e-6, down_seen, downs_while_dead, L.bridge->link_error().c_str(),
              static_cast<long long>(L.watch->status.boot_id), static_cast<long long>(b.firmware_boot_id),
              b.boot_ids_seen, b.link_up, L.watch->status.state, moved_um, driver.result().controller_restarted);
  EXPECT_TRUE(down_seen);
  EXPECT_EQ(downs_while_dead, 1);
  EXPECT_EQ(L.watch->status.boot_id, 2);
  EXPECT_EQ(b.firmware_boot_id, 2);
  EXPECT_EQ(b.boot_ids_seen, 2);
  EXPECT_EQ(b.link_up, 1);
  EXPECT_EQ(b.links_attached, 2);
  EXPECT_EQ(L.watch->status.state, S::STATE_IDLE);
  EXPECT_LT(moved_um, 0.1);  // the drives hold where they are: no motion until told
  EXPECT_GT(std::hypot(at_restart.x_mm, at_restart.y_mm), 1.0);  // killed mid-way, not at home
  EXPECT_TRUE(driver.result().controller_restarted);
}

// rrr-controller --firmware as a process in lockstep, between rrr-stage and rrr-vision: the same
// move gives the same result, to the last digit, as the x86 core in one process over memq://.
TEST_F(FirmwareLoop, ControllerProcessWithTheFirmwareEqualsTheX86CoreInOneProcess) {
  std::signal(SIGPIPE, SIG_IGN);
  std::vector<Proc> procs = {
      spawn(stage_args()), spawn(vision_args()),
      spawn(args(RRR_CONTROLLER_BIN, {"--lockstep", "--cpu", "0", "--firmware", RRR_FIRMWARE_ELF, "--qemu",
                                      RRR_QEMU_BIN, "--qemu-log", ::testing::TempDir() + "firmware_loop_controller.log"}))};
  struct Reap {
    std::vector<Proc>& procs;
    ~Reap() {
      for (Proc& pr : procs) {
        if (pr.pid > 0) {
          kill(pr.pid, SIGTERM);
          wait_exit(pr, 3000);
        }
      }
    }
  } reap{procs};
  lcm::LCM lcm(kUrl);
  ASSERT_TRUE(lcm.good());
  runtime::LockstepMaster master(lcm, {A::NODE_STAGE, A::NODE_VISION, A::NODE_CONTROLLER});
  ASSERT_TRUE(master.roll_call(15000)) << master.missing();
  World world(WorldParams{});
  MoveJob job = job_to(-60, -30);
  job.request_id = 65;
  const MoveResult local = world.run(job);
  MoveDriver driver(lcm, job);
  int64_t t = 0;
  while (!driver.done() && t < 30000000) {
    t += runtime::kBasePeriodUs;
    ASSERT_TRUE(master.tick(t, {&driver})) << "no ack from " << master.missing() << " at t = " << t;
  }
  master.stop();
  const MoveResult& r = driver.result();
  std::printf("target (-60, -30): firmware process %d adjustments in %.4f s, truth error (%.4f, %.4f) um; x86 in one "
              "process %d in %.4f s, (%.4f, %.4f) um\n",
              r.adjustments, r.sim_time_s, r.final_error_x_um, r.final_error_y_um, local.adjustments,
              local.sim_time_s, local.final_error_x_um, local.final_error_y_um);
  ASSERT_TRUE(r.finished);
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.adjustments, local.adjustments);
  EXPECT_EQ(r.sim_time_s, local.sim_time_s);
  EXPECT_EQ(r.first_move_error_um, local.first_move_error_um);
  EXPECT_EQ(r.final_error_x_um, local.final_error_x_um);
  EXPECT_EQ(r.final_error_y_um, local.final_error_y_um);
  EXPECT_EQ(r.final_error_phi_urad, local.final_error_phi_urad);
  EXPECT_EQ(r.measured_error_x_um, local.measured_error_x_um);
  EXPECT_EQ(r.measured_error_y_um, local.measured_error_y_um);
  EXPECT_EQ(r.last_status.boot_id, 1);
  for (Proc& pr : procs) EXPECT_EQ(wait_exit(pr, 5000), 0) << "a process did not exit cleanly";
}

}  // namespace
}  // namespace rrr::system
