#include "rrr/system/live_move.hpp"

#include "rrr/runtime/realtime.hpp"

namespace rrr::system {

bool run_on_wall_clock(lcm::LCM& lcm, const std::vector<runtime::Node*>& nodes, const std::function<bool()>& done,
                       const std::function<bool()>& interrupted) {
  while (!done()) {
    if (interrupted()) return false;
    lcm.handleTimeout(10);
    const int64_t now = runtime::wall_clock_us();
    for (runtime::Node* n : nodes) n->tick(now);
  }
  return true;
}

std::optional<MoveResult> run_live_move(lcm::LCM& lcm, MoveJob job, int64_t lead_us,
                                        const MoveClient::Progress& progress,
                                        const std::function<bool()>& interrupted) {
  job.start_us = runtime::wall_clock_us() + lead_us;
  job.trajectory_period_us = 0;
  MoveClient client(lcm, std::move(job), progress);
  if (!run_on_wall_clock(lcm, {&client}, [&] { return client.done(); }, interrupted)) return std::nullopt;
  return client.result();
}

}  // namespace rrr::system
