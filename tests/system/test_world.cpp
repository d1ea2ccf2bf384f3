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
