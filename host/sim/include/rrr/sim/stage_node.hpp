// The simulated stage as a node of the running system: takes servo setpoints, publishes encoder
// feedback at the servo rate, the camera scene at the camera rate (for the synthetic camera of
// the vision service) and the ground truth (for the experiment only).
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <functional>

#include <lcm/lcm-cpp.hpp>

#include "rrr/runtime/inbox.hpp"
#include "rrr/runtime/node.hpp"
#include "rrr/sim/drive_faults.hpp"
#include "rrr/sim/stage_plant.hpp"
#include "rrr_msgs/camera_scene_t.hpp"
#include "rrr_msgs/encoder_feedback_t.hpp"
#include "rrr_msgs/servo_setpoint_t.hpp"

namespace rrr::sim {

struct StageNodeParams {
  PlantParams plant{};
  int64_t camera_period_us = 33333;    // 30 fps
  int64_t setpoint_timeout_us = 20000; // drives hold when the controller falls silent
  int64_t boot_id = 1;
  bool publish_truth = true;
  // What else is in front of the simulated camera (a hand over an LED, a plate knocked out of
  // place): called with each scene before it is published, to hide markers, add reflections or
  // move what the camera sees. Empty: nothing. Simulation only; a real camera has its own.
  std::function<void(rrr_msgs::camera_scene_t&)> scene_events;
  // One requirement of the drive contract broken on purpose, for testing the drive check
  // (rrr/sim/drive_faults.hpp). none: the drives keep the contract (docs/drives.md).
  DriveFault fault = DriveFault::none;
};

class StageNode : public runtime::Node {
 public:
  StageNode(lcm::LCM& lcm, const StageNodeParams& p);
  const char* name() const override { return "stage"; }
  int8_t id() const override;
  void tick(int64_t t_us) override;

  const PlantState& plant() const { return state_; }
  int64_t boot_id() const { return p_.fault == DriveFault::same_boot_id ? 1 : p_.boot_id; }

 private:
  // What the drives are told to follow this tick, and whether they follow at all: the last
  // setpoint, or (a fault injected) something else.
  std::array<int32_t, 3> demand(int64_t t_us, bool& enabled) const;
  void publish_feedback(int64_t t_us);

  lcm::LCM& lcm_;
  StageNodeParams p_;
  PlantState state_;
  runtime::Inbox<rrr_msgs::servo_setpoint_t> setpoints_;
  std::array<int32_t, 3> setpoint_{};
  bool enabled_ = false;
  int64_t last_setpoint_us_ = INT64_MIN / 2;
  int64_t last_setpoint_seq_ = -1;
  std::array<int32_t, 3> start_counts_{};     // where the drives booted (faults mirror about it)
  std::array<int32_t, 3> prev_setpoint_{};    // the setpoint before the last, and its stamp
  int64_t prev_setpoint_us_ = INT64_MIN / 2;
  std::deque<rrr_msgs::encoder_feedback_t> late_;  // late-feedback: readings not yet published
  int64_t next_frame_us_ = 0;
  int64_t seq_ = 0, frame_seq_ = 0;
};

}  // namespace rrr::sim
