// rrr move | stop | experiment | robustness: the running system from the host's side.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <tuple>
#include <utility>

#include "cli_common.hpp"
#include "commands.hpp"
#include "exit_codes.hpp"
#include "rrr/runtime/channels.hpp"
#include "rrr/runtime/inbox.hpp"
#include "rrr/runtime/realtime.hpp"
#include "rrr/sim/truth_options.hpp"
#include "rrr/system/controller_commands.hpp"
#include "rrr/system/status_words.hpp"
#include "rrr/system/experiment.hpp"
#include "rrr/system/live_move.hpp"
#include "rrr/system/records.hpp"
#include "rrr/system/robustness.hpp"
#include "rrr/system/world.hpp"
#include "rrr_msgs/controller_status_t.hpp"

namespace rrr::cli {
namespace {

using system::limit_name;
using system::reason_name;
using system::state_name;

// The tolerances a move asks for: xy in um; phi in urad, by default (0) the xy tolerance seen
// at the platform radius h of the controller's model (its rule: 10 um / 112 mm = 89.3 urad for
// the paper's stage).
struct Tolerances {
  double xy_um = 10;
  double phi_urad = 0;
};

void add_tolerance_options(CLI::App& app, Tolerances& t) {
  app.add_option("--tolerance-um", t.xy_um, "Converged when |e_x| and |e_y| are below this (um)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--tolerance-urad", t.phi_urad,
                 "Converged when |e_phi| is below this (urad); default: the xy tolerance over the platform radius h")
      ->check(CLI::PositiveNumber);
}

// The request's tolerances in mm and rad.
std::pair<double, double> tolerance_mm_rad(const Tolerances& t) { return {t.xy_um * 1e-3, t.phi_urad * 1e-6}; }

// --timeout: seconds, more than none (a move without a time limit is not on offer: no status or
// no drives end it within 2 s, anything else after the limit).
const CLI::Validator kPositiveSeconds(
    [](std::string& text) -> std::string {
      char* end = nullptr;
      const double v = std::strtod(text.c_str(), &end);
      return end != text.c_str() && *end == '\0' && v > 0 && std::isfinite(v)
                 ? ""
                 : "'" + text + "' is not a positive number of seconds (0 is not 'no limit')";
    },
    "SECONDS > 0");

struct MoveOpts {
  std::vector<double> xyz;
  std::string controller = "fuzzy-pi";
  std::string model;
  bool sim = false;
  std::string lcm_url = channels::kDefaultUrl;
  int max_adjustments = 50;
  double timeout_s = 60;
  Tolerances tolerance;
  int64_t camera_period_us = 33333;  // --sim: the simulated camera's frame period
};

// The progress line on stderr, redrawn in place: the state, the corrections so far and the last
// measured error of this move (none before its first evaluation: the status's errors are then
// the previous move's). finish() ends the line if one was drawn.
class ProgressLine {
 public:
  void draw(const rrr_msgs::controller_status_t& s, bool measured) {
    char e[128];
    if (measured) {
      std::snprintf(e, sizeof e, "error x %+9.2f um  y %+9.2f um  phi %+8.2f urad", s.error_x_nm * 1e-3,
                    s.error_y_nm * 1e-3, s.error_phi_nrad * 1e-3);
    } else {
      std::snprintf(e, sizeof e, "no measurement yet");
    }
    std::fprintf(stderr, "\r  %-9s adjustment %2d  %-58s", state_name(s.state), s.adjustments, e);
    drawn_ = true;
  }
  void finish() {
    if (drawn_) std::fputc('\n', stderr);
    drawn_ = false;
  }

