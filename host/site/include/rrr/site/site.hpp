// The site: one YAML file (/etc/rrr/site.yaml on a lab PC) with what every process and `rrr`
// command of this installation takes unless its command line says otherwise, and the state
// folder where what the site learns (the identified model, the calibration files) is kept.
// Loading refuses a file it does not fully understand; it never opens a device or a bus.
#pragma once

#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace rrr::site {

// what(): "FILE: KEY: what is wrong (allowed: RANGE)", KEY a dotted path (camera.exposure_us).
class SiteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One process's real-time settings; each one not given leaves the process's own default.
struct RealtimeSite {
  std::optional<int> cpu;          // -1: not pinned; 0..1023
  std::optional<int> rt_priority;  // 0: SCHED_OTHER; 1..99 SCHED_FIFO
  std::optional<bool> lock_memory;
};

inline constexpr const char* kDefaultSitePath = "/etc/rrr/site.yaml";
inline constexpr const char* kDefaultStateDir = "/var/lib/rrr";

struct Site {
  std::string path;           // the file read ("" when none: every value is its default)
  std::string lcm_url;        // lcm.url
  std::string camera_source;  // camera.source: synthetic | aravis:ID | video:PATH | device:PATH
  std::optional<double> exposure_us, gain, frame_rate_hz;  // camera.*: acquisition settings
  std::optional<double> preview_hz;  // camera.preview_hz: rrr-vision --preview-hz, 0..30
  std::string camera_file;    // camera.calibration (absolute; "" none)
  std::string stage_file;     // stage.calibration (absolute; "" none)
  std::string control_model;  // control.model: a shipped name, a file (absolute), or "identified"
  std::string serial_device;  // firmware.device ("" none)
  int serial_baud = 4000000;  // firmware.baud
  std::string state_dir;      // state_dir (absolute)
  std::map<std::string, RealtimeSite> realtime;  // realtime.<process>: vision, controller, stage, serial-bridge
  // The dotted keys the file gave; every other value is the built-in default.
  std::set<std::string> given;

  bool from_file(const std::string& key) const { return given.count(key) != 0; }
};

// The processes a realtime section may name.
const std::vector<std::string>& realtime_processes();
// The line rates the serial bridge can open a tty at (rrr/bridge/baud_rates.hpp).
const std::vector<int>& allowed_bauds();

// No file: every value its default.
Site default_site();
// Reads and checks the file (SiteError if it cannot be read or a key or value is refused).
// Relative file paths in it are relative to its folder; a calibration or model file it names
// must exist.
Site load_site(const std::string& path);
// The same on a text, as if read from `path` (relative paths against path's folder).
Site parse_site(const std::string& yaml_text, const std::string& path);

// $RRR_SITE if set and not empty, else /etc/rrr/site.yaml (which may not exist).
std::string default_site_path();
// The site a program runs with: `given` (--site) if not empty, else $RRR_SITE, each of which
// must exist; else /etc/rrr/site.yaml if it exists; else default_site(). `none` (as --site or
// $RRR_SITE) is default_site() even where /etc/rrr/site.yaml exists.
Site find_site(const std::string& given);

// Where the state folder keeps what the site learns.
std::string identified_model_path(const Site& s);      // <state>/models/identified.yaml
std::string stored_camera_file_path(const Site& s);    // <state>/calibration/camera.yaml
std::string stored_stage_file_path(const Site& s);     // <state>/calibration/stage.yaml

// A model as load_model() takes it: "identified" is the state folder's identified model
// (SiteError naming `key` if there is none yet: run `rrr calibrate kinematics --store`);
// anything else is returned as it is.
std::string resolve_model(const Site& s, const std::string& name_or_path, const std::string& key);

// Writes `text` to `path` in the state folder, creating its folders: the previous file, if
// any, is first kept as `path`.prev, then the new one is written to a temporary in the same
// folder, synced and renamed over `path`, and the folder synced. Killed at any point, `path` is
// the old file or the new one. std::runtime_error naming the path if it cannot.
void store_state_file(const std::string& path, const std::string& text);

// One line per setting, "key = value  (file|default)", in the file's order of sections.
std::string describe(const Site& s);

}  // namespace rrr::site
