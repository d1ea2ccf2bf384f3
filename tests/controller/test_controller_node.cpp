// rrr::controller::ControllerNode, the x86 shell of the controller (host/controller), in one
// process over memq://: the test publishes its inputs with lcm-gen's types, ticks the node by
// hand (the lockstep rule: a tick at t takes what was published before t) and decodes what it
// publishes on RRR_SERVO and RRR_STATUS with lcm-gen's types again. What the shell owns is
// checked here without processes: no setpoint before encoder feedback, the first setpoints from
// the encoders, a refusal in the status, the counters for undecodable bytes and a full inbox,
// the lockstep rule, and a whole move with an ideal drive and a biased camera.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "rrr/controller/controller_node.hpp"
#include "rrr/core/service.hpp"
#include "rrr/convert/convert.hpp"
#include "rrr/kinematics.hpp"
#include "rrr/runtime/channels.hpp"
#include "rrr/stage_model.hpp"
#include "rrr_msgs/controller_status_t.hpp"
#include "rrr_msgs/encoder_feedback_t.hpp"
#include "rrr_msgs/move_request_t.hpp"
#include "rrr_msgs/pose_measurement_t.hpp"
#include "rrr_msgs/servo_setpoint_t.hpp"
#include "rrr_msgs/sim_ack_t.hpp"

namespace rrr {
namespace {

using StatusLcm = rrr_msgs::controller_status_t;
using MoveLcm = rrr_msgs::move_request_t;
using PoseLcm = rrr_msgs::pose_measurement_t;
using convert::counts_from_rad;
using convert::nm_from_mm;
using convert::nrad_from_rad;
using convert::or_throw;
using convert::rad_from_counts;

// Encoder counts of the joints at `pose` on `model` (the drives' own encoders).
std::array<int32_t, 3> counts_at(const StageModel& model, const Pose& pose) {
  const IkResult ik = inverse_kinematics(model, pose);
  std::array<int32_t, 3> c{};
  for (size_t i = 0; i < 3; ++i) c[i] = or_throw(counts_from_rad(ik.theta_rad[i]), "joint");
  return c;
}

// The node with the theoretical model in its flash, on its own memq:// bus, and what it
// publishes, decoded with lcm-gen's types.
class ControllerNode : public ::testing::Test {
 protected:
  ControllerNode() {
    sub_servo_ = lcm.subscribe(channels::kServo, &ControllerNode::on_servo, this);
    sub_status_ = lcm.subscribe(channels::kStatus, &ControllerNode::on_status, this);
  }
  ~ControllerNode() override {
    lcm.unsubscribe(sub_servo_);
    lcm.unsubscribe(sub_status_);
  }

  // One tick at t + 1 ms: everything published so far is delivered first, then the node ticks;
  // what it publishes is collected.
  void tick() {
    t += 1000;
    deliver();
    node.tick(t);
    deliver();
  }
  void ticks(int n) {
    for (int k = 0; k < n; ++k) tick();
  }
  void deliver() {
    while (lcm.handleTimeout(0) > 0) {
    }
  }

  void publish_encoder(const std::array<int32_t, 3>& counts, int64_t utime) {
    rrr_msgs::encoder_feedback_t m{};
    m.utime = utime;
    m.seq = ++encoder_seq;
    m.boot_id = 1;
    for (size_t i = 0; i < 3; ++i) m.theta_counts[i] = counts[i];
    lcm.publish(channels::kEncoder, &m);
  }
  void publish_pose(const Pose& p, int64_t capture_us, int64_t processing_us) {
    PoseLcm m{};
    m.utime = capture_us;
    m.seq = ++pose_seq;
    m.x_nm = or_throw(nm_from_mm(p.x_mm), "x");
    m.y_nm = or_throw(nm_from_mm(p.y_mm), "y");
    m.phi_nrad = or_throw(nrad_from_rad(p.phi_rad), "phi");
    m.markers = 3;
    m.status = PoseLcm::STATUS_OK;
    m.processing_us = processing_us;
    lcm.publish(channels::kPose, &m);
  }
  static MoveLcm request(int32_t id, const Pose& target) {
    MoveLcm m{};
    m.request_id = id;
    m.command = MoveLcm::COMMAND_MOVE;
    m.controller = MoveLcm::CONTROLLER_FUZZY_PI;
    m.x_nm = or_throw(nm_from_mm(target.x_mm), "x");
    m.y_nm = or_throw(nm_from_mm(target.y_mm), "y");
    m.phi_nrad = or_throw(nrad_from_rad(target.phi_rad), "phi");
    return m;
  }
  void publish_move(MoveLcm m) {
    m.utime = t;
    m.seq = ++move_seq;
    lcm.publish(channels::kMove, &m);
  }

