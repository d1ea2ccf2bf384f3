// The vision service as a node: frames in from a frame source (a camera's driver, files, a
// video, or the simulator's scene camera: host/sim/scene_camera.hpp), the platform's pose out on
// RRR_POSE at the source's rate. It measures what the source gives it, whatever the source;
// it never sees the controller's model and never publishes anything but measurements.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "rrr/runtime/channels.hpp"
#include "rrr/runtime/node.hpp"
#include "rrr/sim/scene_camera.hpp"
#include "rrr/vision/frame_source.hpp"
#include "rrr/vision/online_gain.hpp"
#include "rrr/vision_service/preview.hpp"
#include "rrr/vision/pose.hpp"
#include "rrr_msgs/pose_measurement_t.hpp"
#include "rrr_msgs/vision_status_t.hpp"

namespace rrr::vision_service {

struct VisionNodeParams {
  // Camera and stage calibration, measurement config. model.config.detector.sensor_bits 0: each
  // frame's Frame::sensor_bits (the source's word); otherwise it wins over the source's.
  // model.config.detector.gain_e_per_dn is the starting gain (rrr-vision: the camera file's;
  // 0: none), used until the running estimate is usable.
  vision::VisionModel model{};
  // The running gain estimate (online_gain.hpp) from the frames of a still platform: once
  // usable it sets the centroid weights' gain; a change of the camera's gain setting
  // (Frame::camera_gain) restarts it, and the gain is then unknown until it is usable again.
  bool estimate_gain = true;
  vision::OnlineGainConfig gain_estimate{};
  // The starting gain's relative 1-sigma, for the disagreement test (vision_status_t's
  // "disagrees with file": beyond 3 combined sigmas, vision::gain_disagrees).
  double file_gain_rel_sigma = vision::kGivenGainRelSigma;
  bool track = true;                   // tracking mode after the first full-frame find
  // Wall clock for real-time runs (capture stamp when a frame arrives, processing time);
  // empty in lockstep, where both follow the simulated clock.
  std::function<int64_t()> wall_clock_us;
  // Poses out. Renamed to put something between the service and the rest (a recorder, a
  // fault-injection proxy in the tests).
  std::string pose_channel = channels::kPose;
  // The service's health (vision_status_t): every status_period_us of the node's clock, and at
  // once when the camera is lost or back. Empty channel: none published.
  std::string status_channel = channels::kVisionStatus;
  int64_t status_period_us = 500'000;
  std::string source_name = "synthetic";   // what vision_status_t.source says
  // What the camera sees, for a person (vision_preview_t, preview.hpp): at most preview_hz
  // (0..kMaxPreviewHz; 0: none) of the node's clock, encoded on a thread of its own and published
  // at a later tick (lockstep: the next one, waiting for the encoder).
  double preview_hz = 0;
  std::string preview_channel = channels::kVisionPreview;
  // The simulator's camera, for the constructor without a source only (the in-process World
  // builds its vision service that way); remove both once World passes its own camera.
  sim::SceneCameraParams camera{};
};

// Default parameters for the simulated system: the scene camera of the paper's scene and the
// calibration files that describe it.
VisionNodeParams default_sim_params();

// Converts a measurement to the message (integer nm / nrad, status, uncertainty). A pose with
// a NaN anywhere in it goes out as STATUS_NO_POSE.
rrr_msgs::pose_measurement_t to_message(const vision::Measurement& m, int64_t capture_us,
                                        int64_t seq, int64_t processing_us);

class VisionNode : public runtime::Node {
 public:
  // Frames from `source`, asked for at every tick (next_before the tick's time).
  VisionNode(lcm::LCM& lcm, VisionNodeParams p, std::unique_ptr<vision::FrameSource> source);
  // The simulator's camera (p.camera) as the source: see VisionNodeParams::camera.
  VisionNode(lcm::LCM& lcm, VisionNodeParams p);
  ~VisionNode() override;
  const char* name() const override { return "vision"; }
  int8_t id() const override;
  void tick(int64_t t_us) override;
  bool wants_tick() const override { return source_->waiting(); }

  uint64_t frames() const { return static_cast<uint64_t>(status_.frames_measured); }
  const rrr_msgs::vision_status_t& status() const { return status_; }
  const vision::Measurement& last() const { return last_; }
  const vision::OnlineGainResult& gain_estimate() const { return gain_.result(); }
  vision::FrameSource& source() { return *source_; }
  uint64_t previews_sent() const { return previews_sent_; }
  uint64_t previews_dropped() const { return previews_dropped_; }  // the encoder still busy

 private:
  vision::Measurement measure(vision::Frame& f, int64_t& capture_us, int64_t t_us);
  void publish(const vision::Measurement& m, int64_t capture_us, int64_t t_us);
  void update_status(int64_t t_us);
  void update_gain(const vision::Frame& f, const vision::Measurement& m);
  void set_gain_status();
  void publish_preview();
  void offer_preview(vision::Frame& f, const vision::Measurement& m, int64_t capture_us, int64_t t_us);

  lcm::LCM& lcm_;
  VisionNodeParams p_;
  std::unique_ptr<vision::FrameSource> source_;
  vision::MeasureState state_;
  vision::Measurement last_;
  std::vector<cv::Rect> windows_;
  int configured_bits_ = 0;  // p.model.config.detector.sensor_bits as given: 0 = the source's
  double file_gain_ = 0;     // the starting gain as given
  vision::OnlineGain gain_;
  std::optional<double> camera_gain_;  // the camera's gain setting of the last frame
  int64_t seq_ = 0;
  rrr_msgs::vision_status_t status_{};
  int64_t next_status_us_ = 0;
  int64_t next_poll_us_ = 0;
  std::unique_ptr<PreviewEncoder> preview_;  // null when preview_hz is 0
  int64_t next_preview_us_ = 0;
  rrr_msgs::vision_preview_t preview_msg_{};
  uint64_t previews_sent_ = 0, previews_dropped_ = 0;
};

}  // namespace rrr::vision_service
