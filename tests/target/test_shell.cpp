// The firmware's shell (rrr/shell/shell.hpp) on x86: the boot configuration's two parsers, the
// per-tick buffers' drop-oldest rule, the clock-sync filter, dispatch of frames by channel and
// mode, and the cost accounting of a tick from its first byte to its last byte sent. The QEMU
// tests (tests/firmware) run the same unit inside the STM32F405 image and compare with it.
#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "builtin_models.hpp"
#include "rrr/shell/boot_config.hpp"
#include "rrr/shell/shell.hpp"
#include "rrr/wire/frame.hpp"
#include "rrr/wire/lcm_codec.hpp"

namespace {

using rrr::shell::BootConfig;
namespace msg = rrr::core::msg;

BootConfig cmdline(const std::string& s, const char** error_out = nullptr) {
  BootConfig c;
  const char* error = nullptr;
  const bool ok = rrr::shell::parse_boot_cmdline(s.data(), s.size(), c, error);
  if (error_out != nullptr) *error_out = ok ? nullptr : error;
  if (!ok) c.boot_id = -1;
  return c;
}

TEST(BootConfig, CommandLineTakesBootIdLockstepAndPeriod) {
  const BootConfig c = cmdline("rrr_firmware --boot-id=42 --lockstep --period-us=5000");
  EXPECT_EQ(c.boot_id, 42);
  EXPECT_TRUE(c.lockstep);
  EXPECT_EQ(c.servo_period_us, 5000u);
  const BootConfig d = cmdline("rrr_firmware");
  EXPECT_EQ(d.boot_id, 1);
  EXPECT_FALSE(d.lockstep);
  EXPECT_EQ(d.servo_period_us, 1000u);
}

TEST(BootConfig, CommandLineRefusesWhatItCannotUse) {
  for (const char* bad : {"x --boot-id=0", "x --boot-id=12x", "x --boot-id=", "x --boot-id=9223372036854775808",
                          "x --period-us=99", "x --period-us=10001", "x --period-us=1e3", "x --speed=9",
                          "x --lockstepp"}) {
    const char* error = nullptr;
    EXPECT_EQ(cmdline(bad, &error).boot_id, -1) << bad;
    ASSERT_NE(error, nullptr) << bad;
    EXPECT_GT(std::strlen(error), 10u) << bad;
  }
  EXPECT_EQ(cmdline("x --boot-id=9223372036854775807").boot_id, INT64_MAX);
  EXPECT_EQ(cmdline("x --period-us=100").servo_period_us, 100u);
  EXPECT_EQ(cmdline("x --period-us=10000").servo_period_us, 10000u);
}

TEST(BootConfig, FlashRecordRoundTripsAndEveryDamageIsNamed) {
  BootConfig in;
  in.boot_id = 0x0123456789ABCDEF;
  in.servo_period_us = 2000;
  uint8_t rec[rrr::shell::kBootRecordSize];
  rrr::shell::make_boot_record(in, rec);
  BootConfig out;
  const char* error = nullptr;
  ASSERT_TRUE(rrr::shell::parse_boot_record(rec, sizeof rec, out, error)) << error;
  EXPECT_EQ(out.boot_id, in.boot_id);
  EXPECT_EQ(out.servo_period_us, 2000u);
  EXPECT_FALSE(out.lockstep);

  uint8_t erased[rrr::shell::kBootRecordSize];
  std::memset(erased, 0xFF, sizeof erased);
  EXPECT_FALSE(rrr::shell::parse_boot_record(erased, sizeof erased, out, error));
  EXPECT_NE(std::string(error).find("no boot record"), std::string::npos) << error;
  // Every single bit flipped is caught (by the CRC, or a field check before it).
  for (size_t bit = 0; bit < 8 * sizeof rec; ++bit) {
    uint8_t bad[sizeof rec];
    std::memcpy(bad, rec, sizeof rec);
    bad[bit / 8] ^= static_cast<uint8_t>(1u << (bit % 8));
    EXPECT_FALSE(rrr::shell::parse_boot_record(bad, sizeof bad, out, error)) << "bit " << bit;
  }
  // A well-formed record with a value out of range names the value, not the CRC.
  BootConfig slow = in;
  slow.servo_period_us = 20000;
  rrr::shell::make_boot_record(slow, rec);
  EXPECT_FALSE(rrr::shell::parse_boot_record(rec, sizeof rec, out, error));
  EXPECT_NE(std::string(error).find("servo period"), std::string::npos) << error;
  EXPECT_FALSE(rrr::shell::parse_boot_record(rec, 31, out, error));
}

TEST(TickBuffer, FullDropsTheOldestAndCountsIt) {
  rrr::shell::TickBuffer<int, 3> b;
  uint32_t dropped = 0;
  for (int k = 1; k <= 5; ++k) b.put(k, dropped);
  EXPECT_EQ(dropped, 2u);
  ASSERT_EQ(b.n, 3u);
  EXPECT_EQ(b.items[0], 3);
  EXPECT_EQ(b.items[2], 5);
}

TEST(ClockSync, TakesTheLeastDelayedOfTheWindowAndNeverGoesBack) {
  rrr::shell::ClockSync s;
  EXPECT_FALSE(s.take(-1, 0));
  EXPECT_FALSE(s.synced);
  // Host time 1,000,000 + board time, delayed by 300, 100, 500 us on the line.
  EXPECT_TRUE(s.take(1000000 + 1000 - 300, 1000));
  EXPECT_EQ(s.offset_us, 1000000 - 300);
  EXPECT_TRUE(s.take(1000000 + 2000 - 100, 2000));
  EXPECT_TRUE(s.take(1000000 + 3000 - 500, 3000));
  EXPECT_EQ(s.offset_us, 1000000 - 100);
  EXPECT_EQ(s.controller_time(4000), 1004000 - 100);
  // Eight later syncs, each delayed 400 us: the 100 us one leaves the window.
  for (int k = 0; k < 8; ++k) s.take(1000000 + 5000 + k - 400, 5000 + k);
  EXPECT_EQ(s.offset_us, 1000000 - 400);
  EXPECT_EQ(s.controller_time(4000), 1004000 - 100) << "time moved backwards";
}

const rrr::core::ModelFx& theoretical() {
  for (const auto& m : rrr::golden::kBuiltinModels) {
    if (std::string(m.name) == "theoretical") return m.model;
  }
  throw std::runtime_error("no theoretical model");
}

template <class X>
std::vector<uint8_t> frame(const char* ch, const X& m) {
  std::vector<uint8_t> f(rrr::wire::kMaxFrame);
  f.resize(rrr::wire::frame_message(ch, m, f.data(), f.size()));
  return f;
}

// A board for the shell on x86: what it sends, a counter that advances 7 per read, its lines.
struct FakeBoard {
  std::vector<uint8_t> tx;
  std::vector<std::string> lines;
  uint32_t counter = 0;
  rrr::shell::BoardHooks hooks() {
    rrr::shell::BoardHooks h;
    h.ctx = this;
    h.write = [](void* c, const uint8_t* p, size_t n) noexcept {
      auto* b = static_cast<FakeBoard*>(c);
      b->tx.insert(b->tx.end(), p, p + n);
    };
    h.cost_counter = [](void* c) noexcept { return static_cast<FakeBoard*>(c)->counter += 7; };
    h.cost_ns = [](void*, uint32_t d) noexcept { return d * 10; };
    h.diag = [](void* c, const char* line) noexcept { static_cast<FakeBoard*>(c)->lines.emplace_back(line); };
    return h;
  }
  std::vector<std::string> channels() const {
    std::vector<std::string> out;
    rrr::wire::FrameDecoder d;
    for (uint8_t b : tx) {
      if (d.push(b)) out.emplace_back(d.channel(), d.channel_len());
    }
    return out;
  }
};

TEST(Shell, LockstepDispatchesByChannelAndAnswersEachTick) {
  FakeBoard board;
  auto sh = std::make_unique<rrr::shell::Shell>();
  rrr::shell::init(*sh, rrr::core::default_service_config(theoretical()), true, board.hooks());
  msg::EncoderFeedback e;
  e.utime = 1000;
  e.seq = 1;
  e.boot_id = 1;
  std::vector<uint8_t> bytes;
  for (int k = 0; k < 10; ++k) {  // 10 encoder readings in one tick: 2 over the buffer
    e.seq = k + 1;
    const auto f = frame(msg::kChannelEncoder, e);
    bytes.insert(bytes.end(), f.begin(), f.end());
  }
  const auto bogus = frame("RRR_BOGUS", e);
  bytes.insert(bytes.end(), bogus.begin(), bogus.end());
  const auto sync = frame(msg::kChannelClockSync, msg::SimTick{5, -1});  // not taken in lockstep
  bytes.insert(bytes.end(), sync.begin(), sync.end());
  const auto tick = frame(msg::kChannelSimTick, msg::SimTick{1000, 1});
  bytes.insert(bytes.end(), tick.begin(), tick.end());
  EXPECT_EQ(rrr::shell::receive(*sh, bytes.data(), bytes.size(), 100, 0), 1u);
  EXPECT_EQ(board.channels(), (std::vector<std::string>{msg::kChannelServo, msg::kChannelStatus, msg::kChannelSimAck}));
  EXPECT_EQ(sh->svc.counters.inbox_overflows, 2);
  EXPECT_EQ(sh->svc.counters.messages_dropped, 2);
  // The tick's cost: the interrupt's 100 units, and every counter read from its first byte to
  // its last byte handed over (the fake counter advances 7 a read).
  ASSERT_FALSE(board.lines.empty());
  EXPECT_EQ(board.lines[0].rfind("# tick cost: worst ", 0), 0u) << board.lines[0];
  EXPECT_EQ(sh->cost.worst_ns, (100u + 7u) * 10u);
  EXPECT_EQ(sh->cost.worst_tick, 1);
}

TEST(Shell, RealClockStepsOnlyOnceSyncedAndCountsLateTicks) {
  FakeBoard board;
  auto sh = std::make_unique<rrr::shell::Shell>();
  rrr::shell::init(*sh, rrr::core::default_service_config(theoretical()), false, board.hooks());
  EXPECT_FALSE(rrr::shell::servo_tick(*sh, 1, 1000));
  const auto tick = frame(msg::kChannelSimTick, msg::SimTick{1000, 1});  // not taken on the real clock
  EXPECT_EQ(rrr::shell::receive(*sh, tick.data(), tick.size(), 0, 0), 0u);
  EXPECT_TRUE(board.tx.empty());
  const auto sync = frame(msg::kChannelClockSync, msg::SimTick{5000000, -1});
  rrr::shell::receive(*sh, sync.data(), sync.size(), 0, 2000);
  EXPECT_TRUE(sh->sync.synced);
  EXPECT_FALSE(rrr::shell::servo_tick(*sh, 0, 3000));
  EXPECT_TRUE(rrr::shell::servo_tick(*sh, 3, 3000));
  EXPECT_EQ(sh->late_ticks, 2u);
  EXPECT_EQ(sh->svc.t_last_us, 5000000 + 1000);
  EXPECT_EQ(board.channels(), (std::vector<std::string>{msg::kChannelStatus}));  // no feedback: no servo
  EXPECT_EQ(sh->svc.counters.messages_dropped, 1);
}

}  // namespace
