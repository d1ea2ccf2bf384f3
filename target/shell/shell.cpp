#include "rrr/shell/shell.hpp"

#include <new>

#include "rrr/core/units.hpp"
#include "rrr/wire/lcm_codec.hpp"

namespace rrr::shell {

core::TickMessages Inboxes::view() const noexcept {
  core::TickMessages t;
  t.encoders = encoders.items;
  t.n_encoders = encoders.n;
  t.models = models.items;
  t.n_models = models.n;
  t.moves = moves.items;
  t.n_moves = moves.n;
  t.poses = poses.items;
  t.n_poses = poses.n;
  t.undecodable = undecodable;
  t.overflowed = overflowed;
  return t;
}

void Inboxes::clear() noexcept {
  encoders.n = poses.n = moves.n = models.n = 0;
  undecodable = overflowed = 0;
}

// With host_us >= 0 and the board's clock >= 0 the difference cannot overflow, and the sum in
// controller_time saturates.
bool ClockSync::take(int64_t host_us, int64_t board_us) noexcept {
  if (host_us < 0) return false;
  offsets_us[n++ % kWindow] = host_us - board_us;
  const size_t m = n < kWindow ? n : kWindow;
  int64_t best = offsets_us[0];
  for (size_t k = 1; k < m; ++k) best = offsets_us[k] > best ? offsets_us[k] : best;
  offset_us = best;
  synced = true;
  return true;
}

int64_t ClockSync::controller_time(int64_t board_us) noexcept {
  int64_t t = core::units::add_us_sat(board_us, offset_us);
  if (t < last_t_us) t = last_t_us;
  last_t_us = t;
  return t;
}

// ---- diagnostics ----------------------------------------------------------------------------
Line& Line::s(const char* t) noexcept {
  while (*t != '\0' && n_ < sizeof buf_ - 2) buf_[n_++] = *t++;
  return *this;
}

Line& Line::i(int64_t v) noexcept {
  char tmp[24];
  size_t k = 0;
  const bool neg = v < 0;
  uint64_t u = neg ? 0 - static_cast<uint64_t>(v) : static_cast<uint64_t>(v);
  do {
    tmp[k++] = static_cast<char>('0' + static_cast<int>(u % 10));
    u /= 10;
  } while (u != 0);
  if (neg) tmp[k++] = '-';
  while (k > 0 && n_ < sizeof buf_ - 2) buf_[n_++] = tmp[--k];
  return *this;
}

void Line::emit() noexcept {
  buf_[n_++] = '\n';
  buf_[n_] = '\0';
  if (b_.diag != nullptr) b_.diag(b_.ctx, buf_);
  n_ = 0;
}

namespace {

uint32_t counter(const Shell& sh) noexcept {
  return sh.board.cost_counter != nullptr ? sh.board.cost_counter(sh.board.ctx) : 0;
}

void report_cost(Shell& sh, uint32_t cost, int64_t tick) noexcept {
  const uint32_t ns = sh.board.cost_ns != nullptr ? sh.board.cost_ns(sh.board.ctx, cost) : 0;
  TickCost& c = sh.cost;
  if (sh.trace_cost) Line(sh.board).s("# cost ").i(tick).s(" ").i(ns).emit();
  if (ns > c.worst_ns) {
    c.worst_ns = ns;
    c.worst_tick = tick;
    Line(sh.board).s("# tick cost: worst ").i(ns).s(" ns (tick ").i(tick).s(")").emit();
  }
  if (c.window_ticks == 0) c.window_first = tick;
  c.window_worst_ns = ns > c.window_worst_ns ? ns : c.window_worst_ns;
  if (++c.window_ticks == TickCost::kWindow) {
    Line(sh.board).s("# tick cost: worst ").i(c.window_worst_ns).s(" ns in ticks ").i(c.window_first).s("..")
        .i(tick).emit();
    c.window_ticks = 0;
    c.window_worst_ns = 0;
  }
}

// One tick at t_us; c0: the counter when the work since the last accounted point began.
void run_tick(Shell& sh, int64_t t_us, int64_t tick, uint32_t& c0) noexcept {
  const core::TickMessages in = sh.in.view();
  core::LinkCounters link;
  link.crc_errors = sh.dec.crc_errors;
  link.framing_errors = sh.dec.framing_errors;
  link.overruns = sh.dec.overruns + (sh.board.rx_overruns != nullptr ? sh.board.rx_overruns(sh.board.ctx) : 0);
  const core::ServiceOutputs out = core::service_tick(sh.svc, sh.cfg, t_us, in, link);
  sh.in.clear();

  size_t n = 0;
  uint8_t* tx = sh.tx;
  constexpr size_t cap = sizeof sh.tx;
  if (out.has_servo) n += wire::frame_message(msg::kChannelServo, out.servo, tx + n, cap - n);
  if (out.has_status) n += wire::frame_message(msg::kChannelStatus, out.status, tx + n, cap - n);
  if (sh.lockstep) {
    msg::SimAck ack;
    ack.utime = t_us;
    ack.tick = tick;
    ack.node = msg::SimAck::NODE_CONTROLLER;
    ack.busy = out.busy ? 1 : 0;
    n += wire::frame_message(msg::kChannelSimAck, ack, tx + n, cap - n);
  }
  if (sh.board.write != nullptr) sh.board.write(sh.board.ctx, tx, n);
  const uint32_t c1 = counter(sh);
  const uint32_t cost = sh.pending_cost + (c1 - c0);
  sh.pending_cost = 0;
  report_cost(sh, cost, tick);
  c0 = counter(sh);  // the diagnostics above are not the next tick's work
}

template <class X, size_t N>
void take(Shell& sh, TickBuffer<X, N>& box) noexcept {
  X m;
  if (wire::decode(sh.dec.message(), sh.dec.message_len(), m)) {
    box.put(m, sh.in.overflowed);
  } else {
    ++sh.in.undecodable;
  }
}

// One good frame; true when it ran a tick.
bool on_frame(Shell& sh, uint32_t& c0, int64_t board_us) noexcept {
  const wire::FrameDecoder& d = sh.dec;
  if (d.channel_is(msg::kChannelEncoder)) {
    take(sh, sh.in.encoders);
  } else if (d.channel_is(msg::kChannelPose)) {
    take(sh, sh.in.poses);
  } else if (d.channel_is(msg::kChannelMove)) {
    take(sh, sh.in.moves);
  } else if (d.channel_is(msg::kChannelModel)) {
    take(sh, sh.in.models);
  } else if (sh.lockstep && d.channel_is(msg::kChannelSimTick)) {
    msg::SimTick t;
    if (wire::decode(d.message(), d.message_len(), t)) {
      run_tick(sh, t.utime, t.tick, c0);
      return true;
    }
    ++sh.in.undecodable;
  } else if (!sh.lockstep && d.channel_is(msg::kChannelClockSync)) {
    // A clock sync is the host's time when it was sent, against the board's when it was read.
    msg::SimTick t;
    if (!wire::decode(d.message(), d.message_len(), t) || !sh.sync.take(t.utime, board_us)) {
      ++sh.in.undecodable;
    }
  } else {
    // An unknown channel, or one this mode does not take (a tick in real-clock mode, a clock
    // sync in lockstep, the firmware's own outputs echoed back): dropped, counted.
    ++sh.in.undecodable;
  }
  return false;
}

}  // namespace

void init(Shell& sh, const core::ServiceConfig& cfg, bool lockstep, const BoardHooks& board) noexcept {
  sh.~Shell();
  new (&sh) Shell{};
  sh.cfg = cfg;
  sh.board = board;
  sh.lockstep = lockstep;
  core::service_init(sh.svc, sh.cfg);
}

uint32_t receive(Shell& sh, const uint8_t* bytes, size_t n, uint32_t rx_cost, int64_t board_us) noexcept {
  sh.pending_cost += rx_cost;
  uint32_t c0 = counter(sh);
  uint32_t ticks = 0;
  size_t k = 0;
  while (k < n) {
    bool frame = false;
    k += sh.dec.push(bytes + k, n - k, frame);
    if (frame && on_frame(sh, c0, board_us)) ++ticks;
  }
  sh.pending_cost += counter(sh) - c0;
  return ticks;
}

bool servo_tick(Shell& sh, uint32_t elapsed, int64_t board_us) noexcept {
  if (elapsed == 0 || !sh.sync.synced) return false;
  uint32_t c0 = counter(sh);
  sh.late_ticks += elapsed - 1;
  const int64_t t = sh.sync.controller_time(board_us);
  run_tick(sh, t, sh.local_tick++, c0);
  if (sh.late_ticks != sh.late_reported && sh.local_tick % 1000 == 0) {
    sh.late_reported = sh.late_ticks;
    Line(sh.board).s("# servo ticks missed: ").i(sh.late_ticks).s(" of ").i(sh.local_tick + sh.late_ticks).emit();
  }
  return true;
}

}  // namespace rrr::shell
