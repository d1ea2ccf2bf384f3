// The x86 shell of the control core: moves bytes between LCM and core::step(), at the servo
// rate. Every decode, range and freshness check on what arrives happens here, before anything
// reaches the core; the core itself (target/) is the same code as on the MCU.
#pragma once

#include <cstdint>
#include <string>

#include <lcm/lcm-cpp.hpp>

#include "rrr/core/controller.hpp"
#include "rrr/stage_model.hpp"
#include "rrr/runtime/inbox.hpp"
#include "rrr/runtime/node.hpp"
#include "rrr_msgs/control_model_t.hpp"
#include "rrr_msgs/controller_status_t.hpp"
#include "rrr_msgs/encoder_feedback_t.hpp"
#include "rrr_msgs/move_request_t.hpp"
#include "rrr_msgs/pose_measurement_t.hpp"

namespace rrr::controller {

// A measurement is published when its processing is done, not when its frame was captured.
// Saturating: a forged stamp near INT64_MAX must not overflow.
inline int64_t pose_published_at(const rrr_msgs::pose_measurement_t& m) {
  const int64_t p = m.processing_us > 0 ? m.processing_us : 0;
  return m.utime > INT64_MAX - p ? INT64_MAX : m.utime + p;
}

struct ControllerNodeParams {
  int64_t boot_id = 1;
  int64_t status_period_us = 20000;       // 50 Hz
  // No encoder feedback for this long: stop. 50 servo periods: a process on a general-purpose
  // kernel can be descheduled for tens of ms; an MCU shell would use 2-3 periods.
  int64_t feedback_timeout_us = 50000;
  // Measurements captured longer ago than this when they arrive are stale and refused (a
  // delayed frame); a gap in fresh ones is the core's watchdog's business.
  int64_t meas_max_age_us = 70000;
  // Bounds on a move request; outside them it is refused with the limit, never clipped.
  double max_condition = 100.0;            // Jacobian conditioning at the target (kinematics.hpp)
  double min_elbow_sine = 0.05;            // sin of each chain's elbow angle at the target
  int32_t max_tolerance_xy_nm = 1000000;   // 1 mm
  int32_t max_tolerance_phi_nrad = 10000000;  // 10 mrad
  int16_t max_adjustments_limit = 100;
  core::ModelFx initial_model{};          // the model in the controller's flash
  // Gains for each controller; the move request picks one.
  core::ControllerParams fuzzy_params{};
  core::ControllerParams pi_params{};
};

// Defaults for a model: the core's defaults, fuzzy-PI and conventional PI (Kp = Ki = 1).
ControllerNodeParams default_node_params(const core::ModelFx& model);

class ControllerNode : public runtime::Node {
 public:
  ControllerNode(lcm::LCM& lcm, const ControllerNodeParams& p);
  const char* name() const override { return "controller"; }
  int8_t id() const override;
  void tick(int64_t t_us) override;
  bool busy() const override;
  bool wants_tick() const override { return pose_.waiting() > 0; }

  const core::Outputs& last_outputs() const { return out_; }
  const rrr_msgs::controller_status_t& last_status() const { return status_; }

 private:
  void publish_status(int64_t t_us);
  // Why a move request must be refused before it touches the cycle; false if it may run.
  bool refuse(const rrr_msgs::move_request_t& m, const core::PoseFx& target);
  void note_refusal(int32_t request_id, int8_t reason, int8_t limit, int8_t chain, int32_t value);

  lcm::LCM& lcm_;
  ControllerNodeParams p_;
  core::ControllerState st_{};
  core::Outputs out_{};
  runtime::Inbox<rrr_msgs::encoder_feedback_t> enc_;
  runtime::Inbox<rrr_msgs::pose_measurement_t, pose_published_at> pose_;
  runtime::Inbox<rrr_msgs::move_request_t> move_;
  runtime::Inbox<rrr_msgs::control_model_t> model_;
  rrr_msgs::controller_status_t status_{};

  bool have_feedback_ = false;
  int64_t last_feedback_us_ = 0;
  int64_t last_feedback_seq_ = -1;
  int64_t feedback_boot_id_ = 0;
  core::Joints encoder_{};
  int64_t last_pose_seq_ = -1;
  int64_t last_pose_capture_us_ = INT64_MIN;
  int64_t last_used_capture_us_ = 0;
  int32_t request_id_ = 0;
  int64_t seq_ = 0, status_seq_ = 0;
  int64_t next_status_us_ = 0;
  int32_t rejected_ = 0, dropped_ = 0;
  bool feedback_lost_ = false;
  core::Phase last_phase_ = core::Phase::idle;
  uint16_t last_adjustments_ = 0;
  int8_t last_reason_ = 0;
  core::ModelFx pending_model_{};
  core::ControllerParams pending_params_{};
  core::PoseFx first_error_{};
  int32_t refused_request_id_ = 0;
  int8_t refused_reason_ = 0, refused_chain_ = 0, refused_limit_ = 0;
  int32_t refused_value_ = 0;
  int32_t model_id_ = 0, pending_model_id_ = 0, last_model_id_ = 0;
  int8_t last_model_result_ = 0;
  rrr::StageModel model_double_{};       // the core's model, for the conditioning check
  bool force_status_ = false;
  bool have_first_error_ = false;
};

}  // namespace rrr::controller
