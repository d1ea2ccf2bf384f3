// Lockstep across processes: a clock master publishes sim_tick_t and waits until every expected
// node has acknowledged it; a follower runs its node's tick() on each tick and acknowledges.
// Nodes see only messages published at earlier ticks (Inbox::take_before), so the result does
// not depend on the order in which packets from different processes arrive.
#pragma once

#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "rrr/runtime/node.hpp"
#include "rrr_msgs/sim_ack_t.hpp"
#include "rrr_msgs/sim_tick_t.hpp"

namespace rrr::runtime {

// Runs `node` in lockstep until a tick with utime < 0 (the master's "stop") arrives or
// `idle_timeout_ms` passes with no tick. Returns 0 on a clean stop, 1 on time-out.
int follow_lockstep(lcm::LCM& lcm, Node& node, int idle_timeout_ms = 10000);

class LockstepMaster {
 public:
  // `nodes`: the sim_ack_t::NODE_* ids that must acknowledge every tick.
  LockstepMaster(lcm::LCM& lcm, std::vector<int8_t> nodes);
  // Publishes tick t and waits for every acknowledgement (handling other traffic meanwhile).
  // Local nodes (in this process) tick after the remote ones have acknowledged. Returns false
  // if an acknowledgement did not come within timeout_ms.
  bool tick(int64_t t_us, const std::vector<Node*>& local, int timeout_ms = 5000);
  // Changes which nodes must acknowledge (a process stopped or restarted).
  void set_nodes(std::vector<int8_t> nodes) { nodes_ = std::move(nodes); }
  // Waits until every expected node answers (processes starting up). Runs no tick.
  bool roll_call(int timeout_ms = 10000);
  // Tells the followers to exit.
  void stop();
  // True if any remote node said it is busy at the last tick.
  bool remote_busy() const { return remote_busy_; }
  std::string missing() const;

 private:
  void on_ack(const lcm::ReceiveBuffer* rbuf, const std::string&);
  lcm::LCM& lcm_;
  std::vector<int8_t> nodes_;
  std::set<int8_t> acked_;
  int64_t tick_ = 0;
  bool remote_busy_ = false;
};

}  // namespace rrr::runtime
