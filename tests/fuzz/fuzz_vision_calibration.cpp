// The camera and stage calibration loaders of host/vision on arbitrary files. The first byte
// picks the loader, the rest is the file (written to a private temporary file, since the loaders
// take a path). Each loader must return or throw std::runtime_error naming the file; any other
// exception (an OpenCV one escaping), crash, hang or sanitizer report is a finding.
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <stdexcept>
#include <string>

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
      // The loader's documented check.
      if (c.image_width <= 0 || c.image_height <= 0 || !(c.fx_px > 0) || !(c.fy_px > 0)) {
        finding("load_camera_calibration accepted", "a non-positive image size or focal length");
      }
    } else {
      const rrr::vision::StageCalibration s = rrr::vision::load_stage_calibration(path);
      (void)s;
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
  return 0;
}
