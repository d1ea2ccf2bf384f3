// rrr-stage: the simulated stage (drives, encoders, true mechanism, camera scene) as a process.
#include <iostream>

#include <CLI/CLI.hpp>

#include "app_common.hpp"
#include "rrr/runtime/realtime.hpp"
#include "rrr/sim/drive_faults.hpp"
#include "rrr/sim/stage_node.hpp"
#include "rrr/sim/truth_options.hpp"

int main(int argc, char** argv) {
  CLI::App app{"rrr-stage: the simulated 3-RRR stage on LCM"};
  rrr::apps::CommonOptions common;
  rrr::apps::add_common_options(app, common, rrr::apps::kStageRealtime);
  rrr::sim::StageNodeParams p;
  rrr::sim::StageTruthOptions truth;
  rrr::sim::add_stage_truth_options(app, truth);
  app.add_option("--camera-period-us", p.camera_period_us, "Camera frame period")->capture_default_str();
  p.boot_id = 0;
  app.add_option("--boot-id", p.boot_id,
                 "Identifies this start in the feedback (0: the start's wall-clock time in us on the real "
                 "clock, 1 in lockstep; a restart must change it: docs/drives.md)")
      ->capture_default_str();
  rrr::sim::add_drive_fault_option(app, p.fault);
  namespace ch = rrr::channels;
  rrr::apps::ReadyInfo ready{{ch::kServo}, {ch::kEncoder, ch::kSimTruth, ch::kSimScene}, {}};
  return rrr::apps::run_app(app, argc, argv, common, ready, [&](lcm::LCM& lcm) {
    // The plant advances one tick period per tick: at --period-us 500 it integrates 0.5 ms steps,
    // so simulated time keeps pace with the wall clock at any servo rate.
    p.plant = rrr::sim::plant_params(truth);
    p.plant.servo_period_s = static_cast<double>(common.period_us) * 1e-6;
    if (p.boot_id == 0) p.boot_id = common.lockstep ? 1 : rrr::runtime::wall_clock_us();
    auto node = std::make_unique<rrr::sim::StageNode>(lcm, p);
    ready.what = "camera every " + std::to_string(p.camera_period_us) + " us, boot id " + std::to_string(node->boot_id());
    if (p.fault != rrr::sim::DriveFault::none) {
      ready.what += std::string(", fault injected for testing the drive check: ") + rrr::sim::drive_fault_name(p.fault);
    }
    return node;
  });
}
