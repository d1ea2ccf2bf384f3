#include "rrr/calibration/procedure.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace rrr::calibration {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The drives whose play the fit held (no pose approached from both sides): "1, 3", or "".
std::string play_held(const IdentificationResult& r) {
  std::string held;
  for (int i = 0; i < 3; ++i) {
    if (r.parameters[kParamsPerChain * i + kBacklash].held) held += (held.empty() ? "" : ", ") + std::to_string(i + 1);
  }
  return held;
}

// The procedure's state across its rounds: what was visited and measured.
struct Visits {
  CalibrationStage& stage;
  const ProcedureEvents& events;
  CalibrationRun& run;
  double sigma_xy_mm = 0, sigma_phi_rad = 0;  // sums of each measured pose's frame sigma

  // Visits `poses` in order with `with` as the controller's model, then home; each pose is
  // measured in the lead-in of the move after it.
  void round(const std::vector<Pose>& poses, const StageModel& with) {
    const size_t base = run.targets.size();
    run.targets.insert(run.targets.end(), poses.begin(), poses.end());
    for (size_t k = 0; k <= poses.size(); ++k) {
      VisitRequest rq;
      rq.goal = k < poses.size() ? poses[k] : Pose{};
      rq.model = &with;
      rq.number = static_cast<int32_t>(base + k + 1);
      rq.pose = k > 0 ? base + k : 0;
      const Visit v = stage.visit(rq);
      if (rq.pose != 0) take(rq.pose, v.measured);
      if (!v.ended) {
        char t[160];
        std::snprintf(t, sizeof t, "move %d to (%.4f, %.4f mm, %.4f deg) did not end", int(rq.number), rq.goal.x_mm,
                      rq.goal.y_mm, rq.goal.phi_rad * 180.0 / kPi);
        throw MoveNotEnded(t);
      }
    }
  }

  void take(size_t n, const PoseMeans& m) {
    if (m.usable()) {
      run.observations.push_back(m.observation);
      run.observation_pose.push_back(n);
      // A frame's sigma, not the mean's: averaging takes out the frame noise, not the camera's
      // errors over its field (calibration, distortion), which are of the same order.
      sigma_xy_mm += m.sigma_xy_mm;
      sigma_phi_rad += m.sigma_phi_rad;
    }
    if (events.pose) events.pose(n, run.targets.size(), run.targets[n - 1], m);
  }

  void fit() {
    const double n = static_cast<double>(run.observations.size());
    run.options.noise.sigma_xy_mm = sigma_xy_mm / n;
    run.options.noise.sigma_phi_rad = sigma_phi_rad / n;
    run.fit = identify_kinematics(run.start, run.observations, run.options);
    if (!run.fit.ok) throw std::runtime_error("identification failed: " + run.fit.message);
  }
};

}  // namespace

CalibrationRun calibrate_kinematics(const StageModel& start, const ProcedureOptions& o, CalibrationStage& stage,
                                    const ProcedureEvents& events) {
  if (o.poses < 7) throw std::invalid_argument("poses: at least 7 (21 parameters, 3 equations a pose)");
  if (o.approach_poses < 0) throw std::invalid_argument("approach poses: 0 or more");
  CalibrationRun run;
  run.start = start;
  DesignOptions dopt;
  dopt.poses = o.poses;
  run.design = design_poses(start, dopt);
  if (static_cast<int>(run.design.poses.size()) < o.poses) {
    throw std::runtime_error("only " + std::to_string(run.design.poses.size()) + " poses within the margins");
  }
  if (events.designed) events.designed(run.design);
  const int64_t begin_us = stage.now_us();
  Visits visits{stage, events, run};
  visits.round(run.design.poses, start);
  if (run.observations.size() < 7) throw std::runtime_error("fewer than 7 poses measured");
  visits.fit();
  // A drive's play shows only between poses it reached from opposite sides. The start model's
  // first moves miss by up to millimetres, so their corrections, which end each move, turn
  // every drive the same way at every pose: the play and the encoder zero are then one. The
  // model identified so far needs no correction, so with it each drive ends its move in the
  // direction it travelled from the pose before, and those differ from pose to pose.
  const std::string held = play_held(run.fit);
  if (!held.empty() && o.approach_poses > 0) {
    const size_t n2 = std::min<size_t>(static_cast<size_t>(o.approach_poses), run.design.poses.size());
    if (events.second_round) events.second_round(held, n2);
    const StageModel first_fit = run.fit.model;
    visits.round(std::vector<Pose>(run.design.poses.begin(), run.design.poses.begin() + static_cast<std::ptrdiff_t>(n2)),
                 first_fit);
    run.second_round = true;
    visits.fit();
  }
  // The stage's clock from the first move's start to the end of the last move home: the moves,
  // the settling and the frames (the fit's computing time is not on it).
  run.stage_time_s = (stage.now_us() - begin_us) * 1e-6;
  return run;
}

std::string hand_over_model(const CalibrationRun& run, CalibrationStage& stage, bool send_identified) {
  if (send_identified) {
    const std::string refusal = stage.upload(run.fit.model);
    return refusal.empty() ? "" : "identified model written but not taken: " + refusal;
  }
  if (!run.second_round) return "";
  // The second round moved with the model identified so far: the controller gets its start
  // model back, as without that round.
  const std::string refusal = stage.upload(run.start);
  return refusal.empty() ? ""
                         : "identified model written, but the controller did not take '" + run.start.name +
                               "' back: " + refusal;
}

TruthCheck check_against_truth(const CalibrationRun& run, const StageModel& truth) {
  TruthCheck c;
  c.before = first_move(run.start, truth);
  c.after = first_move(run.fit.model, truth);
  const std::array<double, kParams> tp = model_parameters(truth);
  for (int k = 0; k < kParams; ++k) {
    const ParameterEstimate& p = run.fit.parameters[k];
    if (p.held || !(p.sigma > 0)) continue;
    double d = p.value - tp[k];
    if (!is_length(k)) d = std::remainder(d, 2 * kPi);
    const double ratio = std::abs(d) / p.sigma;
    ++c.free;
    c.within_3_sigma += ratio <= 3.0 ? 1 : 0;
    c.worst_sigma = std::max(c.worst_sigma, ratio);
  }
  return c;
}

}  // namespace rrr::calibration
