// The whole system in one process, in lockstep over memq://.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "rrr/system/world.hpp"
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

}  // namespace
}  // namespace rrr::system

#include "rrr/system/experiment.hpp"

namespace rrr::system {
namespace {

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

// The paper's experiment, all 240 runs: fuzzy-PI reaches |e_x|, |e_y| < 10 um by the
// simulator's truth at every point with every model in at most 3 adjustments; the
// conventional PI is reported as it comes out (it must at least finish every run).
TEST(Experiment, PapersProtocolWithEveryModelAndController) {
  ExperimentParams p;
  const auto records = run_experiment(p);
  ASSERT_EQ(records.size(), 240u);
  int fuzzy = 0, pi = 0, two = 0;
  for (const ExperimentRecord& r : records) {
    const std::string what = r.run.controller + " " + r.run.model + " point " + std::to_string(r.run.point.number);
    ASSERT_TRUE(r.result.finished) << what;
    if (r.run.controller == "fuzzy-pi") {
      ++fuzzy;
      EXPECT_TRUE(r.result.converged) << what;
      EXPECT_LE(r.result.adjustments, 3) << what;
      EXPECT_LT(std::abs(r.result.final_error_x_um), 10.0) << what;
      EXPECT_LT(std::abs(r.result.final_error_y_um), 10.0) << what;
      two += r.result.adjustments <= 2;
    } else {
      ++pi;
    }
  }
  EXPECT_EQ(fuzzy, 120);
  EXPECT_EQ(pi, 120);
  std::printf("fuzzy-PI: %d of 120 runs within 2 adjustments\n", two);
}

}  // namespace
}  // namespace rrr::system

namespace rrr::system {
namespace {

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
