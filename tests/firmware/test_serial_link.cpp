// The host's end of the firmware's serial line (host/firmware_link/) without QEMU: SerialLink over a
// socketpair, and QemuProcess's refusals (no image, no QEMU, QEMU that exits at once).
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "rrr/core/messages.hpp"
#include "rrr/firmware_link/qemu.hpp"
#include "rrr/firmware_link/serial_link.hpp"
#include "rrr/wire/frame.hpp"
#include "rrr/wire/lcm_codec.hpp"

namespace msg = rrr::core::msg;
using rrr::firmware_link::QemuOptions;
using rrr::firmware_link::QemuProcess;
using rrr::firmware_link::SerialLink;

namespace {

struct Pair {
  int a = -1, b = -1;
  Pair() {
    int sv[2];
    if (socketpair(AF_UNIX, SOCK_STREAM, 0, sv) != 0) throw std::runtime_error("socketpair");
    a = sv[0];
    b = sv[1];
  }
  ~Pair() {
    if (a >= 0) close(a);
    if (b >= 0) close(b);
  }
};

struct Got {
  std::string channel;
  std::vector<uint8_t> msg;
};

}  // namespace

TEST(SerialLink, FramesGoBothWaysWithByteCounts) {
  Pair p;
  SerialLink x(p.a), y(p.b);
  msg::SimTick t;
  t.utime = 123456789;
  t.tick = 42;
  ASSERT_TRUE(x.send_message(msg::kChannelSimTick, t));
  msg::EncoderFeedback e;
  e.seq = 7;
  e.theta_counts = {1, -2, 3};
  ASSERT_TRUE(x.send_message(msg::kChannelEncoder, e));

  std::vector<Got> got;
  auto on = [&](const char* ch, size_t ch_len, const uint8_t* m, size_t n) {
    got.push_back({std::string(ch, ch_len), std::vector<uint8_t>(m, m + n)});
  };
  for (int i = 0; i < 10 && got.size() < 2; ++i) y.poll(1000, on);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].channel, "RRR_SIM_TICK");
  msg::SimTick t2;
  ASSERT_TRUE(rrr::wire::decode(got[0].msg.data(), got[0].msg.size(), t2));
  EXPECT_EQ(t2.utime, 123456789);
  EXPECT_EQ(t2.tick, 42);
  EXPECT_EQ(got[1].channel, "RRR_ENCODER");
  msg::EncoderFeedback e2;
  ASSERT_TRUE(rrr::wire::decode(got[1].msg.data(), got[1].msg.size(), e2));
  EXPECT_EQ(e2.seq, 7);
  EXPECT_EQ(e2.theta_counts[1], -2);
  EXPECT_EQ(x.bytes_out(), y.bytes_in());
  EXPECT_GT(x.bytes_out(), rrr::wire::kEncodedSize<msg::SimTick> + rrr::wire::kEncodedSize<msg::EncoderFeedback>);
  EXPECT_EQ(y.decoder().frames_ok, 2u);
}

TEST(SerialLink, PollTimesOutWithNothingAndSeesTheLineClose) {
  Pair p;
  SerialLink y(p.b);
  int calls = 0;
  auto on = [&](const char*, size_t, const uint8_t*, size_t) { ++calls; };
  const int64_t t0 = rrr::firmware_link::monotonic_ms();
  EXPECT_EQ(y.poll(100, on), 0);
  const int64_t dt = rrr::firmware_link::monotonic_ms() - t0;
  EXPECT_GE(dt, 90);
  EXPECT_LT(dt, 2000);
  EXPECT_FALSE(y.closed());
  close(p.a);
  p.a = -1;
  EXPECT_EQ(y.poll(1000, on), 0);
  EXPECT_TRUE(y.closed());
  EXPECT_EQ(calls, 0);
}

TEST(SerialLink, NoiseIsCountedAndTheNextFrameDecodes) {
  Pair p;
  SerialLink x(p.a), y(p.b);
  std::mt19937 rng(7);
  std::vector<uint8_t> noise(500);
  for (auto& b : noise) b = static_cast<uint8_t>(rng() | 1u);  // no delimiter inside: one bad frame
  noise.push_back(0);
  ASSERT_TRUE(x.send_bytes(noise.data(), noise.size()));
  msg::SimTick t;
  t.tick = 5;
  ASSERT_TRUE(x.send_message(msg::kChannelSimTick, t));
  int frames = 0;
  int64_t tick = -1;
  auto on = [&](const char*, size_t, const uint8_t* m, size_t n) {
    ++frames;
    msg::SimTick r;
    if (rrr::wire::decode(m, n, r)) tick = r.tick;
  };
  for (int i = 0; i < 10 && frames == 0; ++i) y.poll(1000, on);
  EXPECT_EQ(frames, 1);
  EXPECT_EQ(tick, 5);
  const auto& d = y.decoder();
  EXPECT_EQ(d.crc_errors + d.framing_errors + d.overruns, 1u)
      << "crc " << d.crc_errors << " framing " << d.framing_errors << " overruns " << d.overruns;
}

