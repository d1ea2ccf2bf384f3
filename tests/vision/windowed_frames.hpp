// Test helpers shared by the accuracy tests: frames rendered only about the markers, and
// running mean and standard deviation.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "rrr/vision/renderer.hpp"

namespace rrr::vision::test {

// Renders only windows around the markers into a full-size frame. test_renderer.cpp proves a
// window's pixels equal the full frame's, so this is the full frame wherever the windows reach,
// and tracking mode reads nothing outside them.
struct WindowedFrames {
  RenderConfig cfg;
  cv::Mat frame;
  std::vector<cv::Rect> rois;
  // full_first: start from a whole rendered frame; otherwise from black outside the windows
  // (the first, whole-frame detection then sees a darker background, which only its threshold
  // uses: the centroid takes its background from a ring around each blob).
  WindowedFrames(const RenderConfig& c, const Pose& pose, bool full_first) : cfg(c) {
    frame = full_first ? render_frame(cfg, pose, 12345)
                       : cv::Mat(cfg.camera.image_height, cfg.camera.image_width,
                                 cfg.sensor.bit_depth > 8 ? CV_16U : CV_8U, cv::Scalar(0));
    for (const auto& p : marker_image_truth(cfg, pose))
      rois.emplace_back(int(p.x()) - 40, int(p.y()) - 40, 81, 81);
  }
  const cv::Mat& render(const Pose& pose, std::uint64_t seed) {
    for (const auto& r : rois) render_frame(cfg, pose, seed, r).copyTo(frame(r));
    return frame;
  }
};

struct Stats {
  double n = 0, s = 0, ss = 0;
  void add(double x) { n += 1; s += x; ss += x * x; }
  double mean() const { return s / n; }
  double sd() const { return std::sqrt(std::max(0.0, ss / n - mean() * mean()) * n / (n - 1)); }
};

}  // namespace rrr::vision::test
