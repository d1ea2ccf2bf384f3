// The host's side of a move (rrr/system/move_client.hpp) and its commands to the controller
// (controller_commands.hpp), in lockstep in one process: against the whole simulated system, a
// controller alone (no drives) or nothing at all. How each move ends and how soon.
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "rrr/controller/controller_node.hpp"
#include "rrr/convert/convert.hpp"
#include "rrr/runtime/channels.hpp"
#include "rrr/runtime/node.hpp"
#include "rrr/system/controller_commands.hpp"
#include "rrr/system/move_client.hpp"
#include "rrr/system/world.hpp"

namespace rrr::system {
namespace {

using S = rrr_msgs::controller_status_t;

MoveJob job_to(Pose target, int32_t request_id = 7) {
  MoveJob job;
  job.target = target;
  job.model = load_model("modified-1");
  job.request_id = request_id;
  job.timeout_us = 60000000;
  return job;
}

// Another sender on the bus: publishes `m` once at t_us (a second host, an operator's stop).
class SendsAt : public runtime::Node {
 public:
  SendsAt(lcm::LCM& lcm, int64_t t_us, rrr_msgs::move_request_t m) : lcm_(lcm), t_us_(t_us), m_(m) {}
  const char* name() const override { return "sender"; }
  int8_t id() const override { return 0; }
  void tick(int64_t t_us) override {
    if (sent_ || t_us < t_us_) return;
    m_.utime = t_us;
    lcm_.publish(channels::kMove, &m_);
    sent_ = true;
  }

