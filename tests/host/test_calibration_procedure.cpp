// The self-calibration procedure (rrr/calibration/procedure.hpp) in one process: on the simulated
// world in lockstep through the stage of rrr/system/calibration_stage.hpp, and on a stage written
// here that fails where the test says.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "rrr/calibration/procedure.hpp"
#include "rrr/sim/stage_plant.hpp"
#include "rrr/sim/truth_options.hpp"
#include "rrr/system/calibration_stage.hpp"

namespace rrr::calibration {
namespace {

TEST(CalibrationProcedure, TwelvePosesOnTheSimulatedStageMakeTheFirstMoveLandWithin10um) {
  system::WorldParams wp;
  wp.stage.plant = sim::plant_params(sim::StageTruthOptions{});
  system::CalibrationStageOptions so;
  so.frames = 5;
  system::SimCalibrationStage stage(wp, so);
  ProcedureOptions po;
  po.poses = 12;
  int designed = 0, measured = 0;
  ProcedureEvents ev;
  ev.designed = [&](const PoseDesign& d) { designed += static_cast<int>(d.poses.size()); };
  ev.pose = [&](size_t n, size_t total, const Pose&, const PoseMeans& m) {
    ++measured;
    EXPECT_EQ(m.frames, 5) << "pose " << n << "/" << total;
    EXPECT_GT(m.readings, 100) << "pose " << n;  // 1 kHz encoders over the 0.4 s hold
  };
  const StageModel start = load_model("modified-1");
  const CalibrationRun run = calibrate_kinematics(start, po, stage, ev);
  EXPECT_EQ(designed, 12);
  const size_t poses = run.second_round ? 24 : 12;
  EXPECT_EQ(measured, static_cast<int>(poses));
  EXPECT_EQ(run.observations.size(), poses);
  EXPECT_EQ(run.targets.size(), poses);
  ASSERT_TRUE(run.fit.ok) << run.fit.message;
  EXPECT_GT(run.stage_time_s, 0.4 * static_cast<double>(poses));  // a hold of 0.4 s at each, moves besides
  const sim::PlantParams plant = sim::plant_params(sim::StageTruthOptions{});
  StageModel truth = sim::true_geometry(load_model(plant.nominal_model), plant.flaws);
  for (Chain& c : truth.chains) c.backlash_rad = plant.drive.backlash_rad;
  const TruthCheck c = check_against_truth(run, truth);
  std::printf("%zu poses%s: first move with modified-1 max %.1f um, identified max %.2f um (|dx| %.2f, |dy| %.2f)"
              ", %d of %d parameters within 3 sigma\n", poses, run.second_round ? " (two rounds)" : "",
              c.before.max_um, c.after.max_um, c.after.max_abs_dx_um, c.after.max_abs_dy_um, c.within_3_sigma,
              c.free);
  EXPECT_GT(c.before.max_um, 1000.0);
  EXPECT_LE(c.after.max_abs_dx_um, 10.0);
  EXPECT_LE(c.after.max_abs_dy_um, 10.0);
  // The identified model handed over: the simulated controller takes it.
  EXPECT_EQ(hand_over_model(run, stage, true), "");
  EXPECT_GT(stage.simulated_world().controller().state().models.in_use_id, 0);
}

// A stage that measures nothing usable at the poses in `blind`, never ends move `stuck` and
// refuses every model. It stands where the visit before sent it.
class ScriptedStage : public CalibrationStage {
 public:
  std::vector<size_t> blind;
  int32_t stuck = 0;
  std::vector<VisitRequest> visits;
  std::vector<std::string> uploads;
  Visit visit(const VisitRequest& rq) override {
    visits.push_back(rq);
    t_us_ += 1000000;
    Visit v;
    v.ended = rq.number != stuck;
    const Pose here = at_;
    at_ = rq.goal;
    if (rq.pose == 0) return v;
    for (size_t b : blind) {
      if (b == rq.pose) return v;
    }
    v.measured.frames = 10;
    v.measured.readings = 100;
    v.measured.observation.pose_stage = here;
    return v;
  }
  std::string upload(const StageModel& m) override {
    uploads.push_back(m.name);
    return "refused: the controller is in a cycle";
  }
  int64_t now_us() override { return t_us_; }

 private:
  int64_t t_us_ = 0;
  Pose at_{};
};

TEST(CalibrationProcedure, AMoveThatDoesNotEndStopsItNamingTheMove) {
  ScriptedStage stage;
  stage.stuck = 3;
  ProcedureOptions po;
  po.poses = 8;
  try {
    calibrate_kinematics(load_model("theoretical"), po, stage);
    FAIL() << "no MoveNotEnded";
  } catch (const MoveNotEnded& e) {
    EXPECT_EQ(std::string(e.what()).rfind("move 3 to (", 0), 0u) << e.what();
  }
  // Move 3 measured pose 2 first; pose 3 was never reached.
  ASSERT_EQ(stage.visits.size(), 3u);
  EXPECT_EQ(stage.visits[0].pose, 0u);
  EXPECT_EQ(stage.visits[2].pose, 2u);
}

TEST(CalibrationProcedure, PosesWithoutAMeasurementAreLeftOutAndTooFewStopIt) {
  ScriptedStage stage;
  stage.blind = {1, 2, 3};
  ProcedureOptions po;
  po.poses = 9;
  std::vector<size_t> usable;
  ProcedureEvents ev;
  ev.pose = [&](size_t n, size_t, const Pose&, const PoseMeans& m) {
    if (m.usable()) usable.push_back(n);
  };
  EXPECT_THROW(calibrate_kinematics(load_model("theoretical"), po, stage, ev), std::runtime_error);
  EXPECT_EQ(usable, (std::vector<size_t>{4, 5, 6, 7, 8, 9}));
  // Nine poses and the move home, in whose lead-in the last is measured.
  ASSERT_EQ(stage.visits.size(), 10u);
  EXPECT_EQ(stage.visits.front().pose, 0u);
  EXPECT_EQ(stage.visits.back().pose, 9u);
  EXPECT_EQ(stage.visits.back().goal.x_mm, 0.0);
  EXPECT_THROW(calibrate_kinematics(load_model("theoretical"), ProcedureOptions{6, 12}, stage), std::invalid_argument);
}

TEST(CalibrationProcedure, TheStartModelGoesBackOnlyAfterASecondRound) {
  ScriptedStage stage;
  CalibrationRun run;
  run.start = load_model("modified-1");
  run.fit.model = load_model("modified-2");
  EXPECT_EQ(hand_over_model(run, stage, false), "");
  EXPECT_TRUE(stage.uploads.empty());
  run.second_round = true;
  EXPECT_EQ(hand_over_model(run, stage, false),
            "identified model written, but the controller did not take 'modified-1' back: refused: the controller "
            "is in a cycle");
  EXPECT_EQ(hand_over_model(run, stage, true),
            "identified model written but not taken: refused: the controller is in a cycle");
  EXPECT_EQ(stage.uploads, (std::vector<std::string>{"modified-1", "modified-2"}));
}

}  // namespace
}  // namespace rrr::calibration
