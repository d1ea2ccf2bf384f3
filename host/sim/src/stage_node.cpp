#include "rrr/sim/stage_node.hpp"

#include "rrr/convert/convert.hpp"
#include "rrr/runtime/channels.hpp"
#include "rrr_msgs/camera_scene_t.hpp"
#include "rrr_msgs/encoder_feedback_t.hpp"
#include "rrr_msgs/sim_ack_t.hpp"
#include "rrr_msgs/stage_truth_t.hpp"

namespace rrr::sim {

StageNode::StageNode(lcm::LCM& lcm, const StageNodeParams& p)
    : lcm_(lcm), p_(p), state_(make_plant(p.plant)), setpoints_(lcm, channels::kServo) {
  setpoint_ = encoder_counts(state_);
  start_counts_ = prev_setpoint_ = setpoint_;
}

int8_t StageNode::id() const { return rrr_msgs::sim_ack_t::NODE_STAGE; }

using convert::counts_diff;
using convert::wrap_counts;

std::array<int32_t, 3> StageNode::demand(int64_t t_us, bool& enabled) const {
  // A drive whose controller falls silent holds position (its own watchdog).
  const bool silent = (t_us - last_setpoint_us_) > p_.setpoint_timeout_us;
  enabled = enabled_ && !silent;
  std::array<int32_t, 3> d = setpoint_;
  for (int i = 0; i < 3; ++i) {
    const int64_t from_start = counts_diff(setpoint_[i], start_counts_[i]);
    switch (p_.fault) {
      case DriveFault::wrong_sign: d[i] = wrap_counts(start_counts_[i] - from_start); break;
      case DriveFault::wrong_scale: d[i] = wrap_counts(start_counts_[i] + from_start / 2); break;
      case DriveFault::no_hold: {
        // No watchdog: the drives go on at the speed of the last two setpoints.
        if (!enabled_ || !silent) break;
        enabled = true;
        const int64_t dt_us = last_setpoint_us_ - prev_setpoint_us_;
        if (dt_us <= 0 || dt_us > p_.setpoint_timeout_us) break;
        const double per_us = static_cast<double>(counts_diff(setpoint_[i], prev_setpoint_[i])) / static_cast<double>(dt_us);
        d[i] = wrap_counts(setpoint_[i] + static_cast<int64_t>(per_us * static_cast<double>(t_us - last_setpoint_us_)));
        break;
      }
      default: break;
    }
  }
  return d;
}

void StageNode::publish_feedback(int64_t t_us) {
  if (p_.fault == DriveFault::no_feedback) return;
  rrr_msgs::encoder_feedback_t fb{};
  fb.utime = t_us;
  fb.seq = ++seq_;
  if (p_.fault == DriveFault::seq_repeat && seq_ % kSeqRepeatEvery == 0) fb.seq = seq_ - 1;
  fb.boot_id = boot_id();
  const auto enc = encoder_counts(state_);
  const auto fe = following_error_counts(state_);
  for (int i = 0; i < 3; ++i) {
    fb.theta_counts[i] = enc[i];
    fb.following_error_counts[i] = fe[i];
  }
  fb.fault = state_.assembled ? 0 : 1;
  if (p_.fault != DriveFault::late_feedback) {
    lcm_.publish(channels::kEncoder, &fb);
    return;
  }
  late_.push_back(fb);
  while (!late_.empty() && late_.front().utime <= t_us - kLateFeedbackUs) {
    lcm_.publish(channels::kEncoder, &late_.front());
    late_.pop_front();
  }
}

void StageNode::tick(int64_t t_us) {
  setpoints_.take_before(t_us, [&](const rrr_msgs::servo_setpoint_t& m) {
    if (m.seq <= last_setpoint_seq_ && m.utime <= last_setpoint_us_) return;  // stale duplicate
    prev_setpoint_ = setpoint_;
    prev_setpoint_us_ = last_setpoint_us_;
    last_setpoint_seq_ = m.seq;
    last_setpoint_us_ = m.utime;
    for (int i = 0; i < 3; ++i) setpoint_[i] = m.theta_counts[i];
    enabled_ = m.enabled != 0;
  });
  bool enabled = false;
  const std::array<int32_t, 3> d = demand(t_us, enabled);
  step_plant(state_, p_.plant, d, enabled);
  publish_feedback(t_us);

  if (p_.publish_truth) {
    rrr_msgs::stage_truth_t tr{};
    tr.utime = t_us;
    tr.seq = seq_;
    tr.x_mm = state_.pose.x_mm;
    tr.y_mm = state_.pose.y_mm;
    tr.phi_rad = state_.pose.phi_rad;
    for (int i = 0; i < 3; ++i) tr.theta_rad[i] = state_.drives[i].motor_rad;
    tr.assembled = state_.assembled ? 1 : 0;
    lcm_.publish(channels::kSimTruth, &tr);
  }

  if (t_us >= next_frame_us_) {
    next_frame_us_ += p_.camera_period_us;
    if (next_frame_us_ <= t_us) next_frame_us_ = t_us + p_.camera_period_us;
    rrr_msgs::camera_scene_t sc{};
    sc.utime = t_us;
    sc.seq = ++frame_seq_;
    sc.x_mm = state_.pose.x_mm;
    sc.y_mm = state_.pose.y_mm;
    sc.phi_rad = state_.pose.phi_rad;
    // Independent sensor noise per frame, reproducible from the plant's seed.
    sc.noise_seed = static_cast<int64_t>((p_.plant.flaws.seed * 0x9E3779B97F4A7C15ull) ^
                                         static_cast<uint64_t>(frame_seq_));
    if (p_.scene_events) p_.scene_events(sc);
    lcm_.publish(channels::kSimScene, &sc);
  }
}

}  // namespace rrr::sim
