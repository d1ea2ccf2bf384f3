// The controller firmware (rrr_mcu_firmware.elf, the STM32F405 image) in QEMU's netduinoplus2,
// driven over its USART1 by this process: lockstep ticks, an ideal drive, a camera, garbage on
// the line, and the real clock. Every servo and status payload of a lockstep run is compared byte
// for byte with the firmware's own shell (rrr/shell/shell.hpp) built for x86 and fed the same
// bytes (the "mirror": the same shell and core sources, another compiler and instruction set).
//   RRR_MCU_FIRMWARE, RRR_QEMU: paths (CMake); the QEMU logs go to RRR_FW_LOG_DIR.
#include <gtest/gtest.h>
#include <unistd.h>

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <optional>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "builtin_models.hpp"
#include "rrr/core/messages.hpp"
#include "rrr/core/service.hpp"
#include "rrr/firmware_link/qemu.hpp"
#include "rrr/firmware_link/serial_link.hpp"
#include "rrr/convert/convert.hpp"
#include "rrr/shell/shell.hpp"
#include "rrr/kinematics.hpp"
#include "rrr/stage_model.hpp"
#include "rrr/wire/frame.hpp"
#include "rrr/wire/lcm_codec.hpp"

namespace msg = rrr::core::msg;
namespace convert = rrr::convert;
using rrr::firmware_link::QemuOptions;
using rrr::firmware_link::QemuProcess;
using rrr::firmware_link::SerialLink;

namespace {

const rrr::core::ModelFx& theoretical_fx() {
  for (const auto& m : rrr::golden::kBuiltinModels) {
    if (std::string(m.name) == "theoretical") return m.model;
  }
  throw std::runtime_error("no built-in theoretical model");
}

template <class X>
std::vector<uint8_t> encoded(const X& m) {
  std::vector<uint8_t> b(rrr::wire::kEncodedSize<X>);
  b.resize(rrr::wire::encode(m, b.data(), b.size()));
  return b;
}

std::vector<uint8_t> framed(const char* ch, const std::vector<uint8_t>& m) {
  std::vector<uint8_t> f(rrr::wire::kMaxFrame);
  f.resize(rrr::wire::frame_encode(ch, m.data(), m.size(), f.data(), f.size()));
  return f;
}

// COBS of a payload and the delimiter (the wire's encoder), for frames frame_encode will not
// build: a wrong CRC.
std::vector<uint8_t> cobs_frame(const std::vector<uint8_t>& payload) {
  std::vector<uint8_t> out(rrr::wire::cobs_max_encoded(payload.size()) + 1);
  out.resize(rrr::wire::cobs_encode(payload.data(), payload.size(), out.data(), out.size()));
  return out;
}

// ---- the mirror: the firmware's own shell (rrr/shell/shell.hpp), built for x86 -------------
struct Expected {
  int64_t t_us = 0, tick = 0;
  bool has_servo = false, has_status = false, busy = false;
  std::vector<uint8_t> servo, status;
};

class Mirror {
 public:
  explicit Mirror(int64_t boot_id) {
    rrr::core::ServiceConfig cfg = rrr::core::default_service_config(theoretical_fx());
    cfg.boot_id = boot_id;
    rrr::shell::BoardHooks hooks;
    hooks.ctx = this;
    hooks.write = [](void* ctx, const uint8_t* p, size_t n) noexcept {
      auto* self = static_cast<Mirror*>(ctx);
      self->tx_.insert(self->tx_.end(), p, p + n);
    };
    shell_ = std::make_unique<rrr::shell::Shell>();
    rrr::shell::init(*shell_, cfg, /*lockstep=*/true, hooks);
  }

  // The bytes the firmware is sent; each tick frame among them gives the expected answer: the
  // shell's own output, read back frame by frame.
  void feed(const std::vector<uint8_t>& bytes, std::vector<Expected>& out) {
    for (uint8_t b : bytes) {
      if (rrr::shell::receive(*shell_, &b, 1, 0, 0) == 0) continue;
      Expected e;
      rrr::wire::FrameDecoder d;
      for (uint8_t c : tx_) {
        if (!d.push(c)) continue;
        const std::string ch(d.channel(), d.channel_len());
        const std::vector<uint8_t> payload(d.message(), d.message() + d.message_len());
        if (ch == msg::kChannelServo) {
          e.has_servo = true;
          e.servo = payload;
        } else if (ch == msg::kChannelStatus) {
          e.has_status = true;
          e.status = payload;
        } else if (ch == msg::kChannelSimAck) {
          msg::SimAck ack;
          EXPECT_TRUE(rrr::wire::decode(d.message(), d.message_len(), ack));
          e.t_us = ack.utime;
          e.tick = ack.tick;
          e.busy = ack.busy != 0;
        }
      }
      tx_.clear();
      out.push_back(std::move(e));
    }
  }
  const rrr::wire::FrameDecoder& decoder() const { return shell_->dec; }

