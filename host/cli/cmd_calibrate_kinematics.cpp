// rrr calibrate kinematics: the stage identifies its own geometry. Moves to the poses of a
// D-optimal design (rrr::calibration), averages the vision's measurements and the encoders'
// angles at each, fits the chain parameters and writes the model. On the simulated stage in
// lockstep in this process (--sim), or through the running processes over LCM on the real clock
// (as `rrr move`), where --send then gives the controller the identified model on RRR_MODEL.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <utility>
#include <stdexcept>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "cli_common.hpp"
#include "commands.hpp"
#include "exit_codes.hpp"
#include "rrr/calibration/first_move.hpp"
#include "rrr/calibration/kinematic_identification.hpp"
#include "rrr/calibration/pose_design.hpp"
#include "rrr/host/convert.hpp"
#include "rrr/runtime/channels.hpp"
#include "rrr/runtime/inbox.hpp"
#include "rrr/runtime/realtime.hpp"
#include "rrr/system/move_driver.hpp"
#include "rrr_msgs/camera_scene_t.hpp"
#include "rrr_msgs/controller_status_t.hpp"
#include "rrr/sim/truth_options.hpp"
#include "rrr/system/records.hpp"
#include "rrr/system/world.hpp"
#include "rrr/workspace.hpp"
#include "rrr_msgs/encoder_feedback_t.hpp"
#include "rrr_msgs/pose_measurement_t.hpp"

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
  std::string lcm_url = channels::kDefaultUrl;
  double move_timeout_s = 20;
  sim::StageTruthOptions truth;
  // Events in front of the simulated camera while the stage holds one pose (--sim only):
  // "POSE:LED" hides LED 1..3, "POSE:UM" shows the plate UM micrometres off in x and y.
  std::string hide_marker, plate_offset;
};

// What the simulated camera sees while the stage holds pose `pose` (1-based) during its
// measurement window: a hidden LED, a plate seen displaced (a knock, a loose plate).
struct SceneEvents {
  int hide_pose = 0, hide_led = 0;
  int offset_pose = 0;
  double offset_um = 0;
  // Set per pose by the loop below: the pose being measured and its window.
  int measuring = 0;
  int64_t from_us = 0, to_us = 0;
  void apply(rrr_msgs::camera_scene_t& sc) const {
    if (sc.utime < from_us || sc.utime >= to_us || measuring == 0) return;
    if (measuring == hide_pose) sc.hidden_markers = static_cast<int8_t>(sc.hidden_markers | (1 << (hide_led - 1)));
    if (measuring == offset_pose) {
      sc.x_mm += offset_um * 1e-3;
      sc.y_mm += offset_um * 1e-3;
    }
  }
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

// Where the poses are visited: the simulated stage in this process, on its clock, or the running
// processes, on the wall clock. Both run one move whose request goes out lead_us from now.
class PoseRunner {
 public:
  virtual ~PoseRunner() = default;
  virtual lcm::LCM& lcm() = 0;
  virtual int64_t now_us() = 0;
  virtual system::MoveResult run(system::MoveJob job, int64_t lead_us) = 0;
};

class SimRunner final : public PoseRunner {
 public:
  explicit SimRunner(const system::WorldParams& wp) : world_(wp) {}
  lcm::LCM& lcm() override { return world_.lcm(); }
  int64_t now_us() override { return world_.now_us(); }
  system::MoveResult run(system::MoveJob job, int64_t lead_us) override {
    job.start_us = lead_us;  // the world's runs count from its present
    return world_.run(job);
  }

