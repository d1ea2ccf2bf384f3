// The board layer: what the firmware's controller loop needs from the hardware, and nothing else.
// One header, one implementation file per board (board_stm32f405.cpp: the STM32F405, on silicon
// and in QEMU's netduinoplus2); the firmware's glue (firmware_main.cpp) is its only user, and
// neither the shell (rrr/shell/shell.hpp) nor the control core includes it.
// Every function is nonblocking unless it says otherwise; none allocates, throws or uses float.
#pragma once

#include <cstddef>
#include <cstdint>

#include "rrr/shell/boot_config.hpp"

namespace rrr::board {

// Clocks, serial port (8N1), monotonic clock, interrupts. Once, before anything else.
void init() noexcept;
// One line on what init found (clock source and frequency, emulator or silicon), for the boot
// diagnostics.
const char* clock_summary() noexcept;

// The boot configuration (rrr/shell/boot_config.hpp: silicon, the flash boot record; QEMU, the
// semihosting command line); false, with `error` naming the problem, when it cannot be read or is
// malformed (the firmware then refuses to run: a controller must know who it is).
bool boot_config(shell::BootConfig& out, const char*& error) noexcept;

// ---- serial line to the host ---------------------------------------------------------------
// The received bytes waiting, oldest first, as one span of n bytes in the board's receive
// buffer (n = 0: none; the rest of a wrapped buffer comes at the next call). They stay valid
// until serial_consume, which hands the first n of them back.
const uint8_t* serial_peek(size_t& n) noexcept;
void serial_consume(size_t n) noexcept;
// Hands up to n bytes to the transmitter; how many it took (0: transmitter full, try again).
size_t serial_write(const uint8_t* buf, size_t n) noexcept;
// Frame delimiters (0x00) received since init, and bytes waiting: the loop hands bytes to the
// shell a frame at a time, not byte by byte as they trickle in.
uint32_t serial_rx_delimiters() noexcept;
uint32_t serial_rx_waiting() noexcept;
// Bytes lost on reception since init (hardware overrun, or the receive buffer was full).
uint32_t serial_rx_overruns() noexcept;
// What the receive interrupt spent since the last call (cost_counter units): its share of the
// tick's cost.
uint32_t serial_rx_cost_take() noexcept;
// The line's rate (8N1), bits per second.
uint32_t serial_baud() noexcept;

// ---- servo tick and clock ------------------------------------------------------------------
// Starts (or restarts) the periodic servo tick; the clock below keeps counting across a restart.
void servo_timer_start(uint32_t period_us) noexcept;
// Servo ticks elapsed since the last call (or since the start); more than 1: the loop was late.
uint32_t servo_ticks_take() noexcept;
// Microseconds since init: monotonic, 64-bit (does not wrap).
int64_t now_us() noexcept;

// ---- measuring work ------------------------------------------------------------------------
// A free-running counter for timing a piece of work (wraps; use differences), and a difference
// of it in nanoseconds. Resolution and source are the board's (F405: TIM2, 11.9 ns on silicon at
// 84 MHz; 1 ns in QEMU, whose timers count at 1 GHz: one instruction under -icount shift=0).
uint32_t cost_counter() noexcept;
uint32_t cost_counter_ns(uint32_t counter_delta) noexcept;

// ---- idle and diagnostics ------------------------------------------------------------------
// Sleeps until something may have happened (a byte, a servo tick); may return at once. Returns
// at once if a delimiter beyond `delimiters_seen` has come or `waiting_limit` bytes wait (a
// frame's bytes before its delimiter do not keep the loop awake: under QEMU a spinning core
// starves the emulator's own input).
void idle(uint32_t delimiters_seen, uint32_t waiting_limit) noexcept;
// The idle loop's own instructions between wake-ups since the last call (cost_counter units).
uint32_t idle_cost_take() noexcept;
// Writes a diagnostic text (whole lines, each starting with '#') to the debug console.
void diag_write(const char* text) noexcept;
// The deepest the stack has been since reset, bytes, and the reserve it has.
uint32_t stack_high_water_bytes() noexcept;
uint32_t stack_reserve_bytes() noexcept;
// Stops the board for good (QEMU: exits with this status; silicon: interrupts off, no output).
[[noreturn]] void halt(int status) noexcept;

}  // namespace rrr::board
