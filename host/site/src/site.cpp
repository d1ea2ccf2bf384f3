#include "rrr/site/site.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "rrr/bridge/baud_rates.hpp"
#include "rrr/runtime/channels.hpp"
#include "rrr/stage_model.hpp"

namespace fs = std::filesystem;

namespace rrr::site {
namespace {

// The file's sections and, for each, its keys: what a key is not one of is refused.
const std::vector<std::pair<std::string, std::vector<std::string>>>& sections() {
  static const std::vector<std::pair<std::string, std::vector<std::string>>> s = {
      {"lcm", {"url"}},
      {"camera", {"source", "exposure_us", "gain", "frame_rate_hz", "calibration", "preview_hz"}},
      {"stage", {"calibration"}},
      {"control", {"model"}},
      {"firmware", {"device", "baud"}},
      {"realtime", {}},  // one section per process (realtime_processes())
      {"state_dir", {}},
  };
  return s;
}

const std::vector<std::string> kRealtimeKeys = {"cpu", "rt_priority", "lock_memory"};

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

// Reads one file's nodes into a Site, each refusal naming the file, the key and what is allowed.
class Reader {
 public:
  Reader(std::string file, Site& s) : file_(std::move(file)), site_(s) {
    const fs::path p = fs::absolute(fs::path(file_)).lexically_normal();
    dir_ = p.parent_path();
  }

  [[noreturn]] void fail(const std::string& key, const std::string& what, const std::string& allowed) const {
    throw SiteError(file_ + ": " + key + ": " + what + " (allowed: " + allowed + ")");
  }

  // A mapping's keys, each one of `known`, none twice (yaml-cpp would keep the first silently).
  void check_keys(const YAML::Node& map, const std::string& prefix, const std::vector<std::string>& known) const {
    std::set<std::string> seen;
    for (const auto& kv : map) {
      const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : "?";
      const std::string key = prefix.empty() ? k : prefix + "." + k;
      if (!kv.first.IsScalar()) fail(key, "a key that is not a plain name", join(known));
      if (!seen.insert(k).second) fail(key, "given twice", "each key once");
      bool ok = false;
      for (const std::string& n : known) ok = ok || n == k;
      if (!ok) fail(key, "unknown key", join(known));
    }
  }

  // A section: absent or empty is nothing given; anything but a mapping is refused.
  YAML::Node section(const YAML::Node& parent, const std::string& name, const std::string& key,
                     const std::vector<std::string>& known) const {
    const YAML::Node n = parent[name];
    if (!n || n.IsNull()) return YAML::Node();
    if (!n.IsMap()) fail(key, "not a section", "a mapping of " + join(known));
    check_keys(n, key, known);
    return n;
  }

  const YAML::Node* scalar(const YAML::Node& n, const std::string& key, const std::string& allowed) const {
    if (!n.IsScalar()) fail(key, "not a single value", allowed);
    site_.given.insert(key);
    return &n;
  }

  std::string text(const YAML::Node& n, const std::string& key, const std::string& allowed) const {
    const std::string v = scalar(n, key, allowed)->Scalar();
    if (v.empty()) fail(key, "empty", allowed);
    return v;
  }

  long long integer(const YAML::Node& n, const std::string& key, long long lo, long long hi,
                    const std::string& allowed) const {
    const std::string v = scalar(n, key, allowed)->Scalar();
    size_t used = 0;
    long long x = 0;
    try {
      x = std::stoll(v, &used, 10);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != v.size()) fail(key, "'" + v + "' is not an integer", allowed);
    if (x < lo || x > hi) fail(key, v + " is out of range", allowed);
    return x;
  }

  double number(const YAML::Node& n, const std::string& key, double lo, bool lo_open, const std::string& allowed) const {
    const std::string v = scalar(n, key, allowed)->Scalar();
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    if (v.empty() || end != v.c_str() + v.size() || !std::isfinite(x)) fail(key, "'" + v + "' is not a number", allowed);
    if (lo_open ? !(x > lo) : !(x >= lo)) fail(key, v + " is out of range", allowed);
    return x;
  }

  bool boolean(const YAML::Node& n, const std::string& key) const {
    const std::string allowed = "true or false";
    scalar(n, key, allowed);
    try {
      return n.as<bool>();
    } catch (const YAML::Exception&) {
      fail(key, "'" + n.Scalar() + "' is not true or false", allowed);
    }
  }

  // A path as the file gives it, made absolute against the site file's folder.
  std::string path(const YAML::Node& n, const std::string& key, const std::string& allowed) const {
    const fs::path p(text(n, key, allowed));
    return (p.is_absolute() ? p : dir_ / p).lexically_normal().string();
  }

