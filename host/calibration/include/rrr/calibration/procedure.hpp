// The self-calibration as a procedure: designs the poses, visits them, fits, and visits a
// second round with the model identified so far when a drive's play is not identified; then
// hands the controller the model it should keep. It reaches the stage only through
// CalibrationStage (the simulated world in lockstep, or the running processes: rrr/system/
// calibration_stage.hpp), so it is the same procedure for both and a test runs it in one
// process. Pure like the rest of rrr::calibration: no LCM, no clock, no process, no output.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "rrr/calibration/first_move.hpp"
#include "rrr/calibration/kinematic_identification.hpp"
#include "rrr/calibration/pose_design.hpp"
#include "rrr/kinematics.hpp"
#include "rrr/stage_model.hpp"

namespace rrr::calibration {

// What the vision and the encoders said while the stage held a pose: the means (the
// observation) and what they were taken from.
struct PoseMeans {
  int frames = 0, frames_refused = 0, readings = 0;
  Observation observation;
  double sigma_xy_mm = 0, sigma_phi_rad = 0;  // a frame's sigma, the mean over the frames
  bool usable() const { return frames > 0 && readings > 0; }
};

struct VisitRequest {
  Pose goal;
  const StageModel* model = nullptr;  // the controller's model for the move
  int32_t number = 0;                 // the move's number in the procedure, 1-based
  size_t pose = 0;                    // the pose it stands at before the move, to measure (1-based; 0: none)
};

struct Visit {
  bool ended = false;                 // the controller reported an end of the move
  PoseMeans measured;                 // where it stood before the move (with VisitRequest::pose)
};

// The stage as the procedure needs it.
class CalibrationStage {
 public:
  virtual ~CalibrationStage() = default;
  // With a pose number, measures where the stage stands (the goal of the visit before) while it
  // holds; then moves to the goal with the model (near it is enough: where it stands is what
  // the next visit measures). Each pose is measured in the lead-in of the move after it, the
  // last in that of the move home.
  virtual Visit visit(const VisitRequest& request) = 0;
  // Gives the controller `model`: "" when it took it, else why not.
  virtual std::string upload(const StageModel& model) = 0;
  virtual int64_t now_us() = 0;  // the stage's clock
};

// A move that did not end: the procedure stops there, nothing identified.
class MoveNotEnded : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ProcedureOptions {
  int poses = 30;           // D-optimal, at least 7 (21 parameters, 3 equations a pose)
  int approach_poses = 12;  // visited again when a drive's play is not identified (0: never)
};

struct ProcedureEvents {
  // The poses chosen, before the first move.
  std::function<void(const PoseDesign& design)> designed;
  // Pose n of `total` measured (or, not usable, left out).
  std::function<void(size_t n, size_t total, const Pose& target, const PoseMeans& m)> pose;
  // A second round of `poses` poses, for the play of these drives ("2, 3").
  std::function<void(const std::string& drives, size_t poses)> second_round;
};

struct CalibrationRun {
  StageModel start;
  PoseDesign design;
  std::vector<Pose> targets;        // every pose visited, in order: pose n is targets[n - 1]
  std::vector<Observation> observations;
  std::vector<size_t> observation_pose;  // each observation's pose number, 1-based
  IdentificationOptions options;    // as the last fit used them (its noise model)
  IdentificationResult fit;
  bool second_round = false;        // the controller then moved with the model of the first fit
  double stage_time_s = 0;          // the stage's clock over the visits (moves, settling, frames)
};

// Throws std::invalid_argument for bad options, std::runtime_error when too few poses fit the
// margins or were measured or the fit fails, MoveNotEnded when a move does not end.
CalibrationRun calibrate_kinematics(const StageModel& start, const ProcedureOptions& options,
                                    CalibrationStage& stage, const ProcedureEvents& events = {});

// The model the controller keeps: the identified one with `send_identified`; otherwise the start
// model, given back if the second round moved with another. "" when that went well, else what
// went wrong.
std::string hand_over_model(const CalibrationRun& run, CalibrationStage& stage, bool send_identified);

// The identified model against a known geometry (the simulator's truth): the first moves to the
// paper points with the start and the identified model, and how many free parameters lie within
// 3 of their sigmas of the truth's.
struct TruthCheck {
  FirstMove before, after;
  int free = 0, within_3_sigma = 0;
  double worst_sigma = 0;
};
TruthCheck check_against_truth(const CalibrationRun& run, const StageModel& truth);

}  // namespace rrr::calibration
