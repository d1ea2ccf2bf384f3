// The figures of `rrr doctor`, gathered from the machine: each probe reads one thing (a file,
// /proc, the kernel's route, the bus, the camera, the serial line) and returns figures or a
// Check. The judgments themselves are in checks.hpp. Private to host/doctor.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "rrr/doctor/checks.hpp"
#include "rrr/runtime/heartbeat.hpp"

namespace rrr::doctor {

// Wall clock, us (what the processes stamp with on the real clock).
int64_t wall_us();

// ---- files -----------------------------------------------------------------------------------
// "camera file", "stage file", "control model": the file parses with the loader its process uses.
Check check_camera_file(const std::string& path, bool aravis);
Check check_stage_file(const std::string& path);
Check check_control_model(const std::string& name_or_path);
// `identified`: the state folder's model (`path`), which `rrr calibrate kinematics --store` writes.
Check check_identified_model(const std::string& path);

// ---- the machine -----------------------------------------------------------------------------
// The group of a udpm:// URL and whether it keeps ttl=0; nothing for another provider.
std::optional<RouteLookup> lookup_route(const std::string& lcm_url);
// A /proc/sys value as an integer (-1: unreadable).
int64_t read_proc_integer(const std::string& path);
Limits this_process_limits();
// The keys of an installed unit that grant real-time settings; nothing when it is not installed.
std::optional<UnitGrant> read_unit_grant(const std::string& units_dir, const std::string& unit);

// ---- the bus ---------------------------------------------------------------------------------
struct BusReport {
  bool opened = false;
  std::string error;
  int64_t listened_us = 0, ended_us = 0;
  std::map<std::string, Seen> seen;  // by process name; the status channels fill their process's
  // rrr-serial-bridge's view of the serial line, if one was seen.
  std::optional<bool> bridge_link_up;
  int64_t bridge_frames_from_firmware = 0;
};
// Listens `listen_s`, and while one of `expected` or of the processes heard has sent no heartbeat
// or no status yet, until kHeartbeatWaitUs from the start.
inline constexpr int64_t kHeartbeatWaitUs = runtime::kHeartbeatPeriodUs * 3 / 2;
BusReport listen_bus(const std::string& lcm_url, double listen_s, const std::vector<std::string>& expected);

// ---- devices ---------------------------------------------------------------------------------
// The camera opened by its Aravis id, its settings read back; no acquisition is started.
Check check_aravis_camera(const std::string& id);
// The firmware's serial line: present, opens in raw mode, and a good frame within `wait_ms`.
Check check_serial_device(const std::string& path, int baud, int wait_ms);

}  // namespace rrr::doctor
