#include "rrr/shell/boot_config.hpp"

#include "rrr/wire/frame.hpp"

namespace rrr::shell {
namespace {

bool valid_period(uint64_t p) noexcept { return p >= kMinServoPeriodUs && p <= kMaxServoPeriodUs; }

// A decimal integer of n bytes into v (at most max); false on anything else.
bool parse_decimal(const char* s, size_t n, uint64_t max, uint64_t& v) noexcept {
  if (n == 0) return false;
  v = 0;
  for (size_t k = 0; k < n; ++k) {
    const char c = s[k];
    if (c < '0' || c > '9') return false;
    const uint64_t d = static_cast<uint64_t>(c - '0');
    if (v > (max - d) / 10) return false;
    v = v * 10 + d;
  }
  return true;
}

// tok (n bytes) starts with the NUL-terminated prefix: how long the prefix is, else 0.
size_t prefix_len(const char* tok, size_t n, const char* prefix) noexcept {
  size_t k = 0;
  while (prefix[k] != '\0' && k < n && tok[k] == prefix[k]) ++k;
  return prefix[k] == '\0' ? k : 0;
}

uint32_t get_u32(const uint8_t* p) noexcept {
  return uint32_t{p[0]} | uint32_t{p[1]} << 8 | uint32_t{p[2]} << 16 | uint32_t{p[3]} << 24;
}
void put_u32(uint8_t* p, uint32_t v) noexcept {
  for (int k = 0; k < 4; ++k) p[k] = static_cast<uint8_t>(v >> (8 * k));
}

}  // namespace

bool parse_boot_cmdline(const char* cmdline, size_t len, BootConfig& out, const char*& error) noexcept {
  BootConfig cfg;
  size_t i = 0;
  bool first = true;
  while (i < len) {
    while (i < len && cmdline[i] == ' ') ++i;
    if (i >= len) break;
    const size_t start = i;
    while (i < len && cmdline[i] != ' ') ++i;
    const char* tok = cmdline + start;
    const size_t n = i - start;
    uint64_t v = 0;
    if (n == 10 && prefix_len(tok, n, "--lockstep") == 10) {
      cfg.lockstep = true;
    } else if (n == 12 && prefix_len(tok, n, "--trace-cost") == 12) {
      cfg.trace_cost = true;
    } else if (const size_t b = prefix_len(tok, n, "--boot-id="); b != 0) {
      if (!parse_decimal(tok + b, n - b, INT64_MAX, v)) {
        error = "--boot-id: not a positive decimal integer below 2^63";
        return false;
      }
      if (v == 0) {
        error = "--boot-id: must be > 0";
        return false;
      }
      cfg.boot_id = static_cast<int64_t>(v);
    } else if (const size_t p = prefix_len(tok, n, "--period-us="); p != 0) {
      if (!parse_decimal(tok + p, n - p, UINT32_MAX, v) || !valid_period(v)) {
        error = "--period-us: a whole number of microseconds from 100 to 10000";
        return false;
      }
      cfg.servo_period_us = static_cast<uint32_t>(v);
    } else if (!(first && tok[0] != '-')) {  // the first word may be the program's name
      error = "unknown argument on the semihosting command line (expected --boot-id=N, --lockstep, --period-us=P, --trace-cost)";
      return false;
    }
    first = false;
  }
  out = cfg;
  return true;
}

bool parse_boot_record(const uint8_t* rec, size_t len, BootConfig& out, const char*& error) noexcept {
  if (rec == nullptr || len < kBootRecordSize) {
    error = "boot record: shorter than 32 bytes";
    return false;
  }
  bool erased = true;
  for (size_t k = 0; k < kBootRecordSize; ++k) erased = erased && rec[k] == 0xFF;
  if (erased) {
    error = "no boot record in flash (write one: scripts/flash-firmware.sh --boot-id N)";
    return false;
  }
  if (get_u32(rec) != kBootRecordMagic) {
    error = "boot record: bad magic (not written by scripts/flash-firmware.sh)";
    return false;
  }
  const uint32_t version_size = get_u32(rec + 4);
  if ((version_size & 0xFFFFu) != kBootRecordVersion || (version_size >> 16) != kBootRecordSize) {
    error = "boot record: unknown version or size";
    return false;
  }
  if (wire::crc32(rec, kBootRecordSize - 4) != get_u32(rec + 28)) {
    error = "boot record: CRC mismatch (damaged flash or an interrupted write)";
    return false;
  }
  const uint64_t id = uint64_t{get_u32(rec + 8)} | uint64_t{get_u32(rec + 12)} << 32;
  if (id == 0 || id > static_cast<uint64_t>(INT64_MAX)) {
    error = "boot record: boot id must be > 0 and below 2^63";
    return false;
  }
  const uint32_t period = get_u32(rec + 16);
  if (!valid_period(period)) {
    error = "boot record: servo period outside 100..10000 us";
    return false;
  }
  const uint32_t flags = get_u32(rec + 20);
  if ((flags & ~1u) != 0 || get_u32(rec + 24) != 0) {
    error = "boot record: unknown flags or reserved bits set";
    return false;
  }
  out.boot_id = static_cast<int64_t>(id);
  out.servo_period_us = period;
  out.lockstep = (flags & 1u) != 0;
  return true;
}

void make_boot_record(const BootConfig& cfg, uint8_t (&rec)[kBootRecordSize]) noexcept {
  const uint64_t id = static_cast<uint64_t>(cfg.boot_id);
  put_u32(rec, kBootRecordMagic);
  put_u32(rec + 4, uint32_t{kBootRecordVersion} | uint32_t{kBootRecordSize} << 16);
  put_u32(rec + 8, static_cast<uint32_t>(id));
  put_u32(rec + 12, static_cast<uint32_t>(id >> 32));
  put_u32(rec + 16, cfg.servo_period_us);
  put_u32(rec + 20, cfg.lockstep ? 1u : 0u);
  put_u32(rec + 24, 0);
  put_u32(rec + 28, wire::crc32(rec, kBootRecordSize - 4));
}

}  // namespace rrr::shell
