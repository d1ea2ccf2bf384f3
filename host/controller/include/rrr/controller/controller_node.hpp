// The x86 shell of the controller: decode, intake, step, encode. Messages arrive on LCM, are
// decoded by the firmware's own codec (rrr/wire/lcm_codec.hpp) and handed, once per tick, to
// core::service_tick() (target/: the gate and the cycle, the same code as in the firmware);
// what it returns is encoded and published. This shell decides nothing.
#pragma once

#include <cstdint>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "rrr/controller/wire_inbox.hpp"
#include "rrr/core/service.hpp"
#include "rrr/runtime/node.hpp"

namespace rrr::controller {

class ControllerNode : public runtime::Node {
 public:
  // Throws std::invalid_argument if the core refuses the configuration (core::validate_config:
  // a servo period its parameters cannot run at, say).
  ControllerNode(lcm::LCM& lcm, const core::ServiceConfig& cfg);
  const char* name() const override { return "controller"; }
  int8_t id() const override { return core::msg::SimAck::NODE_CONTROLLER; }
  void tick(int64_t t_us) override;
  bool busy() const override { return core::cycle_active(st_.out.phase); }
  bool wants_tick() const override { return pose_.waiting() > 0; }

  const core::ServiceState& state() const { return st_; }

 private:
  lcm::LCM& lcm_;
  core::ServiceConfig cfg_;
  core::ServiceState st_{};
  WireInbox<core::msg::EncoderFeedback> enc_;
  WireInbox<core::msg::ControlModel> model_;
  WireInbox<core::msg::MoveRequest> move_;
  WireInbox<core::msg::PoseMeasurement, pose_stamp> pose_;
  std::vector<core::msg::EncoderFeedback> encoders_;
  std::vector<core::msg::ControlModel> models_;
  std::vector<core::msg::MoveRequest> moves_;
  std::vector<core::msg::PoseMeasurement> poses_;
  uint64_t undecodable_reported_ = 0, overflowed_reported_ = 0;
};

}  // namespace rrr::controller
