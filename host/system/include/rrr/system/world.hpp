// The whole simulated system in one process: stage, vision service, controller and a move
// driver on one LCM instance (memq:// by default), run in lockstep. The experiment and the
// tests use it; the same nodes run as separate processes for the loopback tests and the demo.
#pragma once

#include <memory>
#include <string>

#include <lcm/lcm-cpp.hpp>

#include "rrr/controller/controller_node.hpp"
#include "rrr/sim/stage_node.hpp"
#include "rrr/system/move_driver.hpp"
#include "rrr/vision_service/vision_node.hpp"

namespace rrr::system {

struct WorldParams {
  std::string lcm_url = "memq://";
  sim::StageNodeParams stage{};
  vision_service::VisionNodeParams vision = vision_service::default_sim_params();
  std::string controller_boot_model = "theoretical";  // in the controller's flash at start
};

class World {
 public:
  explicit World(const WorldParams& p);
  // Runs one move to completion (or its time-out) in lockstep; returns the driver's result.
  MoveResult run(const MoveJob& job);

  lcm::LCM& lcm() { return lcm_; }
  sim::StageNode& stage() { return *stage_; }
  vision_service::VisionNode& vision() { return *vision_; }
  controller::ControllerNode& controller() { return *controller_; }
  int64_t now_us() const { return t_us_; }

 private:
  lcm::LCM lcm_;
  std::unique_ptr<sim::StageNode> stage_;
  std::unique_ptr<vision_service::VisionNode> vision_;
  std::unique_ptr<controller::ControllerNode> controller_;
  int64_t t_us_ = 0;
};

}  // namespace rrr::system
