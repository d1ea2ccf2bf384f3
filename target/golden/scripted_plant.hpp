// A scripted, integer-only stand-in for the stage and its camera, for the golden scenarios and
// the controller tests: drives that follow the setpoints with a lag, a stage that ends up at the
// commanded pose plus a pose-dependent error (what a wrong control model does), and a camera
// that exposes a frame every period and delivers it after a latency. Scripted faults: a camera
// blackout window and extra delivery delay (stale frames). Not a physical model: the simulator
// with the real geometry lives on the host.
#pragma once

#include <cstdint>

#include "rrr/core/controller.hpp"

namespace rrr::golden {

struct PlantScript {
  core::PoseFx bias{150000, -120000, 20000};  // stage error at home: nm, nm, bam
  int32_t slope_ppm = 2000;                    // error grows with distance from home: ppm
  int32_t noise_nm = 800;                      // camera noise, +-, uniform (LCG)
  int32_t noise_bam = 3000;
  uint32_t seed = 12345u;                      // of the noise LCG
  int lag_shift = 3;                           // encoders close 1/8 of the gap per step
  int32_t still_bam = 1024;                    // platform at rest once every gap is below
  uint64_t frame_period_us = 33333;            // 30 fps
  uint64_t latency_us = 20000;                 // exposure to delivery
  uint64_t blackout_from_us = 0, blackout_until_us = 0;  // no frames delivered in [from, until)
  uint64_t extra_delay_from_us = 0, extra_delay_until_us = 0, extra_delay_us = 0;
};

struct ScriptedPlant {
  PlantScript script{};
  core::Joints encoder{};
  core::PoseFx realized{};           // where the platform is
  uint32_t lcg = 12345u;
  uint64_t next_exposure_us = 0;
  bool frame_pending = false;
  core::Measurement pending{};
  uint64_t pending_delivery_us = 0;
};

// Advances the plant to time t given the controller's last outputs, and fills the encoder and
// measurement fields of the next inputs.
void plant_step(ScriptedPlant& p, const core::Outputs& out, uint64_t t_us, core::Inputs& next) noexcept;

}  // namespace rrr::golden
