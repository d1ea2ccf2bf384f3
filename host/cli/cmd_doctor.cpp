// rrr doctor: checks the lab PC that runs the stage, one line per check (host/doctor,
// docs/doctor.md). Exit 0 when nothing failed (warnings allowed), else ExitCode::check_failed.
#include <iostream>

#include "commands.hpp"
#include "exit_codes.hpp"
#include "rrr/doctor/doctor.hpp"
#include "rrr/runtime/channels.hpp"

namespace rrr::cli {

void register_doctor_commands(CLI::App& app) {
  auto* cmd = app.add_subcommand("doctor", "Check this PC's stage system: files, bus, limits, processes, devices");
  auto cfg = std::make_shared<doctor::DoctorConfig>();
  cfg->lcm_url = channels::kDefaultUrl;
  cmd->add_option("--lcm-url", cfg->lcm_url, "LCM URL the processes share")->capture_default_str();
  cmd->add_option("--camera", cfg->camera_source, "The vision service's camera source: synthetic, aravis:ID, ...");
  cmd->add_option("--camera-file", cfg->camera_file, "Camera calibration file the vision service reads");
  cmd->add_option("--stage-file", cfg->stage_file, "Stage calibration file the vision service reads");
  cmd->add_option("--model", cfg->control_model, "Control model of the controller: a shipped name or a file");
  cmd->add_option("--serial-device", cfg->serial_device, "The firmware's serial device (the controller on its board)");
  cmd->add_option("--baud", cfg->serial_baud, "Line rate of --serial-device")->capture_default_str();
  cmd->add_option("--expect", cfg->expect,
                  "Processes that must be on the bus (default: rrr-vision, rrr-controller or with --serial-device "
                  "rrr-serial-bridge, and rrr-stage with --camera synthetic)")
      ->delimiter(',');
  cmd->add_option("--listen-s", cfg->listen_s, "Listen on the bus this long")
      ->capture_default_str()
      ->check(CLI::Range(0.5, 60.0));
  cmd->add_option("--units-dir", cfg->units_dir, "Where the systemd units are installed")->capture_default_str();
  cmd->footer("Exit status: 0 when no check failed (warnings allowed), " +
              std::to_string(code_of(ExitCode::check_failed)) + " when one did, 2 for a bad argument.");
  cmd->callback([cfg] {
    std::cout << "rrr doctor " << doctor::own_version() << std::endl;
    const auto checks = doctor::run_checks(*cfg, [](const doctor::Check& c) { std::cout << doctor::format_check(c) << std::flush; });
    if (doctor::any_failed(checks)) throw ExitError(ExitCode::check_failed, "doctor: a check failed (its FAIL line says what to do)");
  });
}

}  // namespace rrr::cli
