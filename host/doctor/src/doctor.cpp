#include "rrr/doctor/doctor.hpp"

#include <algorithm>
#include <set>

#include "app_common.hpp"
#include "rrr/vision/aravis_source.hpp"
#include "contract.hpp"
#include "probes.hpp"
#include "rrr/bridge/bridge_node.hpp"
#include "rrr/core/controller.hpp"

namespace rrr::doctor {

namespace {

// What each process asks for (host/apps/app_common.hpp) and what it publishes about itself.
struct ProcessSpec {
  const char* process;
  apps::RealtimeDefaults rt;
  ProcessRole role;
};
const ProcessSpec kProcesses[] = {
    {"rrr-controller", apps::kControllerRealtime, {"rrr-controller", channels::kStatus, 20000}},
    {"rrr-stage", apps::kStageRealtime, {"rrr-stage", channels::kEncoder, 1000}},
    {"rrr-vision", apps::kVisionRealtime, {"rrr-vision", channels::kVisionStatus, 500000}},
    {"rrr-serial-bridge", apps::kNoRealtime, {"rrr-serial-bridge", bridge::kChannelBridgeStatus, 100000}},
};

const ProcessSpec* spec_of(const std::string& process) {
  for (const ProcessSpec& p : kProcesses) {
    if (process == p.process) return &p;
  }
  return nullptr;
}

void limits_checks(const DoctorConfig& cfg, const std::vector<std::string>& expected,
                   const std::function<void(const Check&)>& add) {
  std::vector<RealtimeNeed> needs;
  std::vector<Check> units;
  for (const std::string& p : expected) {
    const ProcessSpec* s = spec_of(p);
    if (s == nullptr) continue;
    const RealtimeNeed need{p, s->rt.rt_priority, s->rt.lock_memory};
    needs.push_back(need);
    if (const auto g = read_unit_grant(cfg.units_dir, p + ".service")) units.push_back(judge_unit_grant(*g, need, s->rt.cpu));
  }
  // With the units installed the services take their limits from them: this shell's are then
  // only those of a process started by hand.
  add(judge_shell_limits(this_process_limits(), needs, units.empty()));
  for (const Check& c : units) add(c);
}

void bus_checks(const DoctorConfig& cfg, const std::vector<std::string>& expected,
                const std::function<void(const Check&)>& add) {
  const BusReport bus = listen_bus(cfg.lcm_url, cfg.listen_s);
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
  if (!cfg.camera_file.empty()) add(check_camera_file(cfg.camera_file, aravis));
  if (!cfg.stage_file.empty()) add(check_stage_file(cfg.stage_file));
  if (!cfg.control_model.empty()) add(check_control_model(cfg.control_model));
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
