// The whole system in one process, in lockstep over memq://.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>

#include "rrr/system/experiment.hpp"
#include "rrr/system/world.hpp"
#include "rrr/vision_service/vision_node.hpp"
#include "rrr_msgs/move_request_t.hpp"

namespace rrr::system {
namespace {

TEST(World, FuzzyPiReachesAPaperPoint) {
  World w(WorldParams{});
  MoveJob job;
  job.target = Pose{30, 60, 0};
  job.model = load_model("modified-1");
  job.controller = rrr_msgs::move_request_t::CONTROLLER_FUZZY_PI;
  const MoveResult r = w.run(job);
  std::printf("finished %d converged %d state %d reason %d adjustments %d first %.1f um final %.2f %.2f um %.2f urad, measured %.2f %.2f, t %.2f s\n",
              r.finished, r.converged, r.state, r.reason, r.adjustments, r.first_move_error_um,
              r.final_error_x_um, r.final_error_y_um, r.final_error_phi_urad, r.measured_error_x_um,
              r.measured_error_y_um, r.sim_time_s);
  ASSERT_TRUE(r.finished);
  EXPECT_TRUE(r.converged);
  EXPECT_LT(std::abs(r.final_error_x_um), 10.0);
  EXPECT_LT(std::abs(r.final_error_y_um), 10.0);
}


// The move to (30, 60) mm with modified-1 (two corrections) at 2 to 100 frames per second:
// converged every time, and a correction costs a settle and the frames it waits for, so a move
// at a slow rate takes at most about one frame period per evaluation longer than at 30 fps.
// Before the waits followed the camera's period, 10 fps took 9.7-35.8 s and 5 fps never ended.
TEST(World, AMoveConvergesAtEveryCameraRate) {
  double at30_s = 0;
  for (int fps : {30, 2, 5, 10, 100}) {
    WorldParams wp;
    wp.stage.camera_period_us = 1000000 / fps;
    World w(wp);
    MoveJob job;
    job.target = Pose{30, 60, 0};
    job.model = load_model("modified-1");
    job.controller = rrr_msgs::move_request_t::CONTROLLER_FUZZY_PI;
    const MoveResult r = w.run(job);
    std::printf("%3d fps: %s in %.3f s of stage time, %d adjustments, final error %.2f %.2f um\n", fps,
                r.converged ? "converged" : "NOT converged", r.sim_time_s, r.adjustments, r.final_error_x_um,
                r.final_error_y_um);
    ASSERT_TRUE(r.finished) << fps << " fps";
    EXPECT_TRUE(r.converged) << fps << " fps, reason " << int(r.reason);
    if (fps == 30) at30_s = r.sim_time_s;
    const double period_s = 1.0 / fps;
    EXPECT_LE(r.sim_time_s, at30_s + (r.adjustments + 1) * (period_s + 0.02)) << fps << " fps";
  }
}

TEST(World, SameScenarioGivesTheSameResultEveryRun) {
  MoveJob job;
  job.target = Pose{-60, 30, 0};
  job.model = load_model("modified-4");
  job.controller = rrr_msgs::move_request_t::CONTROLLER_PI;
  World a(WorldParams{}), b(WorldParams{});
  const MoveResult ra = a.run(job), rb = b.run(job);
  EXPECT_EQ(ra.adjustments, rb.adjustments);
  EXPECT_EQ(ra.final_error_x_um, rb.final_error_x_um);
  EXPECT_EQ(ra.final_error_y_um, rb.final_error_y_um);
  EXPECT_EQ(ra.sim_time_s, rb.sim_time_s);
}

// The paper's experiment, all 240 runs, against what the table of docs/experiment.md
// states: every run converges by the simulator's truth (|e_x|, |e_y| < 10 um), each controller
// and model needs at most the table's maximum of adjustments, its worst final error is at most
// the table's (printed to 0.01 um, so + 0.005), and the fuzzy-PI needs 2 or fewer in at least
// 108 of its 120 runs. A change of these figures is a change of that page too.
TEST(Experiment, PapersProtocolWithEveryModelAndController) {
  struct Claim {
    int max_adjustments;
    double worst_final_um;
  };
  const std::map<std::pair<std::string, std::string>, Claim> readme = {
      {{"fuzzy-pi", "theoretical"}, {1, 0.82}}, {{"fuzzy-pi", "modified-1"}, {3, 4.73}},
      {{"fuzzy-pi", "modified-2"}, {3, 3.89}},  {{"fuzzy-pi", "modified-3"}, {3, 3.89}},
      {{"fuzzy-pi", "modified-4"}, {3, 5.23}},  {{"pi", "theoretical"}, {1, 0.95}},
      {{"pi", "modified-1"}, {3, 3.42}},        {{"pi", "modified-2"}, {3, 3.03}},
      {{"pi", "modified-3"}, {3, 3.03}},        {{"pi", "modified-4"}, {3, 2.51}},
  };
  struct Seen {
    int runs = 0, converged = 0, max_adjustments = 0;
    double worst_final_um = 0;
  };
  std::map<std::pair<std::string, std::string>, Seen> seen;
  ExperimentParams p;
  const auto records = run_experiment(p);
  ASSERT_EQ(records.size(), 240u);
  int two = 0;
  for (const ExperimentRecord& r : records) {
    const std::string what = r.run.controller + " " + r.run.model + " point " + std::to_string(r.run.point.number);
    ASSERT_TRUE(r.result.finished) << what;
    EXPECT_TRUE(r.result.converged) << what;
    EXPECT_LT(std::abs(r.result.final_error_x_um), 10.0) << what;
    EXPECT_LT(std::abs(r.result.final_error_y_um), 10.0) << what;
    Seen& s = seen[{r.run.controller, r.run.model}];
    ++s.runs;
    s.converged += r.result.converged;
    s.max_adjustments = std::max(s.max_adjustments, r.result.adjustments);
    s.worst_final_um = std::max({s.worst_final_um, std::abs(r.result.final_error_x_um),
                                 std::abs(r.result.final_error_y_um)});
    if (r.run.controller == "fuzzy-pi") two += r.result.adjustments <= 2;
  }
  ASSERT_EQ(seen.size(), readme.size());
  for (const auto& [key, claim] : readme) {
    const std::string what = key.first + " " + key.second;
    ASSERT_EQ(seen.count(key), 1u) << what;
    const Seen& s = seen.at(key);
    std::printf("%-9s %-12s converged %d/%d, max adjustments %d (docs %d), worst final %.2f um (docs %.2f)\n",
                key.first.c_str(), key.second.c_str(), s.converged, s.runs, s.max_adjustments,
                claim.max_adjustments, s.worst_final_um, claim.worst_final_um);
    EXPECT_EQ(s.runs, 24) << what;
    EXPECT_EQ(s.converged, 24) << what;
    EXPECT_LE(s.max_adjustments, claim.max_adjustments) << what;
    EXPECT_LE(s.worst_final_um, claim.worst_final_um + 0.005) << what;
  }
  std::printf("fuzzy-PI: %d of 120 runs within 2 adjustments (docs/experiment.md: 108)\n", two);
  EXPECT_GE(two, 108);
}

// What the host puts on the wire: a target beyond the int32 nm range saturates (it used to wrap
// to the other side of the stage), a NaN is not sent at all, and a NaN pose is "no pose".
TEST(Wire, MoveRequestsSaturateAndANaNIsNotSent) {
  MoveJob job;
  job.target = Pose{2150.0, -2150.0, 0.1};
  const rrr_msgs::move_request_t m = move_message(job);
  EXPECT_EQ(m.x_nm, INT32_MAX);
  EXPECT_EQ(m.y_nm, INT32_MIN);
  EXPECT_EQ(m.phi_nrad, 100000000);
  job.target.x_mm = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(move_message(job), std::invalid_argument);
  lcm::LCM lcm("memq://");
  EXPECT_THROW(MoveDriver(lcm, job), std::invalid_argument);
  StageModel model = load_model("theoretical");
  model.chains[1].beta_rad = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(model_message(model, 0, 1), std::invalid_argument);
}

TEST(Wire, AVisionMeasurementWithANaNIsPublishedAsNoPose) {
  using P = rrr_msgs::pose_measurement_t;
  vision::Measurement m;
  m.status = vision::MeasureStatus::ok;
  m.markers = 3;
  m.X_stage_platform = Pose{1.0, -2.0, 0.01};
  m.covariance = Eigen::Matrix3d::Identity() * 1e-8;
  const P ok = vision_service::to_message(m, 5, 1, 0);
  EXPECT_EQ(ok.status, P::STATUS_OK);
  EXPECT_EQ(ok.x_nm, 1000000);
  EXPECT_EQ(ok.y_nm, -2000000);
  EXPECT_EQ(ok.phi_nrad, 10000000);
  EXPECT_EQ(ok.sigma_x_nm, 100);
  m.X_stage_platform.y_mm = std::numeric_limits<double>::quiet_NaN();
  const P bad = vision_service::to_message(m, 5, 2, 0);
  EXPECT_EQ(bad.status, P::STATUS_NO_POSE);
  EXPECT_EQ(bad.x_nm, 0);
  EXPECT_EQ(bad.y_nm, 0);
  m.X_stage_platform.y_mm = -2.0;
  m.covariance(2, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(vision_service::to_message(m, 5, 3, 0).status, P::STATUS_NO_POSE);
}


// Successive moves with their own request ids each get their own result (the controller must
// not take a new request for a repeat of the last one).
TEST(World, SuccessiveMovesEachRunTheirOwnCycle) {
  World w(WorldParams{});
  MoveJob a;
  a.target = Pose{30, 60, 0};
  a.model = load_model("modified-1");
  a.request_id = 7;
  const MoveResult ra = w.run(a);
  MoveJob b = a;
  b.target = Pose{-30, 0, 0.05};
  b.request_id = 8;
  const MoveResult rb = w.run(b);
  ASSERT_TRUE(ra.converged);
  ASSERT_TRUE(rb.converged);
  EXPECT_LT(std::abs(rb.final_error_x_um), 10.0);
  EXPECT_LT(std::abs(rb.final_error_y_um), 10.0);
  EXPECT_NE(ra.final_error_x_um, rb.final_error_x_um);
  // The same id again after that move ended is a new request, not a repeat.
  MoveJob c = b;
  c.target = Pose{0, -60, 0};
  const MoveResult rc = w.run(c);
  ASSERT_TRUE(rc.converged);
  EXPECT_GE(rc.adjustments, 1);
  EXPECT_LT(std::abs(rc.final_error_x_um), 10.0);
  EXPECT_LT(std::abs(rc.final_error_y_um), 10.0);
}

}  // namespace
}  // namespace rrr::system
