// rrr doctor: checks the lab PC that runs the stage, one line per check (host/doctor,
// docs/doctor.md). What it checks is the site's (rrr --site F doctor, $RRR_SITE,
// /etc/rrr/site.yaml), each option given on its command line instead of the site's value.
// Exit 0 when nothing failed (warnings allowed), else ExitCode::check_failed.
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "exit_codes.hpp"
#include "rrr/doctor/doctor.hpp"
#include "site_cli.hpp"

namespace rrr::cli {

namespace {

// The site's checks, with each option the command line gave in place of the site's value.
doctor::DoctorConfig doctor_config(const CLI::App& cmd, const doctor::DoctorConfig& given) {
  doctor::DoctorConfig c = doctor::config_from_site(loaded_site(), site_refusal());
  auto take = [&cmd](const char* option, auto& to, const auto& from) {
    if (cmd.get_option(option)->count() > 0) to = from;
  };
  take("--lcm-url", c.lcm_url, given.lcm_url);
  take("--camera", c.camera_source, given.camera_source);
  take("--camera-file", c.camera_file, given.camera_file);
  take("--stage-file", c.stage_file, given.stage_file);
  take("--model", c.control_model, given.control_model);
  take("--serial-device", c.serial_device, given.serial_device);
  take("--baud", c.serial_baud, given.serial_baud);
  c.expect = given.expect;
  c.listen_s = given.listen_s;
  c.units_dir = given.units_dir;
  return c;
}

}  // namespace

void register_doctor_commands(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "doctor", "Check this PC's stage system: the site and its files, bus, limits, processes, devices");
  auto cfg = std::make_shared<doctor::DoctorConfig>();
  const char* site = " (default: the site's)";
  cmd->add_option("--lcm-url", cfg->lcm_url, std::string("LCM URL the processes share") + site);
  cmd->add_option("--camera", cfg->camera_source,
                  std::string("The vision service's camera source: synthetic, aravis:ID, ...") + site);
  cmd->add_option("--camera-file", cfg->camera_file, std::string("Camera calibration file the vision service reads") + site);
  cmd->add_option("--stage-file", cfg->stage_file, std::string("Stage calibration file the vision service reads") + site);
  cmd->add_option("--model", cfg->control_model,
                  std::string("Control model of the controller: a shipped name, a file or identified") + site);
  cmd->add_option("--serial-device", cfg->serial_device,
                  std::string("The firmware's serial device (the controller on its board)") + site);
  cmd->add_option("--baud", cfg->serial_baud, std::string("Line rate of --serial-device") + site);
  cmd->add_option("--expect", cfg->expect,
                  "Processes that must be on the bus (default: rrr-vision, rrr-controller or with a serial device "
                  "rrr-serial-bridge, and rrr-stage with the synthetic camera)")
      ->delimiter(',');
  cmd->add_option("--listen-s", cfg->listen_s, "Listen on the bus this long")
      ->capture_default_str()
      ->check(CLI::Range(0.5, 60.0));
  cmd->add_option("--units-dir", cfg->units_dir, "Where the systemd units are installed")->capture_default_str();
  cmd->footer("The site: rrr --site FILE doctor, else $RRR_SITE, else /etc/rrr/site.yaml (docs/site.md); a site "
              "it refuses is the first FAIL line. Exit status: 0 when no check failed (warnings allowed), " +
              std::to_string(code_of(ExitCode::check_failed)) + " when one did, 2 for a bad argument.");
  cmd->callback([cmd, cfg] {
    std::cout << "rrr doctor " << doctor::own_version() << std::endl;
    const auto checks = doctor::run_checks(doctor_config(*cmd, *cfg), [](const doctor::Check& c) {
      std::cout << doctor::format_check(c) << std::flush;
    });
    if (doctor::any_failed(checks)) throw ExitError(ExitCode::check_failed, "doctor: a check failed (its FAIL line says what to do)");
  });
}

}  // namespace rrr::cli
