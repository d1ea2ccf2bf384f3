// rrr-controller: the control core of target/ (the MCU image's sources) as an x86 process.
// --period-us changes the servo rate safely: it is the service's servo period
// (ServiceConfig::servo_period_us), so the core tells a stall from a normal tick by it; the core
// samples its profile, settling and watchdogs by the time it is given, not by counting steps,
// and its PI period T (pi_period_ms) is a tuning constant applied once per evaluation of a
// measurement, not per servo step, so the correction loop is the same at 200 Hz, 1 kHz and 2 kHz.
#include <iostream>

#include <CLI/CLI.hpp>

#include "app_common.hpp"
#include "rrr/bridge/bridge_node.hpp"
#include "rrr/controller/controller_node.hpp"
#include "rrr/convert/convert.hpp"

int main(int argc, char** argv) {
  CLI::App app{"rrr-controller: the 3-RRR controller core on LCM"};
  rrr::apps::CommonOptions common;
  rrr::apps::add_common_options(app, common, rrr::apps::kControllerRealtime);
  std::string model = "theoretical";
  int64_t boot_id = 1;
  app.add_option("--model", model, "Initial control model (until one arrives on RRR_MODEL)")
      ->capture_default_str();
  app.add_option("--boot-id", boot_id, "Identifies this start in the status")->capture_default_str();
  // --firmware: the same controller as the Cortex-M4 image under QEMU behind a serial bridge
  // (rrr-serial-bridge --firmware), in place of the x86 core; the same channels on LCM.
  std::string firmware, qemu = "qemu-system-arm", qemu_log;
  app.add_option("--firmware", firmware, "Run the controller firmware (rrr_mcu_firmware.elf) under QEMU instead");
  app.add_option("--qemu", qemu, "QEMU binary for --firmware")->capture_default_str();
  app.add_option("--qemu-log", qemu_log, "With --firmware: QEMU's and the firmware's own output to this file");
  namespace ch = rrr::channels;
  rrr::apps::ReadyInfo ready{{ch::kEncoder, ch::kPose, ch::kMove, ch::kModel}, {ch::kServo, ch::kStatus}, {}};
  return rrr::apps::run_app(app, argc, argv, common, ready, [&](lcm::LCM& lcm) -> std::unique_ptr<rrr::runtime::Node> {
    if (!firmware.empty()) {
      if (model != "theoretical") {
        throw std::runtime_error("--model " + model + " with --firmware: the firmware's flash holds the theoretical "
                                 "model; send another on RRR_MODEL");
      }
      rrr::bridge::FirmwareOptions fo;
      fo.elf = firmware;
      fo.qemu = qemu;
      fo.boot_id = boot_id;
      fo.period_us = static_cast<uint32_t>(common.period_us);  // the firmware's servo tick as well
      fo.log_path = qemu_log;
      fo.bridge.lockstep = common.lockstep;
      // QEMU is the MCU, not a part of this process: it starts under SCHED_OTHER, not under this
      // process's SCHED_FIFO, where an emulator that keeps a core busy would starve the stage.
      rrr::runtime::OrdinarySchedulingScope ordinary;
      auto node = std::make_unique<rrr::bridge::FirmwareController>(lcm, fo);
      ready.out.push_back(rrr::bridge::kChannelBridgeStatus);
      ready.what = "firmware " + firmware + " under " + qemu + " (its flash's theoretical model)";
      return node;
    }
    const rrr::StageModel m = rrr::load_model(model);
    auto p = rrr::core::default_service_config(rrr::convert::to_fixed(m));
    p.boot_id = boot_id;
    p.servo_period_us = static_cast<uint32_t>(common.period_us);  // the core's period is the clock's
    ready.what = "model " + m.name + (m.name == model ? "" : " (" + model + ")");
    return std::make_unique<rrr::controller::ControllerNode>(lcm, p);
  });
}
