// Golden scenarios: a fixed set of runs of the core (IK over a grid for all five models, the
// fuzzy surfaces, whole correction cycles against the scripted plant, and extreme inputs) that
// print integer results. The x86 build and the Cortex-M4 image under QEMU run this same code;
// ctest compares their output byte for byte.
#pragma once

#include <cstdint>

#include "rrr/core/controller.hpp"
#include "scripted_plant.hpp"
#include "text.hpp"

namespace rrr::golden {

struct CycleSetup {
  core::ModelFx control_model{};
  core::ControllerParams params{};
  bool use_default_params = true;      // params = default_params(model) with golden speeds
  PlantScript script{};
  core::PoseFx target{};
  uint32_t servo_period_us = core::kDefaultServoPeriodUs;  // the plant's step, and the period step() is told
  uint64_t max_time_us = 30000000;
  uint64_t stop_at_us = 0;             // 0: never
  const core::ModelFx* model_at = nullptr;  // offered as new_model at model_at_us
  uint64_t model_at_us = 0;
};

struct CycleResult {
  core::Outputs last{};
  uint64_t steps = 0;
  uint64_t t_end_us = 0;
  uint64_t setpoint_hash = 0;          // FNV-1a over every setpoint of every step
  uint32_t halts = 0;                  // watchdog halts (rising edges)
  core::ReplaceStatus model_update = core::ReplaceStatus::none;
  core::ModelStatus model_status = core::ModelStatus::ok;
  bool prepared = false;               // the control model passed prepare_model
};

// The golden parameter set: defaults for the model, joints at 60 deg/s and 300 deg/s^2, and a
// measurement time-out of 250 ms.
core::ControllerParams golden_params(const core::PreparedModel& model) noexcept;

// One whole cycle from home to setup.target. `state` is caller-owned scratch.
CycleResult run_cycle(const CycleSetup& setup, core::ControllerState& state) noexcept;

// All scenarios; returns the number of lines written.
int run_golden(const Sink& sink) noexcept;

}  // namespace rrr::golden
