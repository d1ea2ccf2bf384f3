// `rrr doctor`: checks the lab PC that runs the stage and says, one line per check, what is wrong
// and what to do (docs/doctor.md). run_checks() gathers the figures (the files, /proc, the bus,
// the camera, the serial line) and hands them to the judgments of checks.hpp. It only listens on
// the bus and reads the camera's settings: it never moves the stage, never sends on the system's
// channels, and opens the serial line only when no bridge holds it.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "rrr/doctor/checks.hpp"
#include "rrr/site/site.hpp"

namespace rrr::doctor {

// What the doctor checks, one struct: the site's settings (config_from_site), each overridden
// by the command line's option where one is given.
struct DoctorConfig {
  std::string site_file;               // the site file read ("" none: the built-in defaults)
  std::string site_refusal;            // the site loader's refusal ("" it loaded)
  std::string lcm_url;                 // the bus the processes share
  std::string camera_source;           // "aravis:ID": the camera is opened and its settings read
  std::string camera_file, stage_file; // calibration files: each must parse ("" none named)
  std::string control_model;           // a shipped model's name, a file, or "identified" ("" none)
  std::string identified_model;        // what "identified" names: <state_dir>/models/identified.yaml
  std::string serial_device;           // the firmware's tty ("" none: the x86 controller)
  int serial_baud = 4000000;
  // The site's realtime.<process> settings ("controller", "vision", ...) over each process's
  // defaults: the limits it will ask for.
  std::map<std::string, site::RealtimeSite> realtime;
  // The processes that must be on the bus; empty: rrr-vision, rrr-controller (rrr-serial-bridge
  // with a serial device) and, with the synthetic camera, rrr-stage.
  std::vector<std::string> expect;
  double listen_s = 3;                 // how long to listen on the bus
  std::string units_dir = "/lib/systemd/system";  // where the package installs its units
};

// The checks a site asks for: its settings, the file it was read from and, when the loader
// refused it (`refusal` not ""), that refusal with the built-in defaults.
DoctorConfig config_from_site(const site::Site& s, const std::string& refusal);

// The doctor's own version (rrr::version()): each process's is compared with it.
const char* own_version();

// The processes the site needs on the bus (cfg.expect, or its defaults).
std::vector<std::string> expected_processes(const DoctorConfig& cfg);

// Runs every check in order, calling on_check as each ends (the report is written as it goes).
std::vector<Check> run_checks(const DoctorConfig& cfg, const std::function<void(const Check&)>& on_check);

}  // namespace rrr::doctor
