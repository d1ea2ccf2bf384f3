// The whole simulated system in one process: stage, vision service, controller and a move
// driver on one LCM instance (memq:// by default), run in lockstep. The experiment and the
// tests use it; the same nodes run as separate processes for the loopback tests and the demo.
// The controller is the x86 core, or (WorldParams::firmware_elf) the firmware image under QEMU
// behind a serial bridge, in lockstep with instruction-counted time: the same moves give the
// same results either way.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "rrr/bridge/bridge_node.hpp"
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
  // The controller as firmware: rrr_mcu_firmware.elf under QEMU ("": the x86 core). Its flash
  // holds the theoretical model, so controller_boot_model must be "theoretical".
  std::string firmware_elf;
  std::string qemu = "qemu-system-arm";
  std::string firmware_log;  // QEMU's and the firmware's own output ("": none)
  // Simulation study switches (docs/pi_adjustments.md), for both controllers of the x86 core:
  // the correction form of eq. (13) and its sampling period T in ms. Unset: the core's defaults
  // (incremental, 1 ms). Not on the wire: the firmware keeps its defaults, so with firmware_elf
  // they must stay unset (the World refuses them).
  std::optional<core::CorrectionForm> correction_form;
  std::optional<int32_t> pi_period_ms;
  std::optional<int16_t> fuzzy_ki0;  // the fuzzy-PI's base integral gain Ki0 (unset: the core's 0)
  // The unidirectional final approach's overtravel (0: corrections straight to their goal, as
  // before it) and the no-progress limit (0: never ends early), both controllers; unset: the
  // core's defaults. For comparisons with the behaviour they replace.
  std::optional<int32_t> approach_overtravel_bam;
  std::optional<uint16_t> no_progress_limit;
};

class World {
 public:
  explicit World(const WorldParams& p);
  // Runs one move to completion (or its time-out) in lockstep; returns the driver's result.
  // `also` tick after the driver (another sender on the bus, a recorder); `progress` as the
  // move client's.
  MoveResult run(const MoveJob& job, const std::vector<runtime::Node*>& also = {},
                 const MoveClient::Progress& progress = {});
  // Runs the world with `nodes` added until `until()` or for at most duration_us; the clock
  // goes on from where the last run left it.
  void run_until(const std::vector<runtime::Node*>& nodes, int64_t duration_us, const std::function<bool()>& until);

  lcm::LCM& lcm() { return lcm_; }
  sim::StageNode& stage() { return *stage_; }
  vision_service::VisionNode& vision() { return *vision_; }
  // The x86 controller; throws std::logic_error when the firmware is the controller.
  controller::ControllerNode& controller();
  // The firmware controller (QEMU and its bridge); nullptr when the x86 core is the controller.
  bridge::FirmwareController* firmware() { return firmware_.get(); }
  int64_t now_us() const { return t_us_; }

 private:
  lcm::LCM lcm_;
  std::unique_ptr<sim::StageNode> stage_;
  std::unique_ptr<vision_service::VisionNode> vision_;
  std::unique_ptr<controller::ControllerNode> controller_;
  std::unique_ptr<bridge::FirmwareController> firmware_;
  int64_t t_us_ = 0;
};

}  // namespace rrr::system
