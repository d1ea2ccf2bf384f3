#include "rrr/sim/scene_camera.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace rrr::sim {

SceneCamera::SceneCamera(lcm::LCM& lcm, SceneCameraParams p)
    : p_(std::move(p)),
      scenes_(lcm, p_.scene_channel, 8),
      base_hidden_(p_.scene.scene.hidden_markers),
      base_strays_(p_.scene.scene.strays) {}

bool SceneCamera::next(vision::Frame& out) { return next_before(std::numeric_limits<int64_t>::max(), out); }

bool SceneCamera::next_before(int64_t t_us, vision::Frame& out) {
  bool have = false;
  rrr_msgs::camera_scene_t newest{};
  scenes_.take_before(t_us, [&](const rrr_msgs::camera_scene_t& s) {
    if (have) ++skipped_;
    newest = s;
    have = true;
  });
  if (!have) return false;
  if (!std::isfinite(newest.x_mm) || !std::isfinite(newest.y_mm) || !std::isfinite(newest.phi_rad) ||
      std::abs(newest.x_mm) > 500 || std::abs(newest.y_mm) > 500 || std::abs(newest.phi_rad) > 10) {
    ++refused_;
    return false;
  }
  truth_ = Pose{newest.x_mm, newest.y_mm, newest.phi_rad};
  seed_ = static_cast<uint64_t>(newest.noise_seed);
  apply_occlusions(newest);
  const cv::Size size(p_.scene.camera.image_width, p_.scene.camera.image_height);
  const int type = p_.scene.sensor.bit_depth > 8 ? CV_16UC1 : CV_8UC1;
  if (frame_.size() != size || frame_.type() != type) frame_ = cv::Mat::zeros(size, type);
  out = vision::Frame{};
  out.index = newest.seq;
  out.name = "scene:" + std::to_string(newest.seq);
  out.exposure_us = newest.utime;
  // Above 8 bits the renderer writes 0..2^bits - 1 right-aligned in CV_16U, as a Mono12 camera.
  out.sensor_bits = p_.scene.sensor.bit_depth > 8 ? p_.scene.sensor.bit_depth : 0;
  if (!windows_.empty()) {
    // Only the windows the measurement reads first, exactly (render_frame gives exactly the full
    // frame's pixels in a window); the rest on complete() if the measurement needs it.
    for (const cv::Rect& w0 : windows_) {
      const cv::Rect w = w0 & cv::Rect(0, 0, size.width, size.height);
      if (w.area() > 0) vision::render_frame(p_.scene, truth_, seed_, w).copyTo(frame_(w));
    }
    out.windows_only = true;
    out.image = frame_;
    return true;
  }
  complete(out);
  return true;
}

void SceneCamera::complete(vision::Frame& f) {
  if (p_.full_frames) {
    frame_ = vision::render_frame(p_.scene, truth_, seed_);
  } else {
    render_sparse();
  }
  f.image = frame_;
  f.windows_only = false;
}

// What the scene says is in front of the camera besides the LEDs: occluded markers and stray
// reflections, on top of those of the configuration (kept in base_hidden_ / base_strays_).
void SceneCamera::apply_occlusions(const rrr_msgs::camera_scene_t& s) {
  vision::SceneModel& sc = p_.scene.scene;
  sc.hidden_markers = base_hidden_;
  sc.strays = base_strays_;
  for (int i = 0; i < 7; ++i) {
    if ((s.hidden_markers >> i) & 1) sc.hidden_markers.push_back(i);
  }
  const int n = std::clamp<int>(s.strays, 0, rrr_msgs::camera_scene_t::MAX_STRAYS);
  for (int k = 0; k < n; ++k) {
    if (!std::isfinite(s.stray_x_mm[k]) || !std::isfinite(s.stray_y_mm[k])) continue;
    vision::StrayBlob b;
    const Eigen::Vector2d uv = vision::stage_to_image(p_.scene, Eigen::Vector2d(s.stray_x_mm[k], s.stray_y_mm[k]));
    b.u_px = uv.x();
    b.v_px = uv.y();
    b.angle_rad = 0.7 * k;
    sc.strays.push_back(b);
  }
}

void SceneCamera::render_sparse() {
  const vision::SensorModel& sn = p_.scene.sensor;
  // The expected background level, quantised as the renderer does (no vignetting here).
  const double bg_dn = p_.scene.scene.background_e / sn.gain_e_per_dn + sn.black_level_dn;
  frame_.setTo(cv::Scalar(std::round(bg_dn)));
  const cv::Rect all(0, 0, frame_.cols, frame_.rows);
  const int h = p_.sparse_half_window_px;
  auto paint = [&](double u, double v) {
    const cv::Rect w = cv::Rect(static_cast<int>(std::floor(u)) - h, static_cast<int>(std::floor(v)) - h,
                                2 * h + 1, 2 * h + 1) & all;
    if (w.area() > 0) vision::render_frame(p_.scene, truth_, seed_, w).copyTo(frame_(w));
  };
  for (const Eigen::Vector2d& p : vision::marker_image_truth(p_.scene, truth_)) paint(p.x(), p.y());
  for (const vision::StrayBlob& b : p_.scene.scene.strays) paint(b.u_px, b.v_px);
}

}  // namespace rrr::sim
