// The tests' fake-camera picture: the project's renderer draws the LED plate of the simulated
// scene at a pose the test chooses, a few noise seeds pre-rendered once, and a fill-pattern
// callback for Aravis' fake cameras (in-process and GigE Vision) copies them into the buffers.
// The truth the measurement is compared with is the simulated scene's own camera and stage
// calibration (vision_service::default_sim_params()).
#pragma once

#include <atomic>
#include <cstdint>
#include <vector>

#include <arv.h>
#include <opencv2/core.hpp>

#include "rrr/kinematics.hpp"
#include "rrr/vision/aravis_source.hpp"
#include "rrr/vision/pose.hpp"
#include "rrr/vision/renderer.hpp"

namespace rrr::vision::test {

// The pose every fake-camera test renders (stage frame), and the tolerance of the issue: 1 um.
inline const Pose kTruth{12.345, -7.89, 0.0312};
constexpr double kTolUm = 1.0;

struct LedPlate {
  RenderConfig scene;
  VisionModel model;
  std::vector<cv::Mat> frames;  // same pose, different noise, CV_8U or CV_16U
  std::atomic<unsigned> fills{0}, mismatched{0};
  std::atomic<std::int64_t> filled_wall_us{0};  // host wall clock when the last fill finished
  // `bits` 8, 12 or 16; `count` frames (1 whole render, the rest re-rendered around the LEDs only:
  // a window's pixels equal the whole frame's, renderer.hpp).
  LedPlate(int bits, int count, const Pose& truth = kTruth);
  int width() const { return scene.camera.image_width; }
  int height() const { return scene.camera.image_height; }
  // Position error of a measured pose against the truth, um.
  static double error_um(const Pose& measured, const Pose& truth = kTruth);
};

// ArvFakeCameraFillPattern: copies frames[n % size] when the buffer is the plate's size and
// format, else fills zeros and counts a mismatch. `data` is a LedPlate*.
void fill_led_plate(ArvBuffer* buffer, void* data, guint32 exposure_us, guint32 gain, ArvPixelFormat format);

// An AravisSource open hook that makes `plate` the in-process Fake camera's picture (at every
// open, reopens included).
CameraOpenHook in_process_fill(LedPlate& plate);

}  // namespace rrr::vision::test