  lcm::LCM lcm{"memq://"};
  StageModel model = load_model("theoretical");
  controller::ControllerNode node{lcm, core::default_service_config(convert::to_fixed(model))};
  int64_t t = 0;
  int64_t encoder_seq = 0, pose_seq = 0, move_seq = 0;
  std::vector<rrr_msgs::servo_setpoint_t> servo;
  std::vector<StatusLcm> statuses;
  int undecodable_outputs = 0;

 private:
  template <class Msg>
  bool decode(const lcm::ReceiveBuffer* rb, Msg& m) {
    const bool ok = m.decode(rb->data, 0, static_cast<int>(rb->data_size)) == static_cast<int>(rb->data_size);
    if (!ok) ++undecodable_outputs;
    return ok;
  }
  void on_servo(const lcm::ReceiveBuffer* rb, const std::string&) {
    rrr_msgs::servo_setpoint_t m;
    if (decode(rb, m)) servo.push_back(m);
  }
  void on_status(const lcm::ReceiveBuffer* rb, const std::string&) {
    StatusLcm m;
    if (decode(rb, m)) statuses.push_back(m);
  }
  lcm::Subscription* sub_servo_ = nullptr;
  lcm::Subscription* sub_status_ = nullptr;
};

TEST_F(ControllerNode, NoSetpointBeforeEncoderFeedbackAndRequestsRefusedUntilThen) {
  ticks(10);
  publish_move(request(3, Pose{10, 10, 0}));
  ticks(40);
  EXPECT_TRUE(servo.empty()) << servo.size() << " setpoints without feedback";
  ASSERT_FALSE(statuses.empty());
  const StatusLcm& s = statuses.back();
  EXPECT_EQ(s.state, StatusLcm::STATE_HOLD);
  EXPECT_EQ(s.request_id, 0);
  EXPECT_EQ(s.requests_without_feedback, 1);
  EXPECT_EQ(s.requests_refused, 0);
  EXPECT_EQ(undecodable_outputs, 0);
}

TEST_F(ControllerNode, FirstSetpointsAreTheEncoderReadingsAndStayWhileIdle) {
  const std::array<int32_t, 3> c = counts_at(model, Pose{5, -3, 0.01});
  ticks(5);
  publish_encoder(c, t);
  tick();
  ASSERT_EQ(servo.size(), 1u);
  for (size_t i = 0; i < 3; ++i) EXPECT_EQ(servo[0].theta_counts[i], c[i]) << "joint " << i + 1;
  EXPECT_EQ(servo[0].enabled, 1);
  EXPECT_EQ(servo[0].measurement_utime, 0);
  // Idle with fresh feedback: one setpoint a tick, all the same.
  for (int k = 0; k < 20; ++k) {
    publish_encoder(c, t);
    tick();
  }
  ASSERT_EQ(servo.size(), 21u);
  for (const auto& sp : servo) {
    for (size_t i = 0; i < 3; ++i) ASSERT_EQ(sp.theta_counts[i], c[i]);
  }
  EXPECT_EQ(statuses.back().state, StatusLcm::STATE_IDLE);
  EXPECT_EQ(undecodable_outputs, 0);
}

TEST_F(ControllerNode, RefusedRequestsSayWhyInTheStatusAndNothingMoves) {
  const std::array<int32_t, 3> home = counts_at(model, Pose{});
  auto run = [&](int n) {
    for (int k = 0; k < n; ++k) {
      publish_encoder(home, t);
      tick();
    }
  };
  run(5);
  publish_move(request(7, Pose{300, 0, 0}));  // no chain reaches 300 mm out
  run(5);
  StatusLcm s = statuses.back();
  EXPECT_EQ(s.refused_request_id, 7);
  EXPECT_EQ(s.refused_reason, StatusLcm::REASON_UNREACHABLE);
  EXPECT_EQ(s.refused_limit, StatusLcm::LIMIT_REACH);
  EXPECT_GE(s.refused_chain, 1);
  EXPECT_LE(s.refused_chain, 3);
  EXPECT_EQ(s.requests_refused, 1);
  EXPECT_EQ(s.request_id, 0);
  EXPECT_EQ(s.state, StatusLcm::STATE_IDLE);
  MoveLcm tol = request(8, Pose{10, 10, 0});
  tol.tolerance_xy_nm = 2000000;  // 2 mm: beyond (0, 1 mm]
  publish_move(tol);
  run(5);
  s = statuses.back();
  EXPECT_EQ(s.refused_request_id, 8);
  EXPECT_EQ(s.refused_reason, StatusLcm::REASON_BAD_REQUEST);
  EXPECT_EQ(s.refused_limit, StatusLcm::LIMIT_TOLERANCE);
  EXPECT_EQ(s.refused_value, 2000000);
  EXPECT_EQ(s.requests_refused, 2);
  EXPECT_EQ(s.state, StatusLcm::STATE_IDLE);
  for (const auto& sp : servo) {
    for (size_t i = 0; i < 3; ++i) ASSERT_EQ(sp.theta_counts[i], home[i]) << "a setpoint moved";
  }
}

TEST_F(ControllerNode, UndecodableBytesAreCountedInMessagesDroppedOnce) {
  const std::array<int32_t, 3> home = counts_at(model, Pose{});
  publish_encoder(home, t);
  ticks(2);
  // On each of the four input channels: random bytes, an encoder reading one byte short, and a
  // whole message of another type (its fingerprint differs).
  const char* channels_in[4] = {channels::kEncoder, channels::kPose, channels::kMove, channels::kModel};
  std::mt19937 rng(11);
  int sent = 0;
  for (const char* ch : channels_in) {
    std::vector<uint8_t> junk(1 + rng() % 120);
    for (auto& b : junk) b = static_cast<uint8_t>(rng());
    lcm.publish(ch, junk.data(), static_cast<unsigned>(junk.size()));
    rrr_msgs::encoder_feedback_t e{};
    std::vector<uint8_t> cut(static_cast<size_t>(e.getEncodedSize()));
    e.encode(cut.data(), 0, static_cast<int>(cut.size()));
    cut.resize(cut.size() - 1);
    lcm.publish(ch, cut.data(), static_cast<unsigned>(cut.size()));
    rrr_msgs::sim_ack_t foreign{};
    lcm.publish(ch, &foreign);
    sent += 3;
  }
  for (int k = 0; k < 30; ++k) {  // past the next periodic status
    publish_encoder(home, t);
    tick();
  }
  const StatusLcm& s = statuses.back();
  EXPECT_EQ(s.messages_dropped, sent);
  EXPECT_EQ(s.measurements_rejected, 0);
  EXPECT_EQ(s.encoder_readings_rejected, 0);
  EXPECT_EQ(s.inbox_overflows, 0);
  EXPECT_EQ(s.requests_refused + s.requests_without_feedback, 0);
  EXPECT_EQ(s.state, StatusLcm::STATE_IDLE);
}

TEST_F(ControllerNode, AFullInboxDropsTheOldestAndCountsThemInInboxOverflows) {
  // 70 readings before one tick; the encoder inbox holds 64: the 6 oldest are dropped, the
  // newest is the one taken.
  std::array<int32_t, 3> c = counts_at(model, Pose{});
  for (int k = 0; k < 70; ++k) {
    c[0] += 1;
    publish_encoder(c, t);
  }
  ticks(25);
  ASSERT_FALSE(servo.empty());
  EXPECT_EQ(servo.front().theta_counts[0], c[0]);
  const StatusLcm& s = statuses.back();
  EXPECT_EQ(s.inbox_overflows, 6);
  EXPECT_EQ(s.messages_dropped, 0);
  EXPECT_EQ(s.encoder_readings_rejected, 0);
}

TEST_F(ControllerNode, AMessagePublishedAtTIsTakenAtTheTickAfterT) {
  const std::array<int32_t, 3> home = counts_at(model, Pose{});
  // Feedback stamped with the time of the next tick: not taken by that tick.
  publish_encoder(home, t + 1000);
  tick();
  EXPECT_TRUE(servo.empty()) << "feedback stamped " << t << " taken at tick " << t;
  tick();
  ASSERT_EQ(servo.size(), 1u) << "feedback stamped " << t - 1000 << " not taken at tick " << t;
  // A pose is published when it is processed: capture stamp + processing time. Published at the
  // next tick's time: taken one tick later; published 1 us before it: taken by it.
  const int64_t next = t + 1000;
  publish_pose(Pose{}, next - 2000, 2000);
  publish_encoder(home, t);
  tick();
  EXPECT_EQ(servo.back().measurement_utime, 0) << "a pose published at " << t << " taken at tick " << t;
  publish_encoder(home, t);
  tick();
  EXPECT_EQ(servo.back().measurement_utime, next - 2000);
  const int64_t capture = t + 1000 - 1999;
  publish_pose(Pose{}, capture, 1998);  // published at the next tick's time - 1 us
  publish_encoder(home, t);
  tick();
  EXPECT_EQ(servo.back().measurement_utime, capture);
}

// The closed loop in one process: the drives follow every enabled setpoint exactly (the encoder
// reads the last setpoint), and the camera reports, at 30 fps, the pose the double-precision
// forward kinematics gives for the drives' angles plus a fixed bias. The controller has to
// correct: it converges where the camera sees the target, i.e. the stage ends at target - bias.
TEST_F(ControllerNode, AMoveConvergesWithAnIdealDriveAndABiasedCamera) {
  const Pose target{20, -10, 0.02};
  const Pose bias{0.030, -0.020, 0};  // mm, rad: 36 um, beyond the 10 um tolerance
  std::array<int32_t, 3> drive = counts_at(model, Pose{});
  Pose truth{};
  auto true_pose = [&]() {
    const FkResult fk = forward_kinematics(
        model, {rad_from_counts(drive[0]), rad_from_counts(drive[1]), rad_from_counts(drive[2])}, truth);
    EXPECT_TRUE(fk.converged);
    return fk.pose;
  };
  publish_encoder(drive, t);
  ticks(2);
  publish_move(request(31, target));
  const int64_t t_request = t;
  while (t < t_request + 20000000) {
    if (!servo.empty() && servo.back().enabled) {
      for (size_t i = 0; i < 3; ++i) drive[i] = servo.back().theta_counts[i];
    }
    publish_encoder(drive, t);
    if (t % 33000 == 0) {
      truth = true_pose();
      publish_pose(Pose{truth.x_mm + bias.x_mm, truth.y_mm + bias.y_mm, truth.phi_rad + bias.phi_rad}, t, 0);
    }
    tick();
    const StatusLcm& s = statuses.back();
    if (s.request_id == 31 && (s.state == StatusLcm::STATE_CONVERGED || s.state == StatusLcm::STATE_FAILED)) break;
  }
  truth = true_pose();
  const StatusLcm& s = statuses.back();
  const double ex_um = 1e3 * (truth.x_mm - (target.x_mm - bias.x_mm));
  const double ey_um = 1e3 * (truth.y_mm - (target.y_mm - bias.y_mm));
  std::printf("state %d reason %d after %d adjustments in %.2f s; measured error (%d, %d) nm; stage - "
              "(target - bias) = (%.3f, %.3f) um; stage - target = (%.3f, %.3f) um\n",
              s.state, s.stop_reason, s.adjustments, (t - t_request) * 1e-6, s.error_x_nm, s.error_y_nm, ex_um,
              ey_um, 1e3 * (truth.x_mm - target.x_mm), 1e3 * (truth.y_mm - target.y_mm));
  ASSERT_EQ(s.state, StatusLcm::STATE_CONVERGED) << "reason " << int(s.stop_reason);
  EXPECT_EQ(s.stop_reason, StatusLcm::REASON_CONVERGED);
  EXPECT_GE(s.adjustments, 1) << "the bias needs a correction";
  EXPECT_LT(std::abs(s.error_x_nm), 10000);
  EXPECT_LT(std::abs(s.error_y_nm), 10000);
  // Where the camera puts the target, to the tolerance (10 um), and measurably off the target
  // itself by the bias.
  EXPECT_LT(std::abs(ex_um), 10.0);
  EXPECT_LT(std::abs(ey_um), 10.0);
  EXPECT_GT(1e3 * std::hypot(truth.x_mm - target.x_mm, truth.y_mm - target.y_mm), 20.0);
  EXPECT_EQ(s.measurements_rejected, 0);
  EXPECT_EQ(s.messages_dropped + s.inbox_overflows, 0);
  EXPECT_EQ(undecodable_outputs, 0);
}

}  // namespace
}  // namespace rrr
