// A fixed set of frames for comparing detectors: the project's renderer and the independent one
// (independent_frames.hpp), 8, 12 and 16 bits, with and without the gain, one with a stray
// reflection; and the detector's figures on them as text, one number per token, for the
// vector/scalar agreement test and the check against the detector's figures before its vector
// code (golden/detector_before_highway.txt).
#pragma once

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "independent_frames.hpp"
#include "rrr/vision/detector.hpp"
#include "rrr/vision/renderer.hpp"

namespace rrr::vision::testing {

struct DetectorCase {
  cv::Mat frame;
  DetectorConfig config;
};

inline std::vector<DetectorCase> detector_cases() {
  std::vector<DetectorCase> cases;
  for (int bits : {8, 12, 16}) {
    RenderConfig cfg = default_render_config();
    cfg.sensor.bit_depth = bits;
    cfg.sensor.gain_e_per_dn = 38.0 / std::ldexp(1.0, bits - 8);
    DetectorConfig dc;
    dc.sensor_bits = bits;
    dc.gain_e_per_dn = cfg.sensor.gain_e_per_dn;
    cases.push_back({render_frame(cfg, {-30.0, 20.0, 0.0}, 100), dc});
    cfg.scene.strays.push_back(StrayBlob{900, 1000});
    cases.push_back({render_frame(cfg, {14.0, -8.0, 0.3}, 101), dc});
    const IndependentSensor s = at_bit_depth(IndependentSensor{}, bits);
    for (int k = 0; k < 2; ++k) {
      DetectorConfig d2;
      d2.sensor_bits = bits;
      d2.gain_e_per_dn = k == 1 ? s.gain_e_per_dn : 0;
      const auto centres = marker_image_truth(cfg, {5.0 * k, -3.0 * k, 0.05 * k});
      cases.push_back({independent_frame(s, centres, 2048, 2048, 7 + k), d2});
    }
  }
  return cases;
}

// Whole-frame detection, then tracking windows of +-32 px about each blob found.
inline std::string detector_figures(const DetectorCase& c, bool vector_scan) {
  DetectorConfig dc = c.config;
  dc.vector_scan = vector_scan;
  DetectScratch s;
  Detection d;
  detect_blobs(c.frame, dc, s, d);
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line, "frame %.17g %.17g %.17g %zu %d\n", d.background_dn, d.noise_dn, d.threshold_dn,
                d.blobs.size(), d.bright_regions);
  out += line;
  std::vector<cv::Rect> windows;
  for (const Blob& b : d.blobs) {
    std::snprintf(line, sizeof line, "blob %.17g %.17g %.17g %.17g\n", b.p_image_px.x(), b.p_image_px.y(),
                  b.centroid_sigma_px, b.flux_dn);
    out += line;
    windows.emplace_back(int(b.p_image_px.x()) - 32, int(b.p_image_px.y()) - 32, 65, 65);
  }
  Detection t;
  std::vector<bool> found;
  detect_in_windows(c.frame, dc, windows, d.background_dn, d.noise_dn, d.threshold_dn, s, t, found);
  for (size_t k = 0; k < t.blobs.size(); ++k) {
    std::snprintf(line, sizeof line, "window %d %.17g %.17g\n", int(found[k]), t.blobs[k].p_image_px.x(),
                  t.blobs[k].p_image_px.y());
    out += line;
  }
  return out;
}

}  // namespace rrr::vision::testing
