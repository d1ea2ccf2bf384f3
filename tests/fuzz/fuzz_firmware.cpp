// The controller firmware's serial line end to end: the x86 build of target/mcu/firmware_main.cpp
// and its shell (rrr/shell/shell.hpp: frame decoder, per-tick buffers, wire decoding, the core's
// intake and service_tick, the encoding of its answers) on a board whose serial line is the fuzzer's input. Klipper's way: the
// same shell sources on a host "board" (this file implements target/mcu/board.hpp).
// Input: byte 0 bit 0: lockstep (1) or real clock; then records [kind][n][n bytes]: kind % 8 =
//   0: the n bytes raw on the line;
//   1..6: a well-formed frame (good COBS and CRC) on RRR_ENCODER, RRR_POSE, RRR_MOVE, RRR_MODEL,
//         RRR_SIM_TICK, RRR_CLOCK_SYNC whose message is the n bytes laid over a valid encoding
//         of that type (fingerprint kept, so the intake sees arbitrary field values);
//   7: the real clock advances by n * 100 us.
// The firmware's loop runs until the line is drained; its answers are checked to be well-formed
// frames of RRR_SERVO, RRR_STATUS or RRR_SIM_ACK that decode.
#include <csetjmp>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "board.hpp"
#include "rrr/core/messages.hpp"
#include "rrr/wire/frame.hpp"
#include "rrr/wire/lcm_codec.hpp"

int rrr_firmware_main();  // target/mcu/firmware_main.cpp's main(), renamed for this build

namespace {

namespace msg = rrr::core::msg;
namespace wire = rrr::wire;

std::jmp_buf g_done;
std::vector<uint8_t> g_line;       // host -> firmware
size_t g_pos = 0;
bool g_lockstep = true;
int64_t g_now_us = 1000000;
std::vector<std::pair<size_t, int64_t>> g_clock_steps;  // at line position, advance by
wire::FrameDecoder g_out;          // firmware -> host, checked

template <class X>
void put_frame(const char* channel, const uint8_t* bytes, size_t n) {
  X m{};
  uint8_t enc[wire::kEncodedSize<X>];
  wire::encode(m, enc, sizeof enc);
  // Lay the fuzzer's bytes over the fields, after the 8-byte fingerprint.
  for (size_t k = 0; k < n && 8 + k < sizeof enc; ++k) enc[8 + k] = bytes[k];
  uint8_t frame[wire::kMaxFrame];
  const size_t len = wire::frame_encode(channel, enc, sizeof enc, frame, sizeof frame);
  g_line.insert(g_line.end(), frame, frame + len);
}

}  // namespace

namespace rrr::board {

void init() noexcept {}
const char* clock_summary() noexcept { return "fuzzer's board"; }
bool boot_config(shell::BootConfig& out, const char*& error) noexcept {
  out.boot_id = 1;
  out.lockstep = g_lockstep;
  error = nullptr;
  return true;
}
// The line in spans that end where the clock is due to advance.
const uint8_t* serial_peek(size_t& n) noexcept {
  while (!g_clock_steps.empty() && g_clock_steps.front().first <= g_pos) {
    g_now_us += g_clock_steps.front().second;
    g_clock_steps.erase(g_clock_steps.begin());
  }
  size_t end = g_line.size();
  if (!g_clock_steps.empty() && g_clock_steps.front().first < end) end = g_clock_steps.front().first;
  n = end > g_pos ? end - g_pos : 0;
  if (n > 64) n = 64;
  return g_line.data() + g_pos;
}
void serial_consume(size_t n) noexcept { g_pos += n; }
// Every byte counts as a delimiter: the loop takes whatever the line holds.
uint32_t serial_rx_delimiters() noexcept {
  return static_cast<uint32_t>(g_pos) + (g_pos < g_line.size() ? 1u : 0u);
}
uint32_t serial_rx_waiting() noexcept { return static_cast<uint32_t>(g_line.size() - g_pos); }
size_t serial_write(const uint8_t* buf, size_t n) noexcept {
  for (size_t k = 0; k < n; ++k) {
    if (!g_out.push(buf[k])) continue;
    bool ok = false;
    if (g_out.channel_is(msg::kChannelServo)) {
      msg::ServoSetpoint m;
      ok = wire::decode(g_out.message(), g_out.message_len(), m);
    } else if (g_out.channel_is(msg::kChannelStatus)) {
      msg::ControllerStatus m;
      ok = wire::decode(g_out.message(), g_out.message_len(), m);
    } else if (g_out.channel_is(msg::kChannelSimAck)) {
      msg::SimAck m;
      ok = wire::decode(g_out.message(), g_out.message_len(), m);
    }
    if (!ok) std::abort();  // the firmware sent something it should never send
  }
  return n;
}
uint32_t serial_rx_overruns() noexcept { return 0; }
uint32_t serial_rx_cost_take() noexcept { return 0; }
uint32_t serial_baud() noexcept { return 3000000; }
void servo_timer_start(uint32_t) noexcept {}
uint32_t servo_ticks_take() noexcept {
  static int64_t last_us = 0;
  if (last_us == 0) last_us = g_now_us;
  const int64_t n = (g_now_us - last_us) / 1000;
  last_us += n * 1000;
  return static_cast<uint32_t>(n);
}
int64_t now_us() noexcept { return g_now_us; }
uint32_t cost_counter() noexcept { return 0; }
uint32_t cost_counter_ns(uint32_t) noexcept { return 0; }
uint32_t idle_cost_take() noexcept { return 0; }
void idle(uint32_t, uint32_t) noexcept {
  if (g_pos >= g_line.size()) std::longjmp(g_done, 1);
}
void diag_write(const char*) noexcept {}
uint32_t stack_high_water_bytes() noexcept { return 0; }
uint32_t stack_reserve_bytes() noexcept { return 0; }
[[noreturn]] void halt(int status) noexcept {
  if (status != 0) std::abort();
  std::longjmp(g_done, 1);
}

}  // namespace rrr::board

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  g_lockstep = (data[0] & 1) != 0;
  g_line.clear();
  g_clock_steps.clear();
  g_pos = 0;
  g_out = wire::FrameDecoder{};
  size_t pos = 1;
  while (pos + 2 <= size) {
    const int kind = data[pos] % 8;
    size_t n = data[pos + 1];
    pos += 2;
    if (n > size - pos) n = size - pos;
    const uint8_t* b = data + pos;
    switch (kind) {
      case 0: g_line.insert(g_line.end(), b, b + n); break;
      case 1: put_frame<msg::EncoderFeedback>(msg::kChannelEncoder, b, n); break;
      case 2: put_frame<msg::PoseMeasurement>(msg::kChannelPose, b, n); break;
      case 3: put_frame<msg::MoveRequest>(msg::kChannelMove, b, n); break;
      case 4: put_frame<msg::ControlModel>(msg::kChannelModel, b, n); break;
      case 5: put_frame<msg::SimTick>(msg::kChannelSimTick, b, n); break;
      case 6: put_frame<msg::SimTick>(msg::kChannelClockSync, b, n); break;
      case 7: g_clock_steps.push_back({g_line.size(), static_cast<int64_t>(data[pos - 1]) * 100}); n = 0; break;
    }
    pos += n;
  }
  if (setjmp(g_done) == 0) rrr_firmware_main();
  return 0;
}
