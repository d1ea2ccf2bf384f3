#include "rrr/vision_service/vision_node.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <utility>

#include "rrr/convert/convert.hpp"
#include "rrr/runtime/channels.hpp"
#include "rrr_msgs/sim_ack_t.hpp"

namespace rrr::vision_service {

VisionNodeParams default_sim_params() {
  VisionNodeParams p;
  p.model.camera = vision::true_camera_calibration(p.camera.scene);
  p.model.stage = vision::true_stage_calibration(p.camera.scene);
  // detector.sensor_bits stays 0: the scene camera says its depth with every frame.
  return p;
}

rrr_msgs::pose_measurement_t to_message(const vision::Measurement& m, int64_t capture_us, int64_t seq,
                                        int64_t processing_us) {
  using P = rrr_msgs::pose_measurement_t;
  P msg{};
  msg.utime = capture_us;
  msg.seq = seq;
  msg.markers = static_cast<int8_t>(m.markers);
  msg.processing_us = processing_us;
  using convert::nm_from_mm;
  using convert::nrad_from_rad;
  const Pose& X = m.X_stage_platform;
  const auto x = nm_from_mm(X.x_mm), y = nm_from_mm(X.y_mm);
  const auto phi = nrad_from_rad(X.phi_rad);
  const auto sx = nm_from_mm(m.sigma_x_mm()), sy = nm_from_mm(m.sigma_y_mm());
  const auto sphi = nrad_from_rad(m.sigma_phi_rad());
  const auto res = nm_from_mm(m.residual_rms_mm);
  // A pose with a NaN anywhere in it is no pose: never a number made up for the NaN.
  if (m.status == vision::MeasureStatus::no_pose || !x || !y || !phi || !sx || !sy || !sphi || !res) {
    msg.status = P::STATUS_NO_POSE;
    return msg;
  }
  msg.status = m.status == vision::MeasureStatus::ok ? P::STATUS_OK : P::STATUS_TWO_MARKERS;
  msg.x_nm = *x;
  msg.y_nm = *y;
  msg.phi_nrad = *phi;
  msg.sigma_x_nm = *sx;
  msg.sigma_y_nm = *sy;
  msg.sigma_phi_nrad = *sphi;
  msg.residual_nm = *res;
  return msg;
}

VisionNode::VisionNode(lcm::LCM& lcm, VisionNodeParams p, std::unique_ptr<vision::FrameSource> source)
    : lcm_(lcm),
      p_(std::move(p)),
      source_(std::move(source)),
      configured_bits_(p_.model.config.detector.sensor_bits),
      file_gain_(p_.model.config.detector.gain_e_per_dn),
      gain_(p_.gain_estimate) {
  status_.source = p_.source_name;
  status_.gain_file_e_per_dn = file_gain_;
  set_gain_status();
  status_.connected = 1;
  status_.state = "starting";
  if (!(p_.preview_hz >= 0 && p_.preview_hz <= kMaxPreviewHz)) {
    throw std::invalid_argument("preview_hz " + std::to_string(p_.preview_hz) + " outside 0.." +
                                std::to_string(static_cast<int>(kMaxPreviewHz)));
  }
  if (p_.preview_hz > 0 && !p_.preview_channel.empty()) {
    preview_ = std::make_unique<PreviewEncoder>(p_.source_name, static_cast<bool>(p_.wall_clock_us));
  }
}

VisionNode::~VisionNode() = default;

VisionNode::VisionNode(lcm::LCM& lcm, VisionNodeParams p)
    : VisionNode(lcm, p, std::make_unique<sim::SceneCamera>(lcm, p.camera)) {}

int8_t VisionNode::id() const { return rrr_msgs::sim_ack_t::NODE_VISION; }

void VisionNode::tick(int64_t t_us) {
  // Tracking reads the windows about the last positions first: a source that can read out
  // just those (the scene camera renders only them) need not deliver the rest.
  if (p_.track) {
    vision::tracking_windows(p_.model.config, state_, windows_);
  } else {
    windows_.clear();
  }
  source_->read_windows(windows_);
  update_status(t_us);
  publish_preview();
  vision::Frame f;
  if (!source_->next_before(t_us, f)) return;
  int64_t capture_us = 0;
  const vision::Measurement m = measure(f, capture_us, t_us);
  publish(m, capture_us, t_us);
  update_gain(f, m);
  offer_preview(f, m, capture_us, t_us);
}

// The preview encoded since the last tick, if any. Lockstep waits for it (the encoder was given
// it at an earlier tick), so the tick it goes out at follows the simulated clock alone.
void VisionNode::publish_preview() {
  if (!preview_) return;
  const bool lockstep = !p_.wall_clock_us;
  if (!preview_->take(preview_msg_, lockstep)) return;
  lcm_.publish(p_.preview_channel, &preview_msg_);
  ++previews_sent_;
}

// After the pose is out, at the preview rate only: a copy of what the preview shows for the
// encoder, or nothing if it is still busy with the last one (that preview is dropped).
void VisionNode::offer_preview(vision::Frame& f, const vision::Measurement& m, int64_t capture_us, int64_t t_us) {
  if (!preview_ || t_us < next_preview_us_ || !f.reason.empty()) return;
  const auto period_us = static_cast<int64_t>(1e6 / p_.preview_hz);
  next_preview_us_ += period_us;
  if (next_preview_us_ <= t_us) next_preview_us_ = t_us + period_us;  // late: none owed
  PreviewSnapshot* s = preview_->slot();
  if (s == nullptr) {
    ++previews_dropped_;
    return;
  }
  if (f.windows_only) source_->complete(f);  // the simulator's camera: the rest of the frame
  const auto msg = to_message(m, capture_us, seq_, 0);
  take_snapshot(f.image, p_.model.config.detector.sensor_bits, m, state_.detection, capture_us, seq_, msg.status, *s);
  preview_->submit();
}

// A source with a capture stamp of its own in host time (a camera's timestamp, mapped) is
// stamped with it. Otherwise, lockstep: the exposure's stamp if the source knows it, else the
// tick's; real time: when the source has delivered the frame, as a camera driver stamps a
// received frame (again after complete(), which delivers the rest).
vision::Measurement VisionNode::measure(vision::Frame& f, int64_t& capture_us, int64_t t_us) {
  auto stamp = [&] {
    if (f.capture_wall_us) {
      capture_us = *f.capture_wall_us;
    } else {
      capture_us = p_.wall_clock_us ? p_.wall_clock_us() : f.exposure_us.value_or(t_us);
    }
  };
  stamp();
  vision::Measurement m;
  if (!f.reason.empty()) {
    m.status = vision::MeasureStatus::no_pose;
    m.reason = f.reason;
    return m;
  }
  // The sensor's bit depth: the camera file's (sensor_bit_depth) when it gives one, else what
  // the source says of this frame (a Mono12 camera, the scene camera above 8 bits).
  p_.model.config.detector.sensor_bits = configured_bits_ > 0 ? configured_bits_ : f.sensor_bits;
  if (f.windows_only) {
    // Only the tracking windows hold pixels: keep the result if tracking answered from them
    // alone (it then read nothing else), else get the whole frame and measure it.
    vision::MeasureState probe = state_;
    m = vision::measure_frame(f.image, p_.model, probe, true);
    if (m.tracked) {
      state_ = std::move(probe);
      return m;
    }
    source_->complete(f);
    stamp();
  }
  return vision::measure_frame(f.image, p_.model, state_, p_.track);
}

// After the pose is out: the frame into the running gain estimate, which sets the centroid
// weights' gain from the next frame on once usable. A windows_only frame holds only the
// tracking windows, which the estimate's crops must lie in.
void VisionNode::update_gain(const vision::Frame& f, const vision::Measurement& m) {
  if (!p_.estimate_gain || !f.reason.empty()) return;
  if (f.camera_gain && camera_gain_ && *f.camera_gain != *camera_gain_) {
    gain_.restart();
    ++status_.gain_restarts;
    file_gain_ = 0;  // the file's gain was of the old setting
    p_.model.config.detector.gain_e_per_dn = 0;
  }
  if (f.camera_gain) camera_gain_ = f.camera_gain;
  const auto& r = gain_.update(f.image, m, p_.model.config.detector.sensor_bits, vision::Motion::unknown,
                               f.windows_only ? &windows_ : nullptr);
  if (r.usable()) p_.model.config.detector.gain_e_per_dn = r.gain_e_per_dn;
  set_gain_status();
}

// vision_status_t's gain fields from the estimate and the starting gain.
void VisionNode::set_gain_status() {
  const vision::OnlineGainResult& r = gain_.result();
  status_.gain_e_per_dn = p_.model.config.detector.gain_e_per_dn;
  status_.gain_estimate_e_per_dn = r.gain_e_per_dn;
  status_.gain_estimate_rel_sigma = r.gain_rel_sigma;
  status_.gain_estimate_frames = r.frames;
  if (r.usable()) {
    status_.gain_source = vision::gain_disagrees(r, file_gain_, p_.file_gain_rel_sigma) ? "disagrees with file" : "measured";
  } else if (file_gain_ > 0) {
    status_.gain_source = "file";
  } else {
    status_.gain_source = p_.estimate_gain ? "estimating" : "none";
  }
}

void VisionNode::publish(const vision::Measurement& m, int64_t capture_us, int64_t t_us) {
  last_ = m;
  const int64_t now = p_.wall_clock_us ? p_.wall_clock_us() : t_us;
  const auto msg = to_message(m, capture_us, ++seq_, now - capture_us);
  lcm_.publish(p_.pose_channel, &msg);
  ++status_.frames_measured;
  if (msg.status == rrr_msgs::pose_measurement_t::STATUS_NO_POSE) {
    ++status_.no_pose;
  } else {
    ++status_.poses_ok;
  }
  status_.worst_processing_us = std::max(status_.worst_processing_us, msg.processing_us);
}

// The source's counters into vision_status_t, read every 10 ms of the node's clock (not at every
// tick: the state is a string), published on its period or at once when the camera's connection
// changes.
void VisionNode::update_status(int64_t t_us) {
  constexpr int64_t kPollUs = 10'000;
  if (t_us < next_poll_us_) return;
  next_poll_us_ = t_us + kPollUs;
  const std::optional<vision::SourceStatus> s = source_->status();
  const int8_t connected = s ? (s->connected ? 1 : 0) : 1;
  const bool changed = connected != status_.connected;
  status_.connected = connected;
  status_.has_camera_counters = s ? 1 : 0;
  if (s) {
    status_.state = s->state;
    status_.frames_completed = static_cast<int64_t>(s->frames_completed);
    status_.frames_incomplete = static_cast<int64_t>(s->frames_incomplete);
    status_.underruns = static_cast<int64_t>(s->underruns);
    status_.missing_packets = static_cast<int64_t>(s->missing_packets);
    status_.resend_requests = static_cast<int64_t>(s->resend_requests);
    status_.resent_packets = static_cast<int64_t>(s->resent_packets);
    status_.reconnects = static_cast<int64_t>(s->reconnects);
  } else {
    status_.state = "running";
  }
  if (p_.status_channel.empty() || (!changed && t_us < next_status_us_)) return;
  next_status_us_ = t_us + p_.status_period_us;
  status_.utime = p_.wall_clock_us ? p_.wall_clock_us() : t_us;
  ++status_.seq;
  lcm_.publish(p_.status_channel, &status_);
}

}  // namespace rrr::vision_service
