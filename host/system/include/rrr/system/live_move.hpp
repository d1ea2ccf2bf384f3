// The one loop that runs the host's nodes (a move client, a model upload, a stop request) on the
// wall clock against the running processes: LCM traffic handled between ticks, each tick at the
// time it is read. `rrr move`, `rrr stop` and the live calibration all run here, so what a move
// does live is what the tests see it do in lockstep with the same nodes.
#pragma once

#include <functional>
#include <optional>
#include <stdexcept>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "rrr/runtime/node.hpp"
#include "rrr/system/move_client.hpp"

namespace rrr::system {

// A wall-clock procedure stopped by interrupted() (SIGINT, SIGTERM) before its end.
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Ticks `nodes` on the wall clock until `done()` or `interrupted()` (checked every 10 ms or so);
// returns false when interrupted first.
bool run_on_wall_clock(lcm::LCM& lcm, const std::vector<runtime::Node*>& nodes, const std::function<bool()>& done,
                       const std::function<bool()>& interrupted);

// A move against the running processes: its request goes out lead_us from now, truth not
// recorded (the running stage publishes none). Returns nullopt when interrupted first.
std::optional<MoveResult> run_live_move(lcm::LCM& lcm, MoveJob job, int64_t lead_us,
                                        const MoveClient::Progress& progress,
                                        const std::function<bool()>& interrupted);

}  // namespace rrr::system
