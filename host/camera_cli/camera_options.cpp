#include "camera_options.hpp"

#include <cmath>
#include <ostream>
#include <sstream>
#include <stdexcept>

namespace rrr::camera_cli {

void add_camera_options(CLI::App& app, CameraOptions& o) {
  const char* g = "Camera (--source aravis:ID)";
  app.add_option("--pixel-format", o.pixel_format, "Camera pixel format: Mono8, Mono12 or Mono16")->group(g);
  app.add_option("--exposure-us", o.exposure_us, "Camera exposure time, us")->group(g);
  app.add_option("--gain", o.gain, "Camera gain, in the camera's own units (Gain or GainRaw)")->group(g);
  app.add_option("--frame-rate-hz", o.frame_rate_hz, "Camera frame rate, Hz (free-running)")->group(g);
  app.add_option("--roi", o.roi, "Camera region of interest x,y,w,h, sensor pixels")->group(g);
  app.add_option("--buffers", o.buffers, "Camera buffers preallocated (2..64, default 8)")->group(g);
  app.add_option("--acquisition", o.acquisition,
                 "KEY=VALUE of the camera file's acquisition map (repeatable; e.g. packet_size_bytes=8192)")
      ->group(g);
}

std::optional<std::string> aravis_id(const std::string& spec) {
  static const std::string kPrefix = "aravis:";
  if (spec.rfind(kPrefix, 0) != 0) return std::nullopt;
  std::string id = spec.substr(kPrefix.size());
  if (id.empty()) throw std::invalid_argument("'aravis:' needs a camera id (aravis:ID: its name, serial or address)");
  return id;
}

vision::AcquisitionSettings acquisition_settings(const std::string& camera_file, const CameraOptions& o) {
  vision::AcquisitionSettings s;
  try {
    if (!camera_file.empty()) s = vision::load_acquisition_settings(camera_file);
  } catch (const std::runtime_error& e) {
    throw std::invalid_argument(e.what());
  }
  auto num = [](double v) {
    std::ostringstream os;
    os.precision(17);
    os << v;
    return os.str();
  };
  std::vector<std::pair<std::string, std::string>> given;  // option, key=value
  if (!o.pixel_format.empty()) given.push_back({"--pixel-format", "pixel_format=" + o.pixel_format});
  if (o.exposure_us) given.push_back({"--exposure-us", "exposure_us=" + num(*o.exposure_us)});
  if (o.gain) given.push_back({"--gain", "gain=" + num(*o.gain)});
  if (o.frame_rate_hz) given.push_back({"--frame-rate-hz", "frame_rate_hz=" + num(*o.frame_rate_hz)});
  if (!o.roi.empty()) given.push_back({"--roi", "roi=" + o.roi});
  if (o.buffers) given.push_back({"--buffers", "buffers=" + std::to_string(*o.buffers)});
  for (const auto& kv : o.acquisition) given.push_back({"--acquisition", kv});
  for (const auto& [origin, kv] : given) {
    try {
      vision::apply_acquisition_option(s, kv, origin);
    } catch (const std::runtime_error& e) {
      throw std::invalid_argument(e.what());
    }
  }
  return s;
}

std::unique_ptr<vision::AravisSource> open_camera(const std::string& id, const vision::AcquisitionSettings& s,
                                                  const vision::CameraCalibration& cam, std::ostream& log) {
  std::unique_ptr<vision::AravisSource> src;
  try {
    src = std::make_unique<vision::AravisSource>(id, s);
  } catch (const vision::CameraSettingError& e) {
    throw std::invalid_argument(e.what());
  }
  const vision::CameraReadback r = src->readback();
  log << "camera " << r.device_id << " (" << r.protocol << ", " << r.model << ", serial " << r.serial << "): "
      << r.pixel_format << ", " << r.roi.width_px << "x" << r.roi.height_px << " at " << r.roi.x_px << ","
      << r.roi.y_px << " of " << r.sensor_width_px << "x" << r.sensor_height_px;
  if (r.exposure_us) log << ", exposure " << *r.exposure_us << " us";
  if (r.gain) log << ", gain " << *r.gain;
  if (r.frame_rate_hz) log << ", " << *r.frame_rate_hz << " fps";
  log << "\n";
  if (cam.image_width > 0 && (r.roi.width_px != cam.image_width || r.roi.height_px != cam.image_height))
    throw std::invalid_argument("camera " + id + " delivers " + std::to_string(r.roi.width_px) + "x" +
                                std::to_string(r.roi.height_px) + " frames, but the camera calibration is for " +
                                std::to_string(cam.image_width) + "x" + std::to_string(cam.image_height) +
                                ": set the region of interest it was calibrated at (--roi or acquisition.roi)");
  if (cam.sensor_bits > 0 && cam.sensor_bits != r.sensor_bits)
    throw std::invalid_argument("camera " + id + " delivers " + r.pixel_format + " (" + std::to_string(r.sensor_bits) +
                                " bits), but the camera calibration says sensor_bit_depth " +
                                std::to_string(cam.sensor_bits) + ": set the pixel format it was calibrated with");
  return src;
}

int detector_bits(const vision::CameraCalibration& cam, const vision::AravisSource& src) {
  return cam.sensor_bits > 0 ? cam.sensor_bits : src.readback().sensor_bits;
}

void next_whole_frame(vision::AravisSource& src, vision::Frame& f, const std::string& what) {
  for (int misses = 1; !src.next(f); ++misses) {
    if (misses >= src.settings().lost_after_timeouts) {
      const auto st = src.status();
      throw std::runtime_error("camera " + src.id() + " gave no frame for " + std::to_string(misses) +
                               " timeouts in a row while taking " + what + " (" +
                               (st ? st->state : std::string("no status")) + ")");
    }
  }
}

std::vector<cv::Mat> take_frames(vision::AravisSource& src, int n, const std::string& what, std::ostream& log) {
  std::vector<cv::Mat> out;
  out.reserve(static_cast<size_t>(n));
  vision::Frame f;
  while (static_cast<int>(out.size()) < n) {
    next_whole_frame(src, f, what + " " + std::to_string(out.size() + 1) + " of " + std::to_string(n));
    out.push_back(f.image.clone());
    log << "taking " << what << " " << out.size() << "/" << n << (static_cast<int>(out.size()) == n ? "\n" : "\r");
  }
  return out;
}

}  // namespace rrr::camera_cli
