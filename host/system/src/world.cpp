#include "rrr/system/world.hpp"

#include <stdexcept>

#include "rrr/convert/convert.hpp"

namespace rrr::system {

World::World(const WorldParams& p) : lcm_(p.lcm_url) {
  if (!lcm_.good()) throw std::runtime_error("cannot open LCM at " + p.lcm_url);
  stage_ = std::make_unique<sim::StageNode>(lcm_, p.stage);
  vision_ = std::make_unique<vision_service::VisionNode>(lcm_, p.vision);
  if (p.firmware_elf.empty()) {
    core::ServiceConfig cfg = core::default_service_config(convert::to_fixed(load_model(p.controller_boot_model)));
    for (core::ControllerParams* cp : {&cfg.fuzzy_params, &cfg.pi_params}) {
      if (p.correction_form) cp->form = *p.correction_form;
      if (p.pi_period_ms) cp->pi_period_ms = *p.pi_period_ms;
      if (p.approach_overtravel_bam) cp->approach_overtravel_bam = *p.approach_overtravel_bam;
      if (p.no_progress_limit) cp->no_progress_limit = *p.no_progress_limit;
    }
    if (p.fuzzy_ki0) {
      for (core::AxisGains& a : cfg.fuzzy_params.axis) a.ki0 = core::Q16::from_int(*p.fuzzy_ki0);
    }
    controller_ = std::make_unique<controller::ControllerNode>(lcm_, cfg);
    return;
  }
  if (p.correction_form || p.pi_period_ms || p.fuzzy_ki0 || p.approach_overtravel_bam || p.no_progress_limit) {
    throw std::invalid_argument("the correction form, the PI period, Ki0, the approach overtravel and the no-progress "
                                "limit are simulation study switches of the x86 controller; the firmware keeps its "
                                "defaults");
  }
  if (p.controller_boot_model != "theoretical") {
    throw std::invalid_argument("the firmware's flash holds the theoretical model, not '" + p.controller_boot_model +
                                "' (send another on RRR_MODEL)");
  }
  bridge::FirmwareOptions fo;
  fo.elf = p.firmware_elf;
  fo.qemu = p.qemu;
  fo.log_path = p.firmware_log;
  fo.bridge.lockstep = true;
  firmware_ = std::make_unique<bridge::FirmwareController>(lcm_, fo);
}

controller::ControllerNode& World::controller() {
  if (!controller_) throw std::logic_error("World::controller(): the firmware is this world's controller");
  return *controller_;
}

MoveResult World::run(const MoveJob& job, const std::vector<runtime::Node*>& also,
                      const MoveClient::Progress& progress) {
  MoveJob j = job;
  j.start_us += t_us_;
  MoveDriver driver(lcm_, j, progress);
  std::vector<runtime::Node*> nodes = {&driver};
  nodes.insert(nodes.end(), also.begin(), also.end());
  run_until(nodes, j.start_us + j.timeout_us + 1000000, [&] { return driver.done(); });
  return driver.result();
}

void World::run_until(const std::vector<runtime::Node*>& added, int64_t duration_us,
                      const std::function<bool()>& until) {
  // Fixed order every tick; each node sees only what was published at earlier ticks, so the
  // order does not change the result (and the multi-process run gives the same one).
  runtime::Node* controller = controller_ ? static_cast<runtime::Node*>(controller_.get()) : firmware_.get();
  std::vector<runtime::Node*> nodes = {stage_.get(), vision_.get(), controller};
  nodes.insert(nodes.end(), added.begin(), added.end());
  t_us_ = runtime::run_lockstep(lcm_, nodes, t_us_, t_us_ + duration_us, [&](int64_t) { return until(); });
}

}  // namespace rrr::system
