// The firmware's shell: everything between the serial line's bytes and core::service_tick, as one
// allocation-free unit that compiles for x86 and for every board. Frames in through a
// wire::FrameDecoder, each message decoded into fixed per-tick buffers (sizes in InboxSizes; full:
// the oldest dropped and counted), one service_tick per tick, RRR_SERVO / RRR_STATUS (and
// RRR_SIM_ACK in lockstep) framed out through the board's transmitter.
//   lockstep:   one tick per RRR_SIM_TICK frame, at its utime; the ack closes the tick.
//   real clock: one tick per servo timer tick, at the board's clock + the offset of the host's
//               RRR_CLOCK_SYNC (none before the first sync; time never moves backwards).
// The cost of every tick is measured with the board's counter from the first byte received for
// it to the last byte handed to the transmitter (the receive interrupt's own cost, which the
// board counts, included); a new worst and each second's worst are '#' diagnostic lines.
// A board file supplies BoardHooks and calls receive() / servo_tick(); firmware_main.cpp is that
// glue. No heap, no exceptions, no float.
#pragma once

#include <cstddef>
#include <cstdint>

#include "rrr/core/messages.hpp"
#include "rrr/core/service.hpp"
#include "rrr/wire/frame.hpp"

namespace rrr::shell {

namespace msg = core::msg;

// ---- per-tick message buffers: one table of their sizes ------------------------------------
// At most this many readings of each kind per tick; the drives send one encoder reading and the
// camera at most one pose a tick, so the depth is for a late tick, not for normal traffic.
struct InboxSizes {
  static constexpr size_t encoders = 8;
  static constexpr size_t poses = 8;
  static constexpr size_t moves = 4;
  static constexpr size_t models = 2;
};

// What arrived since the last tick, oldest first. Full: the oldest is dropped (the newest
// reading is the one that matters) and counted.
template <class X, size_t N>
struct TickBuffer {
  X items[N]{};
  size_t n = 0;

  void put(const X& m, uint32_t& overflowed) noexcept {
    if (n == N) {
      for (size_t k = 1; k < N; ++k) items[k - 1] = items[k];
      --n;
      ++overflowed;
    }
    items[n++] = m;
  }
};

struct Inboxes {
  TickBuffer<msg::EncoderFeedback, InboxSizes::encoders> encoders;
  TickBuffer<msg::PoseMeasurement, InboxSizes::poses> poses;
  TickBuffer<msg::MoveRequest, InboxSizes::moves> moves;
  TickBuffer<msg::ControlModel, InboxSizes::models> models;
  uint32_t undecodable = 0;
  uint32_t overflowed = 0;

  core::TickMessages view() const noexcept;
  void clear() noexcept;
};

// ---- clock sync (real clock) ---------------------------------------------------------------
// Controller time = board time + offset, once a sync has come. A sync read off the line is late
// by its time in transit (behind whatever was queued before it), so each gives host time - board
// time - delay: the largest of the last kWindow (0.8 s at the protocol's 10 Hz) is the least
// delayed, and the window lets it follow a drift of either clock.
struct ClockSync {
  static constexpr size_t kWindow = 8;
  int64_t offsets_us[kWindow] = {};
  size_t n = 0;
  bool synced = false;
  int64_t offset_us = 0;
  int64_t last_t_us = INT64_MIN;  // the controller time of the last tick: never backwards

  // false: refused (a negative host time is not one: a corrupted or forged sync).
  bool take(int64_t host_us, int64_t board_us) noexcept;
  // The controller's time for board time board_us (>= 0), never before the last one returned.
  int64_t controller_time(int64_t board_us) noexcept;
};

// ---- what the shell needs from the board -----------------------------------------------------
struct BoardHooks {
  void* ctx = nullptr;
  // Hands all n bytes to the transmitter (waits while it is full).
  void (*write)(void* ctx, const uint8_t* bytes, size_t n) noexcept = nullptr;
  // A free-running counter for timing work (wraps; differences), and a difference in ns.
  uint32_t (*cost_counter)(void* ctx) noexcept = nullptr;
  uint32_t (*cost_ns)(void* ctx, uint32_t counter_delta) noexcept = nullptr;
  // One diagnostic line (starts with '#', ends with '\n').
  void (*diag)(void* ctx, const char* line) noexcept = nullptr;
  // Bytes the board's receiver lost (hardware overrun or a full ring), since start.
  uint32_t (*rx_overruns)(void* ctx) noexcept = nullptr;
};

// ---- cost and traffic of each tick ------------------------------------------------------------
struct TickCost {
  uint32_t worst_ns = 0;
  int64_t worst_tick = 0;
  // The worst of each window of kWindow ticks, printed at its end (one line a second at 1 kHz).
  static constexpr int64_t kWindow = 1000;
  uint32_t window_worst_ns = 0;
  int64_t window_ticks = 0, window_first = 0;
};

struct Shell {
  core::ServiceConfig cfg{};
  core::ServiceState svc{};
  wire::FrameDecoder dec{};
  Inboxes in{};
  ClockSync sync{};
  BoardHooks board{};
  bool lockstep = false;
  bool trace_cost = false;              // every tick's cost as a "# cost T N" line
  int64_t local_tick = 0;               // real clock: ticks run
  uint32_t late_ticks = 0, late_reported = 0;
  uint32_t pending_cost = 0;            // counter units spent on the tick being assembled
  TickCost cost{};
  uint8_t tx[3 * wire::kMaxFrame] = {};
};

// Starts the shell: the service initialised from cfg (its boot id and servo period included).
// In place: a Shell is a few KiB and belongs in static storage, not on a stack.
void init(Shell& sh, const core::ServiceConfig& cfg, bool lockstep, const BoardHooks& board) noexcept;

// n received bytes, oldest first, read at the board's time board_us; rx_cost is what the board's
// receive interrupt spent on them (counter units). In lockstep a tick frame among them runs its
// tick before the next byte. Returns the ticks run.
uint32_t receive(Shell& sh, const uint8_t* bytes, size_t n, uint32_t rx_cost, int64_t board_us) noexcept;

// Work the board did for the next tick outside receive() and servo_tick() (its loop's wake-ups
// between bytes, counter units): counted in that tick's cost.
inline void add_cost(Shell& sh, uint32_t units) noexcept { sh.pending_cost += units; }

// Real clock: `elapsed` servo ticks of the board's timer are due (more than 1: the loop was
// late, counted); board_us is the board's clock. Runs one tick once the clock is synced.
// Returns whether a tick ran.
bool servo_tick(Shell& sh, uint32_t elapsed, int64_t board_us) noexcept;

// Diagnostic text without printf: "# ..." lines, written through the board's diag hook.
class Line {
 public:
  explicit Line(const BoardHooks& b) noexcept : b_(b) {}
  Line& s(const char* t) noexcept;
  Line& i(int64_t v) noexcept;
  void emit() noexcept;

 private:
  const BoardHooks& b_;
  char buf_[120];
  size_t n_ = 0;
};

}  // namespace rrr::shell
