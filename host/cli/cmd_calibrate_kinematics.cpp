// rrr calibrate kinematics: the stage identifies its own geometry. Moves to the poses of a
// D-optimal design (rrr::calibration), averages the vision's measurements and the encoders'
// angles at each, fits the chain parameters and writes the model. On the simulated stage in
// lockstep in this process (--sim), or through the running processes over LCM on the real clock
// (as `rrr move`), where --send then gives the controller the identified model on RRR_MODEL.
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "cli_common.hpp"
#include "commands.hpp"
#include "exit_codes.hpp"
#include "rrr/calibration/kinematic_identification.hpp"
#include "rrr/calibration/procedure.hpp"
#include "rrr/runtime/channels.hpp"
#include "rrr/runtime/realtime.hpp"
#include "rrr/sim/truth_options.hpp"
#include "rrr/system/calibration_stage.hpp"
#include "rrr/system/live_move.hpp"
#include "rrr/system/records.hpp"
#include "rrr/system/world.hpp"
#include "site_cli.hpp"

namespace rrr::cli {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadToDeg = 180.0 / kPi;

struct CalKinematicsArgs {
  std::string start_model;
  std::string out;
  std::string residuals;  // CSV of the loop residuals per pose, at the start model and identified
  int poses = 30;
  int approach_poses = 12;  // visited again when a drive's play is not identified (0: never)
  int frames = 10;
  bool sim = false;
  bool send = false;       // give the controller the identified model (not with --sim)
  bool store = false;      // keep it as the state folder's identified model (site.hpp)
  std::string lcm_url = channels::kDefaultUrl;
  double move_timeout_s = 20;
  sim::StageTruthOptions truth;
  // Events in front of the simulated camera while the stage holds one pose (--sim only):
  // "POSE:LED" hides LED 1..3, "POSE:UM" shows the plate UM micrometres off in x and y.
  std::string hide_marker, plate_offset;
};

// "POSE:VALUE" of a --sim-* option; throws UsageError naming the option.
std::pair<int, double> pose_and_value(const std::string& option, const std::string& text) {
  const size_t colon = text.find(':');
  try {
    if (colon == std::string::npos) throw std::invalid_argument("no colon");
    size_t used = 0;
    const int pose = std::stoi(text.substr(0, colon), &used);
    if (used != colon) throw std::invalid_argument("pose");
    const std::string v = text.substr(colon + 1);
    const double value = std::stod(v, &used);
    if (used != v.size() || !std::isfinite(value)) throw std::invalid_argument("value");
    return {pose, value};
  } catch (const std::exception&) {
    throw UsageError(option + " '" + text + "': expected POSE:VALUE, e.g. 5:1");
  }
}

std::string pose_text(const Pose& p) {
  char b[96];
  std::snprintf(b, sizeof b, "(%.4f, %.4f mm, %.4f deg)", p.x_mm, p.y_mm, p.phi_rad * kRadToDeg);
  return b;
}

// One row per measured pose: where it was, its three loop-closure residuals at the start model
// and at the identified one (um), and the robust loss's verdict on it.
std::string residuals_csv(const StageModel& start, const calibration::IdentificationResult& r,
                          const std::vector<calibration::Observation>& obs, const std::vector<size_t>& obs_pose,
                          const std::vector<Pose>& targets) {
  std::string csv =
      "pose,target_x_mm,target_y_mm,target_phi_deg,x_mm,y_mm,phi_deg,start_r1_um,start_r2_um,start_r3_um,"
      "identified_r1_um,identified_r2_um,identified_r3_um,norm_sigma,weight,down_weighted\n";
  char line[512];
  for (size_t n = 0; n < obs.size(); ++n) {
    const std::array<double, 3> before = calibration::loop_closure_residual_mm(start, obs[n]);
    const calibration::PoseResidual& after = r.poses[n];
    const Pose& t = targets[obs_pose[n] - 1];
    const Pose& m = obs[n].pose_stage;
    std::snprintf(line, sizeof line, "%zu,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.3f,%.4g,%d\n",
                  obs_pose[n], t.x_mm, t.y_mm, t.phi_rad * kRadToDeg, m.x_mm, m.y_mm, m.phi_rad * kRadToDeg,
                  before[0] * 1e3, before[1] * 1e3, before[2] * 1e3, after.residual_mm[0] * 1e3,
                  after.residual_mm[1] * 1e3, after.residual_mm[2] * 1e3, after.norm_sigma, after.weight,
                  after.down_weighted ? 1 : 0);
    csv += line;
  }
  return csv;
}

// The simulated camera's events from --sim-hide-marker and --sim-plate-offset, checked.
system::SceneEvents scene_events(const CalKinematicsArgs& a) {
  system::SceneEvents events;
  if (!a.hide_marker.empty()) {
    const auto [pose, led] = pose_and_value("--sim-hide-marker", a.hide_marker);
    if (pose < 1 || pose > a.poses || (led != 1 && led != 2 && led != 3)) {
      throw UsageError("--sim-hide-marker '" + a.hide_marker + "': POSE 1.." + std::to_string(a.poses) + ", LED 1..3");
    }
    events.hide_pose = static_cast<size_t>(pose);
    events.hide_led = static_cast<int>(led);
  }
  if (!a.plate_offset.empty()) {
    const auto [pose, um] = pose_and_value("--sim-plate-offset", a.plate_offset);
    if (pose < 1 || pose > a.poses || std::abs(um) > 1000) {
      throw UsageError("--sim-plate-offset '" + a.plate_offset + "': POSE 1.." + std::to_string(a.poses) +
                       ", at most 1000 um");
    }
    events.offset_pose = static_cast<size_t>(pose);
    events.offset_um = um;
  }
  if (!a.sim && (events.hide_pose != 0 || events.offset_pose != 0)) {
    throw UsageError("--sim-hide-marker and --sim-plate-offset need --sim");
  }
  return events;
}

void check_args(const CalKinematicsArgs& a) {
  if (a.out.empty() && !a.store) throw UsageError("--out FILE or --store is needed: where the identified model goes");
  if (!a.out.empty()) check_output_file("--out", a.out);  // before minutes of stage motion, not after
  if (a.sim && a.send) throw UsageError("--send: only to running processes (without --sim)");
  if (!a.sim && !sim::stage_truth_args(a.truth).empty()) {
    throw UsageError("the simulated stage's truth options (" + sim::stage_truth_args(a.truth).substr(1) +
                     ") need --sim: the running stage has its own (rrr-stage's options)");
  }
  if (!(a.move_timeout_s > 0)) throw UsageError("--move-timeout: a positive number of seconds");
  if (a.poses < 7) throw UsageError("--poses: at least 7 (21 parameters, 3 equations a pose)");
  if (a.frames < 1) throw UsageError("--frames: at least 1");
  if (a.approach_poses < 0) throw UsageError("--approach-poses: 0 or more");
}

void print_pose(size_t n, size_t total, const Pose& target, const calibration::PoseMeans& m) {
  if (!m.usable()) {
    std::printf("pose %zu/%zu: target %s: no measurement (%d frames refused), left out\n", n, total,
                pose_text(target).c_str(), m.frames_refused);
  } else {
    const calibration::Observation& o = m.observation;
    auto side = [](int a) { return a > 0 ? '+' : a < 0 ? '-' : '?'; };
    std::printf("pose %zu/%zu: target %s measured %s from %d frames, encoders (%.6f, %.6f, %.6f) deg "
                "from %d readings, approached %c%c%c\n",
                n, total, pose_text(target).c_str(), pose_text(o.pose_stage).c_str(), m.frames,
                o.theta_joint_rad[0] * kRadToDeg, o.theta_joint_rad[1] * kRadToDeg, o.theta_joint_rad[2] * kRadToDeg,
                m.readings, side(o.approach[0]), side(o.approach[1]), side(o.approach[2]));
  }
  std::fflush(stdout);
}

void print_fit(const calibration::CalibrationRun& run, int frames) {
  const calibration::IdentificationResult& r = run.fit;
  std::printf("stage time: %.3f s for %zu poses (moves, settling, %d frames each)\n", run.stage_time_s,
              run.observations.size(), frames);
  std::printf("noise model: the vision's mean sigma of a frame, %.3f um, %.3f urad\n",
              run.options.noise.sigma_xy_mm * 1e3, run.options.noise.sigma_phi_rad * 1e6);
  std::printf("fit: %zu poses, %d down-weighted, rms loop residual %.3f um, sigma scale %.2f, loss scale "
              "%.1f sigma, %d iterations; condition %.1f at the start, %.1f at the solution\n",
              run.observations.size(), r.outliers, r.residual_rms_mm * 1e3, r.sigma_scale, r.loss_scale_sigma,
              r.iterations, r.at_start.condition, r.at_solution.condition);
  for (size_t n = 0; n < r.poses.size(); ++n) {
    if (!r.poses[n].down_weighted) continue;
    std::printf("  pose %zu down-weighted: residuals %.1f %.1f %.1f um (%.0f sigma), weight %.2g\n",
                run.observation_pose[n], r.poses[n].residual_mm[0] * 1e3, r.poses[n].residual_mm[1] * 1e3,
                r.poses[n].residual_mm[2] * 1e3, r.poses[n].norm_sigma, r.poses[n].weight);
  }
  for (const calibration::Direction& d : r.at_start.unidentifiable) {
    std::printf("  unidentifiable (relative singular value %.2g): %s\n", d.relative_singular_value,
                d.description.c_str());
  }
  std::printf("%-24s %14s %14s %12s\n", "parameter", "start", "identified", "sigma");
  for (int k = 0; k < calibration::kParams; ++k) {
    const calibration::ParameterEstimate& p = r.parameters[k];
    const double f = calibration::is_length(k) ? 1.0 : 1e3;  // mm; angles in mrad
    std::string name = calibration::parameter_name(k);
    if (!calibration::is_length(k)) name = name.substr(0, name.size() - 3) + "mrad";
    std::printf("%-24s %14.6f %14.6f %12.6f%s\n", name.c_str(), p.start * f, p.value * f, p.sigma * f,
                p.held ? " held" : "");
  }
}

// The simulator knows its geometry (at time 0, rigid): what the first move would miss by.
void print_truth_check(const calibration::CalibrationRun& run, const sim::PlantParams& plant) {
  StageModel truth = sim::true_geometry(load_model(plant.nominal_model), plant.flaws);
  for (Chain& c : truth.chains) c.backlash_rad = plant.drive.backlash_rad;
  const calibration::TruthCheck c = calibration::check_against_truth(run, truth);
  std::printf("first move to the 24 paper points on the simulator's geometry (rigid, time 0): with '%s' "
              "max %.2f um, median %.2f um; identified max %.2f um, median %.2f um (per axis: |dx| %.2f um, "
              "|dy| %.2f um)\n",
              run.start.name.c_str(), c.before.max_um, c.before.median_um, c.after.max_um, c.after.median_um,
              c.after.max_abs_dx_um, c.after.max_abs_dy_um);
  std::printf("identified parameters against the simulator's (rigid, time 0): %d of %d free parameters within 3 "
              "sigma, worst %.2f sigma\n", c.within_3_sigma, c.free, c.worst_sigma);
}

// The stage the poses are visited on: the simulated one in this process, or the running
// processes through `lcm` (opened here).
std::unique_ptr<system::StageSession> make_stage(const CalKinematicsArgs& a, const system::WorldParams& wp,
                                                 const system::SceneEvents& events, std::optional<lcm::LCM>& lcm) {
  system::CalibrationStageOptions so;
  so.frames = a.frames;
  so.move_timeout_us = static_cast<int64_t>(a.move_timeout_s * 1e6);
  if (a.sim) return std::make_unique<system::SimCalibrationStage>(wp, so, events);
  lcm.emplace(a.lcm_url);
  if (!lcm->good()) throw std::runtime_error("cannot open LCM at " + a.lcm_url);
  runtime::install_stop_handlers();
  return std::make_unique<system::LiveCalibrationStage>(*lcm, a.lcm_url, so, runtime::stop_requested,
                                                        fresh_message_id);
}

void run_calibrate_kinematics(const CalKinematicsArgs& a) {
  check_args(a);
  const system::SceneEvents events = scene_events(a);
  const StageModel start = load_model(a.start_model);
  system::WorldParams wp;
  try {
    wp.stage.plant = sim::plant_params(a.truth);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  std::optional<lcm::LCM> lcm;
  const std::unique_ptr<system::StageSession> stage = make_stage(a, wp, events, lcm);
  calibration::ProcedureOptions po;
  po.poses = a.poses;
  po.approach_poses = a.approach_poses;
  calibration::ProcedureEvents pe;
  pe.designed = [&](const calibration::PoseDesign& design) {
    std::fprintf(stderr,
                 "calibrate kinematics: %zu poses of %d candidates (D-optimal at '%s'): log det %.2f, "
                 "condition %.1f, smallest singular value %.3g (relative %.3g)\n",
                 design.poses.size(), design.candidates, start.name.c_str(), design.log_det,
                 design.condition, design.min_singular_value, design.min_relative_singular_value);
    if (!a.sim) std::fprintf(stderr, "calibrate kinematics: through the running processes on %s\n", a.lcm_url.c_str());
  };
  pe.pose = print_pose;
  pe.second_round = [](const std::string& drives, size_t n) {
    std::printf("the play of drive %s is not identified (every pose approached from one side); %zu poses again, "
                "moving with the model identified so far\n", drives.c_str(), n);
    std::fflush(stdout);
  };
  calibration::CalibrationRun run;
  try {
    run = calibration::calibrate_kinematics(start, po, *stage, pe);
  } catch (const calibration::MoveNotEnded& e) {
    throw ExitError(ExitCode::timed_out, std::string(e.what()) + " within " + fmt(a.move_timeout_s) +
                                             " s (are rrr-controller, rrr-stage and rrr-vision running?)");
  } catch (const system::Interrupted& e) {
    throw ExitError(ExitCode::interrupted, e.what());
  }
  print_fit(run, a.frames);
  if (a.sim) print_truth_check(run, wp.stage.plant);
  if (!a.out.empty()) {
    system::write_file_atomic(a.out, to_yaml(run.fit.model));
    std::printf("wrote %s\n", a.out.c_str());
  }
  if (a.store) {
    const std::string stored = site::identified_model_path(loaded_site());
    site::store_state_file(stored, to_yaml(run.fit.model));
    std::printf("stored %s (the site's control model `identified`; the previous one kept as .prev)\n",
                stored.c_str());
  }
  if (!a.residuals.empty()) {
    system::write_file_atomic(a.residuals,
                              residuals_csv(start, run.fit, run.observations, run.observation_pose, run.targets));
    std::printf("wrote %s (loop residuals of %zu poses, at '%s' and identified)\n", a.residuals.c_str(),
                run.observations.size(), start.name.c_str());
  }
  if (a.sim) return;
  try {
    const std::string problem = calibration::hand_over_model(run, *stage, a.send);
    if (!problem.empty()) throw ExitError(ExitCode::refused, problem);
  } catch (const system::Interrupted& e) {
    throw ExitError(ExitCode::interrupted, e.what());
  }
  if (a.send) {
    std::printf("sent the identified model on %s: accepted by the controller\n", channels::kModel);
  } else {
    std::printf("the controller still has '%s' (the model the poses were visited with); --send gives it the "
                "identified one\n", start.name.c_str());
  }
}

}  // namespace

void register_calibrate_kinematics(CLI::App& calibrate) {
  auto args = std::make_shared<CalKinematicsArgs>();
  auto* c = calibrate.add_subcommand(
      "kinematics", "Self-calibration: identify the chain parameters from measured poses and encoder angles");
  c->add_option("--start-model", args->start_model, "Model to start from and move with (NAME or FILE)")->required();
  c->add_option("--out", args->out, "Model file to write (YAML, as common/models/); --out or --store is needed");
  c->add_flag("--store", args->store,
              "Keep the model in the site's state folder as models/identified.yaml, the model `identified` "
              "(the previous one as .prev; docs/site.md)");
  c->add_option("--residuals", args->residuals,
                "CSV of each pose's loop residuals at the start model and identified (for scripts/plot_calibration_residuals.py)");
  c->add_option("--poses", args->poses, "Identification poses (D-optimal, none a paper point)")->capture_default_str();
  c->add_option("--frames", args->frames, "Vision frames averaged per pose")->capture_default_str();
  c->add_option("--approach-poses", args->approach_poses,
                "Poses visited again, with the model identified so far, when a drive's play is not identified "
                "(every pose approached from one side; 0: never)")
      ->capture_default_str();
  c->add_flag("--sim", args->sim, "On the simulated stage, in lockstep in this process (else: the running processes)");
  c->add_option("--lcm-url", args->lcm_url, "LCM URL of the running processes (without --sim)")->capture_default_str();
  c->add_flag("--send", args->send, "Give the controller the identified model on RRR_MODEL (without --sim)");
  c->add_option("--move-timeout", args->move_timeout_s, "Seconds each move may take")->capture_default_str();
  sim::add_stage_truth_options(*c, args->truth);
  c->add_option("--sim-hide-marker", args->hide_marker,
                "POSE:LED: the simulated camera does not see LED 1..3 while the stage holds pose POSE (--sim)");
  c->add_option("--sim-plate-offset", args->plate_offset,
                "POSE:UM: the simulated camera sees the plate UM um off in x and y at pose POSE, an outlier (--sim)");
  c->callback([args] { run_calibrate_kinematics(*args); });
}

}  // namespace rrr::cli