 private:
  bool drawn_ = false;
};

// "request refused by the controller: elbow (chain nearly stretched or folded), chain 2, elbow
// sine 0.002": the one-line error of a refused move (refused_value's unit depends on the limit).
std::string refusal_line(const rrr_msgs::controller_status_t& s) {
  using S = rrr_msgs::controller_status_t;
  std::string t = "request refused by the controller";
  if (s.refused_reason != S::REASON_BAD_REQUEST) t += std::string(" (") + reason_name(s.refused_reason) + ")";
  t += std::string(": ") + limit_name(s.refused_limit) + " limit";
  if (s.refused_chain != 0) t += ", chain " + std::to_string(s.refused_chain);
  char v[64];
  switch (s.refused_limit) {
    case S::LIMIT_REACH: break;  // the chain says it all
    case S::LIMIT_ELBOW: std::snprintf(v, sizeof v, ", elbow sine %.3f", s.refused_value * 1e-3); t += v; break;
    case S::LIMIT_CONDITION: std::snprintf(v, sizeof v, ", condition number %.1f", s.refused_value * 1e-3); t += v; break;
    default: t += ", value " + std::to_string(s.refused_value); break;
  }
  return t;
}

// The control model a move used, as the result names it: the one sent with --model (which the
// controller keeps for the moves after), or the controller's own.
std::string model_used(const system::MoveResult& r, const system::MoveJob& job, const std::string& name) {
  const int32_t id = r.last_status.model_id;
  if (job.model && id == job.model_id) return name + " (model_id " + std::to_string(id) + ")";
  return "the controller's (model_id " + std::to_string(id) + (id == 0 ? ", its built-in one)" : ")");
}

// The result on stdout, one "key,value" a line; only what this move's end says (a refused move
// has no adjustments or errors of its own).
void report(const system::MoveResult& r, const system::MoveJob& job, const std::string& model_name, bool sim) {
  using system::MoveEnd;
  const auto& s = r.last_status;
  switch (r.end) {
    case MoveEnd::refused:
      std::cout << "result,refused\n"
                << "reason," << reason_name(r.reason) << "\n"
                << "refused_limit," << limit_name(s.refused_limit) << "\n";
      if (s.refused_chain != 0) std::cout << "refused_chain," << int(s.refused_chain) << "\n";
      if (s.refused_limit != rrr_msgs::controller_status_t::LIMIT_REACH) {
        std::cout << "refused_value," << s.refused_value << "\n";
      }
      return;
    case MoveEnd::controller_restarted: std::cout << "result,controller restarted during the move\n"; return;
    case MoveEnd::superseded: std::cout << "result,superseded\nsuperseded_by," << r.superseded_by << "\n"; return;
    case MoveEnd::ended: break;
    default: return;  // nothing the controller said: end_of_move() says why
  }
  std::cout << "result," << (r.converged ? "converged" : "not converged") << "\n"
            << "reason," << reason_name(r.reason) << "\n"
            << "model," << model_used(r, job, model_name) << "\n"
            << "adjustments," << r.adjustments << "\n";
  if (r.measured) {
    std::cout << "measured_error_x_um," << r.measured_error_x_um << "\n"
              << "measured_error_y_um," << r.measured_error_y_um << "\n"
              << "measured_error_phi_urad," << s.error_phi_nrad * 1e-3 << "\n";
  }
  if (sim) {
    std::cout << "true_error_x_um," << r.final_error_x_um << "\n"
              << "true_error_y_um," << r.final_error_y_um << "\n"
              << "true_error_phi_urad," << r.final_error_phi_urad << "\n"
              << "first_move_error_um," << r.first_move_error_um << "\n"
              << "sim_time_s," << r.sim_time_s << "\n";
  }
  if (job.model && s.model_id == job.model_id) {
    std::fprintf(stderr, "move: with control model '%s', which the controller keeps for the moves after this one "
                 "(until another is sent)\n", model_name.c_str());
  } else if (job.model) {
    std::fprintf(stderr, "move: the controller did not take '%s' (last model result %d): the move used model_id %d\n",
                 model_name.c_str(), int(s.last_model_result), int(s.model_id));
  }
}

// The end of `rrr move`: returns if the move converged, otherwise throws ExitError with the
// code of exit_codes.hpp and one line naming the reason.
void end_of_move(const system::MoveResult& r, const system::MoveJob& job, const std::string& url) {
  using system::MoveEnd;
  const auto& s = r.last_status;
  // The decision came at the end of the answer window, or at the time-out if that was sooner.
  const double waited_s = std::min(job.answer_window_us, job.timeout_us) * 1e-6;
  char t[256];
  switch (r.end) {
    case MoveEnd::no_status:
      throw ExitError(ExitCode::timed_out, "no controller status on " + url + " within " + fmt(waited_s) +
                                               " s (is rrr-controller running?)");
    case MoveEnd::no_drives:
      std::snprintf(t, sizeof t, "no drives: the controller has no drive feedback and refused the request %d times "
                    "within %g s (is rrr-stage running?)", r.requests_without_feedback, waited_s);
      throw ExitError(ExitCode::feedback_lost, t);
    case MoveEnd::timed_out:
      throw ExitError(ExitCode::timed_out, "no end of the move reported within " + fmt(job.timeout_us * 1e-6) + " s");
    case MoveEnd::refused: throw ExitError(ExitCode::refused, refusal_line(s));
    case MoveEnd::superseded:
      throw ExitError(ExitCode::superseded, "superseded by request " + std::to_string(r.superseded_by) +
                                                ": another move request took the controller over");
    case MoveEnd::controller_restarted:
      throw ExitError(ExitCode::controller_restarted, "the controller restarted during the move (boot id now " +
                                                          std::to_string(s.boot_id) + "): the move is lost");
    case MoveEnd::running:
    case MoveEnd::ended: break;
  }
  if (r.converged) return;
  const ExitCode code = exit_for_reason(r.reason);
  std::snprintf(t, sizeof t, "move not converged: %s (reason %d) after %d adjustments", reason_name(r.reason),
                int(r.reason), r.adjustments);
  std::string line = t;
  if (r.measured) {
    std::snprintf(t, sizeof t, ", measured error x %.2f um, y %.2f um", r.measured_error_x_um, r.measured_error_y_um);
    line += t;
  }
  throw ExitError(code == ExitCode::converged ? ExitCode::unknown_reason : code, line);
}

// The request `rrr move` sends, from its options; what the wire cannot carry is a usage error.
system::MoveJob move_job(const MoveOpts& o, std::string& model_name) {
  system::MoveJob job;
  job.target = Pose{o.xyz[0], o.xyz[1], o.xyz[2]};
  try {
    job.controller = system::controller_code(o.controller);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  if (!o.model.empty()) {
    job.model = load_model(o.model);
    job.model_id = fresh_message_id();
    model_name = job.model->name;
  }
  job.max_adjustments = static_cast<int16_t>(std::clamp(o.max_adjustments, -1, 32767));
  job.timeout_us = static_cast<int64_t>(o.timeout_s * 1e6);
  std::tie(job.tolerance_xy_mm, job.tolerance_phi_rad) = tolerance_mm_rad(o.tolerance);
  // A fresh id per request, so the status of an earlier move is never taken for this one.
  job.request_id = fresh_message_id();
  // The request's bounds (reach, elbows, conditioning, tolerances) are the controller's to check,
  // with the model it uses: a refusal comes back in its status and ends in refusal_line(). Only
  // what the wire cannot carry (a NaN, fewer than one adjustment) is refused here.
  try {
    system::move_message(job);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  return job;
}

void run_move(const MoveOpts& o) {
  std::string model_name;
  const system::MoveJob job = move_job(o, model_name);
  std::fprintf(stderr, "move: to (%.3f mm, %.3f mm, %.6f rad) with %s\n", job.target.x_mm,
               job.target.y_mm, job.target.phi_rad, o.controller.c_str());
  ProgressLine line;
  if (o.sim) {
    system::WorldParams wp;
    wp.stage.camera_period_us = o.camera_period_us;
    system::World w(wp);
    const system::MoveResult r = w.run(job);
    if (r.end == system::MoveEnd::ended) line.draw(r.last_status, r.measured);
    line.finish();
    report(r, job, model_name, true);
    end_of_move(r, job, "memq://");
    return;
  }
  // Against the running processes, on the wall clock.
  lcm::LCM lcm(o.lcm_url);
  if (!lcm.good()) throw std::runtime_error("cannot open LCM at " + o.lcm_url);
  runtime::install_stop_handlers();
  int64_t last_draw_us = 0;
  rrr_msgs::controller_status_t last{};
  bool last_measured = false;
  const auto r = system::run_live_move(lcm, job, 100000, [&](const rrr_msgs::controller_status_t& s, bool measured) {
    last = s;
    last_measured = measured;
    const int64_t now = runtime::wall_clock_us();
    if (now - last_draw_us > 100000) {
      line.draw(s, measured);
      last_draw_us = now;
    }
  }, runtime::stop_requested);
  if (!r) {
    line.finish();
    throw ExitError(ExitCode::interrupted, "interrupted: the controller may still be moving (rrr stop stops it)");
  }
  if (r->end == system::MoveEnd::ended) line.draw(r->last_status, r->measured);
  else if (last.utime != 0) line.draw(last, last_measured);
  line.finish();
  report(*r, job, model_name, false);
  end_of_move(*r, job, o.lcm_url);
}

// rrr stop: the abort command, until the controller's status shows it out of a cycle.
struct StopOpts {
  std::string lcm_url = channels::kDefaultUrl;
  double timeout_s = 2;
};

void run_stop(const StopOpts& o) {
  lcm::LCM lcm(o.lcm_url);
  if (!lcm.good()) throw std::runtime_error("cannot open LCM at " + o.lcm_url);
  runtime::install_stop_handlers();
  system::StopRequest stop(lcm, runtime::wall_clock_us(), static_cast<int64_t>(o.timeout_s * 1e6));
  if (!system::run_on_wall_clock(lcm, {&stop}, [&] { return stop.done(); }, runtime::stop_requested)) {
    throw ExitError(ExitCode::interrupted, "interrupted: the abort may not have reached the controller");
  }
  if (!stop.stopped()) {
    if (!stop.seen_status()) {
      throw ExitError(ExitCode::timed_out, "no controller status on " + o.lcm_url + " within " + fmt(o.timeout_s) +
                                               " s (is rrr-controller running?)");
    }
    throw ExitError(ExitCode::timed_out, "the controller still shows request " +
                                             std::to_string(stop.before().request_id) + " " +
                                             state_name(stop.before().state) + " after " + fmt(o.timeout_s) + " s");
  }
  const auto& s = stop.after();
  std::cout << "request," << s.request_id << "\n"
            << "state," << state_name(s.state) << "\n"
            << "reason," << reason_name(s.stop_reason) << "\n";
  std::fprintf(stderr, "stop: the controller is %s (request %d, %s)\n", state_name(s.state), int(s.request_id),
               reason_name(s.stop_reason));
}

struct ExperimentOpts {
  std::string controller = "both";
  std::string model = "all";
  std::string points = "paper";
  std::string out = "out/experiment";
  int threads = 2;
  int max_adjustments = 50;
  bool plots = true;
  std::vector<int> point_ids;         // only these points of the set (empty: all)
  std::string firmware;               // rrr_mcu_firmware.elf under QEMU as the controller ("": x86)
  std::string qemu = "qemu-system-arm";
  sim::StageTruthOptions truth;       // the simulated stage every run starts with
  // Simulation study switches of the x86 controller (docs/pi_adjustments.md): "" / 0 = defaults.
  std::string correction_form;        // incremental or positional
  int pi_period_ms = 0;               // T of eq. (13) in ms
  int fuzzy_ki0 = -1;                 // the fuzzy-PI's base Ki0 (-1: the core's 0)
  double approach_overtravel_mrad = -1;  // the unidirectional approach's overtravel (-1: the core's)
  int no_progress_limit = -1;         // evaluations without progress before the early end (-1: the core's)
  Tolerances tolerance;
  int64_t camera_period_us = 33333;   // the simulated camera's frame period
};

namespace fs = std::filesystem;

std::string summary_text(const std::vector<system::ExperimentRecord>& records) {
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
  // The paper's figures, for the paper's models only (Figs. 17 and 18); any other model: "-".
  auto paper = [](const std::string& c, const std::string& m) -> std::string {
    if (m == "theoretical") return "< 2 (Fig. 17)";
    if (m != "modified-1" && m != "modified-2" && m != "modified-3" && m != "modified-4") return "-";
    if (c == "fuzzy-pi") return "< 3 (Fig. 18)";
    return ">= 12, up to 41 (Fig. 18)";
  };
  std::string out;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-9s %-12s %5s %9s %9s %8s %14s %14s  %s\n", "controller", "model", "runs",
                "converged", "mean adj", "max adj", "first move um", "max |final| um", "paper: adjustments");
  out += buf;
  for (const auto& [k, a] : agg) {
    std::snprintf(buf, sizeof buf, "%-9s %-12s %5d %9d %9.2f %8d %14.1f %14.2f  %s\n", k.first.c_str(),
                  k.second.c_str(), a.n, a.conv, a.sum_adj / a.n, a.max_adj, a.sum_first / a.n, a.max_final,
                  paper(k.first, k.second).c_str());
    out += buf;
  }
  out += "(control models 2 and 3 are identical, as Table 5 prints them; 'final' is the "
         "simulator's truth when the controller reported the end)\n";
  return out;
}

std::string trajectory_csv(const std::vector<system::TruthSample>& samples) {
  std::string t = "t_s,x_mm,y_mm,phi_rad\n";
  char buf[128];
  for (const auto& s : samples) {
    std::snprintf(buf, sizeof buf, "%.4f,%.7f,%.7f,%.9f\n", s.t_us * 1e-6, s.x_mm, s.y_mm, s.phi_rad);
    t += buf;
  }
  return t;
}

// The experiment's parameters from the options, the plan checked (a bad name is a usage error).
system::ExperimentParams experiment_params(const ExperimentOpts& o, std::vector<system::ExperimentRun>& plan) {
  system::ExperimentParams p;
  if (o.controller == "both") {
    p.controllers = {"fuzzy-pi", "pi"};
  } else {
    p.controllers = {o.controller};
  }
  if (o.model != "all") p.models = {o.model};
  p.points = o.points;
  p.point_ids = o.point_ids;
  p.world.firmware_elf = o.firmware;
  p.world.qemu = o.qemu;
  p.world.firmware_log = "/dev/null";  // QEMU's diagnostics of each run are not the experiment's record
  p.threads = o.threads;
  p.max_adjustments = static_cast<int16_t>(std::clamp(o.max_adjustments, -1, 32767));
  if (o.correction_form == "positional") {
    p.world.correction_form = core::CorrectionForm::positional;
  } else if (o.correction_form == "incremental") {
    p.world.correction_form = core::CorrectionForm::incremental;
  } else if (!o.correction_form.empty()) {
    throw UsageError("--correction-form: incremental or positional, not '" + o.correction_form + "'");
  }
  if (o.pi_period_ms < 0 || o.pi_period_ms > 10000) throw UsageError("--pi-period-ms: 1 to 10000");
  if (o.pi_period_ms > 0) p.world.pi_period_ms = o.pi_period_ms;
  if (o.fuzzy_ki0 < -1 || o.fuzzy_ki0 > 4) throw UsageError("--fuzzy-ki0: 0 to 4");
  if (o.fuzzy_ki0 >= 0) p.world.fuzzy_ki0 = static_cast<int16_t>(o.fuzzy_ki0);
  if (o.approach_overtravel_mrad > 57.2) throw UsageError("--approach-overtravel-mrad: 0 to 57.2 (4 degrees)");
  if (o.approach_overtravel_mrad >= 0) {
    p.world.approach_overtravel_bam = static_cast<int32_t>(std::lround(o.approach_overtravel_mrad * 1e-3 * core::kBamPerRad));
  }
  if (o.no_progress_limit > 1000) throw UsageError("--no-progress-limit: 0 (never) to 1000");
  if (o.no_progress_limit >= 0) p.world.no_progress_limit = static_cast<uint16_t>(o.no_progress_limit);
  if (!o.firmware.empty() && (p.world.correction_form || p.world.pi_period_ms || p.world.fuzzy_ki0 ||
                              p.world.approach_overtravel_bam || p.world.no_progress_limit)) {
    throw UsageError("--correction-form, --pi-period-ms, --fuzzy-ki0, --approach-overtravel-mrad, --no-progress-limit: "
                     "the x86 controller only, not with --firmware");
  }
  p.world.stage.camera_period_us = o.camera_period_us;
  try {
    std::tie(p.tolerance_xy_mm, p.tolerance_phi_rad) = tolerance_mm_rad(o.tolerance);
    system::MoveJob probe;  // what every run's request will carry, refused now rather than in a run
    probe.max_adjustments = p.max_adjustments;
    probe.tolerance_xy_mm = p.tolerance_xy_mm;
    probe.tolerance_phi_rad = p.tolerance_phi_rad;
    system::move_message(probe);
    p.world.stage.plant = sim::plant_params(o.truth);
    plan = system::plan_runs(p);
    for (const auto& m : p.models) load_model(m);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  return p;
}

// The command line that reproduces this run, recorded in PARTIAL.
std::string experiment_command(const ExperimentOpts& o) {
  std::string command = "rrr experiment --controller " + o.controller + " --model " + o.model +
                        " --points " + o.points + " --out " + o.out + " --threads " +
                        std::to_string(o.threads) + " --max-adjustments " + std::to_string(o.max_adjustments);
  if (!o.plots) command += " --no-plots";
  if (!o.point_ids.empty()) {
    command += " --point-ids ";
    for (size_t k = 0; k < o.point_ids.size(); ++k) command += (k ? "," : "") + std::to_string(o.point_ids[k]);
  }
  if (!o.firmware.empty()) command += " --firmware " + o.firmware;
  command += sim::stage_truth_args(o.truth);
  if (!o.correction_form.empty()) command += " --correction-form " + o.correction_form;
  if (o.pi_period_ms > 0) command += " --pi-period-ms " + std::to_string(o.pi_period_ms);
  if (o.fuzzy_ki0 >= 0) command += " --fuzzy-ki0 " + std::to_string(o.fuzzy_ki0);
  if (o.approach_overtravel_mrad >= 0) command += " --approach-overtravel-mrad " + fmt(o.approach_overtravel_mrad);
  if (o.no_progress_limit >= 0) command += " --no-progress-limit " + std::to_string(o.no_progress_limit);
  command += " --tolerance-um " + fmt(o.tolerance.xy_um);
  if (o.tolerance.phi_urad > 0) command += " --tolerance-urad " + fmt(o.tolerance.phi_urad);
  if (o.camera_period_us != 33333) command += " --camera-period-us " + std::to_string(o.camera_period_us);
  return command;
}

// A line every tenth of the way to a log; a progress bar with the last run on a terminal.
void print_run_progress(int done, int total, const system::ExperimentRecord& r) {
  if (!isatty(2)) {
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
}

// Every file of this run, complete, in the staging directory: results.csv in plan order, the
// kept trajectories, the summary (also printed, with the paper's figures beside this run's)
// and the pictures.
void stage_results(const fs::path& stage, const std::vector<system::ExperimentRecord>& records, bool plots) {
  fs::create_directory(stage);
  std::string csv = system::results_csv_header() + "\n";
  for (const auto& r : records) csv += system::results_csv_row(r) + "\n";
  write_file_atomic((stage / "results.csv").string(), csv);
  for (const auto& r : records) {
    if (r.result.trajectory.empty()) continue;
    const std::string base = "trajectory_" + r.run.controller + "_" + r.run.model + "_point" +
                             std::to_string(r.run.point.number);
    write_file_atomic((stage / (base + ".csv")).string(), trajectory_csv(r.result.trajectory));
    write_file_atomic((stage / (base + "_evaluations.csv")).string(), trajectory_csv(r.result.evaluations));
  }
  const std::string summary = summary_text(records);
  std::fputs(summary.c_str(), stdout);
  std::fflush(stdout);
  write_file_atomic((stage / "summary.txt").string(), summary);
  if (plots) run_plot_script("plot_experiment.py", {"--dir", stage.string()});
}

// The names of the pictures among `names`, comma-separated.
std::string picture_list(const std::set<std::string>& names) {
  std::string pictures;
  for (const auto& name : names) {
    if (name.size() > 4 && name.compare(name.size() - 4, 4, ".png") == 0) {
      pictures += (pictures.empty() ? "" : ", ") + name;
    }
  }
  return pictures;
}

// The runs that did not end converged, one line each on stderr; then ExitError with the code of
// the first of them (in plan order) as `rrr move` would have exited for it. The records stay:
// a run that did not converge is a result like the others.
void not_converged_runs(const std::vector<system::ExperimentRecord>& records) {
  std::size_t n = 0;
  ExitCode first = ExitCode::converged;
  std::string first_line;
  for (const auto& r : records) {
    if (r.result.converged) continue;
    const ExitCode code = r.result.timed_out ? ExitCode::timed_out
                          : r.result.controller_restarted ? ExitCode::controller_restarted
                          : exit_for_reason(r.result.reason);
    char line[192];
    std::snprintf(line, sizeof line, "%s %s point %d: %s", r.run.controller.c_str(), r.run.model.c_str(),
                  r.run.point.number, r.result.timed_out ? "no end reported (timed out)" : reason_name(r.result.reason));
    std::fprintf(stderr, "experiment: not converged: %s (exit status %d)\n", line, code_of(code));
    if (n++ == 0) {
      first = code == ExitCode::converged ? ExitCode::unknown_reason : code;
      first_line = line;
    }
  }
  if (n == 0) return;
  throw ExitError(first, std::to_string(n) + " of " + std::to_string(records.size()) +
                             " runs did not converge (first: " + first_line + "); the results are recorded");
}

// One writer per directory, PARTIAL while unfinished, rows as they finish in
// results.csv.partial, every file staged complete, then renamed into place
// (rrr/system/records.hpp).
void run_experiment(const ExperimentOpts& o) {
  std::vector<system::ExperimentRun> plan;
  const system::ExperimentParams p = experiment_params(o, plan);
  if (o.out.empty()) throw UsageError("--out must name a directory");
  const fs::path dir(o.out), stage = dir / "staged.partial";
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create directory '" + o.out + "': " + ec.message());
  std::optional<system::DirLock> lock;
  try {
    lock.emplace(o.out);
  } catch (const system::DirBusy& e) {
    throw UsageError(e.what());
  }
  fs::remove_all(stage);  // what an earlier run killed while committing had staged

  const system::PartialMarker marker(o.out, experiment_command(o), plan.size());
  marker.update("running", 0);
  const std::string partial = o.out + "/results.csv.partial";
  std::ofstream rows(partial, std::ios::trunc);
  if (!rows) throw std::runtime_error("cannot write " + partial);
  rows << system::results_csv_header() << "\n" << std::flush;
  std::fprintf(stderr, "experiment: %zu runs (%s x %s x %s points), %d threads\n", plan.size(),
               o.controller.c_str(), o.model.c_str(), o.points.c_str(), p.threads);
  std::fprintf(stderr, "experiment: rows in %s as they finish; %s/PARTIAL marks the run unfinished "
               "until its files are in place\n", partial.c_str(), o.out.c_str());
  std::size_t finished = 0;
  std::string pictures;
  std::vector<system::ExperimentRecord> records;
  try {
    records = system::run_experiment(p, [&](int done, int total, const system::ExperimentRecord& r) {
      // Rows as they finish, so an interrupted run keeps what it did (in the .partial file).
      rows << system::results_csv_row(r) << "\n" << std::flush;
      if (!rows) throw std::runtime_error("write failed for " + partial);
      finished = static_cast<std::size_t>(done);
      marker.update("running", finished);
      print_run_progress(done, total, r);
    });
    std::fprintf(stderr, "\n");
    rows.close();
    marker.update("writing", finished);
    stage_results(stage, records, o.plots);
    marker.update("committing", finished);
    pictures = picture_list(system::commit_staged(stage, dir));
    std::remove(partial.c_str());
    marker.remove();
  } catch (const std::exception& e) {
    marker.update("failed", finished, e.what());
    throw;
  }
  std::fprintf(stderr, "experiment: results in %s/results.csv and summary.txt%s%s\n", o.out.c_str(),
               pictures.empty() ? "" : ", pictures in it: ", pictures.c_str());
  not_converged_runs(records);
}

// rrr robustness: the experiment over what the model gets wrong (rrr/system/robustness.hpp).
struct RobustnessOpts {
  ExperimentOpts ex;                    // model (the identified one), the stage identified on, ...
  std::vector<std::string> variants = {"identified", "sibling-2", "sibling-3", "rehomed", "grown"};
  std::vector<std::string> model_plays_mrad = {"identified", "0", "0.25", "0.5", "0.75", "1"};
  std::vector<double> stage_plays_mrad = {0, 0.25, 0.5, 0.75, 1.0};
  double rehome_shift_mrad = 1.0;       // the "rehomed" stage: every encoder zero moved (+ - +)
  double growth_ppm = 50;               // the "grown" stage: every length grown (about 4 K of steel)
  int bound = 3;
};

// The stages the map uses the model on, from the one it was identified on.
std::vector<system::StageVariant> stage_variants(const RobustnessOpts& o) {
  std::vector<system::StageVariant> out;
  for (const std::string& name : o.variants) {
    sim::StageTruthOptions t = o.ex.truth;
    if (name == "identified") {
    } else if (name.rfind("sibling-", 0) == 0) {
      // Another stage of the same design: every flaw drawn again with another seed.
      const std::string digits = name.substr(8);
      if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 9) {
        throw UsageError("--variants: '" + name + "': sibling-N takes a seed N");
      }
      t.flaw_seed = std::stoull(digits);
    } else if (name == "rehomed") {
      t.rehome_shift_rad += o.rehome_shift_mrad * 1e-3;
    } else if (name == "grown") {
      t.growth_ppm += o.growth_ppm;
    } else {
      throw UsageError("--variants: unknown stage '" + name + "' (known: identified, sibling-N, rehomed, grown)");
    }
    try {
      out.push_back({name, sim::plant_params(t)});
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
  }
  return out;
}

void run_robustness_map(RobustnessOpts o) {
  if (o.ex.model == "all") throw UsageError("--model: the identified model (a name or file), not all");
  std::vector<system::ExperimentRun> plan;
  system::RobustnessParams p;
  p.experiment = experiment_params(o.ex, plan);
  p.model = load_model(o.ex.model);
  p.variants = stage_variants(o);
  for (const std::string& v : o.model_plays_mrad) {
    if (v == "identified") {
      p.model_play_rad.push_back(system::kIdentifiedPlay);
      continue;
    }
    char* end = nullptr;
    const double mrad = std::strtod(v.c_str(), &end);
    if (v.empty() || end != v.c_str() + v.size() || !(mrad >= 0 && mrad <= 17.45)) {
      throw UsageError("--model-plays-mrad: '" + v + "' is not identified or a play of 0 to 17.45 mrad");
    }
    p.model_play_rad.push_back(mrad * 1e-3);
  }
  for (double v : o.stage_plays_mrad) p.stage_play_rad.push_back(v * 1e-3);
  p.max_adjustments_bound = o.bound;
  const size_t cells = p.variants.size() * p.model_play_rad.size() * p.stage_play_rad.size();
  std::fprintf(stderr, "robustness: %zu cells of %zu runs (%s, %s x %s points), model %s, %d threads\n", cells,
               plan.size(), o.ex.controller.c_str(), o.ex.points.c_str(),
               o.ex.point_ids.empty() ? "all" : std::to_string(o.ex.point_ids.size()).c_str(), p.model.name.c_str(),
               p.experiment.threads);
  std::error_code ec;
  fs::create_directories(o.ex.out, ec);
  if (ec) throw std::runtime_error("cannot create directory '" + o.ex.out + "': " + ec.message());
  const std::string runs_path = o.ex.out + "/robustness_runs.csv";
  std::string runs_csv = system::robustness_runs_csv_header() + "\n";
  const auto cells_out = system::run_robustness(p, [&](int done, int total, const std::vector<system::RobustnessCell>& c,
                                                       const std::vector<system::ExperimentRecord>& records) {
    for (const auto& r : records) runs_csv += system::robustness_runs_csv_row(c.front(), r) + "\n";
    std::string line;
    for (const auto& x : c) {
      char b[128];
      std::snprintf(b, sizeof b, "  %s %d/%d conv, adj %.2f/%d%s", x.controller.c_str(), x.converged, x.runs,
                    x.mean_adjustments, x.max_adjustments, x.meets(o.bound) ? "" : " MISSES");
      line += b;
    }
    const double mp = c.front().model_play_rad;
    std::fprintf(stderr, "  [%3d/%d] %-11s model %s, stage %4.0f urad:%s\n", done, total, c.front().variant.c_str(),
                 mp == system::kIdentifiedPlay ? "identified" : (fmt(mp * 1e6) + " urad").c_str(),
                 c.front().stage_play_rad * 1e6, line.c_str());
  });
  std::string csv = system::robustness_csv_header() + "\n";
  int missing = 0;
  for (const auto& c : cells_out) {
    csv += system::robustness_csv_row(c, o.bound) + "\n";
    missing += c.meets(o.bound) ? 0 : 1;
  }
  const std::string path = o.ex.out + "/robustness.csv";
  write_file_atomic(path, csv);
  write_file_atomic(runs_path, runs_csv);
  std::fputs(csv.c_str(), stdout);
  if (o.ex.plots) run_plot_script("plot_robustness.py", {path, o.ex.out + "/robustness.png"});
  std::fprintf(stderr, "robustness: %s, every run in %s%s\n", path.c_str(), runs_path.c_str(),
               o.ex.plots ? (", picture " + o.ex.out + "/robustness.png").c_str() : "");
  if (missing > 0) {
    throw ExitError(ExitCode::max_adjustments, std::to_string(missing) + " of " + std::to_string(cells_out.size()) +
                                                   " cells miss the bound (every run converged, fuzzy-PI within " +
                                                   std::to_string(o.bound) + " adjustments)");
  }
}

// The options of a set of runs on the simulated system, shared by `experiment` and `robustness`:
// which runs, where the records go, the controller (x86 or firmware), the stage's truth, the
// request's tolerances and the x86 study switches that both take.
void add_run_options(CLI::App& c, ExperimentOpts& o) {
  c.add_option("--controller", o.controller, "fuzzy-pi, pi or both")->capture_default_str();
  c.add_option("--points", o.points, "Point set")->capture_default_str();
  c.add_option("--out", o.out, "Output directory")->capture_default_str();
  c.add_option("--threads", o.threads, "Runs in parallel")->capture_default_str();
  c.add_option("--max-adjustments", o.max_adjustments, "Give up after this many corrections (at least 1)")
      ->capture_default_str();
  c.add_flag("!--no-plots", o.plots, "Skip the pictures");
  c.add_option("--point-ids", o.point_ids, "Only these points of the set, e.g. 4,17")->delimiter(',');
  c.add_option("--firmware", o.firmware,
               "The controller firmware (rrr_mcu_firmware.elf) under QEMU as the controller of every run");
  c.add_option("--qemu", o.qemu, "QEMU binary for --firmware")->capture_default_str();
  sim::add_stage_truth_options(c, o.truth);
  c.add_option("--approach-overtravel-mrad", o.approach_overtravel_mrad,
               "Simulation study: the unidirectional final approach's overtravel (default 2; 0: corrections go "
               "straight to their goal, crossing the modelled play)")
      ->check(CLI::NonNegativeNumber);
  c.add_option("--no-progress-limit", o.no_progress_limit,
               "Simulation study: evaluations without progress before a cycle ends early (default 3; 0: never)")
      ->check(CLI::NonNegativeNumber);
  add_tolerance_options(c, o.tolerance);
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
  c_mv->add_option("--max-adjustments", mv->max_adjustments, "Give up after this many corrections (at least 1)")
      ->capture_default_str();
  c_mv->add_option("--timeout", mv->timeout_s,
                   "Seconds to wait for the end of the move (> 0; no status within 2 s, or a controller without "
                   "drives, ends it sooner)")
      ->capture_default_str()
      ->check(kPositiveSeconds);
  add_tolerance_options(*c_mv, mv->tolerance);
  c_mv->add_option("--camera-period-us", mv->camera_period_us, "With --sim: the simulated camera's frame period")
      ->capture_default_str()
      ->check(CLI::Range(int64_t{1000}, int64_t{2000000}));
  c_mv->footer(exit_code_table());
  c_mv->callback([mv] { run_move(*mv); });

  auto st = std::make_shared<StopOpts>();
  auto* c_st = app.add_subcommand("stop", "Stop the move the controller serves (the abort command): its rrr move "
                                  "exits 9, stopped");
  c_st->add_option("--lcm-url", st->lcm_url, "LCM URL of the running processes")->capture_default_str();
  c_st->add_option("--timeout", st->timeout_s, "Seconds to wait for the controller to show it stopped")
      ->capture_default_str()
      ->check(kPositiveSeconds);
  c_st->footer("Exit status: 0 when the controller's status shows it out of a cycle (stopped, or it was not\n"
               "moving); 11 when no status shows that within --timeout; 130 when interrupted.");
  c_st->callback([st] { run_stop(*st); });

  auto ex = std::make_shared<ExperimentOpts>();
  auto* c_ex = app.add_subcommand("experiment", "The paper's experiment: every point, model and controller");
  c_ex->add_option("--model", ex->model, "A control model name or all")->capture_default_str();
  add_run_options(*c_ex, *ex);
  c_ex->add_option("--correction-form", ex->correction_form,
                   "Simulation study: incremental (default, commanded += u) or positional (commanded = target + u) "
                   "form of eq. (13), both controllers (docs/pi_adjustments.md)");
  c_ex->add_option("--pi-period-ms", ex->pi_period_ms,
                   "Simulation study: T of eq. (13) in ms, both controllers (default 1, the servo period)");
  c_ex->add_option("--fuzzy-ki0", ex->fuzzy_ki0, "Simulation study: the fuzzy-PI's base integral gain Ki0, 0 to 4 "
                   "(default 0)");
  c_ex->add_option("--camera-period-us", ex->camera_period_us, "The simulated camera's frame period")
      ->capture_default_str()
      ->check(CLI::Range(int64_t{1000}, int64_t{2000000}));
  c_ex->footer("Exit status: 0 when every run converged; otherwise the code `rrr move` gives for the first run\n"
               "that did not (see `rrr move --help`), each such run named on stderr.");
  c_ex->callback([ex] { run_experiment(*ex); });

  auto rb = std::make_shared<RobustnessOpts>();
  rb->ex.out = "out/robustness";
  auto* c_rb = app.add_subcommand("robustness", "The experiment over what the model gets wrong: play, geometry, zeros");
  c_rb->add_option("--model", rb->ex.model, "The identified control model (name or file); its play is each cell's")
      ->required();
  add_run_options(*c_rb, rb->ex);
  c_rb->add_option("--variants", rb->variants,
                   "Stages the model is used on: identified (the stage of the truth options), sibling-N (flaw seed N), "
                   "rehomed (every encoder zero moved), grown (every length grown)")
      ->delimiter(',')
      ->capture_default_str();
  c_rb->add_option("--model-plays-mrad", rb->model_plays_mrad,
                   "The plays the model says each drive has (identified: the model's own)")
      ->delimiter(',')
      ->capture_default_str();
  c_rb->add_option("--stage-plays-mrad", rb->stage_plays_mrad, "The plays each drive of the stage has")
      ->delimiter(',')
      ->check(CLI::Range(0.0, 17.45))
      ->capture_default_str();
  c_rb->add_option("--rehomed-by-mrad", rb->rehome_shift_mrad, "The rehomed stage's zero shift")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  c_rb->add_option("--grown-by-ppm", rb->growth_ppm, "The grown stage's growth")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  c_rb->add_option("--bound", rb->bound, "The fuzzy-PI's adjustments bound a cell must meet")->capture_default_str();
  c_rb->footer("Exit status: 0 when every cell meets the bound (every run converged, the fuzzy-PI within --bound\n"
               "adjustments); 4 when a cell misses it (the map is written either way).");
  c_rb->callback([rb] { run_robustness_map(*rb); });
}

}  // namespace rrr::cli