  std::string existing_file(const YAML::Node& n, const std::string& key, const std::string& what) const {
    const std::string allowed = what + ", an existing file (relative to " + dir_.string() + ")";
    const std::string p = path(n, key, allowed);
    if (!fs::is_regular_file(p)) fail(key, "no file '" + p + "'", allowed);
    return p;
  }

  // A calibration file, or `stored`: the state folder's, which `rrr calibrate ... --store` writes
  // (kept as the word until the state folder is known: resolve_stored()).
  std::string calibration_file(const YAML::Node& n, const std::string& key, const std::string& what) const {
    if (n.IsScalar() && n.Scalar() == "stored") {
      site_.given.insert(key);
      return "stored";
    }
    return existing_file(n, key, "stored, or a " + what + " calibration (OpenCV YAML)");
  }

  void read(const YAML::Node& root);

 private:
  void read_camera(const YAML::Node& c);
  void read_control(const YAML::Node& c);
  void read_realtime(const YAML::Node& r);

  std::string file_;
  fs::path dir_;
  Site& site_;
};

void Reader::read_camera(const YAML::Node& c) {
  if (const YAML::Node n = c["source"]) {
    const std::string allowed = "synthetic, aravis:ID, video:PATH, device:PATH";
    const std::string v = text(n, "camera.source", allowed);
    const bool ok = v == "synthetic" || (v.rfind("aravis:", 0) == 0 && v.size() > 7) ||
                    (v.rfind("video:", 0) == 0 && v.size() > 6) || (v.rfind("device:", 0) == 0 && v.size() > 7);
    if (!ok) fail("camera.source", "'" + v + "' is not a camera source", allowed);
    site_.camera_source = v;
  }
  // The camera's own bounds (vision::check_acquisition_settings), checked here before any camera
  // is opened: the camera checks them again with its own limits when it is.
  if (const YAML::Node n = c["exposure_us"]) site_.exposure_us = number(n, "camera.exposure_us", 0, true, "a number > 0, us");
  if (const YAML::Node n = c["gain"]) site_.gain = number(n, "camera.gain", 0, false, "a number >= 0, the camera's units");
  if (const YAML::Node n = c["frame_rate_hz"])
    site_.frame_rate_hz = number(n, "camera.frame_rate_hz", 0, true, "a number > 0, Hz");
  if (const YAML::Node n = c["preview_hz"]) {
    const std::string allowed = "a number 0..30, Hz (0: no preview)";
    site_.preview_hz = number(n, "camera.preview_hz", 0, false, allowed);
    if (*site_.preview_hz > 30) fail("camera.preview_hz", n.Scalar() + " is out of range", allowed);
  }
  if (const YAML::Node n = c["calibration"]) site_.camera_file = calibration_file(n, "camera.calibration", "camera");
}

void Reader::read_control(const YAML::Node& c) {
  const YAML::Node n = c["model"];
  if (!n) return;
  const std::string key = "control.model";
  const std::string allowed = join(builtin_model_names()) + ", identified, or a model file";
  const std::string v = text(n, key, allowed);
  for (const std::string& name : builtin_model_names()) {
    if (v == name) {
      site_.control_model = v;
      return;
    }
  }
  // identified: the state folder's, which `rrr calibrate kinematics --store` writes later.
  site_.control_model = v == "identified" ? v : existing_file(n, key, allowed);
}

void Reader::read_realtime(const YAML::Node& r) {
  check_keys(r, "realtime", realtime_processes());
  for (const auto& kv : r) {
    const std::string proc = kv.first.Scalar();
    const YAML::Node p = section(r, proc, "realtime." + proc, kRealtimeKeys);
    RealtimeSite& rt = site_.realtime[proc];
    const std::string k = "realtime." + proc + ".";
    if (!p) continue;
    if (const YAML::Node n = p["cpu"]) rt.cpu = static_cast<int>(integer(n, k + "cpu", -1, 1023, "-1 (not pinned) to 1023"));
    if (const YAML::Node n = p["rt_priority"])
      rt.rt_priority = static_cast<int>(integer(n, k + "rt_priority", 0, 99, "0 (SCHED_OTHER) to 99 (SCHED_FIFO)"));
    if (const YAML::Node n = p["lock_memory"]) rt.lock_memory = boolean(n, k + "lock_memory");
  }
}

void Reader::read(const YAML::Node& root) {
  std::vector<std::string> top;
  for (const auto& [name, keys] : sections()) top.push_back(name);
  check_keys(root, "", top);
  if (const YAML::Node l = section(root, "lcm", "lcm", {"url"}); l && l["url"]) {
    const std::string allowed = "udpm://ADDR:PORT?ttl=0, memq://, tcpq://HOST:PORT, file://PATH";
    const std::string v = text(l["url"], "lcm.url", allowed);
    bool ok = false;
    for (const char* scheme : {"udpm://", "mpudpm://", "memq://", "tcpq://", "file://"}) ok = ok || v.rfind(scheme, 0) == 0;
    if (!ok) fail("lcm.url", "'" + v + "' is not an LCM URL", allowed);
    site_.lcm_url = v;
  }
  if (const YAML::Node c = section(root, "camera", "camera", sections()[1].second)) read_camera(c);
  if (const YAML::Node s = section(root, "stage", "stage", {"calibration"}); s && s["calibration"])
    site_.stage_file = calibration_file(s["calibration"], "stage.calibration", "stage");
  if (const YAML::Node c = section(root, "control", "control", {"model"})) read_control(c);
  if (const YAML::Node f = section(root, "firmware", "firmware", {"device", "baud"})) {
    if (f["device"]) site_.serial_device = path(f["device"], "firmware.device", "a serial device, e.g. /dev/ttyACM0");
    if (f["baud"]) {
      std::vector<std::string> rates;
      for (const int b : bridge::kBaudRates) rates.push_back(std::to_string(b));
      const long long b = integer(f["baud"], "firmware.baud", 0, bridge::kBaudRates.back(), join(rates));
      bool ok = false;
      for (const int r : bridge::kBaudRates) ok = ok || r == b;
      if (!ok) fail("firmware.baud", std::to_string(b) + " is not a rate the serial bridge can open", join(rates));
      site_.serial_baud = static_cast<int>(b);
    }
  }
  if (const YAML::Node r = root["realtime"]; r && !r.IsNull()) {
    if (!r.IsMap()) fail("realtime", "not a section", "a mapping of " + join(realtime_processes()));
    read_realtime(r);
  }
  if (const YAML::Node d = root["state_dir"]) site_.state_dir = path(d, "state_dir", "a folder, e.g. /var/lib/rrr");
}

}  // namespace

const std::vector<std::string>& realtime_processes() {
  static const std::vector<std::string> p = {"vision", "controller", "stage", "serial-bridge"};
  return p;
}

const std::vector<int>& allowed_bauds() {
  static const std::vector<int> b(bridge::kBaudRates.begin(), bridge::kBaudRates.end());
  return b;
}

Site default_site() {
  Site s;
  s.lcm_url = channels::kDefaultUrl;
  s.camera_source = "synthetic";
  s.control_model = "theoretical";
  s.state_dir = kDefaultStateDir;
  return s;
}

Site parse_site(const std::string& yaml_text, const std::string& path) {
  Site s = default_site();
  s.path = path;
  Reader r(path, s);
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw SiteError(path + ": not valid YAML: " + e.what());
  }
  if (root.IsNull()) return s;  // an empty file: every default
  if (!root.IsMap()) r.fail("(top)", "not a mapping", "sections " + join({"lcm", "camera", "stage", "control",
                                                                          "firmware", "realtime", "state_dir"}));
  r.read(root);
  if (s.camera_file == "stored") s.camera_file = stored_camera_file_path(s);
  if (s.stage_file == "stored") s.stage_file = stored_stage_file_path(s);
  return s;
}

