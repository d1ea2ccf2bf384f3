#include "rrr/system/experiment.hpp"

#include <atomic>
#include <cstdio>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "rrr_msgs/move_request_t.hpp"

namespace rrr::system {

int8_t controller_code(const std::string& name) {
  if (name == "fuzzy-pi") return rrr_msgs::move_request_t::CONTROLLER_FUZZY_PI;
  if (name == "pi") return rrr_msgs::move_request_t::CONTROLLER_PI;
  throw std::invalid_argument("unknown controller '" + name + "' (known: fuzzy-pi, pi)");
}

std::vector<ExperimentRun> plan_runs(const ExperimentParams& p) {
  const std::vector<std::string> models = p.models.empty() ? builtin_model_names() : p.models;
  std::vector<TestPoint> points = point_set(p.points);
  if (!p.point_ids.empty()) {
    std::vector<TestPoint> picked;
    for (int id : p.point_ids) {
      bool found = false;
      for (const auto& tp : points) {
        if (tp.number == id) {
          picked.push_back(tp);
          found = true;
        }
      }
      if (!found) {
        throw std::invalid_argument("no point " + std::to_string(id) + " in point set '" + p.points + "' (1.." +
                                    std::to_string(points.size()) + ")");
      }
    }
    points = picked;
  }
  std::vector<ExperimentRun> runs;
  for (const auto& c : p.controllers) {
    controller_code(c);
    for (const auto& m : models) {
      for (const auto& tp : points) runs.push_back({c, m, tp});
    }
  }
  return runs;
}

std::vector<ExperimentRecord> run_experiment(
    const ExperimentParams& p, const std::function<void(int, int, const ExperimentRecord&)>& progress) {
  const std::vector<ExperimentRun> runs = plan_runs(p);
  // Load every model once, up front, so a bad name fails before any run.
  std::vector<std::pair<std::string, StageModel>> models;
  for (const auto& r : runs) {
    bool have = false;
    for (const auto& m : models) have = have || m.first == r.model;
    for (const auto& g : p.given_models) {
      if (!have && g.name == r.model) {
        models.emplace_back(r.model, g);
        have = true;
      }
    }
    if (!have) models.emplace_back(r.model, load_model(r.model));
  }
  std::vector<ExperimentRecord> out(runs.size());
  std::atomic<std::size_t> next{0};
  std::mutex mu;
  int done = 0;
  std::exception_ptr failure;
  auto worker = [&] {
    try {
      for (std::size_t i = next++; i < runs.size(); i = next++) {
        const ExperimentRun& run = runs[i];
        MoveJob job;
        job.target = run.point.pose;
        job.controller = controller_code(run.controller);
        job.request_id = static_cast<int32_t>(i + 1);
        for (const auto& m : models) {
          if (m.first == run.model) job.model = m.second;
        }
        job.max_adjustments = p.max_adjustments;
        job.tolerance_xy_mm = p.tolerance_xy_mm;
        job.tolerance_phi_rad = p.tolerance_phi_rad;
        job.trajectory_period_us = 0;
        for (const auto& t : p.trajectories) {
          if (t.first == run.point.number && t.second == run.model) job.trajectory_period_us = 2000;
        }
        World world(p.world);
        ExperimentRecord rec{run, world.run(job)};
        std::lock_guard<std::mutex> lock(mu);
        out[i] = std::move(rec);
        ++done;
        if (progress) progress(done, static_cast<int>(runs.size()), out[i]);
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mu);
      if (!failure) failure = std::current_exception();
      next = runs.size();
    }
  };
  const int n = std::max(1, p.threads);
  std::vector<std::thread> pool;
  for (int k = 1; k < n; ++k) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  return out;
}

std::string results_csv_header() {
  return "controller,model,point,x_mm,y_mm,first_move_error_um,adjustments,final_error_x_um,"
         "final_error_y_um,final_error_phi_urad,measured_error_x_um,measured_error_y_um,converged,"
         "sim_time_s";
}

std::string results_csv_row(const ExperimentRecord& r) {
  char buf[512];
  const MoveResult& m = r.result;
  std::snprintf(buf, sizeof buf, "%s,%s,%d,%.3f,%.3f,%.3f,%d,%.4f,%.4f,%.4f,%.4f,%.4f,%d,%.4f",
                r.run.controller.c_str(), r.run.model.c_str(), r.run.point.number,
                r.run.point.pose.x_mm, r.run.point.pose.y_mm, m.first_move_error_um, m.adjustments,
                m.final_error_x_um, m.final_error_y_um, m.final_error_phi_urad, m.measured_error_x_um,
                m.measured_error_y_um, m.converged ? 1 : 0, m.sim_time_s);
  return buf;
}

}  // namespace rrr::system
