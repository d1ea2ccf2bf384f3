#include "rrr/runtime/lockstep.hpp"

#include <chrono>

#include "rrr/runtime/channels.hpp"

namespace rrr::runtime {
namespace {

struct TickListener {
  bool have = false;
  rrr_msgs::sim_tick_t tick{};
  void on_tick(const lcm::ReceiveBuffer* rbuf, const std::string&) {
    rrr_msgs::sim_tick_t t;
    if (t.decode(rbuf->data, 0, static_cast<int>(rbuf->data_size)) == static_cast<int>(rbuf->data_size)) {
      tick = t;
      have = true;
    }
  }
};

}  // namespace

int follow_lockstep(lcm::LCM& lcm, Node& node, int idle_timeout_ms) {
  TickListener l;
  lcm::Subscription* sub = lcm.subscribe(channels::kSimTick, &TickListener::on_tick, &l);
  int64_t last_tick = -1;
  int rc = 1;
  while (true) {
    const int n = lcm.handleTimeout(idle_timeout_ms);
    if (n <= 0) break;  // time-out or error: the master is gone
    if (!l.have) continue;
    l.have = false;
    if (l.tick.utime < 0) {
      rc = 0;
      break;
    }
    // Tick 0 is the master's roll call: acknowledged, never run. A repeated tick (the master
    // retrying) is acknowledged again but run once.
    if (l.tick.tick > last_tick && l.tick.tick > 0) {
      last_tick = l.tick.tick;
      node.tick(l.tick.utime);
    } else if (l.tick.tick != 0 && l.tick.tick < last_tick) {
      continue;
    }
    rrr_msgs::sim_ack_t ack{};
    ack.utime = l.tick.utime;
    ack.tick = l.tick.tick;
    ack.node = node.id();
    ack.busy = node.busy() ? 1 : 0;
    lcm.publish(channels::kSimAck, &ack);
  }
  lcm.unsubscribe(sub);
  return rc;
}

LockstepMaster::LockstepMaster(lcm::LCM& lcm, std::vector<int8_t> nodes)
    : lcm_(lcm), nodes_(std::move(nodes)) {
  lcm_.subscribe(channels::kSimAck, &LockstepMaster::on_ack, this);
}

void LockstepMaster::on_ack(const lcm::ReceiveBuffer* rbuf, const std::string&) {
  rrr_msgs::sim_ack_t a{};
  if (a.decode(rbuf->data, 0, static_cast<int>(rbuf->data_size)) != static_cast<int>(rbuf->data_size)) return;
  if (a.tick != tick_) return;
  acked_.insert(a.node);
  if (a.busy) remote_busy_ = true;
}

bool LockstepMaster::tick(int64_t t_us, const std::vector<Node*>& local, int timeout_ms) {
  ++tick_;
  acked_.clear();
  remote_busy_ = false;
  rrr_msgs::sim_tick_t t{};
  t.utime = t_us;
  t.tick = tick_;
  lcm_.publish(channels::kSimTick, &t);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (acked_.size() < nodes_.size()) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) return false;
    lcm_.handleTimeout(static_cast<int>(left));
  }
  // Everything the remote nodes published at this tick has arrived before their ack; local
  // nodes defer it to the next tick like everyone else (Inbox::take_before).
  while (lcm_.handleTimeout(0) > 0) {
  }
  for (Node* n : local) n->tick(t_us);
  return true;
}

bool LockstepMaster::roll_call(int timeout_ms) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  const int64_t saved = tick_;
  tick_ = 0;
  acked_.clear();
  bool ok = false;
  while (std::chrono::steady_clock::now() < deadline) {
    rrr_msgs::sim_tick_t t;
    t.utime = 0;
    t.tick = 0;
    lcm_.publish(channels::kSimTick, &t);
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(50);
    while (std::chrono::steady_clock::now() < until && acked_.size() < nodes_.size()) lcm_.handleTimeout(10);
    if (acked_.size() >= nodes_.size()) {
      ok = true;
      break;
    }
  }
  tick_ = saved;
  return ok;
}

void LockstepMaster::stop() {
  rrr_msgs::sim_tick_t t{};
  t.utime = -1;
  t.tick = ++tick_;
  lcm_.publish(channels::kSimTick, &t);
}

std::string LockstepMaster::missing() const {
  std::string s;
  for (int8_t n : nodes_) {
    if (acked_.count(n)) continue;
    // Appended piece by piece: GCC 12 at -O3 warns on `"," + std::to_string(n)` (a false
    // -Wrestrict, GCC PR105651), which -Werror makes a failed Release build.
    if (!s.empty()) s += ',';
    s += std::to_string(n);
  }
  return s;
}

}  // namespace rrr::runtime
