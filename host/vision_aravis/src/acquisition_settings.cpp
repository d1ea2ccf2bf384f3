// The `acquisition:` map of a camera file and the command-line "key=value" overlay: one parser
// for both (apply_key), so a key means the same and is checked the same wherever it comes from.
#include <cmath>
#include <functional>
#include <limits>
#include <string>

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

double positive(const YAML::Node& v, const std::string& key, const Fail& fail) {
  const double x = number_of(v, key, fail);
  if (!(x > 0)) fail(key, "must be > 0 (is " + v.Scalar() + ")");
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

// One key of the map. Every rule about a value lives here.
void apply_key(AcquisitionSettings& s, const std::string& key, const YAML::Node& v, const Fail& fail) {
  constexpr std::int64_t kMaxInt = std::numeric_limits<int>::max();
  if (key == "pixel_format") {
    const std::string f = v.IsScalar() ? v.Scalar() : "";
    if (f != "Mono8" && f != "Mono12" && f != "Mono16")
      fail(key, "'" + f + "' is not one of Mono8, Mono12, Mono16 (packed and colour formats are refused)");
    s.pixel_format = f;
  } else if (key == "exposure_us") {
    s.exposure_us = positive(v, key, fail);
  } else if (key == "gain") {
    const double g = number_of(v, key, fail);
    if (g < 0) fail(key, "must be >= 0 (is " + v.Scalar() + ")");
    s.gain = g;
  } else if (key == "frame_rate_hz") {
    s.frame_rate_hz = positive(v, key, fail);
  } else if (key == "roi") {
    if (!v.IsSequence() || v.size() != 4) fail(key, "not [x, y, width, height]");
    SensorRoi r;
    r.x_px = int(integer_of(v[0], key, 0, kMaxInt, fail));
    r.y_px = int(integer_of(v[1], key, 0, kMaxInt, fail));
    r.width_px = int(integer_of(v[2], key, 1, kMaxInt, fail));
    r.height_px = int(integer_of(v[3], key, 1, kMaxInt, fail));
    s.roi = r;
  } else if (key == "buffers") {
    s.buffers = int(integer_of(v, key, 2, 64, fail));
  } else if (key == "frame_timeout_ms") {
    s.frame_timeout_us = integer_of(v, key, 1, 60'000, fail) * 1000;
  } else if (key == "lost_after_timeouts") {
    s.lost_after_timeouts = int(integer_of(v, key, 1, 100, fail));
  } else if (key == "packet_resend") {
    s.packet_resend = boolean_of(v, key, fail);
  } else if (key == "packet_size_bytes") {
    s.packet_size_bytes = int(integer_of(v, key, 576, 65'000, fail));
  } else if (key == "socket_buffer_bytes") {
    s.socket_buffer_bytes = int(integer_of(v, key, 4096, 1 << 30, fail));
  } else if (key == "frame_retention_us") {
    s.frame_retention_us = integer_of(v, key, 1000, 10'000'000, fail);
  } else if (key == "timestamp_window") {
    s.timestamp_window = int(integer_of(v, key, 1, 100'000, fail));
  } else {
    fail(key, "unknown acquisition setting (known: pixel_format, exposure_us, gain, frame_rate_hz, roi, buffers, "
              "frame_timeout_ms, lost_after_timeouts, packet_resend, packet_size_bytes, socket_buffer_bytes, "
              "frame_retention_us, timestamp_window)");
  }
}

}  // namespace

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
