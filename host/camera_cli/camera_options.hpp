// The command-line face of a camera source, shared by `rrr` (measure, calibrate stage, capture)
// and `rrr-vision`: the `aravis:ID` source spec, the acquisition options over the camera file's
// `acquisition:` map, and the checks that the camera delivers the frames the calibration
// describes. A thin shell over rrr::vision::AravisSource.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>

#include "rrr/vision/aravis_source.hpp"
#include "rrr/vision/camera_model.hpp"

namespace rrr::camera_cli {

// What a user can set on the command line; each one set wins over the camera file.
struct CameraOptions {
  std::string pixel_format;             // Mono8 | Mono12 | Mono16
  std::string roi;                      // x,y,w,h in sensor pixels
  std::optional<double> exposure_us, gain, frame_rate_hz;
  std::optional<int> buffers;
  std::vector<std::string> acquisition;  // KEY=VALUE, any key of the camera file's acquisition map
};

void add_camera_options(CLI::App& app, CameraOptions& o);

// "aravis:ID" -> ID; anything else -> nothing. "aravis:" alone is a usage error
// (std::invalid_argument).
std::optional<std::string> aravis_id(const std::string& spec);

// The camera file's acquisition map with the options over it (std::invalid_argument on a bad
// value, naming the file or the option).
vision::AcquisitionSettings acquisition_settings(const std::string& camera_file, const CameraOptions& o);

// Opens the camera and checks that its frames are the size the camera calibration was made at
// and at the bit depth it says, if it says one (std::invalid_argument if not, or if the camera
// cannot do a setting: CameraSettingError's text). std::runtime_error if the camera cannot be opened. Says on `log` what it opened.
std::unique_ptr<vision::AravisSource> open_camera(const std::string& id, const vision::AcquisitionSettings& s,
                                                  const vision::CameraCalibration& cam, std::ostream& log);

// The bit depth the detector is to assume: the calibration's, else the camera's pixel format's
// (12 for Mono12, right-aligned in 16 bits).
int detector_bits(const vision::CameraCalibration& cam, const vision::AravisSource& src);

// The camera's next whole frame into f; std::runtime_error (naming `what` and the camera's
// state) if none comes for lost_after_timeouts frame timeouts in a row.
void next_whole_frame(vision::AravisSource& src, vision::Frame& f, const std::string& what);

// n whole frames from a camera, copied out of its buffers (a calibration keeps them), with
// progress on `log`. std::runtime_error as next_whole_frame's.
std::vector<cv::Mat> take_frames(vision::AravisSource& src, int n, const std::string& what, std::ostream& log);

}  // namespace rrr::camera_cli
