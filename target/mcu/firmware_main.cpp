// The controller firmware: the shell (rrr/shell/shell.hpp: frames, per-tick buffers, clock sync,
// one core::service_tick per tick) on the board (board.hpp). This file is only the glue: the
// board's hooks for the shell, the boot configuration, and the loop that moves bytes and ticks.
// No heap, no exceptions, no float.
#include <cstddef>
#include <cstdint>

#include "board.hpp"
#include "builtin_models.hpp"
#include "rrr/core/service.hpp"
#include "rrr/shell/shell.hpp"

namespace {

using namespace rrr;

// Bytes waiting that are handed to the shell even before a delimiter (a frame longer than this
// is decoded as it comes, and the ring never fills): half the board's receive ring.
constexpr uint32_t kHandOverBytes = 512;

const golden::NamedModel* builtin_model(const char* name) noexcept {
  for (const golden::NamedModel& m : golden::kBuiltinModels) {
    size_t k = 0;
    while (name[k] != '\0' && m.name[k] == name[k]) ++k;
    if (name[k] == '\0' && m.name[k] == '\0') return &m;
  }
  return nullptr;
}

void write_all(void*, const uint8_t* p, size_t n) noexcept {
  while (n > 0) {
    const size_t k = board::serial_write(p, n);  // 0 while the transmitter is full: poll again
    p += k;
    n -= k;
  }
}
uint32_t cost_counter(void*) noexcept { return board::cost_counter(); }
uint32_t cost_ns(void*, uint32_t d) noexcept { return board::cost_counter_ns(d); }
void diag(void*, const char* line) noexcept { board::diag_write(line); }
uint32_t rx_overruns(void*) noexcept { return board::serial_rx_overruns(); }

// Static: no heap, and off the stack. The configuration is built in place at start-up (a copy
// in main() would be a 700-byte frame).
const golden::NamedModel* const g_model = builtin_model("theoretical");
core::ServiceConfig g_cfg = core::default_service_config(g_model != nullptr ? g_model->model : core::ModelFx{});
shell::Shell g_shell;

[[noreturn]] void fail(const char* what) noexcept {
  shell::Line(g_shell.board).s("# rrr-firmware: error: ").s(what).emit();
  board::halt(2);
}

}  // namespace

int main() {
  board::init();
  shell::BoardHooks hooks;
  hooks.write = write_all;
  hooks.cost_counter = cost_counter;
  hooks.cost_ns = cost_ns;
  hooks.diag = diag;
  hooks.rx_overruns = rx_overruns;
  g_shell.board = hooks;
  shell::BootConfig boot;
  const char* error = nullptr;
  if (!board::boot_config(boot, error)) fail(error);
  if (g_model == nullptr) fail("no built-in model 'theoretical'");
  g_cfg.boot_id = boot.boot_id;
  // The period is the servo timer's on the real clock; in lockstep the ticks come at the
  // simulator's 1 ms, and another period would misread every gap.
  if (boot.lockstep && boot.servo_period_us != core::kDefaultServoPeriodUs) {
    fail("--period-us applies to the real clock only (lockstep ticks every 1000 us)");
  }
  g_cfg.servo_period_us = boot.servo_period_us;
  if (core::validate_config(g_cfg) != core::ParamStatus::ok) {
    fail("the servo period does not fit the controller's parameters (drive hold, stall limit)");
  }
  shell::init(g_shell, g_cfg, boot.lockstep, hooks);
  g_shell.trace_cost = boot.trace_cost;
  shell::Line(hooks).s("# rrr-firmware: boot id ").i(boot.boot_id).s(boot.lockstep ? ", lockstep" : ", real clock")
      .s(", servo period ").i(boot.servo_period_us).s(" us, serial ").i(board::serial_baud()).s(" baud").emit();
  shell::Line(hooks).s("# clock: ").s(board::clock_summary()).emit();
  // Ready: a frame delimiter (idle filler to every decoder) tells the host the line is on; an
  // emulated USART drops what arrives before it is enabled.
  constexpr uint8_t kReady = 0;
  write_all(nullptr, &kReady, 1);
  if (!boot.lockstep) board::servo_timer_start(boot.servo_period_us);

  // The loop: bytes go to the shell a frame at a time (when a delimiter has come, or the ring is
  // filling), servo ticks as they fall due. Its own instructions between interrupts (one wake-up
  // a received byte) are measured and counted in the next tick's cost like the rest.
  uint32_t worst_ns = 0, delimiters_seen = 0;
  for (;;) {
    const uint32_t w0 = board::cost_counter();
    shell::add_cost(g_shell, board::idle_cost_take());
    const uint32_t delimiters = board::serial_rx_delimiters();
    if (delimiters != delimiters_seen || board::serial_rx_waiting() >= kHandOverBytes) {
      delimiters_seen = delimiters;
      // What is waiting now (bytes that come meanwhile wait for the next delimiter): a wrapped
      // ring comes as two spans. The loop's own work (peek and consume) counted; receive()
      // counts its own.
      uint32_t w = w0;
      for (int span = 0; span < 2; ++span) {
        size_t n = 0;
        const uint8_t* bytes = board::serial_peek(n);
        shell::add_cost(g_shell, board::cost_counter() - w);
        if (n == 0) break;
        // The board's clock only for a clock sync: the real clock (a 64-bit division per read).
        shell::receive(g_shell, bytes, n, board::serial_rx_cost_take(), boot.lockstep ? 0 : board::now_us());
        w = board::cost_counter();
        board::serial_consume(n);
        shell::add_cost(g_shell, board::cost_counter() - w);
        w = board::cost_counter();
      }
      continue;
    }
    if (!boot.lockstep) {
      const uint32_t due = board::servo_ticks_take();
      if (due > 0) {
        shell::add_cost(g_shell, board::cost_counter() - w0);
        shell::servo_tick(g_shell, due, board::now_us());
        continue;
      }
    }
    if (g_shell.cost.worst_ns != worst_ns) {  // a new worst tick: how deep the stack went
      worst_ns = g_shell.cost.worst_ns;
      shell::Line(hooks).s("# stack high-water: ").i(board::stack_high_water_bytes()).s(" of ")
          .i(board::stack_reserve_bytes()).s(" bytes").emit();
    }
    shell::add_cost(g_shell, board::cost_counter() - w0);
    board::idle(delimiters_seen, kHandOverBytes);
  }
}
