// The vision service as a node: frames in (the synthetic camera fed by the simulator's scene
// channel, or a real frame source), the platform's pose out on RRR_POSE at the camera rate.
// It never sees the controller's model and never publishes anything but measurements.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "rrr/runtime/channels.hpp"
#include "rrr/runtime/inbox.hpp"
#include "rrr/runtime/node.hpp"
#include "rrr/vision/frame_source.hpp"
#include "rrr/vision/pose.hpp"
#include "rrr/vision/renderer.hpp"
#include "rrr_msgs/camera_scene_t.hpp"
#include "rrr_msgs/pose_measurement_t.hpp"

namespace rrr::vision_service {

struct VisionNodeParams {
  vision::VisionModel model{};         // camera and stage calibration, measurement config
  vision::RenderConfig scene{};        // the synthetic camera (simulation only)
  bool track = true;                   // tracking mode after the first full-frame find
  // Synthetic camera, whole-frame measurements: render every pixel (exact, ~0.6 s a frame), or
  // only windows of sparse_half_window_px around each LED and stray blob, on the noise-free
  // background elsewhere (what the simulator uses: the same thresholds and centroids to well
  // within the noise, see tests/vision_service). Tracking windows are always rendered exactly.
  bool full_frames = false;
  int sparse_half_window_px = 32;
  // Wall clock for real-time runs (capture stamp when a frame arrives, processing time);
  // empty in lockstep, where both follow the simulated clock.
  std::function<int64_t()> wall_clock_us;
  // Channels: the synthetic camera's scenes in, poses out. Renamed to put something between the
  // service and the rest (a recorder, a fault-injection proxy in the tests).
  std::string scene_channel = channels::kSimScene;
  std::string pose_channel = channels::kPose;
};

// Default parameters for the simulated system: the synthetic camera of the paper's scene and
// the calibration files that describe it.
VisionNodeParams default_sim_params();

// Converts a measurement to the message (integer nm / nrad, status, uncertainty).
rrr_msgs::pose_measurement_t to_message(const vision::Measurement& m, int64_t capture_us,
                                        int64_t seq, int64_t processing_us);

class VisionNode : public runtime::Node {
 public:
  // Synthetic camera: frames rendered from the scenes on RRR_SIM_SCENE.
  VisionNode(lcm::LCM& lcm, VisionNodeParams p);
  // A real frame source, polled at every tick for the next frame.
  VisionNode(lcm::LCM& lcm, VisionNodeParams p, std::unique_ptr<vision::FrameSource> source);
  const char* name() const override { return "vision"; }
  int8_t id() const override;
  void tick(int64_t t_us) override;
  bool wants_tick() const override { return scenes_ && scenes_->waiting() > 0; }

  uint64_t frames() const { return frames_; }
  uint64_t scenes_skipped() const { return skipped_; }
  uint64_t scenes_refused() const { return scenes_refused_; }  // not finite or absurd
  const vision::Measurement& last() const { return last_; }

 private:
  void measure_scene(const rrr_msgs::camera_scene_t& s, int64_t t_us);
  void render_sparse(const Pose& truth, uint64_t seed);
  void apply_occlusions(const rrr_msgs::camera_scene_t& s);
  void publish(const vision::Measurement& m, int64_t capture_us, int64_t t_us);

  lcm::LCM& lcm_;
  VisionNodeParams p_;
  std::unique_ptr<vision::FrameSource> source_;
  std::unique_ptr<runtime::Inbox<rrr_msgs::camera_scene_t>> scenes_;
  vision::MeasureState state_;
  vision::Measurement last_;
  cv::Mat frame_;
  int64_t seq_ = 0;
  uint64_t frames_ = 0, skipped_ = 0, scenes_refused_ = 0;
  std::vector<int> base_hidden_;          // the configuration's, before a scene's are added
  std::vector<vision::StrayBlob> base_strays_;
};

}  // namespace rrr::vision_service
