// A process's heartbeat on RRR_PROCESS (process_info_t): a node that wraps the process's own
// node, ticks it, and once per second of the process's clock (and at its first tick) says who
// the process is and which software it runs. The wrapped node is unchanged: name, id, busy and
// wants_tick are its own.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include <lcm/lcm-cpp.hpp>

#include "rrr/runtime/node.hpp"
#include "rrr_msgs/process_info_t.hpp"

namespace rrr::runtime {

inline constexpr int64_t kHeartbeatPeriodUs = 1'000'000;

struct HeartbeatParams {
  std::string name;     // the program, e.g. "rrr-vision"
  std::string version;  // rrr::version()
  std::string clock;    // "real" | "lockstep"
  std::string channel;  // RRR_PROCESS
  std::function<int64_t()> wall_clock_us;  // the stamp: the wall clock, also in lockstep
};

class HeartbeatNode final : public Node {
 public:
  HeartbeatNode(lcm::LCM& lcm, HeartbeatParams p, std::unique_ptr<Node> inner);
  const char* name() const override { return inner_->name(); }
  int8_t id() const override { return inner_->id(); }
  void tick(int64_t t_us) override;
  bool busy() const override { return inner_->busy(); }
  bool wants_tick() const override { return inner_->wants_tick(); }
  int64_t sent() const { return sent_; }

 private:
  lcm::LCM& lcm_;
  HeartbeatParams p_;
  std::unique_ptr<Node> inner_;
  rrr_msgs::process_info_t msg_{};
  int64_t next_us_ = INT64_MIN;
  int64_t sent_ = 0;
};

}  // namespace rrr::runtime