 private:
  system::World world_;
};

class LiveRunner final : public PoseRunner {
 public:
  explicit LiveRunner(const std::string& url) : lcm_(url), url_(url) {
    if (!lcm_.good()) throw std::runtime_error("cannot open LCM at " + url);
    runtime::install_stop_handlers();
  }
  lcm::LCM& lcm() override { return lcm_; }
  int64_t now_us() override { return runtime::wall_clock_us(); }
  system::MoveResult run(system::MoveJob job, int64_t lead_us) override {
    job.start_us = runtime::wall_clock_us() + lead_us;
    // A fresh id per request, so the status of an earlier move is never taken for this one.
    job.request_id = fresh_message_id();
    system::MoveDriver driver(lcm_, job);
    while (!driver.done()) {
      if (runtime::stop_requested()) {
        throw ExitError(ExitCode::interrupted, "interrupted: the controller may still be moving; nothing written");
      }
      lcm_.handleTimeout(10);
      driver.tick(runtime::wall_clock_us());
    }
    return driver.result();
  }
  // Sends `model` on RRR_MODEL and waits for the controller's verdict on it: "" if accepted,
  // else why not.
  std::string send_model(const StageModel& model, double timeout_s) {
    const int32_t model_id = fresh_message_id();
    runtime::Inbox<rrr_msgs::controller_status_t> statuses(lcm_, channels::kStatus, 64);
    const int64_t t0 = runtime::wall_clock_us();
    int64_t next_send = t0;
    int8_t result = rrr_msgs::controller_status_t::MODEL_NONE;
    bool seen = false;
    while (runtime::wall_clock_us() - t0 < static_cast<int64_t>(timeout_s * 1e6) && !seen) {
      if (runtime::wall_clock_us() >= next_send) {  // again each 0.5 s: a lost datagram is not the end
        const auto m = system::model_message(model, runtime::wall_clock_us(), ++seq_, model_id);
        lcm_.publish(channels::kModel, &m);
        next_send += 500000;
      }
      lcm_.handleTimeout(10);
      statuses.take_all([&](const rrr_msgs::controller_status_t& st) {
        if (st.last_model_id == model_id && st.last_model_result != rrr_msgs::controller_status_t::MODEL_NONE) {
          result = st.last_model_result;
          seen = true;
        }
      });
    }
    if (!seen) return "no answer from the controller within " + fmt(timeout_s) + " s on " + url_;
    switch (result) {
      case rrr_msgs::controller_status_t::MODEL_ACCEPTED: return "";
      case rrr_msgs::controller_status_t::MODEL_BUSY: return "refused: the controller is in a cycle";
      case rrr_msgs::controller_status_t::MODEL_INVALID: return "refused: invalid (a length, an elbow, or it does not assemble)";
      case rrr_msgs::controller_status_t::MODEL_OUT_OF_RANGE: return "refused: an angle out of range";
      default: return "refused (result " + std::to_string(int(result)) + ")";
    }
  }

 private:
  lcm::LCM lcm_;
  std::string url_;
  int64_t seq_ = 0;
};

// What the vision and the encoders report inside a window of stage time, summed for the mean.
class Recorder {
 public:
  explicit Recorder(lcm::LCM& lcm) {
    lcm.subscribe(channels::kPose, &Recorder::on_pose, this)->setQueueCapacity(runtime::kLcmQueueMessages);
    lcm.subscribe(channels::kEncoder, &Recorder::on_encoder, this)
        ->setQueueCapacity(runtime::kLcmQueueMessages);
  }
  // Starts a new window [from_us, to_us) of stage time, keeping at most max_frames frames.
  void open(int64_t from_us, int64_t to_us, int max_frames) {
    from_us_ = from_us;
    to_us_ = to_us;
    max_frames_ = max_frames;
    frames = frames_refused = readings = 0;
    x_mm = y_mm = phi_rad = sigma_x_mm = sigma_phi_rad = 0;
    first_counts = {};
    sum_dcounts = {};
    approach = {};
  }
  int frames = 0, frames_refused = 0, readings = 0;
  double x_mm = 0, y_mm = 0, phi_rad = 0, sigma_x_mm = 0, sigma_phi_rad = 0;
  std::array<int64_t, 3> first_counts{}, sum_dcounts{};
  std::array<int, 3> approach{};  // each drive's last direction of motion at the window's readings

  calibration::Observation mean() const {
    calibration::Observation o;
    o.pose_stage = {x_mm / frames, y_mm / frames, phi_rad / frames};
    o.approach = approach;
    for (int i = 0; i < 3; ++i) {
      o.theta_joint_rad[i] = core::host::rad_from_counts(first_counts[i]) +
                             core::host::rad_from_counts(sum_dcounts[i]) / readings;
    }
    return o;
  }

