// The three processes as separate OS processes over LCM udpm (ttl=0) inside a private network
// namespace (scripts/in_netns.sh), pinned to the machine's two cores: lockstep moves that must give the
// same result as the same scenario in one process over memq://, fault rows that kill a process
// or flood every channel, a real-clock run that measures the latency from a frame's capture
// stamp to the first servo setpoint that uses it, and real-clock moves at 1 kHz, 200 Hz and 2 kHz.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "loopback_support.hpp"

#include "rrr/runtime/channels.hpp"
#include "rrr/runtime/realtime.hpp"
#include "rrr/system/world.hpp"
#include "rrr_msgs/camera_scene_t.hpp"
#include "rrr_msgs/controller_status_t.hpp"
#include "rrr_msgs/move_request_t.hpp"
#include "rrr_msgs/pose_measurement_t.hpp"
#include "rrr_msgs/sim_ack_t.hpp"
#include "rrr_msgs/stage_truth_t.hpp"

namespace rrr::system {
namespace {

using namespace loopback;
using S = rrr_msgs::controller_status_t;

class Loopback : public NetnsTest {};

TEST_F(Loopback, LockstepAcrossProcessesEqualsOneProcess) {
  System sys;
  ASSERT_TRUE(sys.ready());
  // Each process keeps its state between moves; the in-process world does the same.
  World world(WorldParams{});
  for (const auto& [x, y] : std::vector<std::pair<double, double>>{{30, 60}, {60, -60}}) {
    MoveJob job = job_to(x, y);
    job.request_id = static_cast<int32_t>(x * 1000 + y);
    const MoveResult local = world.run(job);
    job.start_us += sys.t;
    MoveDriver driver(sys.lcm, job);
    ASSERT_TRUE(sys.move(driver, job.start_us + 30000000));
    const MoveResult& r = driver.result();
    std::printf("target (%g, %g): processes %d adjustments, truth error (%.4f, %.4f) um; one process %d, (%.4f, %.4f) um\n",
                x, y, r.adjustments, r.final_error_x_um, r.final_error_y_um, local.adjustments,
                local.final_error_x_um, local.final_error_y_um);
    ASSERT_TRUE(r.finished);
    EXPECT_TRUE(converged_within(r, 10.0));
    // Bit for bit the same run.
    EXPECT_EQ(r.adjustments, local.adjustments);
    EXPECT_EQ(r.final_error_x_um, local.final_error_x_um);
    EXPECT_EQ(r.final_error_y_um, local.final_error_y_um);
    EXPECT_EQ(r.final_error_phi_urad, local.final_error_phi_urad);
    EXPECT_EQ(r.measured_error_x_um, local.measured_error_x_um);
    EXPECT_EQ(r.sim_time_s, local.sim_time_s);
  }
  for (int rc : sys.stop()) EXPECT_EQ(rc, 0);
}

// Junk on every channel, published ahead of the ticks: every 5 ms random bytes, a truncated
// message or one of a foreign type (in turn, on the eight channels in turn); every 97 ms a
// valid pose 2 m away; every 89 ms a scene (the only doubles on the bus) with NaN or Inf; at
// 0.3 s a valid request (id 99) to a target at (2 m, 2 m).
struct Junk {
  explicit Junk(lcm::LCM& lcm) : lcm_(lcm) {}
  void at(int64_t t) {
    if ((t / 1000) % 5 == 0) {
      const char* ch = kChannels[sent % 8];
      std::vector<uint8_t> buf;
      switch (sent % 3) {
        case 0: {  // random bytes
          buf.resize(rng_() % 200);
          for (auto& b : buf) b = static_cast<uint8_t>(rng_());
          break;
        }
        case 1: {  // a truncated valid message
          rrr_msgs::pose_measurement_t m{};
          m.utime = t;
          buf.resize(m.getEncodedSize());
          m.encode(buf.data(), 0, static_cast<int>(buf.size()));
          buf.resize(buf.size() / 2);
          break;
        }
        case 2: {  // a valid message of a foreign type
          rrr_msgs::sim_ack_t m{};
          m.utime = t;
          buf.resize(m.getEncodedSize());
          m.encode(buf.data(), 0, static_cast<int>(buf.size()));
          break;
        }
      }
      lcm_.publish(ch, buf.data(), static_cast<unsigned>(buf.size()));
      ++sent;
    }
    if ((t / 1000) % 97 == 0) {
      rrr_msgs::pose_measurement_t m{};
      m.utime = t - 500;
      m.seq = 1000000 + t;
      m.x_nm = 2000000000;
      m.markers = 3;
      lcm_.publish(channels::kPose, &m);
    }
    if ((t / 1000) % 89 == 0) {
      rrr_msgs::camera_scene_t m{};
      m.utime = t - 1;
      m.seq = 2000000 + t;
      m.x_mm = (t / 1000) % 2 ? std::nan("") : 0.0;
      m.y_mm = (t / 1000) % 2 ? 0.0 : INFINITY;
      m.phi_rad = std::nan("");
      lcm_.publish(channels::kSimScene, &m);
      nan_scenes.push_back(m.utime);
    }
    if (t == 300000) {
      rrr_msgs::move_request_t m{};
      m.utime = t;
      m.seq = 1;
      m.request_id = 99;
      m.command = rrr_msgs::move_request_t::COMMAND_MOVE;
      m.x_nm = 2000000000;
      m.y_nm = 2000000000;
      lcm_.publish(channels::kMove, &m);
    }
  }
  int sent = 0;                    // random, truncated and foreign messages
  std::vector<int64_t> nan_scenes;  // exposure stamps of the NaN / Inf scenes