// Both ends write far more than a socket buffer holds before either reads: a send that only
// waited for room would deadlock; SerialLink reads while it waits.
TEST(SerialLink, WritingBothWaysAtOnceDoesNotDeadlock) {
  Pair p;
  SerialLink x(p.a), y(p.b);
  msg::ControllerStatus st;
  constexpr int kFrames = 20000;  // ~4 MB each way
  int got_x = 0, got_y = 0;
  auto on_x = [&](const char*, size_t, const uint8_t*, size_t) { ++got_x; };
  auto on_y = [&](const char*, size_t, const uint8_t*, size_t) { ++got_y; };
  pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    for (int i = 0; i < kFrames; ++i) {
      st.seq = i;
      if (!y.send_message(msg::kChannelStatus, st)) _exit(2);
    }
    while (got_y < kFrames && !y.closed()) y.poll(1000, on_y);
    _exit(got_y == kFrames ? 0 : 3);
  }
  for (int i = 0; i < kFrames; ++i) {
    st.seq = i;
    ASSERT_TRUE(x.send_message(msg::kChannelStatus, st));
  }
  while (got_x < kFrames && !x.closed()) x.poll(1000, on_x);
  EXPECT_EQ(got_x, kFrames);
  int status = 0;
  waitpid(child, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
}

TEST(SerialLink, FrameThatCannotBeBuiltIsRefused) {
  Pair p;
  SerialLink x(p.a);
  uint8_t big[rrr::wire::kMaxFramePayload] = {};  // with channel and CRC: longer than any frame
  EXPECT_FALSE(x.send("RRR_STATUS", big, sizeof big));
  EXPECT_FALSE(x.send("", big, 4));
  EXPECT_EQ(x.bytes_out(), 0u);
}

TEST(QemuProcess, RefusesAMissingImage) {
  QemuOptions o;
  o.elf = "/nonexistent/rrr_mcu_firmware.elf";
  try {
    QemuProcess q(o);
    FAIL() << "started without an image";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/rrr_mcu_firmware.elf"), std::string::npos) << e.what();
  }
}

TEST(QemuProcess, SaysWhenQemuCannotBeStarted) {
  QemuOptions o;
  o.elf = "/proc/self/exe";  // exists; never run
  o.qemu = "rrr-no-such-qemu-binary";
  try {
    QemuProcess q(o);
    FAIL() << "started a binary that does not exist";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("rrr-no-such-qemu-binary"), std::string::npos) << e.what();
  }
}

TEST(QemuProcess, SaysWhenQemuExitsAtStart) {
  QemuOptions o;
  o.elf = "/proc/self/exe";
  o.qemu = "/bin/false";
  try {
    QemuProcess q(o);
    FAIL() << "did not notice the exit";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("exit status 1"), std::string::npos) << e.what();
  }
}

TEST(QemuProcess, CommandLineIsThatOfTheProtocol) {
  QemuOptions o;
  o.elf = "fw.elf";
  o.boot_id = 17;
  const auto a = rrr::firmware_link::qemu_command(o, 3);
  std::string joined;
  for (const auto& s : a) joined += s + " ";
  EXPECT_EQ(joined,
            "qemu-system-arm -M netduinoplus2 -kernel fw.elf -display none -monitor none "
            "-semihosting-config enable=on,target=native,arg=rrr_firmware,arg=--boot-id=17,arg=--lockstep "
            "-chardev socket,id=ser0,fd=3 -serial chardev:ser0 -icount shift=0 ");
  o.lockstep = false;
  o.icount = false;
  const auto b = rrr::firmware_link::qemu_command(o, 3);
  EXPECT_EQ(b.size(), a.size() - 2);
  EXPECT_EQ(b[10], "enable=on,target=native,arg=rrr_firmware,arg=--boot-id=17");
  o.period_us = 5000;
  EXPECT_EQ(rrr::firmware_link::qemu_command(o, 3)[10],
            "enable=on,target=native,arg=rrr_firmware,arg=--boot-id=17,arg=--period-us=5000");
}