 private:
  void on_pose(const lcm::ReceiveBuffer*, const std::string&, const rrr_msgs::pose_measurement_t* m) {
    if (m->utime < from_us_ || m->utime >= to_us_ || frames >= max_frames_) return;
    // A pose from two markers is flagged: it is left out of the mean, not averaged in.
    if (m->status != rrr_msgs::pose_measurement_t::STATUS_OK) {
      ++frames_refused;
      return;
    }
    ++frames;
    x_mm += m->x_nm * 1e-6;
    y_mm += m->y_nm * 1e-6;
    phi_rad += m->phi_nrad * 1e-9;
    sigma_x_mm += 0.5 * (m->sigma_x_nm + m->sigma_y_nm) * 1e-6;
    sigma_phi_rad += m->sigma_phi_nrad * 1e-9;
  }
  void on_encoder(const lcm::ReceiveBuffer*, const std::string&, const rrr_msgs::encoder_feedback_t* m) {
    if (m->fault != 0) return;
    track_direction(m->theta_counts);
    if (m->utime < from_us_ || m->utime >= to_us_) return;
    approach = direction_;
    for (int i = 0; i < 3; ++i) {
      if (readings == 0) first_counts[i] = m->theta_counts[i];
      // Differences from the first reading, wrapped to half a turn: a mean across +-pi.
      sum_dcounts[i] += wrapped_counts(static_cast<int64_t>(m->theta_counts[i]) - first_counts[i]);
    }
    ++readings;
  }
  // A difference of two 24-bit encoder counts wrapped to half a turn, [-2^23, 2^23).
  static int64_t wrapped_counts(int64_t d) { return ((d + (1 << 23)) % (1 << 24) + (1 << 24)) % (1 << 24) - (1 << 23); }
  // Which way each drive last moved, from every reading, windows or not: a drive that moves
  // kDirectionCounts past the point where it last turned (or started) has turned. Below that
  // (an encoder's dither at rest, a reversal too small to cross a drive's play) it has not.
  static constexpr int64_t kDirectionCounts = 4;
  void track_direction(const int32_t (&counts)[3]) {
    for (int i = 0; i < 3; ++i) {
      if (!tracking_) turn_counts_[i] = counts[i];
      const int64_t d = wrapped_counts(static_cast<int64_t>(counts[i]) - turn_counts_[i]);
      if (d >= kDirectionCounts || d <= -kDirectionCounts) {
        direction_[i] = d > 0 ? 1 : -1;
        turn_counts_[i] = counts[i];
      }
    }
    tracking_ = true;
  }
  bool tracking_ = false;
  std::array<int64_t, 3> turn_counts_{};
  std::array<int, 3> direction_{};
  int64_t from_us_ = 0, to_us_ = 0;
  int max_frames_ = 0;
};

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

void run_calibrate_kinematics(const CalKinematicsArgs& a) {
  check_output_file("--out", a.out);  // before minutes of stage motion, not after
  if (a.sim && a.send) throw UsageError("--send: only to running processes (without --sim)");
  if (!a.sim && !sim::stage_truth_args(a.truth).empty()) {
    throw UsageError("the simulated stage's truth options (" + sim::stage_truth_args(a.truth).substr(1) +
                     ") need --sim: the running stage has its own (rrr-stage's options)");
  }
  if (!(a.move_timeout_s > 0)) throw UsageError("--move-timeout: a positive number of seconds");
  if (a.poses < 7) throw UsageError("--poses: at least 7 (21 parameters, 3 equations a pose)");
  if (a.frames < 1) throw UsageError("--frames: at least 1");
  if (a.approach_poses < 0) throw UsageError("--approach-poses: 0 or more");
  auto events = std::make_shared<SceneEvents>();
  if (!a.hide_marker.empty()) {
    const auto [pose, led] = pose_and_value("--sim-hide-marker", a.hide_marker);
    if (pose < 1 || pose > a.poses || (led != 1 && led != 2 && led != 3)) {
      throw UsageError("--sim-hide-marker '" + a.hide_marker + "': POSE 1.." + std::to_string(a.poses) + ", LED 1..3");
    }
    events->hide_pose = pose;
    events->hide_led = static_cast<int>(led);
  }
  if (!a.plate_offset.empty()) {
    const auto [pose, um] = pose_and_value("--sim-plate-offset", a.plate_offset);
    if (pose < 1 || pose > a.poses || std::abs(um) > 1000) {
      throw UsageError("--sim-plate-offset '" + a.plate_offset + "': POSE 1.." + std::to_string(a.poses) +
                       ", at most 1000 um");
    }
    events->offset_pose = pose;
    events->offset_um = um;
  }
  if (!a.sim && (events->hide_pose != 0 || events->offset_pose != 0)) {
    throw UsageError("--sim-hide-marker and --sim-plate-offset need --sim");
  }
  const StageModel start = load_model(a.start_model);
  calibration::DesignOptions dopt;
  dopt.poses = a.poses;
  const calibration::PoseDesign design = calibration::design_poses(start, dopt);
  if (static_cast<int>(design.poses.size()) < a.poses) {
    throw std::runtime_error("only " + std::to_string(design.poses.size()) + " poses within the margins");
  }
  std::fprintf(stderr,
               "calibrate kinematics: %zu poses of %d candidates (D-optimal at '%s'): log det %.2f, "
               "condition %.1f, smallest singular value %.3g (relative %.3g)\n",
               design.poses.size(), design.candidates, start.name.c_str(), design.log_det,
               design.condition, design.min_singular_value, design.min_relative_singular_value);

  system::WorldParams wp;
  try {
    wp.stage.plant = sim::plant_params(a.truth);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  if (events->hide_pose != 0 || events->offset_pose != 0) {
    wp.stage.scene_events = [events](rrr_msgs::camera_scene_t& sc) { events->apply(sc); };
  }
  std::unique_ptr<PoseRunner> runner;
  LiveRunner* live = nullptr;
  if (a.sim) {
    runner = std::make_unique<SimRunner>(wp);
  } else {
    auto l = std::make_unique<LiveRunner>(a.lcm_url);
    live = l.get();
    runner = std::move(l);
    std::fprintf(stderr, "calibrate kinematics: through the running processes on %s\n", a.lcm_url.c_str());
  }
  Recorder rec(runner->lcm());

  // Each pose's measurements are taken while the stage holds it: during the lead-in of the
  // next move (its request goes out only after the lead-in), from 100 ms after the previous
  // move ended (settled) until the frames are in (the vision runs at 30 Hz). The last pose's
  // lead-in is that of a move home.
  const int64_t settle_us = 100000;
  const int64_t lead_us = settle_us + (a.frames + 3) * 34000;
  std::vector<Pose> targets;     // every pose visited, in order: pose n is targets[n - 1]
  std::vector<calibration::Observation> obs;
  std::vector<size_t> obs_pose;  // each observation's pose number, 1-based
  double sigma_xy_mm = 0, sigma_phi_rad = 0;
  const int64_t begin_us = runner->now_us();
  // Visits `poses` in order with `with` as the controller's model, then home; each pose is
  // measured in the lead-in of the move after it.
  auto visit = [&](const std::vector<Pose>& poses, const StageModel& with) {
  const size_t base = targets.size();
  targets.insert(targets.end(), poses.begin(), poses.end());
  const size_t total = targets.size();
  for (size_t k = 0; k <= poses.size(); ++k) {
    const Pose goal = k < poses.size() ? poses[k] : Pose{};
    system::MoveJob job;
    job.target = goal;
    job.model = with;
    job.request_id = static_cast<int32_t>(base + k + 1);
    job.max_adjustments = 1;  // only to get near the pose: where it stands is measured
    job.tolerance_xy_mm = 1.0;
    job.timeout_us = static_cast<int64_t>(a.move_timeout_s * 1e6);
    job.trajectory_period_us = 0;
    const int64_t t0 = runner->now_us();
    rec.open(t0 + settle_us, t0 + lead_us, a.frames);
    const size_t n = base + k;  // pose n (1-based) is measured in this lead-in (none for k = 0)
    events->measuring = k > 0 ? static_cast<int>(n) : 0;
    events->from_us = t0 + settle_us;
    events->to_us = t0 + lead_us;
    const system::MoveResult r = runner->run(job, lead_us);
    if (k > 0) {
      const Pose& target = targets[n - 1];
      if (rec.frames == 0 || rec.readings == 0) {
        std::printf("pose %zu/%zu: target %s: no measurement (%d frames refused), left out\n", n,
                    total, pose_text(target).c_str(), rec.frames_refused);
      } else {
        obs.push_back(rec.mean());
        obs_pose.push_back(n);
        // A frame's sigma, not the mean's: averaging takes out the frame noise, not the camera's
        // errors over its field (calibration, distortion), which are of the same order.
        sigma_xy_mm += rec.sigma_x_mm / rec.frames;
        sigma_phi_rad += rec.sigma_phi_rad / rec.frames;
        const calibration::Observation& o = obs.back();
        auto side = [](int a) { return a > 0 ? '+' : a < 0 ? '-' : '?'; };
        std::printf("pose %zu/%zu: target %s measured %s from %d frames, encoders (%.6f, %.6f, %.6f) deg "
                    "from %d readings, approached %c%c%c\n",
                    n, total, pose_text(target).c_str(), pose_text(o.pose_stage).c_str(),
                    rec.frames, o.theta_joint_rad[0] * kRadToDeg, o.theta_joint_rad[1] * kRadToDeg,
                    o.theta_joint_rad[2] * kRadToDeg, rec.readings, side(o.approach[0]), side(o.approach[1]),
                    side(o.approach[2]));
      }
      std::fflush(stdout);
    }
    if (!r.finished) {
      throw ExitError(ExitCode::timed_out, "move " + std::to_string(base + k + 1) + " to " + pose_text(goal) +
                                               " did not end within " + fmt(a.move_timeout_s) +
                                               " s (are rrr-controller, rrr-stage and rrr-vision running?)");
    }
  }
  };
  visit(design.poses, start);
  if (obs.size() < 7) throw std::runtime_error("fewer than 7 poses measured");

  calibration::IdentificationOptions iopt;
  auto fit = [&] {
    iopt.noise.sigma_xy_mm = sigma_xy_mm / static_cast<double>(obs.size());
    iopt.noise.sigma_phi_rad = sigma_phi_rad / static_cast<double>(obs.size());
    calibration::IdentificationResult f = calibration::identify_kinematics(start, obs, iopt);
    if (!f.ok) throw std::runtime_error("identification failed: " + f.message);
    return f;
  };
  calibration::IdentificationResult r = fit();
  // A drive's play shows only between poses it reached from opposite sides. The start model's
  // first moves miss by up to millimetres, so their corrections, which end each move, turn
  // every drive the same way at every pose: the play and the encoder zero are then one. The
  // model identified so far needs no correction, so with it each drive ends its move in the
  // direction it travelled from the pose before, and those differ from pose to pose.
  std::string play_held;
  for (int i = 0; i < 3; ++i) {
    if (r.parameters[calibration::kParamsPerChain * i + calibration::kBacklash].held) {
      play_held += (play_held.empty() ? "" : ", ") + std::to_string(i + 1);
    }
  }
  bool controller_has_start = true;
  if (!play_held.empty() && a.approach_poses > 0) {
    const size_t n2 = std::min<size_t>(static_cast<size_t>(a.approach_poses), design.poses.size());
    std::printf("the play of drive %s is not identified (every pose approached from one side); %zu poses again, "
                "moving with the model identified so far\n", play_held.c_str(), n2);
    std::fflush(stdout);
    visit(std::vector<Pose>(design.poses.begin(), design.poses.begin() + static_cast<std::ptrdiff_t>(n2)), r.model);
    controller_has_start = false;
    r = fit();
  }
  // The stage's clock from the first move's start to the end of the last move home: the moves,
  // the settling and the frames (the fit's computing time is not on it).
  std::printf("stage time: %.3f s for %zu poses (moves, settling, %d frames each)\n", (runner->now_us() - begin_us) * 1e-6,
              obs.size(), a.frames);
  std::printf("noise model: the vision's mean sigma of a frame, %.3f um, %.3f urad\n",
              iopt.noise.sigma_xy_mm * 1e3, iopt.noise.sigma_phi_rad * 1e6);
  std::printf("fit: %zu poses, %d down-weighted, rms loop residual %.3f um, sigma scale %.2f, loss scale "
              "%.1f sigma, %d iterations; condition %.1f at the start, %.1f at the solution\n",
              obs.size(), r.outliers, r.residual_rms_mm * 1e3, r.sigma_scale, r.loss_scale_sigma, r.iterations,
              r.at_start.condition, r.at_solution.condition);
  for (size_t n = 0; n < r.poses.size(); ++n) {
    if (!r.poses[n].down_weighted) continue;
    std::printf("  pose %zu down-weighted: residuals %.1f %.1f %.1f um (%.0f sigma), weight %.2g\n", obs_pose[n],
                r.poses[n].residual_mm[0] * 1e3, r.poses[n].residual_mm[1] * 1e3,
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
  if (a.sim) {
    // The simulator knows its geometry (at time 0, rigid): what the first move would miss by.
    StageModel truth = sim::true_geometry(load_model(wp.stage.plant.nominal_model), wp.stage.plant.flaws);
    for (Chain& c : truth.chains) c.backlash_rad = wp.stage.plant.drive.backlash_rad;
    const calibration::FirstMove before = calibration::first_move(start, truth);
    const calibration::FirstMove after = calibration::first_move(r.model, truth);
    std::printf("first move to the 24 paper points on the simulator's geometry (rigid, time 0): with '%s' "
                "max %.2f um, median %.2f um; identified max %.2f um, median %.2f um (per axis: |dx| %.2f um, "
                "|dy| %.2f um)\n",
                start.name.c_str(), before.max_um, before.median_um, after.max_um, after.median_um,
                after.max_abs_dx_um, after.max_abs_dy_um);
    // Each identified parameter against the simulator's: within 3 of its reported sigmas?
    const std::array<double, calibration::kParams> tp = calibration::model_parameters(truth);
    int free = 0, within = 0;
    double worst = 0;
    for (int k = 0; k < calibration::kParams; ++k) {
      const calibration::ParameterEstimate& p = r.parameters[k];
      if (p.held || !(p.sigma > 0)) continue;
      double d = p.value - tp[k];
      if (!calibration::is_length(k)) d = std::remainder(d, 2 * kPi);
      const double ratio = std::abs(d) / p.sigma;
      ++free;
      within += ratio <= 3.0 ? 1 : 0;
      worst = std::max(worst, ratio);
    }
    std::printf("identified parameters against the simulator's (rigid, time 0): %d of %d free parameters within 3 "
                "sigma, worst %.2f sigma\n", within, free, worst);
  }
  system::write_file_atomic(a.out, to_yaml(r.model));
  std::printf("wrote %s\n", a.out.c_str());
  if (!a.residuals.empty()) {
    system::write_file_atomic(a.residuals, residuals_csv(start, r, obs, obs_pose, targets));
    std::printf("wrote %s (loop residuals of %zu poses, at '%s' and identified)\n", a.residuals.c_str(), obs.size(),
                start.name.c_str());
  }
  if (live != nullptr) {
    if (!a.send) {
      if (!controller_has_start) {
        // The second round moved with the model identified so far: the controller gets its
        // start model back, as without that round.
        const std::string refusal = live->send_model(start, 3.0);
        if (!refusal.empty()) {
          throw ExitError(ExitCode::refused, "identified model written, but the controller did not take '" + start.name +
                                                 "' back: " + refusal);
        }
      }
      std::printf("the controller still has '%s' (the model the poses were visited with); --send gives it the "
                  "identified one\n", start.name.c_str());
      return;
    }
    const std::string refusal = live->send_model(r.model, 3.0);
    if (!refusal.empty()) throw ExitError(ExitCode::refused, "identified model written but not taken: " + refusal);
    std::printf("sent the identified model on %s: accepted by the controller\n", channels::kModel);
  }
}

}  // namespace

void register_calibrate_kinematics(CLI::App& calibrate) {
  auto args = std::make_shared<CalKinematicsArgs>();
  auto* c = calibrate.add_subcommand(
      "kinematics", "Self-calibration: identify the chain parameters from measured poses and encoder angles");
  c->add_option("--start-model", args->start_model, "Model to start from and move with (NAME or FILE)")->required();
  c->add_option("--out", args->out, "Model file to write (YAML, as common/models/)")->required();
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
