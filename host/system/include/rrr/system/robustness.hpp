// The robustness map: how the correction cycle converges when the control model is wrong about
// the stage in the ways a stage in service makes it wrong: the drives' play (the model's and
// the stage's, each independently, a gearhead adjusted after calibration), and the geometry or
// the encoder zeros changed after identification (a sibling stage, re-homing, thermal growth).
// Each cell is the paper's experiment (every point, both controllers) on a fresh simulated
// stage; it only runs experiments and counts, never changes a controller.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "rrr/sim/stage_plant.hpp"
#include "rrr/stage_model.hpp"
#include "rrr/system/experiment.hpp"

namespace rrr::system {

// A stage the model is used on: the simulated truth with its own flaws; its drives' play is
// the cell's (PlantParams::drive.backlash_rad is replaced).
struct StageVariant {
  std::string name;
  sim::PlantParams plant{};
};

inline constexpr double kIdentifiedPlay = -1;

struct RobustnessParams {
  StageModel model;                       // the identified model; its play is the cell's
  std::vector<StageVariant> variants;
  // The play the model says each drive has; kIdentifiedPlay: the model's own, per drive.
  std::vector<double> model_play_rad;
  std::vector<double> stage_play_rad;     // the play each drive of the stage has
  // Controllers, points, threads, adjustments, tolerances and the world (firmware, switches);
  // its models and the stage's plant are set per cell.
  ExperimentParams experiment{};
  int max_adjustments_bound = 3;          // the fuzzy-PI's bound a cell must meet
};

struct RobustnessCell {
  std::string variant;
  double model_play_rad = 0, stage_play_rad = 0;  // model: kIdentifiedPlay for the model's own
  std::string controller;
  int runs = 0, converged = 0, max_adjustments = 0;
  double mean_adjustments = 0;
  double worst_first_move_um = 0;         // |truth - target| after the first movement
  double worst_final_um = 0;              // max |final error| in x or y by the truth
  int no_progress = 0;                    // runs that ended early: the corrections stopped helping
  // Every run converged, and (fuzzy-PI) within the bound.
  bool meets(int bound) const;
};

// Cells in the order variant, model play, stage play, controller. `progress(done, total, cells,
// records)` after each (variant, model play, stage play), with that cell's controllers and its
// experiment's records.
using RobustnessProgress =
    std::function<void(int, int, const std::vector<RobustnessCell>&, const std::vector<ExperimentRecord>&)>;
std::vector<RobustnessCell> run_robustness(const RobustnessParams& p, const RobustnessProgress& progress = {});

std::string robustness_csv_header();
std::string robustness_csv_row(const RobustnessCell& c, int bound);
// Every run of a cell: the cell's variant and plays, then results_csv_row's columns.
std::string robustness_runs_csv_header();
std::string robustness_runs_csv_row(const RobustnessCell& cell, const ExperimentRecord& r);

}  // namespace rrr::system