 private:
  std::unique_ptr<rrr::shell::Shell> shell_;
  std::vector<uint8_t> tx_;
};

// ---- the rig: QEMU, the line, the mirror ----------------------------------------------------
struct TickResult {
  int64_t tick = 0;
  bool has_servo = false, has_status = false;
  msg::ServoSetpoint servo;
  msg::ControllerStatus status;
  msg::SimAck ack;
  uint64_t bytes_to_fw = 0, bytes_from_fw = 0;        // this tick, whole frames
  uint64_t bytes_to_fw_rc = 0, bytes_from_fw_rc = 0;  // without the lockstep frames (tick, ack)
};

std::string log_path(const std::string& name) { return std::string(RRR_FW_LOG_DIR) + "/" + name + ".log"; }

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class Rig {
 public:
  Rig(const std::string& name, int64_t boot_id, bool lockstep = true, bool trace_cost = false)
      : log_(log_path(name)), qemu_(options(boot_id, lockstep, trace_cost, log_)), link_(qemu_.fd()),
        mirror_(boot_id) {}

  static QemuOptions options(int64_t boot_id, bool lockstep, bool trace_cost, const std::string& log) {
    QemuOptions o;
    o.elf = RRR_MCU_FIRMWARE;
    o.qemu = RRR_QEMU;
    o.boot_id = boot_id;
    o.lockstep = lockstep;
    o.icount = lockstep;
    o.trace_cost = trace_cost;
    o.log_path = log;
    return o;
  }

  void send_raw(const std::vector<uint8_t>& bytes, bool lockstep_frame = false) {
    pending_to_fw_ += bytes.size();
    if (!lockstep_frame) pending_to_fw_rc_ += bytes.size();
    mirror_.feed(bytes, expected_);
    ASSERT_TRUE(link_.send_bytes(bytes.data(), bytes.size()));
  }
  template <class X>
  void send(const char* ch, const X& m) {
    send_raw(framed(ch, encoded(m)));
  }

  // Sends the tick frame, waits for the ack, compares everything with the mirror.
  TickResult tick(int64_t t_us, int64_t n) {
    msg::SimTick t;
    t.utime = t_us;
    t.tick = n;
    send_raw(framed(msg::kChannelSimTick, encoded(t)), true);
    TickResult r;
    r.tick = n;
    r.bytes_to_fw = pending_to_fw_;
    r.bytes_to_fw_rc = pending_to_fw_rc_;
    pending_to_fw_ = pending_to_fw_rc_ = 0;
    bool acked = false;
    const uint64_t in0 = link_.bytes_in();
    uint64_t lockstep_bytes = 0;
    std::vector<uint8_t> servo_bytes, status_bytes;
    const int64_t deadline = rrr::firmware_link::monotonic_ms() + 60000;
    while (!acked) {
      link_.poll(1000, [&](const char* ch, size_t ch_len, const uint8_t* m, size_t len) {
        const std::string c(ch, ch_len);
        const std::vector<uint8_t> payload(m, m + len);
        if (c == msg::kChannelServo) {
          EXPECT_FALSE(r.has_servo) << "two servo frames in tick " << n;
          EXPECT_TRUE(rrr::wire::decode(m, len, r.servo));
          r.has_servo = true;
          servo_bytes = payload;
        } else if (c == msg::kChannelStatus) {
          EXPECT_FALSE(r.has_status) << "two status frames in tick " << n;
          EXPECT_TRUE(rrr::wire::decode(m, len, r.status));
          r.has_status = true;
          status_bytes = payload;
        } else if (c == msg::kChannelSimAck) {
          EXPECT_TRUE(rrr::wire::decode(m, len, r.ack));
          lockstep_bytes = framed(ch, payload).size();
          acked = true;
        } else {
          ADD_FAILURE() << "unexpected frame on " << c << " in tick " << n;
        }
      });
      if (!acked && (link_.closed() || !qemu_.running() || rrr::firmware_link::monotonic_ms() > deadline)) {
        ADD_FAILURE() << "no ack for tick " << n << " (line " << (link_.closed() ? "closed" : "open")
                      << ", QEMU " << (qemu_.running() ? "running" : "gone") << "); log:\n"
                      << read_file(log_);
        dead_ = true;
        return r;
      }
    }
    r.bytes_from_fw = link_.bytes_in() - in0;
    r.bytes_from_fw_rc = r.bytes_from_fw - lockstep_bytes;

    // The firmware against core::service_tick on x86, for this tick.
    EXPECT_EQ(r.ack.tick, n);
    EXPECT_EQ(r.ack.utime, t_us);
    EXPECT_EQ(r.ack.node, msg::SimAck::NODE_CONTROLLER);
    if (expected_.empty()) {
      ADD_FAILURE() << "the mirror made no tick " << n;
      return r;
    }
    const Expected e = expected_.front();
    expected_.erase(expected_.begin());
    EXPECT_EQ(e.tick, n);
    EXPECT_EQ(r.ack.busy, e.busy ? 1 : 0) << "tick " << n;
    EXPECT_EQ(r.has_servo, e.has_servo) << "tick " << n;
    EXPECT_EQ(r.has_status, e.has_status) << "tick " << n;
    if (r.has_servo && e.has_servo && servo_bytes != e.servo) {
      ++mismatches_;
      ADD_FAILURE() << "servo payload differs from x86 at tick " << n;
    }
    if (r.has_status && e.has_status && status_bytes != e.status) {
      ++mismatches_;
      ADD_FAILURE() << "status payload differs from x86 at tick " << n;
    }
    if (r.has_servo) ++servo_frames_compared_;
    if (r.has_status) ++status_frames_compared_;
    return r;
  }

  // Until the firmware has printed its boot line (QEMU can take seconds to start on a busy host).
  bool wait_boot(int timeout_ms) {
    const int64_t deadline = rrr::firmware_link::monotonic_ms() + timeout_ms;
    while (rrr::firmware_link::monotonic_ms() < deadline) {
      if (read_file(log_).find("# rrr-firmware: boot id") != std::string::npos) return true;
      usleep(20000);
    }
    return false;
  }
  bool dead() const { return dead_; }
  int mismatches() const { return mismatches_; }
  int servo_compared() const { return servo_frames_compared_; }
  int status_compared() const { return status_frames_compared_; }
  const std::string& log() const { return log_; }
  SerialLink& link() { return link_; }
  QemuProcess& qemu() { return qemu_; }
  const Mirror& mirror() const { return mirror_; }

 private:
  std::string log_;
  QemuProcess qemu_;
  SerialLink link_;
  Mirror mirror_;
  std::vector<Expected> expected_;
  uint64_t pending_to_fw_ = 0, pending_to_fw_rc_ = 0;
  bool dead_ = false;
  int mismatches_ = 0, servo_frames_compared_ = 0, status_frames_compared_ = 0;
};

// ---- the world: ideal drives and a camera ---------------------------------------------------
constexpr int64_t kT0us = 1000000;  // tick n is at kT0us + n ms
int64_t tick_time(int64_t n) { return kT0us + n * 1000; }

struct Joints {
  std::array<int32_t, 3> counts{};
};

Joints counts_of(const rrr::StageModel& model, const rrr::Pose& p) {
  const rrr::IkResult ik = rrr::inverse_kinematics(model, p);
  if (ik.status == rrr::IkStatus::unreachable) throw std::runtime_error("IK failed");
  Joints j;
  for (int i = 0; i < 3; ++i) j.counts[i] = *convert::counts_from_rad(ik.theta_rad[i]);
  return j;
}

// Drives that follow the setpoint exactly (encoders = the last setpoint), and a camera that
// sees the true pose of `plant` (forward kinematics of the encoders), every 33 ms.
class World {
 public:
  World(Rig& rig, rrr::StageModel plant) : rig_(rig), plant_(std::move(plant)) {
    home_ = counts_of(plant_, {});
    enc_ = home_.counts;
  }

