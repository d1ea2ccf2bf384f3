// The paper's experiment (section 4.2): from home to each test point, with each control model
// and each controller, counting adjustments until |e_x|, |e_y| < 10 um. Every run is a fresh
// simulated system in lockstep (the stage starts at home with the same true geometry), so
// runs are independent and may run in parallel without changing any result.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "rrr/system/world.hpp"
#include "rrr/workspace.hpp"

namespace rrr::system {

struct ExperimentRun {
  std::string controller;   // "fuzzy-pi" or "pi"
  std::string model;        // control model name
  TestPoint point{};
};

struct ExperimentRecord {
  ExperimentRun run;
  MoveResult result;
};

struct ExperimentParams {
  std::vector<std::string> controllers = {"fuzzy-pi", "pi"};
  std::vector<std::string> models;          // empty: all five
  std::string points = "paper";
  std::vector<int> point_ids;               // only these points of the set (empty: all of them)
  // Control models given whole (a calibration's result with its play changed, say), used for
  // the runs whose model name is theirs; any other name is load_model()'s.
  std::vector<StageModel> given_models;
  WorldParams world{};                      // world.firmware_elf: the firmware is the controller
  int16_t max_adjustments = 50;
  double tolerance_xy_mm = 0.01;            // the request's tolerances (phi 0: 10 um / h)
  double tolerance_phi_rad = 0;
  int threads = 2;
  // Keep the whole truth trajectory for these (point, model) pairs (the paper's Figs. 19, 20).
  std::vector<std::pair<int, std::string>> trajectories = {{4, "modified-1"}};
};

std::vector<ExperimentRun> plan_runs(const ExperimentParams& p);

// Runs every planned run; `progress(done, total, record)` after each (from the calling
// thread's view: calls are serialised). Records come back in plan order.
std::vector<ExperimentRecord> run_experiment(
    const ExperimentParams& p,
    const std::function<void(int, int, const ExperimentRecord&)>& progress = {});

int8_t controller_code(const std::string& name);  // throws std::invalid_argument

// results.csv: one line per run, with the header docs/experiment.md documents.
std::string results_csv_header();
std::string results_csv_row(const ExperimentRecord& r);

}  // namespace rrr::system
