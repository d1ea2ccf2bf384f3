// How one start of the controller firmware is configured, and the two ways it arrives: the
// semihosting command line under the emulator ("rrr_firmware --boot-id=N [--lockstep]
// [--period-us=P] [--trace-cost]") and, on silicon, a boot record in a reserved flash sector (written by
// scripts/flash-firmware.sh). Both parsers are pure (no hardware, no allocation) so that x86
// tests check them; the board file only fetches the bytes.
#pragma once

#include <cstddef>
#include <cstdint>

namespace rrr::shell {

// Bounds of the servo period: 100 us (the shell's own cost stays a small part of it) to 10 ms
// (the drives' own hold is 20 ms, and a controller must send at least twice within it).
inline constexpr uint32_t kMinServoPeriodUs = 100;
inline constexpr uint32_t kMaxServoPeriodUs = 10000;

struct BootConfig {
  int64_t boot_id = 1;             // controller_status_t.boot_id of this start, > 0
  bool lockstep = false;           // true: step on RRR_SIM_TICK frames; false: on the servo timer
  uint32_t servo_period_us = 1000; // real clock: the servo tick (kMin..kMaxServoPeriodUs)
  bool trace_cost = false;         // a '#' line with every tick's cost (emulator only: tests)
};

// The command line as the emulator's semihosting gives it (len bytes, not NUL-terminated; the
// first word may be the program's name). false, with error naming the problem, when malformed.
bool parse_boot_cmdline(const char* cmdline, size_t len, BootConfig& out, const char*& error) noexcept;

// The boot record, little-endian, 32 bytes, at the start of the reserved sector:
//   0  u32 magic 'RRRB' (0x42525252)    4  u16 version (1)       6  u16 size (32)
//   8  i64 boot_id (> 0)               16  u32 servo_period_us   20  u32 flags (bit 0: lockstep)
//  24  u32 reserved (0)                28  u32 CRC-32 (zlib's) of bytes 0..27
// An erased sector (0xFF) is "no boot record", told apart from a damaged one.
inline constexpr size_t kBootRecordSize = 32;
inline constexpr uint32_t kBootRecordMagic = 0x42525252u;
inline constexpr uint16_t kBootRecordVersion = 1;
bool parse_boot_record(const uint8_t* rec, size_t len, BootConfig& out, const char*& error) noexcept;
// The record for cfg (what the flashing script writes; x86 tests build records with it).
void make_boot_record(const BootConfig& cfg, uint8_t (&rec)[kBootRecordSize]) noexcept;

}  // namespace rrr::shell