Site load_site(const std::string& path) {
  std::ifstream in(path);
  if (!in || fs::is_directory(path)) {
    throw SiteError(path + ": cannot read the site file (--site FILE or $RRR_SITE names a file that must exist)");
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_site(ss.str(), path);
}

std::string default_site_path() {
  if (const char* env = std::getenv("RRR_SITE"); env != nullptr && *env != '\0') return env;
  return kDefaultSitePath;
}

Site find_site(const std::string& given) {
  const std::string p = given.empty() ? default_site_path() : given;
  if (p == "none") return default_site();  // asked for no site, even where /etc/rrr/site.yaml is
  if (!given.empty()) return load_site(given);
  if (p != kDefaultSitePath || fs::exists(p)) return load_site(p);
  return default_site();
}

std::string identified_model_path(const Site& s) { return s.state_dir + "/models/identified.yaml"; }
std::string stored_camera_file_path(const Site& s) { return s.state_dir + "/calibration/camera.yaml"; }
std::string stored_stage_file_path(const Site& s) { return s.state_dir + "/calibration/stage.yaml"; }

std::string resolve_model(const Site& s, const std::string& name_or_path, const std::string& key) {
  if (name_or_path != "identified") return name_or_path;
  const std::string p = identified_model_path(s);
  if (!fs::is_regular_file(p)) {
    throw SiteError((s.path.empty() ? std::string("(no site file)") : s.path) + ": " + key +
                    ": identified: no identified model at " + p +
                    " (allowed: identified once `rrr calibrate kinematics --store` has written it; run that first)");
  }
  return p;
}

}  // namespace rrr::site
