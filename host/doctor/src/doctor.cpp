#include "rrr/doctor/doctor.hpp"

#include <algorithm>
#include <set>

#include "app_common.hpp"
#include "probes.hpp"
#include "rrr/bridge/bridge_node.hpp"
#include "rrr/core/controller.hpp"
#include "rrr/version.hpp"
#include "rrr/vision/aravis_source.hpp"

namespace rrr::doctor {

namespace {

// What each process asks for (host/apps/app_common.hpp), its section of the site's realtime
// settings, and what it publishes about itself.
struct ProcessSpec {
  const char* process;
  const char* site_key;
  apps::RealtimeDefaults rt;
  ProcessRole role;
};
const ProcessSpec kProcesses[] = {
    {"rrr-controller", "controller", apps::kControllerRealtime, {"rrr-controller", channels::kStatus, 20000}},
    {"rrr-stage", "stage", apps::kStageRealtime, {"rrr-stage", channels::kEncoder, 1000}},
    {"rrr-vision", "vision", apps::kVisionRealtime, {"rrr-vision", channels::kVisionStatus, 500000}},
    {"rrr-serial-bridge", "serial-bridge", apps::kNoRealtime,
     {"rrr-serial-bridge", bridge::kChannelBridgeStatus, 100000}},
};

const ProcessSpec* spec_of(const std::string& process) {
  for (const ProcessSpec& p : kProcesses) {
    if (process == p.process) return &p;
  }
  return nullptr;
}

// A process's real-time settings: its defaults, each one the site gives replaced.
apps::RealtimeDefaults realtime_of(const DoctorConfig& cfg, const ProcessSpec& s) {
  apps::RealtimeDefaults rt = s.rt;
  const auto it = cfg.realtime.find(s.site_key);
  if (it == cfg.realtime.end()) return rt;
  rt.cpu = it->second.cpu.value_or(rt.cpu);
  rt.rt_priority = it->second.rt_priority.value_or(rt.rt_priority);
  rt.lock_memory = it->second.lock_memory.value_or(rt.lock_memory);
  return rt;
}

// The site file: the loader's own refusal (file, key, allowed range), or what was read.
Check site_check(const DoctorConfig& cfg) {
  const std::string name = "site file";
  if (!cfg.site_refusal.empty()) {
    return Check{Verdict::fail, name, cfg.site_refusal + "; the checks below use the built-in defaults",
                 "fix that key (docs/site.md lists each key and its range); rrr --site FILE site show once it loads"};
  }
  if (cfg.site_file.empty()) {
    return Check{Verdict::ok, name, "none (no --site, $RRR_SITE, nor /etc/rrr/site.yaml): the built-in defaults", {}};
  }
  return Check{Verdict::ok, name, cfg.site_file + " loads", {}};
}

void file_checks(const DoctorConfig& cfg, bool aravis, const std::function<void(const Check&)>& add) {
  if (!cfg.camera_file.empty()) add(check_camera_file(cfg.camera_file, aravis));
  if (!cfg.stage_file.empty()) add(check_stage_file(cfg.stage_file));
  if (cfg.control_model == "identified") {
    add(check_identified_model(cfg.identified_model));
  } else if (!cfg.control_model.empty()) {
    add(check_control_model(cfg.control_model));
  }
}

void limits_checks(const DoctorConfig& cfg, const std::vector<std::string>& expected,
                   const std::function<void(const Check&)>& add) {
  std::vector<RealtimeNeed> needs;
  std::vector<Check> units;
  for (const std::string& p : expected) {
    const ProcessSpec* s = spec_of(p);
    if (s == nullptr) continue;
    const apps::RealtimeDefaults rt = realtime_of(cfg, *s);
    const RealtimeNeed need{p, rt.rt_priority, rt.lock_memory};
    needs.push_back(need);
    if (const auto g = read_unit_grant(cfg.units_dir, p + ".service")) units.push_back(judge_unit_grant(*g, need, rt.cpu));
  }
  // With the units installed the services take their limits from them: this shell's are then
  // only those of a process started by hand.
  add(judge_shell_limits(this_process_limits(), needs, units.empty()));
  for (const Check& c : units) add(c);
}

void bus_checks(const DoctorConfig& cfg, const std::vector<std::string>& expected,
                const std::function<void(const Check&)>& add) {
  const BusReport bus = listen_bus(cfg.lcm_url, cfg.listen_s, expected);
  if (!bus.opened) {
    add(Check{Verdict::fail, "bus", bus.error, "check the LCM URL and the multicast route above"});
    return;
  }
  std::set<std::string> judged;
  auto judge = [&](const std::string& process) {
    const ProcessSpec* s = spec_of(process);
    const ProcessRole role = s != nullptr ? s->role : ProcessRole{process, "RRR_PROCESS", 1000000};
    const auto it = bus.seen.find(process);
    add(judge_process(role, it == bus.seen.end() ? Seen{} : it->second, bus.ended_us, bus.listened_us, version()));
    judged.insert(process);
  };
  for (const std::string& p : expected) judge(p);
  // Any other process that says it is there (a second controller, a tool): its version too.
  for (const auto& [process, seen] : bus.seen) {
    if (seen.heartbeats > 0 && !judged.count(process)) judge(process);
  }
  std::vector<ClockSample> clocks;
  for (const auto& [process, seen] : bus.seen) {
    if (seen.min_offset_us && seen.clock == "real") clocks.push_back({process, *seen.min_offset_us});
  }
  const std::string reference = cfg.serial_device.empty() ? "rrr-controller" : "rrr-serial-bridge";
  add(judge_clocks(clocks, reference, core::ControllerParams{}.meas_max_age_us));
  if (!cfg.serial_device.empty() && bus.bridge_link_up) {
    // The bridge holds the line: its status says whether the firmware answers.
    add(Check{*bus.bridge_link_up ? Verdict::ok : Verdict::fail, "serial device",
              cfg.serial_device + " held by rrr-serial-bridge, link " + (*bus.bridge_link_up ? "up" : "down") + ", " +
                  std::to_string(bus.bridge_frames_from_firmware) + " frames from the firmware",
              "the firmware does not answer the bridge: check the board (journalctl -u rrr-serial-bridge)"});
  } else if (!cfg.serial_device.empty()) {
    add(check_serial_device(cfg.serial_device, cfg.serial_baud, 1500));
  }
}

}  // namespace

DoctorConfig config_from_site(const site::Site& s, const std::string& refusal) {
  DoctorConfig c;
  c.site_file = s.path;
  c.site_refusal = refusal;
  c.lcm_url = s.lcm_url;
  c.camera_source = s.camera_source;
  c.camera_file = s.camera_file;
  c.stage_file = s.stage_file;
  c.control_model = s.control_model;
  c.identified_model = site::identified_model_path(s);
  c.serial_device = s.serial_device;
  c.serial_baud = s.serial_baud;
  c.realtime = s.realtime;
  return c;
}

const char* own_version() { return version(); }

std::vector<std::string> expected_processes(const DoctorConfig& cfg) {
  if (!cfg.expect.empty()) return cfg.expect;
  std::vector<std::string> p{"rrr-vision", cfg.serial_device.empty() ? "rrr-controller" : "rrr-serial-bridge"};
  if (cfg.camera_source == "synthetic") p.push_back("rrr-stage");
  return p;
}

std::vector<Check> run_checks(const DoctorConfig& cfg, const std::function<void(const Check&)>& on_check) {
  std::vector<Check> all;
  auto add = [&](const Check& c) {
    all.push_back(c);
    if (on_check) on_check(c);
  };
  const bool aravis = cfg.camera_source.rfind("aravis:", 0) == 0;
  add(site_check(cfg));
  file_checks(cfg, aravis, add);
  if (const auto route = lookup_route(cfg.lcm_url)) add(judge_route(*route));
  int64_t camera_buffer = 0;
  if (aravis && !cfg.camera_file.empty()) {
    try {
      camera_buffer = vision::load_acquisition_settings(cfg.camera_file).socket_buffer_bytes.value_or(0);
    } catch (const std::exception&) {
      // refused above, by the camera file's check
    }
  }
  add(judge_socket_buffers(read_proc_integer("/proc/sys/net/core/rmem_max"),
                           read_proc_integer("/proc/sys/net/core/wmem_max"), camera_buffer));
  const std::vector<std::string> expected = expected_processes(cfg);
  limits_checks(cfg, expected, add);
  bus_checks(cfg, expected, add);
  if (aravis) add(check_aravis_camera(cfg.camera_source.substr(7)));
  return all;
}

}  // namespace rrr::doctor
