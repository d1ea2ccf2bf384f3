// The `acquisition:` map of a camera file and the command-line "key=value" overlay: one parser
// for both (apply_key), so a key means the same and is checked the same wherever it comes from.
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <tuple>

#include <yaml-cpp/yaml.h>

#include "calibration_file.hpp"  // host/vision's reader of calibration files (private there)
#include "rrr/vision/aravis_source.hpp"

namespace rrr::vision {
namespace {

using Fail = std::function<void(const std::string& key, const std::string& why)>;

double number_of(const YAML::Node& v, const std::string& key, const Fail& fail) {
  if (!v.IsScalar()) fail(key, "not a number");
  double x = 0;
  try {
    x = v.as<double>();
  } catch (const YAML::Exception&) {
    fail(key, "not a number: '" + v.Scalar() + "'");
  }
  if (!std::isfinite(x)) fail(key, "not finite (" + v.Scalar() + ")");
  return x;
}

std::int64_t integer_of(const YAML::Node& v, const std::string& key, std::int64_t min, std::int64_t max,
                        const Fail& fail) {
  const double x = number_of(v, key, fail);
  if (x != std::floor(x)) fail(key, "not an integer (" + v.Scalar() + ")");
  if (x < double(min) || x > double(max))
    fail(key, "out of range [" + std::to_string(min) + ", " + std::to_string(max) + "] (is " + v.Scalar() + ")");
  return static_cast<std::int64_t>(x);
}

bool boolean_of(const YAML::Node& v, const std::string& key, const Fail& fail) {
  if (v.IsScalar()) {
    const std::string& s = v.Scalar();
    if (s == "1" || s == "true" || s == "on") return true;
    if (s == "0" || s == "false" || s == "off") return false;
  }
  fail(key, "not 0/1, true/false or on/off");
  return false;
}

// One key of the map: its text to its type. The ranges are check_acquisition_settings'.
void apply_key(AcquisitionSettings& s, const std::string& key, const YAML::Node& v, const Fail& fail) {
  // Only so that the conversion to int cannot wrap a huge value into range.
  constexpr std::int64_t kBig = std::numeric_limits<int>::max();
  if (key == "pixel_format") {
    s.pixel_format = v.IsScalar() ? v.Scalar() : "";
  } else if (key == "exposure_us") {
    s.exposure_us = number_of(v, key, fail);
  } else if (key == "gain") {
    s.gain = number_of(v, key, fail);
  } else if (key == "frame_rate_hz") {
    s.frame_rate_hz = number_of(v, key, fail);
  } else if (key == "roi") {
    if (!v.IsSequence() || v.size() != 4) fail(key, "not [x, y, width, height]");
    SensorRoi r;
    r.x_px = int(integer_of(v[0], key, -kBig, kBig, fail));
    r.y_px = int(integer_of(v[1], key, -kBig, kBig, fail));
    r.width_px = int(integer_of(v[2], key, -kBig, kBig, fail));
    r.height_px = int(integer_of(v[3], key, -kBig, kBig, fail));
    s.roi = r;
  } else if (key == "buffers") {
    s.buffers = int(integer_of(v, key, -kBig, kBig, fail));
  } else if (key == "frame_timeout_ms") {
    s.frame_timeout_us = integer_of(v, key, -kBig, kBig, fail) * 1000;
  } else if (key == "lost_after_timeouts") {
    s.lost_after_timeouts = int(integer_of(v, key, -kBig, kBig, fail));
  } else if (key == "packet_resend") {
    s.packet_resend = boolean_of(v, key, fail);
  } else if (key == "packet_size_bytes") {
    s.packet_size_bytes = int(integer_of(v, key, -kBig, kBig, fail));
  } else if (key == "socket_buffer_bytes") {
    s.socket_buffer_bytes = int(integer_of(v, key, -kBig, kBig, fail));
  } else if (key == "frame_retention_us") {
    s.frame_retention_us = integer_of(v, key, -kBig, kBig, fail);
  } else if (key == "timestamp_window") {
    s.timestamp_window = int(integer_of(v, key, -kBig, kBig, fail));
  } else {
    fail(key, "unknown acquisition setting (known: pixel_format, exposure_us, gain, frame_rate_hz, roi, buffers, "
              "frame_timeout_ms, lost_after_timeouts, packet_resend, packet_size_bytes, socket_buffer_bytes, "
              "frame_retention_us, timestamp_window)");
  }
  // The settings were usable before this key: a problem now is this key's.
  if (const auto problem = check_acquisition_settings(s)) fail(key, problem->why);
}

std::string show(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

std::string in_range(std::int64_t v, std::int64_t lo, std::int64_t hi) {
  if (v >= lo && v <= hi) return "";
  return "out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "] (is " + std::to_string(v) + ")";
}

}  // namespace

// Every rule about a value lives here; the file, the command line and the constructor ask it.
std::optional<SettingProblem> check_acquisition_settings(const AcquisitionSettings& s) {
  auto bad = [](const char* key, std::string why) { return std::optional<SettingProblem>({key, std::move(why)}); };
  if (s.pixel_format && *s.pixel_format != "Mono8" && *s.pixel_format != "Mono12" && *s.pixel_format != "Mono16")
    return bad("pixel_format", "'" + *s.pixel_format +
                                   "' is not one of Mono8, Mono12, Mono16 (packed and colour formats are refused)");
  auto positive = [&](const char* key, const std::optional<double>& v) -> std::optional<SettingProblem> {
    if (v && !(std::isfinite(*v) && *v > 0)) return bad(key, "must be > 0 (is " + show(*v) + ")");
    return std::nullopt;
  };
  if (auto p = positive("exposure_us", s.exposure_us)) return p;
  if (auto p = positive("frame_rate_hz", s.frame_rate_hz)) return p;
  if (s.gain && !(std::isfinite(*s.gain) && *s.gain >= 0))
    return bad("gain", "must be >= 0 (is " + show(*s.gain) + ")");
  if (s.roi) {
    const SensorRoi& r = *s.roi;
    if (r.x_px < 0 || r.y_px < 0) return bad("roi", "offsets must be >= 0");
    if (r.width_px < 1 || r.height_px < 1) return bad("roi", "width and height must be >= 1");
  }
  for (const auto& [key, v, lo, hi] : {std::tuple<const char*, std::int64_t, std::int64_t, std::int64_t>
                                       {"buffers", s.buffers, 2, 64},
                                       {"frame_timeout_ms", s.frame_timeout_us / 1000, 1, 60'000},
                                       {"lost_after_timeouts", s.lost_after_timeouts, 1, 100},
                                       {"timestamp_window", s.timestamp_window, 1, 100'000},
                                       {"packet_size_bytes", s.packet_size_bytes.value_or(576), 576, 65'000},
                                       {"socket_buffer_bytes", s.socket_buffer_bytes.value_or(4096), 4096, 1 << 30},
                                       {"frame_retention_us", s.frame_retention_us.value_or(1000), 1000, 10'000'000}}) {
    if (std::string why = in_range(v, lo, hi); !why.empty()) return bad(key, why);
  }
  return std::nullopt;
}

AcquisitionSettings load_acquisition_settings(const std::string& camera_file) {
  const detail::CalibrationFile f(camera_file, "camera calibration");
  AcquisitionSettings s;
  if (!f.has("acquisition")) return s;
  const YAML::Node map = f.node("acquisition");
  const Fail fail = [&](const std::string& key, const std::string& why) { f.fail("acquisition." + key, why); };
  if (!map.IsMap()) f.fail("acquisition", "not a map of settings");
  for (const auto& kv : map) {
    if (!kv.first.IsScalar()) f.fail("acquisition", "a setting's name is not a plain name");
    apply_key(s, kv.first.Scalar(), kv.second, fail);
  }
  return s;
}

void apply_acquisition_option(AcquisitionSettings& s, const std::string& key_equals_value, const std::string& origin) {
  const Fail fail = [&](const std::string& key, const std::string& why) {
    throw std::runtime_error(origin + ": '" + key + "': " + why);
  };
  const auto eq = key_equals_value.find('=');
  if (eq == std::string::npos || eq == 0) fail(key_equals_value, "not key=value");
  const std::string key = key_equals_value.substr(0, eq), text = key_equals_value.substr(eq + 1);
  YAML::Node v;
  if (key == "roi") {
    // x,y,w,h on the command line; each part must be a plain number.
    v = YAML::Node(YAML::NodeType::Sequence);
    std::size_t from = 0;
    while (true) {
      const auto comma = text.find(',', from);
      v.push_back(YAML::Node(text.substr(from, comma == std::string::npos ? std::string::npos : comma - from)));
      if (comma == std::string::npos) break;
      from = comma + 1;
    }
  } else {
    v = YAML::Node(text);  // a scalar, never parsed as YAML structure
  }
  apply_key(s, key, v, fail);
}

}  // namespace rrr::vision