 private:
  lcm::LCM& lcm_;
  int64_t t_us_;
  rrr_msgs::move_request_t m_;
  bool sent_ = false;
};

// The client alone on the bus, or with the nodes given, from t = 0 until it is done.
MoveResult run_alone(lcm::LCM& lcm, MoveClient& client, const std::vector<runtime::Node*>& others = {}) {
  std::vector<runtime::Node*> nodes = others;
  nodes.push_back(&client);
  runtime::run_lockstep(lcm, nodes, 0, 600000000, [&](int64_t) { return client.done(); });
  return client.result();
}

TEST(MoveClient, NoControllerStatusIsKnownAtTheEndOfTheAnswerWindowNotTheTimeOut) {
  lcm::LCM lcm("memq://");
  MoveClient client(lcm, job_to({30, 60, 0}));
  const MoveResult r = run_alone(lcm, client);
  EXPECT_EQ(r.end, MoveEnd::no_status);
  EXPECT_TRUE(r.timed_out);
  EXPECT_EQ(r.statuses_seen, 0);
  EXPECT_NEAR(r.sim_time_s, 2.0, 0.002);
}

TEST(MoveClient, WithoutAnAnswerWindowOnlyTheTimeOutEndsTheWait) {
  lcm::LCM lcm("memq://");
  MoveJob job = job_to({30, 60, 0});
  job.answer_window_us = 0;
  job.timeout_us = 5000000;
  MoveClient client(lcm, job);
  const MoveResult r = run_alone(lcm, client);
  // At the time-out the same question is asked: nothing answered at all.
  EXPECT_EQ(r.end, MoveEnd::no_status);
  EXPECT_NEAR(r.sim_time_s, 5.0, 0.002);
}

TEST(MoveClient, AControllerWithoutDrivesIsKnownInTwoSeconds) {
  lcm::LCM lcm("memq://");
  controller::ControllerNode controller(lcm, core::default_service_config(
                                                 convert::to_fixed(load_model("theoretical"))));
  MoveClient client(lcm, job_to({30, 60, 0}));
  const MoveResult r = run_alone(lcm, client, {&controller});
  EXPECT_EQ(r.end, MoveEnd::no_drives);
  EXPECT_GT(r.statuses_seen, 50);  // 50 Hz for 2 s
  // The request went out every 0.2 s and each was refused for want of feedback.
  EXPECT_GE(r.requests_without_feedback, 9);
  EXPECT_LE(r.requests_without_feedback, 10);
  EXPECT_NEAR(r.sim_time_s, 2.0, 0.002);
  EXPECT_EQ(r.last_status.state, S::STATE_HOLD);
}

TEST(MoveClient, ARefusedMoveReportsItsOwnRefusalAfterAConvergedMove) {
  World w(WorldParams{});
  const MoveResult first = w.run(job_to({30, 60, 0}, 7));
  ASSERT_TRUE(first.converged);
  ASSERT_TRUE(first.measured);
  int progress = 0;
  const MoveResult r = w.run(job_to({400, 0, 0}, 8), {}, [&](const S&, bool) { ++progress; });
  EXPECT_EQ(r.end, MoveEnd::refused);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(progress, 0) << "a refused move has no progress of its own";
  EXPECT_FALSE(r.measured);
  EXPECT_EQ(r.last_status.refused_request_id, 8);
  EXPECT_EQ(r.last_status.refused_limit, S::LIMIT_REACH);
  EXPECT_EQ(r.last_status.refused_chain, 1);
  EXPECT_EQ(r.reason, S::REASON_UNREACHABLE);
  EXPECT_LT(r.sim_time_s, 0.01);
  // A bound with a value: the field's.
  MoveJob many = job_to({0, 0, 0}, 9);
  many.max_adjustments = 500;
  const MoveResult m = w.run(many);
  EXPECT_EQ(m.end, MoveEnd::refused);
  EXPECT_EQ(m.last_status.refused_limit, S::LIMIT_ADJUSTMENTS);
  EXPECT_EQ(m.last_status.refused_value, 500);
  EXPECT_EQ(m.last_status.refused_chain, 0);
}

TEST(MoveClient, ProgressSaysNoMeasurementUntilTheFirstEvaluation) {
  World w(WorldParams{});
  std::vector<std::pair<int8_t, bool>> seen;
  const MoveResult r = w.run(job_to({30, 60, 0}), {}, [&](const S& s, bool measured) {
    seen.emplace_back(s.state, measured);
  });
  ASSERT_TRUE(r.converged);
  ASSERT_GT(seen.size(), 3u);
  EXPECT_FALSE(seen.front().second);
  // measured turns true exactly where the controller first leaves MEASURING, and stays.
  size_t first = 0;
  while (first < seen.size() && !seen[first].second) ++first;
  ASSERT_LT(first, seen.size());
  ASSERT_GT(first, 0u);
  EXPECT_EQ(seen[first - 1].first, S::STATE_MEASURING);
  EXPECT_NE(seen[first].first, S::STATE_MEASURING);
  for (size_t k = first; k < seen.size(); ++k) EXPECT_TRUE(seen[k].second) << k;
  EXPECT_TRUE(r.measured);
}

TEST(MoveClient, ASecondRequestSupersedesTheFirstWithinATick) {
  World w(WorldParams{});
  MoveJob other_job = job_to({-30, 0, 0}, 99);
  other_job.model.reset();
  rrr_msgs::move_request_t other = move_message(other_job);
  SendsAt sender(w.lcm(), 300000, other);  // the first request went out at 20 ms
  const MoveResult r = w.run(job_to({30, 60, 0}, 7), {&sender});
  EXPECT_EQ(r.end, MoveEnd::superseded);
  EXPECT_EQ(r.superseded_by, 99);
  EXPECT_FALSE(r.converged);
  EXPECT_NEAR(r.sim_time_s, 0.28, 0.005);
}

TEST(MoveClient, AnAbortStopsTheMoveWithReasonAborted) {
  World w(WorldParams{});
  StopRequest stop(w.lcm(), 300000, 2000000);
  const MoveResult r = w.run(job_to({30, 60, 0}, 7), {&stop});
  EXPECT_EQ(r.end, MoveEnd::ended);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.reason, S::REASON_ABORTED);
  EXPECT_LT(r.sim_time_s, 0.3);
  EXPECT_TRUE(stop.stopped());
  EXPECT_EQ(stop.after().request_id, 7);
  EXPECT_EQ(stop.after().stop_reason, S::REASON_ABORTED);
}

TEST(MoveClient, NoTimeLimitAndNoCorrectionAreNotOnOffer) {
  lcm::LCM lcm("memq://");
  MoveJob job = job_to({30, 60, 0});
  job.timeout_us = 0;
  EXPECT_THROW(MoveClient(lcm, job), std::invalid_argument);
  job.timeout_us = 1;
  EXPECT_NO_THROW(MoveClient(lcm, job));
  job.max_adjustments = 0;  // on the wire: the controller's default of 50
  EXPECT_THROW(move_message(job), std::invalid_argument);
  EXPECT_THROW(MoveClient(lcm, job), std::invalid_argument);
  job.max_adjustments = 1;
  EXPECT_EQ(move_message(job).max_adjustments, 1);
}

TEST(MoveClient, OneCorrectionMeansOne) {
  World w(WorldParams{});
  MoveJob job = job_to({30, 60, 0});
  job.controller = rrr_msgs::move_request_t::CONTROLLER_PI;
  job.max_adjustments = 1;
  const MoveResult r = w.run(job);
  EXPECT_EQ(r.end, MoveEnd::ended);
  EXPECT_EQ(r.reason, S::REASON_MAX_ADJUSTMENTS);
  EXPECT_EQ(r.adjustments, 1);
}

TEST(ModelUpload, TheControllersVerdictComesBack) {
  World w(WorldParams{});
  ModelUpload good(w.lcm(), load_model("modified-2"), 41, w.now_us(), 2000000);
  w.run_until({&good}, 3000000, [&] { return good.done(); });
  ASSERT_TRUE(good.answered());
  EXPECT_EQ(good.verdict(), S::MODEL_ACCEPTED);
  EXPECT_EQ(good.refusal(), "");
  EXPECT_EQ(w.controller().state().models.in_use_id, 41);
  StageModel bad = load_model("modified-2");
  bad.chains[1].a_mm = -1;
  ModelUpload refused(w.lcm(), bad, 42, w.now_us(), 2000000);
  w.run_until({&refused}, 3000000, [&] { return refused.done(); });
  ASSERT_TRUE(refused.answered());
  EXPECT_EQ(refused.verdict(), S::MODEL_INVALID);
  EXPECT_EQ(w.controller().state().models.in_use_id, 41);
  // Nobody to answer: no verdict when the time is up.
  lcm::LCM silent("memq://");
  ModelUpload none(silent, bad, 43, 0, 1000000);
  runtime::run_lockstep(silent, {&none}, 0, 5000000, [&](int64_t) { return none.done(); });
  EXPECT_FALSE(none.answered());
  EXPECT_EQ(none.refusal(), "no answer from the controller");
}

}  // namespace
}  // namespace rrr::system
