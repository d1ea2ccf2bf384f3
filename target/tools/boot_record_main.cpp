// rrr-boot-record: writes and reads the 32-byte boot record that the firmware parses from flash
// sector 11 on silicon (format and bounds: rrr/shell/boot_config.hpp). Both directions go through
// make_boot_record and parse_boot_record, so this tool never holds a copy of the format's rules.
//   rrr-boot-record --boot-id N [--period-us P] [--lockstep] -o FILE
//   rrr-boot-record --read FILE
// Exit: 0 done; 1 a file could not be read or written, or the record read is bad; 2 bad arguments.
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

#include "rrr/shell/boot_config.hpp"
#include "rrr/version.hpp"

namespace {

constexpr const char* kUsage =
    "usage: rrr-boot-record --boot-id N [--period-us P] [--lockstep] -o FILE\n"
    "       rrr-boot-record --read FILE\n"
    "  --boot-id N     the firmware's boot id (> 0, below 2^63)\n"
    "  --period-us P   servo period in microseconds (100..10000; default 1000)\n"
    "  --lockstep      step on RRR_SIM_TICK frames instead of the servo timer\n"
    "  -o FILE         write the 32-byte record to FILE\n"
    "  --read FILE     parse the record at the start of FILE and print its fields\n"
    "  --version       print the version and exit\n";

int usage_error(const std::string& why) {
  std::fprintf(stderr, "rrr-boot-record: %s (rrr-boot-record --help for usage)\n", why.c_str());
  return 2;
}

// A whole decimal number (digits only) into v; false on anything else or on overflow of u64.
bool parse_u64(const char* s, uint64_t& v) {
  const char* end = s + std::strlen(s);
  if (s == end || *s < '0' || *s > '9') return false;
  const auto r = std::from_chars(s, end, v);
  return r.ec == std::errc{} && r.ptr == end;
}

int read_record(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "rrr-boot-record: cannot open '%s'\n", path.c_str());
    return 1;
  }
  // The record is the file's first 32 bytes (a read-back of the whole sector is longer).
  uint8_t rec[rrr::shell::kBootRecordSize] = {};
  in.read(reinterpret_cast<char*>(rec), sizeof rec);
  const size_t got = static_cast<size_t>(in.gcount());
  rrr::shell::BootConfig cfg;
  const char* error = "";
  if (!rrr::shell::parse_boot_record(rec, got, cfg, error)) {
    std::fprintf(stderr, "rrr-boot-record: %s: %s\n", path.c_str(), error);
    return 1;
  }
  std::printf("boot_id %lld\nservo_period_us %u\nlockstep %d\n", static_cast<long long>(cfg.boot_id),
              static_cast<unsigned>(cfg.servo_period_us), cfg.lockstep ? 1 : 0);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out_path, read_path;
  bool have_id = false, lockstep = false;
  uint64_t boot_id = 0;
  uint64_t period_us = rrr::shell::BootConfig{}.servo_period_us;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "-h" || arg == "--help") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (arg == "--version") {
      std::puts(rrr::version_line(argv[0]).c_str());
      return 0;
    }
    if (arg == "--lockstep") {
      lockstep = true;
      continue;
    }
    if (arg != "--boot-id" && arg != "--period-us" && arg != "-o" && arg != "--read") {
      return usage_error("unknown argument '" + arg + "'");
    }
    if (i + 1 >= argc) return usage_error(arg + " needs a value");
    const char* value = argv[++i];
    if (arg == "-o") {
      out_path = value;
    } else if (arg == "--read") {
      read_path = value;
    } else if (arg == "--boot-id") {
      if (!parse_u64(value, boot_id)) return usage_error("--boot-id: '" + std::string(value) + "' is not a whole decimal number");
      have_id = true;
    } else if (!parse_u64(value, period_us)) {
      return usage_error("--period-us: '" + std::string(value) + "' is not a whole decimal number");
    }
  }
  if (!read_path.empty()) {
    if (!out_path.empty() || have_id || lockstep) return usage_error("--read takes no other option");
    return read_record(read_path);
  }
  if (!have_id) return usage_error("--boot-id is required to write a record");
  if (out_path.empty()) return usage_error("-o FILE is required to write a record");

  // The bounds are the parser's: build the record, read it back, and refuse what the firmware
  // would refuse. Values too wide for the record's fields are made ones it refuses (not wrapped).
  rrr::shell::BootConfig cfg;
  cfg.boot_id = boot_id > static_cast<uint64_t>(INT64_MAX) ? 0 : static_cast<int64_t>(boot_id);
  cfg.servo_period_us = period_us > UINT32_MAX ? 0 : static_cast<uint32_t>(period_us);
  cfg.lockstep = lockstep;
  uint8_t rec[rrr::shell::kBootRecordSize];
  rrr::shell::make_boot_record(cfg, rec);
  rrr::shell::BootConfig back;
  const char* error = "";
  if (!rrr::shell::parse_boot_record(rec, sizeof rec, back, error)) return usage_error(error);

  std::ofstream out(out_path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(rec), sizeof rec);
  out.close();
  if (!out) {
    std::fprintf(stderr, "rrr-boot-record: cannot write '%s'\n", out_path.c_str());
    return 1;
  }
  std::printf("rrr-boot-record: wrote %s (boot id %lld, servo period %u us%s)\n", out_path.c_str(),
              static_cast<long long>(back.boot_id), static_cast<unsigned>(back.servo_period_us),
              back.lockstep ? ", lockstep" : "");
  return 0;
}
