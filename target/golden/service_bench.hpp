// The plant and camera the controller service is run against tick by tick, without processes,
// by the golden scenarios (x86 and the Cortex-M4 image) and by the service's tests: an ideal
// drive that follows every enabled setpoint exactly (and holds where it stands while disabled),
// and a camera that sees the commanded pose plus a constant model error, one frame a period.
// Integer-only, allocation-free, no I/O: it must build into the MCU image unchanged.
#pragma once

#include <cstddef>
#include <cstdint>

#include "rrr/core/service.hpp"

namespace rrr::golden {

struct ServiceBench {
  // The scene, set by the caller; `cfg` before bench_start.
  core::ServiceConfig cfg{};
  int64_t bias_x_nm = 0, bias_y_nm = 0;  // the model error the camera sees, stage frame
  int32_t bias_phi_nrad = 0;
  int64_t camera_period_us = 33333;
  int64_t capture_delay_us = 3000;       // capture to arrival (exposure, transfer, measurement)
  int32_t sigma_nm = 0;                  // the pose's stated sigma, x and y
  int64_t processing_us = 0;             // the pose's stated capture-to-publication time
  int64_t encoder_boot_id = 1;
  bool drives_on = true;                 // false: no reading from the drives this tick
  bool camera_on = true;                 // false: no frame this tick (none is due later for it)

  // The run, kept by the bench.
  core::ServiceState st{};
  core::Joints joints{};                 // where the drives stand
  int64_t enc_seq = 0, pose_seq = 0;
  int64_t next_frame_us = 0;
  int64_t max_step_bam = 0;              // the largest setpoint step a drive was given
};

// Starts the service with `b.cfg` and the drives at the home pose's joint angles; clears the
// run's counters (the scene's settings stay).
void bench_start(ServiceBench& b) noexcept;

// One tick at `t_us`: the drives' reading (stamped 1 ms before the tick) when they are on, a
// camera frame when one is due, then `extra`'s messages after them, into service_tick; then the
// drive follows an enabled setpoint. `encoders` and `poses` are the caller's room for the tick's
// messages: at least 1 + extra.n_encoders and 1 + extra.n_poses of them.
core::ServiceOutputs bench_tick(ServiceBench& b, int64_t t_us, const core::TickMessages& extra,
                                core::msg::EncoderFeedback* encoders, core::msg::PoseMeasurement* poses) noexcept;

}  // namespace rrr::golden