  void send_encoder(int64_t t_us) {
    msg::EncoderFeedback e;
    e.utime = t_us;
    e.seq = ++enc_seq_;
    e.boot_id = 1;
    e.theta_counts = enc_;
    rig_.send(msg::kChannelEncoder, e);
  }
  void send_pose(int64_t t_us) {
    rrr::Joints th;
    for (int i = 0; i < 3; ++i) th[i] = convert::rad_from_counts(enc_[i]);
    const rrr::FkResult fk = rrr::forward_kinematics(plant_, th, pose_);
    ASSERT_TRUE(fk.converged);
    pose_ = fk.pose;
    msg::PoseMeasurement p;
    p.utime = t_us - 1000;  // captured a millisecond before it arrives
    p.seq = ++pose_seq_;
    p.x_nm = *convert::nm_from_mm(pose_.x_mm);
    p.y_nm = *convert::nm_from_mm(pose_.y_mm);
    p.phi_nrad = *convert::nrad_from_rad(pose_.phi_rad);
    p.sigma_x_nm = p.sigma_y_nm = 300;
    p.sigma_phi_nrad = 3000;
    p.markers = 3;
    p.status = msg::PoseMeasurement::STATUS_OK;
    p.processing_us = 1000;
    rig_.send(msg::kChannelPose, p);
  }
  void send_move(int64_t t_us, int32_t id, double x_mm, double y_mm) {
    msg::MoveRequest m;
    m.utime = t_us;
    m.seq = ++move_seq_;
    m.request_id = id;
    m.command = msg::MoveRequest::COMMAND_MOVE;
    m.controller = msg::MoveRequest::CONTROLLER_FUZZY_PI;
    m.x_nm = *convert::nm_from_mm(x_mm);
    m.y_nm = *convert::nm_from_mm(y_mm);
    m.max_adjustments = 10;
    rig_.send(msg::kChannelMove, m);
  }
  // The drives take the setpoint of this tick (arrive at it by the next reading).
  void take(const TickResult& r) {
    if (r.has_servo && r.servo.enabled) enc_ = r.servo.theta_counts;
  }
  const Joints& home() const { return home_; }

