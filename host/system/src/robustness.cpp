#include "rrr/system/robustness.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "rrr_msgs/controller_status_t.hpp"

namespace rrr::system {

bool RobustnessCell::meets(int bound) const {
  return runs > 0 && converged == runs && (controller != "fuzzy-pi" || max_adjustments <= bound);
}

namespace {

// The cell's model: the identified one, every drive's play replaced, under a name of its own
// (the experiment's records and model lookup go by name).
StageModel with_play(const StageModel& m, double play_rad) {
  if (play_rad == kIdentifiedPlay) return m;
  StageModel out = m;
  for (Chain& c : out.chains) c.backlash_rad = play_rad;
  char name[64];
  std::snprintf(name, sizeof name, "%s@play%.0furad", m.name.c_str(), play_rad * 1e6);
  out.name = name;
  return out;
}

RobustnessCell summarise(const std::vector<ExperimentRecord>& records, const std::string& controller) {
  RobustnessCell c;
  c.controller = controller;
  double sum = 0;
  for (const ExperimentRecord& r : records) {
    if (r.run.controller != controller) continue;
    const MoveResult& m = r.result;
    ++c.runs;
    c.converged += m.converged ? 1 : 0;
    c.max_adjustments = std::max(c.max_adjustments, m.adjustments);
    sum += m.adjustments;
    c.worst_first_move_um = std::max(c.worst_first_move_um, m.first_move_error_um);
    c.worst_final_um = std::max({c.worst_final_um, std::abs(m.final_error_x_um), std::abs(m.final_error_y_um)});
    c.no_progress += m.reason == rrr_msgs::controller_status_t::REASON_NO_PROGRESS ? 1 : 0;
  }
  c.mean_adjustments = c.runs > 0 ? sum / c.runs : 0;
  return c;
}

}  // namespace

std::vector<RobustnessCell> run_robustness(const RobustnessParams& p, const RobustnessProgress& progress) {
  if (p.variants.empty() || p.model_play_rad.empty() || p.stage_play_rad.empty()) {
    throw std::invalid_argument("robustness map: no stage variant, model play or stage play to run");
  }
  for (double v : p.model_play_rad) {
    if (!(v >= 0) && v != kIdentifiedPlay) {
      throw std::invalid_argument("robustness map: a model play is negative or not a number");
    }
  }
  for (double v : p.stage_play_rad) {
    if (!(v >= 0)) throw std::invalid_argument("robustness map: a stage play is negative or not a number");
  }
  const int total = static_cast<int>(p.variants.size() * p.model_play_rad.size() * p.stage_play_rad.size());
  std::vector<RobustnessCell> cells;
  int done = 0;
  for (const StageVariant& v : p.variants) {
    for (double model_play : p.model_play_rad) {
      for (double stage_play : p.stage_play_rad) {
        ExperimentParams e = p.experiment;
        const StageModel m = with_play(p.model, model_play);
        e.given_models = {m};
        e.models = {m.name};
        e.world.stage.plant = v.plant;
        e.world.stage.plant.drive.backlash_rad = stage_play;
        const std::vector<ExperimentRecord> records = run_experiment(e);
        std::vector<RobustnessCell> these;
        for (const std::string& controller : e.controllers) {
          RobustnessCell c = summarise(records, controller);
          c.variant = v.name;
          c.model_play_rad = model_play;
          c.stage_play_rad = stage_play;
          these.push_back(c);
        }
        cells.insert(cells.end(), these.begin(), these.end());
        ++done;
        if (progress) progress(done, total, these, records);
      }
    }
  }
  return cells;
}

std::string robustness_csv_header() {
  return "variant,model_play_urad,stage_play_urad,controller,runs,converged,mean_adjustments,max_adjustments,"
         "no_progress,worst_first_move_um,worst_final_um,meets_bound";
}

namespace {

// "variant,model_play_urad,stage_play_urad": the model's own play is written "identified".
std::string cell_columns(const RobustnessCell& c) {
  char buf[160];
  if (c.model_play_rad == kIdentifiedPlay) {
    std::snprintf(buf, sizeof buf, "%s,identified,%.1f", c.variant.c_str(), c.stage_play_rad * 1e6);
  } else {
    std::snprintf(buf, sizeof buf, "%s,%.1f,%.1f", c.variant.c_str(), c.model_play_rad * 1e6, c.stage_play_rad * 1e6);
  }
  return buf;
}

}  // namespace

std::string robustness_runs_csv_header() { return "variant,model_play_urad,stage_play_urad," + results_csv_header(); }

std::string robustness_runs_csv_row(const RobustnessCell& cell, const ExperimentRecord& r) {
  return cell_columns(cell) + "," + results_csv_row(r);
}

std::string robustness_csv_row(const RobustnessCell& c, int bound) {
  char buf[320];
  std::snprintf(buf, sizeof buf, "%s,%s,%d,%d,%.3f,%d,%d,%.3f,%.3f,%d", cell_columns(c).c_str(), c.controller.c_str(),
                c.runs, c.converged, c.mean_adjustments, c.max_adjustments, c.no_progress, c.worst_first_move_um, c.worst_final_um,
                c.meets(bound) ? 1 : 0);
  return buf;
}

}  // namespace rrr::system
