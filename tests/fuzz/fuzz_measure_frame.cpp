// The marker detector and pose measurement (rrr::vision::measure_frame) on arbitrary frames.
// Input layout (all of it fuzzed):
//   byte 0: bit 0 = 16-bit frame (else 8-bit), bit 1 = also measure in tracking mode
//   byte 1, 2: width, height = 16 + 2 * byte (16..526 px)
//   byte 3: background level (x 257 for 16-bit)
//   byte 4: number of spots n (0..15); then n records of 6 bytes: u (2, LE), v (2, LE),
//           peak (1), sigma (1, px / 8) -- Gaussian spots, so that small inputs can make
//           marker-like blobs and whole plates
//   the rest: XORed over the pixels in raster order (arbitrary noise, edges, saturation)
// The camera is the renderer's (rrr::vision::true_camera_calibration(default_render_config()))
// with the image size changed and the principal point at its centre, so that the frame matches
// the calibration as measure_frame requires; the stage calibration is the renderer's for it.
// Any crash, hang or sanitizer report is a finding, and so is a pose that is not finite or a
// status that contradicts the number of markers.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include <opencv2/core.hpp>

#include "rrr/vision/pose.hpp"
#include "rrr/vision/renderer.hpp"

namespace {

using rrr::vision::Measurement;
using rrr::vision::MeasureStatus;

void check(const Measurement& m) {
  if (m.status == MeasureStatus::no_pose) return;
  const auto& X = m.X_stage_platform;
  if (!std::isfinite(X.x_mm) || !std::isfinite(X.y_mm) || !std::isfinite(X.phi_rad)) {
    std::fprintf(stderr, "measure_frame: %s with a non-finite pose\n", m.status_text().c_str());
    std::abort();
  }
  const int need = m.status == MeasureStatus::ok ? 3 : 2;
  if (m.markers < need) {
    std::fprintf(stderr, "measure_frame: %s from %d markers\n", m.status_text().c_str(), m.markers);
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 5) return 0;
  const bool deep = (data[0] & 1) != 0;
  const bool track = (data[0] & 2) != 0;
  const int w = 16 + 2 * data[1], h = 16 + 2 * data[2];
  const double full = deep ? 65535.0 : 255.0;
  const double scale = deep ? 257.0 : 1.0;

  rrr::vision::RenderConfig cfg = rrr::vision::default_render_config();
  cfg.camera.image_width = w;
  cfg.camera.image_height = h;
  cfg.camera.cx_px = (w - 1) / 2.0;
  cfg.camera.cy_px = (h - 1) / 2.0;
  rrr::vision::VisionModel model;
  model.camera = rrr::vision::true_camera_calibration(cfg);
  model.stage = rrr::vision::true_stage_calibration(cfg);

  cv::Mat f(h, w, CV_64F, cv::Scalar(data[3] * scale));
  size_t pos = 4;
  const int spots = data[pos++] % 16;
  for (int s = 0; s < spots && pos + 6 <= size; ++s, pos += 6) {
    const double u = data[pos] | (data[pos + 1] << 8), v = data[pos + 2] | (data[pos + 3] << 8);
    const double peak = data[pos + 4] * scale, sigma = 0.5 + data[pos + 5] / 8.0;
    const int r = static_cast<int>(std::ceil(4 * sigma));
    for (int y = std::max(0, static_cast<int>(v) - r); y <= std::min(h - 1, static_cast<int>(v) + r); ++y) {
      for (int x = std::max(0, static_cast<int>(u) - r); x <= std::min(w - 1, static_cast<int>(u) + r); ++x) {
        const double d2 = (x - u) * (x - u) + (y - v) * (y - v);
        f.at<double>(y, x) += peak * std::exp(-d2 / (2 * sigma * sigma));
      }
    }
  }
  cv::Mat frame(h, w, deep ? CV_16U : CV_8U);
  size_t k = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x, ++k) {
      const double v = std::min(full, f.at<double>(y, x));
      if (deep) {
        uint16_t p = static_cast<uint16_t>(v);
        if (pos + 2 * k + 1 < size) p ^= static_cast<uint16_t>(data[pos + 2 * k] | (data[pos + 2 * k + 1] << 8));
        frame.at<uint16_t>(y, x) = p;
      } else {
        uint8_t p = static_cast<uint8_t>(v);
        if (pos + k < size) p ^= data[pos + k];
        frame.at<uint8_t>(y, x) = p;
      }
    }
  }

  rrr::vision::MeasureState state;
  check(rrr::vision::measure_frame(frame, model, state, false));
  if (track) {
    check(rrr::vision::measure_frame(frame, model, state, true));
    check(rrr::vision::measure_frame(frame, model, state, true));
  }
  return 0;
}
