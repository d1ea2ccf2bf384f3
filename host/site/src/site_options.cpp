#include "rrr/site/site_options.hpp"

#include <filesystem>
#include <sstream>

namespace rrr::site {
namespace {

std::string number_text(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

std::optional<std::string> realtime_value(const Site& s, const std::string& key) {
  // realtime.<process>.<setting>
  const size_t a = key.find('.'), b = key.rfind('.');
  const auto it = s.realtime.find(key.substr(a + 1, b - a - 1));
  if (it == s.realtime.end()) return std::nullopt;
  const std::string setting = key.substr(b + 1);
  const RealtimeSite& rt = it->second;
  if (setting == "cpu" && rt.cpu) return std::to_string(*rt.cpu);
  if (setting == "rt_priority" && rt.rt_priority) return std::to_string(*rt.rt_priority);
  if (setting == "lock_memory" && rt.lock_memory) return *rt.lock_memory ? "true" : "false";
  return std::nullopt;
}

// A calibration the site names as `stored` exists only once a calibration has stored it.
void check_stored(const Site& s, const std::string& key, const std::string& path) {
  if (std::filesystem::is_regular_file(path)) return;
  const std::string what = key == "camera.calibration" ? "camera" : "stage";
  throw SiteError(s.path + ": " + key + ": stored: no file at " + path + " (allowed: stored once `rrr calibrate " +
                  what + " --store` has written it; run that first)");
}

bool excludes_a_given_option(const CLI::Option& o) {
  for (const CLI::Option* x : o.get_excludes()) {
    if (x->count() > 0) return true;
  }
  return false;
}

void set_result(CLI::Option& o, const std::string& value) {
  o.clear();
  o.add_result(value);
  o.run_callback();  // the option's own checks and its bound variable, as if typed
}

}  // namespace

std::optional<std::string> file_value(const Site& s, const std::string& key) {
  if (key.rfind("realtime.", 0) == 0) return realtime_value(s, key);
  if (!s.from_file(key)) return std::nullopt;
  if (key == "lcm.url") return s.lcm_url;
  if (key == "camera.source") return s.camera_source;
  if (key == "camera.exposure_us") return number_text(*s.exposure_us);
  if (key == "camera.gain") return number_text(*s.gain);
  if (key == "camera.frame_rate_hz") return number_text(*s.frame_rate_hz);
  if (key == "camera.calibration") return s.camera_file;
  if (key == "camera.preview_hz") return number_text(*s.preview_hz);
  if (key == "stage.calibration") return s.stage_file;
  if (key == "control.model") return s.control_model;
  if (key == "firmware.device") return s.serial_device;
  if (key == "firmware.baud") return std::to_string(s.serial_baud);
  if (key == "state_dir") return s.state_dir;
  return std::nullopt;
}

std::vector<OptionFill> process_fills(const std::string& process) {
  const std::string rt = "realtime." + process + ".";
  std::vector<OptionFill> f = {{"--lcm-url", "lcm.url"},
                               {"--cpu", rt + "cpu"},
                               {"--rt-priority", rt + "rt_priority"},
                               {"--lock-memory", rt + "lock_memory"}};
  if (process == "vision") {
    f.insert(f.end(), {{"--source", "camera.source"},
                       {"--camera", "camera.calibration"},
                       {"--stage", "stage.calibration"},
                       {"--exposure-us", "camera.exposure_us"},
                       {"--gain", "camera.gain"},
                       {"--frame-rate-hz", "camera.frame_rate_hz"},
                       {"--preview-hz", "camera.preview_hz"}});
  } else if (process == "controller") {
    f.push_back({"--model", "control.model"});
  } else if (process == "serial-bridge") {
    f.insert(f.end(), {{"--device", "firmware.device"}, {"--baud", "firmware.baud"}});
  }
  return f;
}

std::vector<std::string> fill_options(CLI::App& app, const Site& s, const std::vector<OptionFill>& fills) {
  std::vector<std::string> filled;
  std::set<std::string> model_from_site;
  for (const OptionFill& f : fills) {
    CLI::Option* o = app.get_option_no_throw(f.option);
    if (o == nullptr || o->count() > 0 || excludes_a_given_option(*o)) continue;
    const std::optional<std::string> v = file_value(s, f.key);
    if (!v) continue;
    if (f.key == "camera.calibration" || f.key == "stage.calibration") check_stored(s, f.key, *v);
    set_result(*o, *v);
    filled.push_back(f.option + " " + f.key);
    if (f.key == "control.model") model_from_site.insert(f.option);
  }
  for (const char* name : {"--model", "--start-model"}) {
    CLI::Option* o = app.get_option_no_throw(name);
    if (o == nullptr || o->count() != 1 || o->results().front() != "identified") continue;
    const std::string key = model_from_site.count(name) ? "control.model" : name;
    set_result(*o, resolve_model(s, "identified", key));
  }
  return filled;
}

}  // namespace rrr::site
