// A move on the simulated system, as the experiment and the tests run it: the move client
// (move_client.hpp) and the truth recorder (truth_recorder.hpp) side by side, one result with
// both. A node, so the same driver runs in one process (memq://) or against the three processes
// (udpm, lockstep or real clock).
#pragma once

#include <lcm/lcm-cpp.hpp>

#include "rrr/runtime/node.hpp"
#include "rrr/system/move_client.hpp"
#include "rrr/system/truth_recorder.hpp"

namespace rrr::system {

class MoveDriver : public runtime::Node {
 public:
  // Throws std::invalid_argument as MoveClient does.
  MoveDriver(lcm::LCM& lcm, MoveJob job, MoveClient::Progress progress = {});
  const char* name() const override { return "driver"; }
  int8_t id() const override { return 0; }
  void tick(int64_t t_us) override;
  bool busy() const override { return !done(); }
  bool done() const { return client_.done(); }
  // The client's result as it stands; with the truth once the move is done.
  const MoveResult& result() const { return done() ? result_ : client_.result(); }

 private:
  TruthRecorder truth_;
  MoveClient client_;
  MoveResult result_;
};

}  // namespace rrr::system