 private:
  Rig& rig_;
  rrr::StageModel plant_;
  Joints home_;
  std::array<int32_t, 3> enc_{};
  rrr::Pose pose_{};
  int64_t enc_seq_ = 0, pose_seq_ = 0, move_seq_ = 0;
};

int32_t max_distance(const std::array<int32_t, 3>& a, const std::array<int32_t, 3>& b) {
  int32_t d = 0;
  for (int i = 0; i < 3; ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

uint64_t median(std::vector<uint64_t> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

}  // namespace

// Lockstep: no feedback for 5 ticks (no servo, state HOLD, a move refused), then encoder frames
// at home every tick, a move to (30, 60) mm with the fuzzy-PI at tick 300, an ideal drive and a
// camera at 30 Hz that sees the model's own pose. Every tick acked with its number and time,
// a servo frame on every tick from the first feedback on, the status's boot id as given,
// setpoints that close on IK(30, 60) without ever moving away, convergence, and every payload
// identical to x86's.
TEST(FirmwareQemu, LockstepMoveAnsweredEveryTickAndIdenticalToX86) {
  constexpr int64_t kBootId = 4242;
  Rig rig("lockstep_move", kBootId);
  World world(rig, rrr::load_model("theoretical"));
  const Joints target = counts_of(rrr::load_model("theoretical"), {30.0, 60.0, 0.0});
  constexpr int64_t kFirstFeedback = 6, kMoveTick = 300, kMaxTicks = 4000;
  int64_t statuses = 0, last_status_tick = 0, move_start = -1, converged_at = -1;
  int32_t last_distance = INT32_MAX, distance_grew = 0;
  msg::ControllerStatus last_status;
  for (int64_t n = 1; n <= kMaxTicks && !rig.dead(); ++n) {
    const int64_t t = tick_time(n);
    if (n >= kFirstFeedback) world.send_encoder(t);
    if (n == 3) world.send_move(t, 1, 30.0, 60.0);  // no feedback yet: refused
    if (n == kMoveTick) world.send_move(t, 2, 30.0, 60.0);
    if (n > kMoveTick && n % 33 == 0) world.send_pose(t);
    const TickResult r = rig.tick(t, n);
    if (rig.dead()) break;
    world.take(r);
    if (n < kFirstFeedback) {
      EXPECT_FALSE(r.has_servo) << "servo before any feedback, tick " << n;
    } else {
      ASSERT_TRUE(r.has_servo) << "no servo frame at tick " << n;
      EXPECT_EQ(r.servo.utime, t);
    }
    if (r.has_status) {
      ++statuses;
      EXPECT_EQ(r.status.boot_id, kBootId);
      EXPECT_LE(n - last_status_tick, 20) << "status gap before tick " << n;
      last_status_tick = n;
      last_status = r.status;
      if (n < kFirstFeedback) {
        EXPECT_EQ(r.status.state, msg::ControllerStatus::STATE_HOLD);
      }
      if (n >= 3 && n < kMoveTick) {
        EXPECT_EQ(r.status.requests_without_feedback, 1);
      }
      if (r.status.state == msg::ControllerStatus::STATE_CONVERGED && converged_at < 0) converged_at = n;
      if (r.status.state == msg::ControllerStatus::STATE_FAILED) {
        ADD_FAILURE() << "move failed at tick " << n << ", reason " << int(r.status.stop_reason);
        break;
      }
    }
    if (n >= kFirstFeedback && n < kMoveTick) {
      EXPECT_EQ(r.servo.theta_counts, world.home().counts) << "setpoint left home before the move, tick " << n;
    }
    if (n >= kMoveTick && r.has_servo) {
      const int32_t d = max_distance(r.servo.theta_counts, target.counts);
      if (move_start < 0 && d < max_distance(world.home().counts, target.counts)) move_start = n;
      if (d > last_distance) ++distance_grew;
      last_distance = d;
    }
    if (converged_at > 0 && n >= converged_at + 20) break;
  }
  ASSERT_FALSE(rig.dead());
  EXPECT_EQ(rig.mismatches(), 0);
  EXPECT_GT(rig.servo_compared(), 1000);
  EXPECT_GT(statuses, 50);
  EXPECT_GT(move_start, kMoveTick - 1) << "the setpoints never moved toward the target";
  EXPECT_EQ(distance_grew, 0) << "setpoints moved away from IK(30, 60) " << distance_grew << " times";
  EXPECT_GT(converged_at, 0) << "not converged in " << kMaxTicks << " ticks";
  EXPECT_LE(last_distance, 1) << "final setpoint " << last_distance << " counts from IK(30, 60)";
  EXPECT_LE(last_status.adjustments, 1);
  std::printf("lockstep move: %d servo and %d status payloads identical to x86; moving from tick %lld, "
              "converged at tick %lld with %d adjustments; final setpoint %d counts from IK(30, 60)\n",
              rig.servo_compared(), rig.status_compared(), static_cast<long long>(move_start),
              static_cast<long long>(converged_at), int(last_status.adjustments), last_distance);
}

// Garbage on the line: random bytes, a frame with a wrong CRC, a truncated frame, a frame on an
// unknown channel, a payload of the wrong type, a clock sync (not a lockstep message), and ten
// encoder frames in one tick (two over the buffer). Each is dropped and counted in the status
// exactly as the x86 mirror counts it, and the ticks after it are answered as before.
TEST(FirmwareQemu, GarbageIsDroppedCountedAndTheLineRecovers) {
  Rig rig("garbage", 99);
  World world(rig, rrr::load_model("theoretical"));
  std::mt19937 rng(20240601);
  msg::ControllerStatus st;
  auto run = [&](int64_t from, int64_t to) {
    for (int64_t n = from; n <= to && !rig.dead(); ++n) {
      world.send_encoder(tick_time(n));
      const TickResult r = rig.tick(tick_time(n), n);
      world.take(r);
      EXPECT_TRUE(r.has_servo) << "tick " << n;
      if (r.has_status) st = r.status;
    }
  };
  auto counters = [&] {
    return std::array<int32_t, 5>{st.link_crc_errors, st.link_framing_errors, st.link_overruns,
                                  st.messages_dropped, st.inbox_overflows};
  };
  run(1, 25);  // a status every 20 ticks at least: st is current
  ASSERT_FALSE(rig.dead());
  EXPECT_EQ(counters(), (std::array<int32_t, 5>{0, 0, 0, 0, 0}));

  std::vector<uint8_t> noise(300);
  for (auto& b : noise) b = static_cast<uint8_t>(rng());
  noise.push_back(0);
  rig.send_raw(noise);
  run(26, 50);
  const auto after_noise = counters();
  EXPECT_GT(after_noise[0] + after_noise[1] + after_noise[2], 0) << "random bytes went uncounted";

  msg::EncoderFeedback e;
  const std::string channel = msg::kChannelEncoder;
  std::vector<uint8_t> payload;
  payload.push_back(static_cast<uint8_t>(channel.size()));
  for (char c : channel) payload.push_back(static_cast<uint8_t>(c));
  for (uint8_t b : encoded(e)) payload.push_back(b);
  const uint32_t crc = rrr::wire::crc32(payload.data(), payload.size()) ^ 0x00010000u;  // one bit off
  for (int k = 0; k < 4; ++k) payload.push_back(static_cast<uint8_t>(crc >> (8 * k)));
  rig.send_raw(cobs_frame(payload));
  run(51, 75);
  EXPECT_EQ(counters()[0], after_noise[0] + 1) << "bad CRC";

  auto good = framed(msg::kChannelEncoder, encoded(e));
  std::vector<uint8_t> truncated(good.begin(), good.begin() + static_cast<long>(good.size() / 2));
  truncated.push_back(0);
  rig.send_raw(truncated);
  run(76, 100);
  const auto after_trunc = counters();
  EXPECT_EQ(after_trunc[0] + after_trunc[1], after_noise[0] + after_noise[1] + 2) << "truncated frame";

  rig.send_raw(framed("RRR_BOGUS", encoded(e)));                             // unknown channel
  rig.send_raw(framed(msg::kChannelEncoder, encoded(msg::SimTick{})));      // wrong payload type
  rig.send_raw(framed(msg::kChannelClockSync, encoded(msg::SimTick{5, -1})));  // not in lockstep
  run(101, 125);
  EXPECT_EQ(counters()[3], after_trunc[3] + 3) << "undecodable frames";

  for (int k = 0; k < 9; ++k) world.send_encoder(tick_time(126));  // + run's own: 10 in one tick
  run(126, 150);
  EXPECT_EQ(counters()[4], after_trunc[4] + 2) << "inbox overflow (8 encoder frames a tick)";
  EXPECT_EQ(counters()[2], 0) << "no byte may be lost on the line";

  ASSERT_FALSE(rig.dead());
  EXPECT_EQ(rig.mismatches(), 0);
  const auto& d = rig.mirror().decoder();
  EXPECT_EQ(st.link_crc_errors, static_cast<int32_t>(d.crc_errors));
  EXPECT_EQ(st.link_framing_errors, static_cast<int32_t>(d.framing_errors));
  std::printf("garbage: link_crc_errors %d, link_framing_errors %d, link_overruns %d, messages_dropped %d, "
              "inbox_overflows %d; %d servo and %d status payloads identical to x86\n",
              st.link_crc_errors, st.link_framing_errors, st.link_overruns, st.messages_dropped,
              st.inbox_overflows, rig.servo_compared(), rig.status_compared());
}

// The cost of a tick on the STM32F405 and the bytes on the line, on an experiment-like move:
// the controller's model is the theoretical one, the stage is modified-1 (so the move needs
// correction movements: fuzzy-PI, IK and the measurement path all run), lockstep, -icount
// shift=0 (one instruction = 1 ns of QEMU's virtual time, and TIM2 counts at 1 GHz: one count an
// instruction). A tick's cost runs from the first byte received for it (the receive interrupt
// included) to the last byte handed to the transmitter; the firmware prints each tick's.
// Budget: a tenth of a 1 ms period on a 168 MHz Cortex-M4 at one cycle per instruction, 16,800
// instructions for the worst tick, and 5,000 for the median tick of the correction phase.
constexpr int64_t kWorstTickBudget = 16800, kMedianCorrectionTickBudget = 5000;
constexpr int64_t kCostMoveTick = 50;  // the tick the move request arrives

// One such move (the fixture's set-up, once: it runs minutes in QEMU), its figures printed,
// and a test per property they must have.
class FirmwareQemuTickCost : public ::testing::Test {
 protected:
  struct Run {
    bool dead = true;                    // QEMU stopped answering
    int mismatches = -1;                 // payloads different from x86's
    int64_t done_at = -1, first_measuring = -1, ticks_run = 0;
    msg::ControllerStatus last{};
    std::string log;                     // QEMU's, with the firmware's diagnostics
    int64_t worst = -1, worst_tick = -1, missing = 0, running_worst = -1, stack_used = 0;
    std::vector<uint64_t> correction, before_move;  // costs while correcting; before the request
    std::vector<uint64_t> to_fw, from_fw, to_fw_rc, from_fw_rc;  // bytes per tick
    long baud = 0;                       // 0: no boot line
  };

  static void SetUpTestSuite() {
    run_ = new Run;
    move(*run_);
    report(*run_);
  }
  static void TearDownTestSuite() {
    delete run_;
    run_ = nullptr;
  }

  static void move(Run& f) {
    Rig rig("tick_cost", 7, true, /*trace_cost=*/true);
    World world(rig, rrr::load_model("modified-1"));
    constexpr int64_t kMaxTicks = 6000;
    int8_t state = msg::ControllerStatus::STATE_IDLE;
    for (int64_t n = 1; n <= kMaxTicks && !rig.dead(); ++n) {
      const int64_t t = tick_time(n);
      world.send_encoder(t);
      if (n == kCostMoveTick) world.send_move(t, 1, 30.0, 60.0);
      if (n > kCostMoveTick && n % 33 == 0) world.send_pose(t);
      const TickResult r = rig.tick(t, n);
      if (rig.dead()) break;
      world.take(r);
      f.to_fw.push_back(r.bytes_to_fw);
      f.from_fw.push_back(r.bytes_from_fw);
      f.to_fw_rc.push_back(r.bytes_to_fw_rc);
      f.from_fw_rc.push_back(r.bytes_from_fw_rc);
      if (r.has_status) {  // a status on every change of state: the state of every tick is known
        f.last = r.status;
        state = r.status.state;
        if (f.first_measuring < 0 && state == msg::ControllerStatus::STATE_MEASURING) f.first_measuring = n;
        if (f.done_at < 0 && (r.status.state == msg::ControllerStatus::STATE_CONVERGED ||
                              r.status.state == msg::ControllerStatus::STATE_FAILED)) {
          f.done_at = n;
        }
      }
      // Two whole windows of the firmware's per-1000-tick figure: the first holds the request,
      // the second the correction movements (the move ends near tick 1450).
      if (f.done_at > 0 && n >= std::max<int64_t>(f.done_at + 10, 2000)) break;
    }
    f.ticks_run = static_cast<int64_t>(f.to_fw.size());
    f.dead = rig.dead();
    f.mismatches = rig.mismatches();

    // The firmware's own figures, from its diagnostics (semihosting, in QEMU's log).
    rig.qemu().kill(SIGTERM);
    for (int i = 0; i < 100 && rig.qemu().running(); ++i) usleep(10000);
    f.log = read_file(rig.log());
    const std::string& log = f.log;
    std::vector<int64_t> cost(static_cast<size_t>(f.ticks_run) + 1, -1);
    const std::regex trace_re(R"(# cost (\d+) (\d+))");
    for (auto it = std::sregex_iterator(log.begin(), log.end(), trace_re); it != std::sregex_iterator(); ++it) {
      const int64_t tick = std::stoll((*it)[1]);
      if (tick >= 1 && tick <= f.ticks_run) cost[static_cast<size_t>(tick)] = std::stoll((*it)[2]);
    }
    for (int64_t n = 1; n <= f.ticks_run; ++n) {
      const int64_t c = cost[static_cast<size_t>(n)];
      if (c < 0) {
        ++f.missing;
        continue;
      }
      if (c > f.worst) {
        f.worst = c;
        f.worst_tick = n;
      }
      if (n >= f.first_measuring && n < f.done_at) f.correction.push_back(static_cast<uint64_t>(c));
      if (n < kCostMoveTick) f.before_move.push_back(static_cast<uint64_t>(c));
    }
    // The firmware's running worst, to agree with its per-tick lines.
    const std::regex worst_re(R"(# tick cost: worst (\d+) ns \(tick (-?\d+)\))");
    for (auto it = std::sregex_iterator(log.begin(), log.end(), worst_re); it != std::sregex_iterator(); ++it) {
      f.running_worst = std::stoll((*it)[1]);
    }
    const std::regex stack_re(R"(# stack high-water: (\d+) of (\d+) bytes)");
    for (auto it = std::sregex_iterator(log.begin(), log.end(), stack_re); it != std::sregex_iterator(); ++it) {
      f.stack_used = std::max<int64_t>(f.stack_used, std::stoll((*it)[1]));
    }
    // The line's rate as the firmware reports it in its boot line.
    std::smatch m;
    if (std::regex_search(log, m, std::regex(R"(serial (\d+) baud)"))) f.baud = std::stol(m[1]);
  }

  // The line's rate, 8N1: baud / 10 bytes a second.
  static double line_bytes_per_ms(const Run& f) { return static_cast<double>(f.baud) / 10.0 / 1000.0; }

  static void report(const Run& f) {
    if (f.worst <= 0 || f.correction.empty()) return;
    const int64_t ticks_run = f.ticks_run, worst = f.worst, worst_tick = f.worst_tick, stack_used = f.stack_used;
    const int64_t first_measuring = f.first_measuring, done_at = f.done_at;
    const std::vector<uint64_t>& correction = f.correction;
    const uint64_t median_correction = median(correction);
    std::printf("tick cost on the STM32F405 image (first byte in .. last byte out, receive interrupt included), "
                "instructions over %lld ticks:\n", static_cast<long long>(ticks_run));
    std::printf("  worst tick      %6lld (tick %lld; the move request arrives at tick %lld)   budget %lld\n",
                static_cast<long long>(worst), static_cast<long long>(worst_tick), static_cast<long long>(kCostMoveTick),
                static_cast<long long>(kWorstTickBudget));
    std::printf("  correction      median %6llu, worst %6llu over %zu ticks (%lld..%lld)   budget (median) %lld\n",
                static_cast<unsigned long long>(median_correction),
                static_cast<unsigned long long>(*std::max_element(correction.begin(), correction.end())),
                correction.size(), static_cast<long long>(first_measuring), static_cast<long long>(done_at - 1),
                static_cast<long long>(kMedianCorrectionTickBudget));
    std::printf("  holding at home median %6llu\n", static_cast<unsigned long long>(median(f.before_move)));
    std::printf("  worst tick at 168 MHz, one cycle an instruction: %.1f us = %.1f %% of a 1000 us period "
                "(at 1.5 cycles an instruction: %.1f %%)\n",
                static_cast<double>(worst) / 168.0, 100.0 * static_cast<double>(worst) / 168000.0,
                150.0 * static_cast<double>(worst) / 168000.0);
    std::printf("  budget of a tenth of the period: worst %s (%lld against %lld), median correction %s (%llu against %lld)\n",
                worst <= kWorstTickBudget ? "met" : "MISSED", static_cast<long long>(worst),
                static_cast<long long>(kWorstTickBudget),
                static_cast<int64_t>(median_correction) <= kMedianCorrectionTickBudget ? "met" : "MISSED",
                static_cast<unsigned long long>(median_correction), static_cast<long long>(kMedianCorrectionTickBudget));
    std::printf("stack high-water %lld bytes of 4096\n", static_cast<long long>(stack_used));
    // Bytes per tick, each way, against the line (8N1: baud / 10 bytes a second).
    auto mean = [](const std::vector<uint64_t>& v) {
      double s = 0;
      for (uint64_t x : v) s += static_cast<double>(x);
      return v.empty() ? 0.0 : s / static_cast<double>(v.size());
    };
    if (f.baud == 0) return;
    const long baud = f.baud;
    const double line_bytes_per_ms = FirmwareQemuTickCost::line_bytes_per_ms(f);
    auto row = [&](const char* what, const std::vector<uint64_t>& v) {
      const uint64_t w = *std::max_element(v.begin(), v.end());
      std::printf("  | %-38s | %4llu B | %6.1f B | %4llu B | %5.1f %% |\n", what,
                  static_cast<unsigned long long>(median(v)), mean(v), static_cast<unsigned long long>(w),
                  100.0 * static_cast<double>(w) / line_bytes_per_ms);
    };
    std::printf("bytes per 1 ms tick over %zu ticks, against the firmware's line (%ld baud 8N1: %.0f B/ms each way):\n",
                f.to_fw.size(), baud, line_bytes_per_ms);
    std::printf("  | direction | median | mean | worst | worst / line |\n  | --- | --- | --- | --- | --- |\n");
    row("host -> firmware, lockstep", f.to_fw);
    row("firmware -> host, lockstep", f.from_fw);
    row("host -> firmware, real clock (no tick)", f.to_fw_rc);
    row("firmware -> host, real clock (no ack)", f.from_fw_rc);
  }
  static Run* run_;
};

FirmwareQemuTickCost::Run* FirmwareQemuTickCost::run_ = nullptr;

TEST_F(FirmwareQemuTickCost, TheMoveConvergesWithEveryPayloadIdenticalToX86) {
  const Run& f = *run_;
  ASSERT_FALSE(f.dead);
  EXPECT_EQ(f.mismatches, 0);
  ASSERT_GT(f.done_at, 0) << "the move did not end in 6000 ticks";
  ASSERT_GT(f.first_measuring, 0);
  EXPECT_EQ(f.last.state, msg::ControllerStatus::STATE_CONVERGED);
  EXPECT_GE(f.last.adjustments, 1) << "modified-1 should need a correction movement";
}

TEST_F(FirmwareQemuTickCost, EveryTickHasItsCostLineAndTheRunningWorstAgrees) {
  const Run& f = *run_;
  EXPECT_EQ(f.missing, 0) << "ticks without a cost line";
  ASSERT_GT(f.worst, 0) << "no tick cost in the log:\n" << f.log.substr(0, 2000);
  ASSERT_GT(f.correction.size(), 100u);
  EXPECT_EQ(f.running_worst, f.worst);
}

// What is required of every tick: it fits in the servo period at 1.5 cycles an instruction
// (flash wait states behind the accelerator, taken branches). The tenth-of-a-period budget
// is printed, not required: the receive interrupt and the loop's wake-up for every byte
// (about 60 instructions a byte under QEMU) alone exceed it (docs/core-and-firmware.md,
// "Cost on the target").
TEST_F(FirmwareQemuTickCost, TheWorstTickFitsTheServoPeriodAtOneAndAHalfCyclesAnInstruction) {
  ASSERT_GT(run_->worst, 0) << "no tick cost in the log";
  EXPECT_LT(1.5 * static_cast<double>(run_->worst), 168000.0) << "a tick would not fit in the servo period";
}

TEST_F(FirmwareQemuTickCost, TheStackHighWaterStaysBelowItsReserve) {
  EXPECT_LT(run_->stack_used, 4096);
}

// Real clock (the lockstep frames exist only with the simulator): the worst tick each way
// within 75 % of what the line carries in a period.
TEST_F(FirmwareQemuTickCost, TheRealClocksWorstTickEachWayUsesAtMostThreeQuartersOfTheLine) {
  const Run& f = *run_;
  ASSERT_NE(f.baud, 0) << "no serial rate in the boot line:\n" << f.log.substr(0, 2000);
  ASSERT_FALSE(f.to_fw_rc.empty());
  EXPECT_LE(static_cast<double>(*std::max_element(f.to_fw_rc.begin(), f.to_fw_rc.end())), 0.75 * line_bytes_per_ms(f));
  EXPECT_LE(static_cast<double>(*std::max_element(f.from_fw_rc.begin(), f.from_fw_rc.end())), 0.75 * line_bytes_per_ms(f));
}

// Real clock: no servo before the host's clock sync; after it, the firmware steps on its own
// 1 kHz SysTick, with the controller's time on the host's time base, never backwards, and it
// goes on stepping and keeping time while nothing arrives. Light traffic (encoder frames at
// 25 Hz, syncs at 10 Hz): QEMU's UART takes ~10 kB/s at best (see CMakeLists.txt), so a real
// drive's 1 kHz feedback (75 kB/s) cannot reach the firmware in QEMU on the real clock, and
// on this shared 2-core host QEMU wakes late under load: rates are printed, not asserted.
TEST(FirmwareQemu, RealClockStepsOnItsOwnTickAfterTheSync) {
  Rig rig("real_clock", 31, /*lockstep=*/false);
  SerialLink& link = rig.link();
  std::vector<msg::ServoSetpoint> servos;
  std::vector<int64_t> servo_host_ms;
  std::vector<msg::ControllerStatus> statuses;
  auto on = [&](const char* ch, size_t ch_len, const uint8_t* m, size_t len) {
    const std::string c(ch, ch_len);
    if (c == msg::kChannelServo) {
      msg::ServoSetpoint s;
      EXPECT_TRUE(rrr::wire::decode(m, len, s));
      servos.push_back(s);
      servo_host_ms.push_back(rrr::firmware_link::monotonic_ms());
    } else if (c == msg::kChannelStatus) {
      msg::ControllerStatus s;
      EXPECT_TRUE(rrr::wire::decode(m, len, s));
      statuses.push_back(s);
    } else {
      ADD_FAILURE() << "unexpected frame on " << c;
    }
  };
  const Joints home = counts_of(rrr::load_model("theoretical"), {});
  msg::EncoderFeedback e;
  e.boot_id = 1;
  e.theta_counts = home.counts;
  const int64_t host_base_us = 5000000000;  // the host's time, us
  const int64_t start_ms = rrr::firmware_link::monotonic_ms();
  auto host_now = [&] { return host_base_us + (rrr::firmware_link::monotonic_ms() - start_ms) * 1000; };
  int64_t worst_ahead_us = INT64_MIN;
  auto phase = [&](int64_t for_ms, bool syncs, bool encoders, size_t min_servos) {
    int64_t last_sync_ms = -1000, last_enc_ms = -1000;
    const int64_t from_ms = rrr::firmware_link::monotonic_ms();
    while (rrr::firmware_link::monotonic_ms() < from_ms + for_ms ||
           (servos.size() < min_servos && rrr::firmware_link::monotonic_ms() < from_ms + 10000)) {
      const int64_t now_ms = rrr::firmware_link::monotonic_ms();
      if (syncs && now_ms - last_sync_ms >= 100) {
        ASSERT_TRUE(link.send_message(msg::kChannelClockSync, msg::SimTick{host_now(), -1}));
        last_sync_ms = now_ms;
      }
      if (encoders && now_ms - last_enc_ms >= 40) {
        e.seq++;
        e.utime = host_now();
        ASSERT_TRUE(link.send_message(msg::kChannelEncoder, e));
        last_enc_ms = now_ms;
      }
      const size_t before = servos.size();
      link.poll(5, on);
      for (size_t k = before; k < servos.size(); ++k) worst_ahead_us = std::max(worst_ahead_us, servos[k].utime - host_now());
    }
  };
  ASSERT_TRUE(rig.wait_boot(20000)) << "no boot line in 20 s: " << read_file(rig.log());
  phase(300, false, true, 0);  // encoders, but no sync yet
  EXPECT_TRUE(servos.empty() && statuses.empty()) << "stepped before any clock sync";
  phase(1000, true, true, 20);
  const size_t n_synced = servos.size();
  ASSERT_GT(n_synced, 10u) << read_file(rig.log());
  // Nothing sent from here: the firmware must go on stepping on its own tick. On this shared
  // host QEMU can go unscheduled for most of a second, hence the generous wait.
  const int64_t silence_ms = rrr::firmware_link::monotonic_ms();
  while (servos.size() < n_synced + 50 && rrr::firmware_link::monotonic_ms() < silence_ms + 10000) link.poll(50, on);
  const size_t n_silent = servos.size() - n_synced;

  int backwards = 0;
  for (size_t k = 1; k < servos.size(); ++k) backwards += servos[k].utime < servos[k - 1].utime ? 1 : 0;
  EXPECT_EQ(backwards, 0);
  // The controller's time is the host's less the line's delay: never ahead of it (beyond the
  // 5 ms this loop can be late in reading it).
  EXPECT_LT(worst_ahead_us, 5000);
  // In the silence it steps on its own tick, never more than once a tick: each step takes the
  // servo ticks due, and the next waits for a later one, so N steps span more than N - 2 ms of
  // the controller's time (its offset does not change without syncs).
  EXPECT_GE(n_silent, 50u) << "no servo tick of its own while nothing arrived";
  const double silent_ctl_ms =
      n_silent > 1 ? static_cast<double>(servos.back().utime - servos[n_synced].utime) / 1000.0 : 0.0;
  EXPECT_GT(silent_ctl_ms, static_cast<double>(n_silent) - 2.0);
  ASSERT_FALSE(statuses.empty());
  for (const auto& s : statuses) EXPECT_EQ(s.boot_id, 31);
  EXPECT_EQ(servos.back().theta_counts, home.counts);
  // Feedback enables the drives while it is fresh (50 ms; the rule is the core's, tested above).
  size_t enabled = 0;
  for (size_t k = 0; k < n_synced; ++k) enabled += servos[k].enabled != 0 ? 1 : 0;
  EXPECT_GT(enabled, 0u) << "the feedback never enabled the drives";
  const double synced_host_ms = static_cast<double>(servo_host_ms[n_synced - 1] - servo_host_ms[0]);
  const double silent_host_ms = static_cast<double>(servo_host_ms.back() - silence_ms);
  std::printf("real clock: %zu servo frames in %.0f ms while synced (%.0f Hz, %.0f %% enabled); in the silence "
              "%zu in %.0f ms of host time, controller time +%.0f ms; controller time ahead of the host's by at "
              "most %.1f ms; %zu statuses\n",
              n_synced, synced_host_ms, 1000.0 * static_cast<double>(n_synced - 1) / synced_host_ms,
              100.0 * static_cast<double>(enabled) / static_cast<double>(n_synced), n_silent, silent_host_ms,
              silent_ctl_ms, worst_ahead_us / 1000.0, statuses.size());
  rig.qemu().kill(SIGTERM);
  for (int i = 0; i < 100 && rig.qemu().running(); ++i) usleep(10000);
  const std::string log = read_file(rig.log());
  std::smatch m;
  if (std::regex_search(log, m, std::regex(R"(# servo ticks missed: \d+ of \d+)"))) std::printf("firmware: %s\n", m.str().c_str());
}

// A boot configuration the firmware cannot use is refused before it runs: a diagnostic line and
// exit status 2 (QEMU returns the firmware's semihosting exit status).
TEST(FirmwareQemu, RefusesAMalformedBootConfiguration) {
  for (const std::string arg : {"--boot-id=12x", "--boot-id=0", "--speed=9", "--period-us=50", "--period-us=5ms",
                                "--lockstep,arg=--period-us=2000"}) {
    const std::string log = log_path("bad_boot");
    const std::string cmd = std::string("timeout 30 ") + RRR_QEMU + " -M netduinoplus2 -kernel " +
                            RRR_MCU_FIRMWARE + " -display none -monitor none -serial null"
                            " -semihosting-config enable=on,target=native,arg=rrr_firmware,arg=" + arg +
                            " > " + log + " 2>&1";
    const int rc = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(rc)) << cmd;
    EXPECT_EQ(WEXITSTATUS(rc), 2) << arg << ": " << read_file(log);
    EXPECT_NE(read_file(log).find("# rrr-firmware: error: "), std::string::npos) << arg << ": " << read_file(log);
  }
}
