#include "rrr/controller/controller_node.hpp"

#include <array>
#include <stdexcept>
#include <string>

#include "rrr/wire/lcm_codec.hpp"

namespace rrr::controller {
namespace {

const core::ServiceConfig& checked(const core::ServiceConfig& cfg) {
  const core::ParamStatus ps = core::validate_config(cfg);
  if (ps == core::ParamStatus::ok) return cfg;
  std::string why = std::string("controller configuration refused (") + core::to_string(ps) + ")";
  if (ps == core::ParamStatus::bad_period) {
    // bad_period covers every period the parameters hold: say which the configuration gives.
    why += ": servo period " + std::to_string(cfg.servo_period_us) + " us (not 0, and two periods within " +
           "drive_hold_us: fuzzy-PI " + std::to_string(cfg.fuzzy_params.drive_hold_us) + " us, PI " +
           std::to_string(cfg.pi_params.drive_hold_us) + " us; stall_limit_us not below drive_hold_us; " +
           "pi_period_ms above 0)";
  }
  throw std::invalid_argument(why);
}

template <class W>
void publish(lcm::LCM& lcm, const char* channel, const W& m) {
  std::array<uint8_t, wire::kEncodedSize<W>> buf{};
  const size_t n = wire::encode(m, buf.data(), buf.size());
  lcm.publish(channel, buf.data(), static_cast<unsigned>(n));
}

}  // namespace

ControllerNode::ControllerNode(lcm::LCM& lcm, const core::ServiceConfig& cfg)
    : lcm_(lcm),
      cfg_(checked(cfg)),
      enc_(lcm, core::msg::kChannelEncoder, 64),
      model_(lcm, core::msg::kChannelModel, 4),
      move_(lcm, core::msg::kChannelMove, 16),
      pose_(lcm, core::msg::kChannelPose, 64) {
  core::service_init(st_, cfg_);
}

void ControllerNode::tick(int64_t t_us) {
  take_before(enc_, t_us, encoders_);
  take_before(model_, t_us, models_);
  take_before(move_, t_us, moves_);
  take_before(pose_, t_us, poses_);
  const uint64_t undecodable = enc_.undecodable() + model_.undecodable() + move_.undecodable() + pose_.undecodable();
  const uint64_t overflowed = enc_.overflowed() + model_.overflowed() + move_.overflowed() + pose_.overflowed();
  core::TickMessages in;
  in.encoders = encoders_.data();
  in.n_encoders = encoders_.size();
  in.models = models_.data();
  in.n_models = models_.size();
  in.moves = moves_.data();
  in.n_moves = moves_.size();
  in.poses = poses_.data();
  in.n_poses = poses_.size();
  in.undecodable = static_cast<uint32_t>(undecodable - undecodable_reported_);
  in.overflowed = static_cast<uint32_t>(overflowed - overflowed_reported_);
  undecodable_reported_ = undecodable;
  overflowed_reported_ = overflowed;

  const core::ServiceOutputs out = core::service_tick(st_, cfg_, t_us, in);
  if (out.has_servo) publish(lcm_, core::msg::kChannelServo, out.servo);
  if (out.has_status) publish(lcm_, core::msg::kChannelStatus, out.status);
}

}  // namespace rrr::controller
