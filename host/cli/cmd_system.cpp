// rrr move | experiment: the running system from the host's side.
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include "cli_common.hpp"
#include "commands.hpp"
#include "rrr/runtime/channels.hpp"
#include "rrr/runtime/realtime.hpp"
#include "rrr/system/experiment.hpp"
#include "rrr/system/world.hpp"
#include "rrr_msgs/controller_status_t.hpp"

namespace rrr::cli {
namespace {

const char* state_name(int8_t s) {
  using S = rrr_msgs::controller_status_t;
  switch (s) {
    case S::STATE_IDLE: return "idle";
    case S::STATE_MOVING: return "moving";
    case S::STATE_SETTLING: return "settling";
    case S::STATE_MEASURING: return "measuring";
    case S::STATE_CONVERGED: return "converged";
    case S::STATE_FAILED: return "failed";
    case S::STATE_HOLD: return "hold";
  }
  return "?";
}

const char* reason_name(int8_t r) {
  using S = rrr_msgs::controller_status_t;
  switch (r) {
    case S::REASON_NONE: return "none";
    case S::REASON_CONVERGED: return "converged";
    case S::REASON_MAX_ADJUSTMENTS: return "maximum adjustments reached";
    case S::REASON_UNREACHABLE: return "target or correction unreachable";
    case S::REASON_SINGULAR: return "near a singularity";
    case S::REASON_MEASUREMENT_STALE: return "measurement stale";
    case S::REASON_NO_POSE: return "no measurement";
    case S::REASON_ABORTED: return "aborted";
    case S::REASON_FEEDBACK_LOST: return "drive feedback lost";
    case S::REASON_FOLLOWING_ERROR: return "a drive did not follow its setpoint";
    case S::REASON_SETTLE_TIMEOUT: return "the drives did not settle in time";
    case S::REASON_BAD_REQUEST: return "request refused";
  }
  return "?";
}

struct MoveOpts {
  std::vector<double> xyz;
  std::string controller = "fuzzy-pi";
  std::string model;
  bool sim = false;
  std::string lcm_url = channels::kDefaultUrl;
  int max_adjustments = 50;
  double timeout_s = 60;
};

void print_progress(const rrr_msgs::controller_status_t& s, bool final) {
  std::fprintf(stderr, "\r  %-9s adjustment %2d  error x %+9.2f um  y %+9.2f um  phi %+8.2f urad%s",
               state_name(s.state), s.adjustments, s.error_x_nm * 1e-3, s.error_y_nm * 1e-3,
               s.error_phi_nrad * 1e-3, final ? "\n" : "   ");
}

void report(const system::MoveResult& r, bool sim) {
  const auto& s = r.last_status;
  if (r.timed_out) throw std::runtime_error("no end of the move reported before the time-out");
  if (r.controller_restarted) std::cout << "result,controller restarted during the move\n";
  std::cout << "result," << (r.converged ? "converged" : "not converged") << "\n"
            << "reason," << reason_name(r.reason) << "\n"
            << "adjustments," << r.adjustments << "\n"
            << "measured_error_x_um," << r.measured_error_x_um << "\n"
            << "measured_error_y_um," << r.measured_error_y_um << "\n"
            << "measured_error_phi_urad," << s.error_phi_nrad * 1e-3 << "\n";
  if (sim) {
    std::cout << "true_error_x_um," << r.final_error_x_um << "\n"
              << "true_error_y_um," << r.final_error_y_um << "\n"
              << "true_error_phi_urad," << r.final_error_phi_urad << "\n"
              << "first_move_error_um," << r.first_move_error_um << "\n"
              << "sim_time_s," << r.sim_time_s << "\n";
  }
}

void run_move(const MoveOpts& o) {
  system::MoveJob job;
  job.target = Pose{o.xyz[0], o.xyz[1], o.xyz[2]};
  try {
    job.controller = system::controller_code(o.controller);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  if (!o.model.empty()) job.model = load_model(o.model);
  job.max_adjustments = static_cast<int16_t>(o.max_adjustments);
  job.timeout_us = static_cast<int64_t>(o.timeout_s * 1e6);
  // A fresh id per request, so the status of an earlier move is never taken for this one.
  job.request_id = static_cast<int32_t>((runtime::wall_clock_us() / 1000) % 2000000000) + 1;
  const IkResult ik = inverse_kinematics(job.model ? *job.model : load_model("theoretical"), job.target);
  if (ik.status == IkStatus::unreachable) {
    throw UsageError("target is outside the workspace: chain " + std::to_string(ik.chain) + " cannot reach it");
  }
  if (ik.status == IkStatus::singular) throw UsageError("target is too close to a singularity");
  std::fprintf(stderr, "move: to (%.3f mm, %.3f mm, %.6f rad) with %s\n", job.target.x_mm,
               job.target.y_mm, job.target.phi_rad, o.controller.c_str());
  if (o.sim) {
    system::World w(system::WorldParams{});
    const system::MoveResult r = w.run(job);
    if (!r.timed_out) print_progress(r.last_status, true);
    report(r, true);
    return;
  }
  // Against the running processes, on the wall clock.
  lcm::LCM lcm(o.lcm_url);
  if (!lcm.good()) throw std::runtime_error("cannot open LCM at " + o.lcm_url);
  const int64_t t0 = runtime::wall_clock_us();
  job.start_us = t0 + 100000;
  job.timeout_us = static_cast<int64_t>(o.timeout_s * 1e6);
  job.trajectory_period_us = 0;
  system::MoveDriver driver(lcm, job);
  runtime::install_stop_handlers();
  int64_t last_print = 0;
  while (!driver.done() && !runtime::stop_requested()) {
    lcm.handleTimeout(10);
    const int64_t now = runtime::wall_clock_us();
    driver.tick(now);
    if (now - last_print > 100000 && driver.result().last_status.utime != 0) {
      print_progress(driver.result().last_status, false);
      last_print = now;
    }
  }
  if (!driver.done()) throw std::runtime_error("interrupted");
  print_progress(driver.result().last_status, true);
  report(driver.result(), false);
}

struct ExperimentOpts {
  std::string controller = "both";
  std::string model = "all";
  std::string points = "paper";
  std::string out = "out/experiment";
  int threads = 2;
  int max_adjustments = 50;
  bool plots = true;
};

void mkdirs(const std::string& dir) {
  std::string cur;
  std::stringstream ss(dir);
  std::string part;
  if (!dir.empty() && dir[0] == '/') cur = "/";
  while (std::getline(ss, part, '/')) {
    if (part.empty()) continue;
    cur += part + "/";
    if (mkdir(cur.c_str(), 0755) != 0 && errno != EEXIST) {
      throw std::runtime_error("cannot create directory '" + cur + "'");
    }
  }
}

void run_experiment(const ExperimentOpts& o) {
  system::ExperimentParams p;
  if (o.controller == "both") {
    p.controllers = {"fuzzy-pi", "pi"};
  } else {
    p.controllers = {o.controller};
  }
  if (o.model != "all") p.models = {o.model};
  p.points = o.points;
  p.threads = o.threads;
  p.max_adjustments = static_cast<int16_t>(o.max_adjustments);
  std::vector<system::ExperimentRun> plan;
  try {
    plan = system::plan_runs(p);
    for (const auto& m : p.models) load_model(m);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  mkdirs(o.out);
  const std::string partial = o.out + "/results.csv.partial";
  std::ofstream rows(partial, std::ios::trunc);
  if (!rows) throw std::runtime_error("cannot write " + partial);
  rows << system::results_csv_header() << "\n";
  std::fprintf(stderr, "experiment: %zu runs (%s x %s x %s points), %d threads\n", plan.size(),
               o.controller.c_str(), o.model.c_str(), o.points.c_str(), p.threads);
  const auto records = system::run_experiment(p, [&](int done, int total, const system::ExperimentRecord& r) {
    // Rows as they finish, so an interrupted run keeps what it did (in the .partial file).
    rows << system::results_csv_row(r) << "\n" << std::flush;
    if (!isatty(2)) {  // a log, not a terminal: a line every tenth of the way
      if (done * 10 / total != (done - 1) * 10 / total || done == total) {
        std::fprintf(stderr, "  %3d/%d runs done\n", done, total);
      }
      return;
    }
    const int width = 40, fill = done * width / total;
    std::fprintf(stderr, "\r  [%s%s] %3d/%d  %-8s %-11s point %2d: %2d adjustments%s", std::string(fill, '#').c_str(),
                 std::string(width - fill, '.').c_str(), done, total, r.run.controller.c_str(),
                 r.run.model.c_str(), r.run.point.number, r.result.adjustments,
                 r.result.converged ? "          " : " (failed) ");
  });
  std::fprintf(stderr, "\n");
  rows.close();
  // The final file, in plan order, replaces any earlier one in one step.
  std::string csv = system::results_csv_header() + "\n";
  for (const auto& r : records) csv += system::results_csv_row(r) + "\n";
  write_file_atomic(o.out + "/results.csv", csv);
  std::remove(partial.c_str());

  for (const auto& r : records) {
    if (r.result.trajectory.empty()) continue;
    std::string t = "t_s,x_mm,y_mm,phi_rad\n";
    char buf[128];
    for (const auto& s : r.result.trajectory) {
      std::snprintf(buf, sizeof buf, "%.4f,%.7f,%.7f,%.9f\n", s.t_us * 1e-6, s.x_mm, s.y_mm, s.phi_rad);
      t += buf;
    }
    std::string e = "t_s,x_mm,y_mm,phi_rad\n";
    for (const auto& s : r.result.evaluations) {
      std::snprintf(buf, sizeof buf, "%.4f,%.7f,%.7f,%.9f\n", s.t_us * 1e-6, s.x_mm, s.y_mm, s.phi_rad);
      e += buf;
    }
    const std::string base = o.out + "/trajectory_" + r.run.controller + "_" + r.run.model + "_point" +
                             std::to_string(r.run.point.number);
    write_file_atomic(base + ".csv", t);
    write_file_atomic(base + "_evaluations.csv", e);
  }

  // Summary, with the paper's figures beside this run's.
  struct Agg { int n = 0, conv = 0, max_adj = 0; double sum_adj = 0, sum_first = 0, max_final = 0; };
  std::map<std::pair<std::string, std::string>, Agg> agg;
  for (const auto& r : records) {
    Agg& a = agg[{r.run.controller, r.run.model}];
    ++a.n;
    a.conv += r.result.converged;
    a.max_adj = std::max(a.max_adj, r.result.adjustments);
    a.sum_adj += r.result.adjustments;
    a.sum_first += r.result.first_move_error_um;
    a.max_final = std::max({a.max_final, std::abs(r.result.final_error_x_um), std::abs(r.result.final_error_y_um)});
  }
  auto paper = [](const std::string& c, const std::string& m) -> std::string {
    if (m == "theoretical") return "< 2 (Fig. 17)";
    if (c == "fuzzy-pi") return "< 3 (Fig. 18)";
    return ">= 12, up to 41 (Fig. 18)";
  };
  std::printf("%-9s %-12s %5s %9s %9s %8s %14s %14s  %s\n", "controller", "model", "runs", "converged",
              "mean adj", "max adj", "first move um", "max |final| um", "paper: adjustments");
  for (const auto& [k, a] : agg) {
    std::printf("%-9s %-12s %5d %9d %9.2f %8d %14.1f %14.2f  %s\n", k.first.c_str(), k.second.c_str(), a.n,
                a.conv, a.sum_adj / a.n, a.max_adj, a.sum_first / a.n, a.max_final,
                paper(k.first, k.second).c_str());
  }
  std::printf("(control models 2 and 3 are identical, as Table 5 prints them; 'final' is the "
              "simulator's truth when the controller reported the end)\n");
  if (o.plots) {
    run_plot_script("plot_experiment.py", {"--dir", o.out});
    std::fprintf(stderr, "experiment: results in %s/results.csv, pictures %s/fig17_theoretical.png, "
                 "fig18_modified.png, fig19_fuzzy_pi_trajectory.png, fig20_pi_trajectory.png\n",
                 o.out.c_str(), o.out.c_str());
  }
}

}  // namespace

void register_system_commands(CLI::App& app) {
  auto mv = std::make_shared<MoveOpts>();
  auto* c_mv = app.add_subcommand("move", "Move the stage to X Y PHI (mm, mm, rad) through the correction cycle");
  c_mv->add_option("pose", mv->xyz, "Target x_mm y_mm phi_rad")->expected(3)->required();
  c_mv->add_option("--controller", mv->controller, "fuzzy-pi or pi")->capture_default_str();
  c_mv->add_option("--model", mv->model, "Send this control model to the controller first");
  c_mv->add_flag("--sim", mv->sim, "Run the whole system in this process (lockstep, memq://)");
  c_mv->add_option("--lcm-url", mv->lcm_url, "LCM URL of the running processes")->capture_default_str();
  c_mv->add_option("--max-adjustments", mv->max_adjustments, "Give up after this many corrections")
      ->capture_default_str();
  c_mv->add_option("--timeout", mv->timeout_s, "Seconds to wait for the end of the move")->capture_default_str();
  c_mv->callback([mv] { run_move(*mv); });

  auto ex = std::make_shared<ExperimentOpts>();
  auto* c_ex = app.add_subcommand("experiment", "The paper's experiment: every point, model and controller");
  c_ex->add_option("--controller", ex->controller, "fuzzy-pi, pi or both")->capture_default_str();
  c_ex->add_option("--model", ex->model, "A control model name or all")->capture_default_str();
  c_ex->add_option("--points", ex->points, "Point set")->capture_default_str();
  c_ex->add_option("--out", ex->out, "Output directory")->capture_default_str();
  c_ex->add_option("--threads", ex->threads, "Runs in parallel")->capture_default_str();
  c_ex->add_option("--max-adjustments", ex->max_adjustments, "Give up after this many corrections")
      ->capture_default_str();
  c_ex->add_flag("!--no-plots", ex->plots, "Skip the pictures");
  c_ex->callback([ex] { run_experiment(*ex); });
}

}  // namespace rrr::cli