 private:
  static constexpr const char* kChannels[8] = {channels::kPose,     channels::kMove,  channels::kEncoder,
                                               channels::kModel,    channels::kSimScene, channels::kServo,
                                               channels::kSimTick,  channels::kStatus};
  lcm::LCM& lcm_;
  std::mt19937 rng_{7};
};

// Fault row "malformed traffic on every channel": while a move runs, junk on every channel
// (above). All of it is dropped or refused and counted; no process crashes; the move in flight
// still converges.
TEST_F(Loopback, MalformedTrafficIsDroppedCountedAndNeverMoves) {
  System sys;
  ASSERT_TRUE(sys.ready());
  const Watch& w = sys.watch;
  MoveJob job = job_to(30, 60);
  job.request_id = 42;
  MoveDriver driver(sys.lcm, job);
  Junk junk(sys.lcm);
  ASSERT_TRUE(sys.move(driver, 30000000, {}, [&](int64_t t) { junk.at(t); }));
  ASSERT_TRUE(sys.run_for(30 * runtime::kBasePeriodUs));  // so that the last status arrives
  const MoveResult& r = driver.result();
  std::printf("junk messages %d; move %s; controller: %d dropped, %d measurements rejected, %d requests refused, "
              "refused request %d (reason %d)\n",
              junk.sent, summary(r).c_str(), w.status.messages_dropped, w.status.measurements_rejected,
              w.status.requests_refused, w.status.refused_request_id, w.status.refused_reason);
  ASSERT_TRUE(r.finished);
  EXPECT_TRUE(converged_within(r, 10.0));
  EXPECT_GT(w.status.messages_dropped, 0);
  // No pose came out of a NaN scene; the vision service measured on.
  int from_nan = 0, measured = 0;
  for (const auto& m : w.poses) {
    if (std::find(junk.nan_scenes.begin(), junk.nan_scenes.end(), m.utime) != junk.nan_scenes.end()) ++from_nan;
    if (m.seq < 1000000 && m.status == rrr_msgs::pose_measurement_t::STATUS_OK) ++measured;
  }
  std::printf("%zu NaN/Inf scenes sent: %d poses from them, %d poses measured\n", junk.nan_scenes.size(), from_nan,
              measured);
  EXPECT_GT(junk.nan_scenes.size(), 10u);
  EXPECT_EQ(from_nan, 0);
  EXPECT_GT(measured, 20);
  EXPECT_EQ(w.status.refused_request_id, 99);
  EXPECT_EQ(w.status.refused_reason, S::REASON_UNREACHABLE);
  EXPECT_GE(w.status.requests_refused, 1);
  for (int rc : sys.stop()) EXPECT_EQ(rc, 0) << "a process did not exit cleanly";
}

// Fault row "vision service killed in the middle of a correction": the controller stops motion
// within 3 camera periods of the last measurement, holds, says why; the service comes back and
// the move resumes from where it stopped, without a jump, and converges.
TEST_F(Loopback, VisionKilledMidMoveHoldsThenResumesWithoutAJump) {
  System sys;
  ASSERT_TRUE(sys.ready());
  sys.watch.watch_encoders();
  const Watch& w = sys.watch;
  MoveJob job = job_to(60, -60);
  job.request_id = 5;
  MoveDriver driver(sys.lcm, job);
  const int64_t kill_at = job.start_us + 400000, back_at = kill_at + 600000;
  std::optional<S> hold;  // the first after the kill
  ASSERT_TRUE(sys.move(driver, 30000000, {}, [&](int64_t t) {
    if (t == kill_at) sys.kill(kVision);
    if (t == back_at - 100000) {  // well after the hold began: nothing may have moved since
      hold = w.first_status(S::STATE_HOLD, kill_at);
      ASSERT_TRUE(hold) << "no hold after the vision service died";
      for (int i = 0; i < 3; ++i) EXPECT_EQ(w.status.theta_cmd_counts[i], hold->theta_cmd_counts[i]) << "moved while holding";
    }
    if (t == back_at) sys.restart(kVision);
  }));
  ASSERT_TRUE(hold);
  const double max_speed = max_drive_speed_counts_per_ms(w.servo, w.encoders);
  const double stop_after_ms = (hold->utime - hold->last_measurement_utime) * 1e-3;
  const MoveResult& r = driver.result();
  std::printf("hold %.1f ms after the last measurement (reason %d); fastest setpoint a drive was given %.1f "
              "counts/ms; move %s\n",
              stop_after_ms, hold->stop_reason, max_speed, summary(r).c_str());
  EXPECT_LE(stop_after_ms, 3 * 33.4 + 1.0);
  EXPECT_EQ(hold->stop_reason, S::REASON_NO_POSE);
  // The profile's speed limit (20 deg/s): no jump on resuming (it starts from the encoders).
  EXPECT_LE(max_speed, kProfileSpeedLimitCountsPerMs);
  ASSERT_TRUE(r.finished);
  EXPECT_TRUE(converged_within(r, 10.0));
}

// Fault row "stage process killed": the controller sees the feedback gap, holds the cycle with
// the drives disabled and says why; when no reading comes back within the hold limit (2 s) the
// cycle fails with that reason, and the drives get no enabled setpoint until a new move.
TEST_F(Loopback, StageKilledControllerHoldsOnTheFeedbackGapThenFails) {
  System sys;
  ASSERT_TRUE(sys.ready());
  const Watch& w = sys.watch;
  MoveJob job = job_to(-60, 60);
  job.request_id = 11;
  MoveDriver driver(sys.lcm, job);
  const int64_t kill_at = job.start_us + 300000;
  rrr_msgs::controller_status_t holding{};
  bool enabled_while_holding = true;
  ASSERT_TRUE(sys.run_to(kill_at + 2300000, {&driver}, [&](int64_t t) {
    if (t == kill_at) {
      EXPECT_EQ(w.status.state, S::STATE_MOVING) << "not moving when the stage is killed";
      sys.kill(kStage);
    }
    if (t == kill_at + 200000) {
      holding = w.status;
      enabled_while_holding = !w.servo.empty() && w.servo.back().enabled != 0;
    }
  }));
  ASSERT_FALSE(w.servo.empty());
  std::printf("0.2 s after the stage died: state %d, reason %d, setpoint enabled %d; after 2.3 s: state %d, "
              "reason %d; driver finished %d reason %d\n",
              holding.state, holding.stop_reason, enabled_while_holding, w.status.state, w.status.stop_reason,
              driver.result().finished, driver.result().reason);
  EXPECT_EQ(holding.state, S::STATE_HOLD);
  EXPECT_EQ(holding.stop_reason, S::REASON_FEEDBACK_LOST);
  EXPECT_FALSE(enabled_while_holding);
  EXPECT_EQ(w.status.state, S::STATE_FAILED);
  EXPECT_EQ(w.status.stop_reason, S::REASON_FEEDBACK_LOST);
  EXPECT_EQ(w.servo.back().enabled, 0);
  EXPECT_TRUE(driver.result().finished);
  EXPECT_FALSE(driver.result().converged);
  EXPECT_EQ(driver.result().reason, S::REASON_FEEDBACK_LOST);
}

// Fault row "controller process restarted during a move": the new controller starts from the
// encoders, does not move until told, and the host sees the restart (a new boot id).
TEST_F(Loopback, ControllerRestartedStartsFromTheEncodersAndWaits) {
  System sys({.controller = {"--boot-id", "1"}});
  ASSERT_TRUE(sys.ready());
  const Watch& w = sys.watch;
  MoveJob job = job_to(60, 60);
  job.request_id = 21;
  MoveDriver driver(sys.lcm, job);
  const int64_t kill_at = job.start_us + 300000, back_at = kill_at + 200000;
  rrr_msgs::stage_truth_t at_restart{};
  ASSERT_TRUE(sys.run_to(back_at + 500000, {&driver}, [&](int64_t t) {
    if (t == kill_at) sys.kill(kController);
    if (t == back_at) {
      sys.restart(kController, {"--boot-id", "2"});
      at_restart = w.truth;
    }
  }));
  const double moved = moved_um(at_restart, w.truth);
  std::printf("after the restart: boot id %lld, state %d; stage moved %.4f um in 0.5 s; host saw the restart: %d\n",
              static_cast<long long>(w.status.boot_id), w.status.state, moved, driver.result().controller_restarted);
  EXPECT_EQ(w.status.boot_id, 2);
  EXPECT_EQ(w.status.state, S::STATE_IDLE);
  EXPECT_LT(moved, 0.1);  // the drives hold where they are: no motion until told
  EXPECT_GT(std::hypot(at_restart.x_mm, at_restart.y_mm), 1.0);  // killed mid-way, not at home
  EXPECT_TRUE(driver.result().controller_restarted);
}

// Real clock: latency from capture stamp to the first setpoint that uses the measurement.
TEST_F(Loopback, RealClockMoveAndMeasurementLatency) {
  System sys({.lockstep = false});
  ASSERT_TRUE(sys.ready());
  MoveJob job = job_to(30, 60);
  const int64_t t0 = runtime::wall_clock_us();
  job.start_us = t0 + 1500000;  // let the processes come up
  job.timeout_us = 20000000;
  MoveDriver driver(sys.lcm, job);
  pump(sys.lcm, t0 + 30000000, [&](int64_t t) {
    driver.tick(t);
    return driver.done();
  });
  // Hold at the target a little longer: the vision service keeps measuring at 30 fps.
  pump(sys.lcm, runtime::wall_clock_us() + 3000000);
  const MoveResult& r = driver.result();
  ASSERT_TRUE(r.finished) << "no end of move reported";
  EXPECT_TRUE(converged_within(r, 10.0));
  std::vector<int64_t> v;  // capture -> the first setpoint that carries its stamp
  int64_t last_meas = 0;
  for (const auto& sp : sys.watch.servo) {
    if (sp.measurement_utime == 0 || sp.measurement_utime == last_meas) continue;
    last_meas = sp.measurement_utime;
    v.push_back(sp.utime - sp.measurement_utime);
  }
  ASSERT_GE(v.size(), 10u);
  std::sort(v.begin(), v.end());
  const int64_t p50 = v[v.size() / 2], p99 = v[std::min(v.size() - 1, v.size() * 99 / 100)];
  std::printf("latency capture -> first setpoint using it: n = %zu, p50 = %lld us, p99 = %lld us, max = %lld us\n",
              v.size(), static_cast<long long>(p50), static_cast<long long>(p99), static_cast<long long>(v.back()));
  RecordProperty("latency_p50_us", static_cast<int>(p50));
  RecordProperty("latency_p99_us", static_cast<int>(p99));
  EXPECT_GT(p50, 0);
}

// The servo period reaches the core: rrr-controller --period-us gives it to the service
// (ServiceConfig::servo_period_us), so its ticks 5 ms apart are the controller running, not
// stalls, and the move to (30, 60) mm takes the profile's own time at 200 Hz and at 2 kHz, as at
// 1 kHz (within 5 %). All three runs on the real clock, here; the times are the controller's own
// (its status stamps): the first movement from the first status in STATE_MOVING to the next in
// another state (the profile's duration, to a tick), the whole move from the request to its end
// (sim_time_s). (Told nothing of the period, the core took every 5 ms gap for a stall and moved
// the profile on by 1 ms a tick: the move took 4.86 s.)
struct TimedMove {
  MoveResult r;
  double first_move_s = 0;
};

void timed_move(const std::vector<std::string>& controller, TimedMove& out) {
  System sys({.lockstep = false, .controller = controller});
  ASSERT_TRUE(sys.ready());
  MoveJob job = job_to(30, 60);
  const int64_t t0 = runtime::wall_clock_us();
  job.start_us = t0 + 1500000;  // let the processes come up
  job.timeout_us = 20000000;
  MoveDriver driver(sys.lcm, job);
  pump(sys.lcm, t0 + 30000000, [&](int64_t t) {
    driver.tick(t);
    return driver.done();
  });
  out.r = driver.result();
  ASSERT_TRUE(out.r.finished) << "no end of move reported";
  EXPECT_TRUE(converged_within(out.r, 10.0));
  const auto& st = sys.watch.statuses;
  size_t k = 0;
  while (k < st.size() && !(st[k].state == S::STATE_MOVING && st[k].request_id == job.request_id)) ++k;
  size_t j = k;
  while (j < st.size() && st[j].state == S::STATE_MOVING) ++j;
  ASSERT_LT(j, st.size()) << "no first movement seen in the status";
  EXPECT_EQ(st[j].state, S::STATE_SETTLING);
  out.first_move_s = static_cast<double>(st[j].utime - st[k].utime) * 1e-6;
}

TEST_F(Loopback, RealClockMoveAt5msAnd500usPeriodsInTheProfilesTime) {
  TimedMove at1;
  ASSERT_NO_FATAL_FAILURE(timed_move({}, at1));
  std::printf("move to (30, 60) mm, --period-us 1000: %.3f s (first movement %.3f s), %s\n", at1.r.sim_time_s,
              at1.first_move_s, summary(at1.r).c_str());
  RecordProperty("move_1000us_ms", static_cast<int>(std::lround(at1.r.sim_time_s * 1e3)));
  EXPECT_GT(at1.first_move_s, 0.5);  // a movement of its own, not a settle in place
  for (const char* period : {"5000", "500"}) {
    TimedMove at;
    ASSERT_NO_FATAL_FAILURE(timed_move({"--period-us", period}, at));
    std::printf("move to (30, 60) mm, --period-us %s: %.3f s (first movement %.3f s), %s\n", period,
                at.r.sim_time_s, at.first_move_s, summary(at.r).c_str());
    RecordProperty(std::string("move_") + period + "us_ms", static_cast<int>(std::lround(at.r.sim_time_s * 1e3)));
    EXPECT_NEAR(at.first_move_s, at1.first_move_s, 0.05 * at1.first_move_s) << "--period-us " << period;
    EXPECT_NEAR(at.r.sim_time_s, at1.r.sim_time_s, 0.05 * at1.r.sim_time_s) << "--period-us " << period;
  }
}

}  // namespace
}  // namespace rrr::system
