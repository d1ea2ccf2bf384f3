// The camera and stage calibration loaders of host/vision on arbitrary files. The first byte
// picks the loader, the rest is the file (written to a private temporary file, since the loaders
// take a path). Each loader must return a calibration that holds what the loaders promise (finite
// numbers, positive focal lengths, the documented matrix sizes) or throw std::runtime_error naming
// the file; any other exception, crash, hang or sanitizer report is a finding. A camera file is
// also read for its `acquisition:` map (host/vision_aravis), under the same rule. (The loaders read
// with yaml-cpp: OpenCV 4.6's YAML parser hung on texts this target found; see the regress_* seeds.)
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "rrr/vision/aravis_source.hpp"
#include "rrr/vision/camera_model.hpp"
#include "rrr/vision/stage_calibration.hpp"

namespace {

const std::string& temp_path() {
  static const std::string p = "/tmp/rrr_fuzz_calib_" + std::to_string(getpid()) + ".yaml";
  return p;
}

[[noreturn]] void finding(const char* what, const std::string& detail) {
  std::fprintf(stderr, "%s: %s\n", what, detail.c_str());
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const bool camera = (data[0] & 1) == 0;
  const std::string& path = temp_path();
  {
    FILE* f = std::fopen(path.c_str(), "wb");
    if (f == nullptr) finding("cannot write", path);
    if (size > 1 && std::fwrite(data + 1, 1, size - 1, f) != size - 1) finding("cannot write", path);
    std::fclose(f);
  }
  try {
    if (camera) {
      const rrr::vision::CameraCalibration c = rrr::vision::load_camera_calibration(path);
      if (c.image_width <= 0 || c.image_height <= 0 || !(c.fx_px > 0) || !(c.fy_px > 0)) {
        finding("load_camera_calibration accepted", "a non-positive image size or focal length");
      }
      bool finite = std::isfinite(c.fx_px) && std::isfinite(c.fy_px) && std::isfinite(c.cx_px) &&
                    std::isfinite(c.cy_px) && std::isfinite(c.avg_reprojection_error_px) &&
                    std::isfinite(c.gain_e_per_dn);
      for (double d : c.dist) finite = finite && std::isfinite(d);
      if (!finite) finding("load_camera_calibration accepted", "a number that is not finite");
    } else {
      const rrr::vision::StageCalibration s = rrr::vision::load_stage_calibration(path);
      if (!s.pixel_to_stage.allFinite() || !s.homography.allFinite())
        finding("load_stage_calibration accepted", "a transform that is not finite");
      if (s.marker_layout_mm.size() < 2) finding("load_stage_calibration accepted", "fewer than 2 markers");
      for (const auto& m : s.marker_layout_mm)
        if (!m.allFinite()) finding("load_stage_calibration accepted", "a marker that is not finite");
      if (!(s.phi_min_deg >= -180 && s.phi_min_deg <= 0 && s.phi_max_deg >= 0 && s.phi_max_deg <= 180))
        finding("load_stage_calibration accepted", "a rotation range that does not hold home or exceeds 180 deg");
    }
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).find(path) == std::string::npos) {
      finding("error does not name the file", e.what());
    }
  } catch (const std::exception& e) {
    finding(camera ? "load_camera_calibration threw a non-runtime_error"
                   : "load_stage_calibration threw a non-runtime_error",
            e.what());
  }
  if (!camera) return 0;
  try {
    const rrr::vision::AcquisitionSettings a = rrr::vision::load_acquisition_settings(path);
    if (a.buffers < 2 || a.buffers > 64) finding("load_acquisition_settings accepted", "a buffer count outside [2, 64]");
    if (a.roi && (a.roi->width_px <= 0 || a.roi->height_px <= 0 || a.roi->x_px < 0 || a.roi->y_px < 0))
      finding("load_acquisition_settings accepted", "an empty or negative region");
    for (const auto& v : {a.exposure_us, a.gain, a.frame_rate_hz})
      if (v && !std::isfinite(*v)) finding("load_acquisition_settings accepted", "a number that is not finite");
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).find(path) == std::string::npos) finding("error does not name the file", e.what());
  } catch (const std::exception& e) {
    finding("load_acquisition_settings threw a non-runtime_error", e.what());
  }
  return 0;
}
