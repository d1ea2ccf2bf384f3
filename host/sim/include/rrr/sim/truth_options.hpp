// The simulated stage's truth from the command line: one set of options, shared by rrr-stage,
// rrr experiment and rrr calibrate kinematics --sim, so that every tool builds the same flawed
// stage from the same words. It only turns options into PlantParams; it never runs the plant.
#pragma once

#include <cstdint>
#include <string>

#include "rrr/sim/stage_plant.hpp"

namespace CLI {
class App;
}

namespace rrr::sim {

// Every flaw size is >= 0 and finite; --flaw-scale multiplies all of them (0: the truth model
// exactly, rigid, without play, drift or friction). Defaults are the simulated stage's (the
// geometric ones as before this header existed; the non-geometric additions off).
// Typical orders of magnitude on a real stage of this kind, as catalogues state them for the
// classes of parts named (none measured on the paper's stage, whose paper names no transmission):
//   link lengths 10-50 um machining tolerance, joint positions 0.1-0.5 mrad; encoder zero
//   (homing) 0.1 mrad; gear backlash 1-3 arcmin (0.3-0.9 mrad) for precision planetary heads,
//   < 1 arcmin (< 0.3 mrad) for harmonic drives, none for a direct drive (the default 4 urad is
//   nearly none); passive joint clearance 1-5 um with precision bearings; thermal growth of
//   steel 11.5 ppm/K, so a few ppm/h while the stage warms up; a drive train's first resonance
//   at 100-300 Hz (compliance 2.8e-7 to 2.5e-6 s^2). A dead band above the controller's settle
//   tolerance (4 encoder counts, 1.5 urad) makes every move end in a settle time-out: this
//   drive has no integral action to push through its friction.
struct StageTruthOptions {
  std::string truth_model = "theoretical";  // NAME or FILE (load_model): the geometry flaws deviate from
  uint64_t flaw_seed = 1;                   // seeds every random flaw (and the camera's noise)
  double link_sigma_mm = 0.05;              // 1 sigma of each a, b, h, d
  double joint_sigma_rad = 2e-4;            // 1 sigma of each alpha, beta (joint positions)
  double zero_offset_sigma_rad = 2e-4;      // 1 sigma of each encoder zero offset
  double backlash_rad = 4e-6;               // total play between motor and drive rod
  double drift_ppm_per_hour = 5.0;          // growth of every length with time (thermal)
  double joint_clearance_mm = 0.0;          // play of each follower rod's length B_i C_i: +-this
  double dead_band_rad = 0.0;               // a drive at rest moves only for a larger error (stiction)
  double compliance_s2 = 0.0;               // drive rod wind-up per drive torque (rad per rad/s^2)
  double rehome_shift_rad = 0.0;            // every encoder zero moved since identification (+ - +)
  double growth_ppm = 0.0;                  // every length grown since identification
  double flaw_scale = 1.0;                  // multiplies every flaw size above
};

// Adds --truth-model, --flaw-seed, --link-sigma-mm, --joint-sigma-rad, --zero-offset-sigma-rad,
// --backlash-rad, --drift-ppm-per-hour, --joint-clearance-mm, --dead-band-rad, --compliance-s2,
// --rehome-shift-rad, --growth-ppm and --flaw-scale to `app`, bound to `o`, each refusing a
// negative or non-finite value (and --truth-model a model that does not load) with a parse error
// naming the option.
void add_stage_truth_options(CLI::App& app, StageTruthOptions& o);

// The plant's parameters for these options (servo period left at its default). Throws
// std::invalid_argument naming the option for a bad value, and for a truth model that does not
// load (the ModelError's text after the option's name).
PlantParams plant_params(const StageTruthOptions& o);

// The options that differ from the defaults, as command-line words with a leading space
// (" --flaw-seed 7 --flaw-scale 10"; "" for the defaults): for records of a run's command.
std::string stage_truth_args(const StageTruthOptions& o);

}  // namespace rrr::sim
