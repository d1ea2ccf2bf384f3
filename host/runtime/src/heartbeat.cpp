#include "rrr/runtime/heartbeat.hpp"

#include <unistd.h>

#include <array>
#include <utility>

namespace rrr::runtime {

HeartbeatNode::HeartbeatNode(lcm::LCM& lcm, HeartbeatParams p, std::unique_ptr<Node> inner)
    : lcm_(lcm), p_(std::move(p)), inner_(std::move(inner)) {
  msg_.name = p_.name;
  msg_.version = p_.version;
  msg_.clock = p_.clock;
  msg_.pid = static_cast<int64_t>(::getpid());
  std::array<char, 256> host{};
  if (::gethostname(host.data(), host.size() - 1) == 0) msg_.hostname = host.data();
  msg_.started_utime = p_.wall_clock_us();
}

void HeartbeatNode::tick(int64_t t_us) {
  inner_->tick(t_us);
  if (next_us_ != INT64_MIN && t_us < next_us_) return;
  next_us_ = t_us + kHeartbeatPeriodUs;
  msg_.utime = p_.wall_clock_us();
  lcm_.publish(p_.channel, &msg_);
  ++sent_;
}

}  // namespace rrr::runtime
