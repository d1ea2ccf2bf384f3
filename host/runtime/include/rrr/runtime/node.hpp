// A process of the running system as a node: it subscribes its inboxes on an LCM instance it is
// given, and does all its work in tick(t), called at the base rate (1 kHz) by a clock it does
// not own: the real clock in a process (whose period may be changed, see RealtimeOptions), or
// a lockstep clock in tests and experiments. A node measures time by t, never by counting ticks.
// A node never sleeps, never reads a clock, and publishes only from tick().
#pragma once

#include <cstdint>
#include <vector>

#include <lcm/lcm-cpp.hpp>

namespace rrr::runtime {

inline constexpr int64_t kBasePeriodUs = 1000;  // the normal servo rate: every node ticks at 1 kHz

class Node {
 public:
  virtual ~Node() = default;
  virtual const char* name() const = 0;
  virtual int8_t id() const = 0;            // sim_ack_t::NODE_*
  // Consume what arrived before t_us, do this period's work, publish.
  virtual void tick(int64_t t_us) = 0;
  // True while the node needs the clock to keep running (a move in flight).
  virtual bool busy() const { return false; }
  // Real clock only: true when something arrived that is worth an extra tick now rather than
  // at the next period (a measurement for the controller, a frame for the vision service).
  virtual bool wants_tick() const { return false; }
};

// Lockstep in one process over one LCM instance (memq:// or udpm): at each tick, deliver every
// pending message, then tick every node in order. Returns the time reached. `until` is checked
// after every tick; the run also stops at t_end_us.
template <class Until>
int64_t run_lockstep(lcm::LCM& lcm, const std::vector<Node*>& nodes, int64_t t0_us, int64_t t_end_us,
                     Until&& until) {
  int64_t t = t0_us;
  while (t < t_end_us) {
    t += kBasePeriodUs;
    while (lcm.handleTimeout(0) > 0) {
    }
    for (Node* n : nodes) n->tick(t);
    if (until(t)) break;
  }
  while (lcm.handleTimeout(0) > 0) {
  }
  return t;
}

}  // namespace rrr::runtime
