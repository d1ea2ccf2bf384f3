// Fault rows of the loopback suite that need something between the real processes: a proxy in
// the test process (a lockstep node) that drops, delays, duplicates and reorders the vision
// service's poses, forges them, or hides markers and adds stray reflections to what the camera
// sees; and requests that break a bound, sent straight to the controller. The three processes
// run as in test_loopback.cpp (loopback::System): lockstep, udpm with ttl=0, inside the private
// namespace of in_netns.sh.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <deque>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "loopback_support.hpp"
#include "rrr/controller/wire_inbox.hpp"
#include "rrr/convert/convert.hpp"
#include "rrr/core/kinematics.hpp"
#include "rrr/kinematics.hpp"
#include "rrr/runtime/channels.hpp"
#include "rrr/runtime/inbox.hpp"
#include "rrr_msgs/camera_scene_t.hpp"
#include "rrr_msgs/control_model_t.hpp"
#include "rrr_msgs/controller_status_t.hpp"
#include "rrr_msgs/move_request_t.hpp"
#include "rrr_msgs/pose_measurement_t.hpp"
#include "rrr_msgs/servo_setpoint_t.hpp"
#include "rrr_msgs/stage_truth_t.hpp"

namespace rrr::system {
namespace {

using namespace loopback;
using S = rrr_msgs::controller_status_t;
using P = rrr_msgs::pose_measurement_t;
using M = rrr_msgs::move_request_t;

constexpr const char* kRawPose = "RRR_POSE_RAW";          // vision -> proxy
constexpr const char* kFaultyScene = "RRR_SIM_SCENE_FAULTY";  // proxy -> vision

// A node of the test process on the path between two others.
struct Proxy : runtime::Node {
  int8_t id() const override { return 0; }
};

// The vision service's poses on their way to the controller: 30 % dropped, 10 % duplicated
// (the copy 5-35 ms later), 15 % delayed by 20-150 ms (later than the next frame: reordered;
// beyond 70 ms: stale as well), the rest passed on at once.
class PoseFaultProxy : public Proxy {
 public:
  PoseFaultProxy(lcm::LCM& lcm, uint32_t seed) : lcm_(lcm), in_(lcm, kRawPose, 64), rng_(seed) {}
  const char* name() const override { return "pose-faults"; }
  void tick(int64_t t_us) override {
    in_.take_before(t_us, [&](const P& m) {
      ++seen;
      const double u = std::uniform_real_distribution<double>(0, 1)(rng_);
      if (u < 0.30) {
        ++dropped;
      } else if (u < 0.40) {
        ++duplicated;
        send(m, t_us);
        later_.push_back({t_us + 5000 + static_cast<int64_t>(rng_() % 30000), m});
      } else if (u < 0.55) {
        ++delayed;
        later_.push_back({t_us + 20000 + static_cast<int64_t>(rng_() % 130000), m});
      } else {
        send(m, t_us);
      }
    });
    for (auto it = later_.begin(); it != later_.end();) {
      if (it->first <= t_us) {
        send(it->second, t_us);
        it = later_.erase(it);
      } else {
        ++it;
      }
    }
  }
  int seen = 0, dropped = 0, duplicated = 0, delayed = 0, forwarded = 0;
  int not_newer = 0;  // forwarded with a capture stamp not newer than one forwarded before
  int stale = 0;      // forwarded more than 70 ms after capture

 private:
  void send(const P& m, int64_t t_us) {
    if (m.utime <= newest_) ++not_newer;
    if (t_us - m.utime > 70000) ++stale;
    newest_ = std::max(newest_, m.utime);
    ++forwarded;
    lcm_.publish(channels::kPose, &m);
  }
  lcm::LCM& lcm_;
  runtime::Inbox<P, controller::pose_published_at> in_;
  std::mt19937 rng_;
  std::deque<std::pair<int64_t, P>> later_;
  int64_t newest_ = INT64_MIN;
};

// The vision service's poses passed on unchanged until `forge` is set; from then on each with
// the forged position, followed by one past the edge (int32 extremes, the next capture stamp).
class PoseForger : public Proxy {
 public:
  explicit PoseForger(lcm::LCM& lcm) : lcm_(lcm), in_(lcm, kRawPose, 64) {}
  const char* name() const override { return "pose-forger"; }
  void tick(int64_t t_us) override {
    in_.take_before(t_us, [&](const P& m) {
      P out = m;
      if (forge) {
        out.x_nm = x_nm;
        out.y_nm = y_nm;
        out.phi_nrad = phi_nrad;
        ++forged;
      }
      lcm_.publish(channels::kPose, &out);
      if (forge) {
        P past = out;
        past.utime += 1;
        past.x_nm = INT32_MIN;
        past.phi_nrad = INT32_MAX;
        lcm_.publish(channels::kPose, &past);
        ++beyond;
      }
    });
  }
  bool forge = false;
  int32_t x_nm = 0, y_nm = 0, phi_nrad = 0;
  int forged = 0, beyond = 0;

 private:
  lcm::LCM& lcm_;
  runtime::Inbox<P, controller::pose_published_at> in_;
};

// What the camera sees, edited on its way to the vision service: markers hidden (a bit mask,
// changed by the test) and stray reflections at fixed places on the marker plane.
class SceneFaultProxy : public Proxy {
 public:
  explicit SceneFaultProxy(lcm::LCM& lcm) : lcm_(lcm), in_(lcm, channels::kSimScene, 16) {}
  const char* name() const override { return "scene-faults"; }
  void tick(int64_t t_us) override {
    in_.take_before(t_us, [&](const rrr_msgs::camera_scene_t& s) {
      rrr_msgs::camera_scene_t m = s;
      m.hidden_markers = hidden;
      m.strays = static_cast<int8_t>(strays.size());
      for (size_t k = 0; k < strays.size() && k < 4; ++k) {
        m.stray_x_mm[k] = strays[k].first;
        m.stray_y_mm[k] = strays[k].second;
      }
      if (hidden != 0) ++frames_hidden;
      lcm_.publish(kFaultyScene, &m);
    });
  }
  int8_t hidden = 0;
  std::vector<std::pair<double, double>> strays;
  int frames_hidden = 0;

 private:
  lcm::LCM& lcm_;
  runtime::Inbox<rrr_msgs::camera_scene_t> in_;
};

class Faults : public NetnsTest {};

// Fault row "30 % of frames dropped, measurements delayed, duplicated or reordered": stale and
// out-of-order measurements are refused; the move still converges.
TEST_F(Faults, DroppedDelayedDuplicatedReorderedPosesAreRefusedAndTheMoveConverges) {
  System sys({.vision = {"--pose-channel", kRawPose}});
  ASSERT_TRUE(sys.ready());
  const Watch& w = sys.watch;
  PoseFaultProxy proxy(sys.lcm, 2024);
  int32_t id = 300;
  for (const auto& [x, y] : std::vector<std::pair<double, double>>{{30, 60}, {60, -60}}) {
    MoveJob job = job_to(x, y);
    job.request_id = ++id;
    job.start_us += sys.t;
    MoveDriver driver(sys.lcm, job);
    ASSERT_TRUE(sys.move(driver, sys.t + 40000000, {&proxy}));
    const MoveResult& r = driver.result();
    std::printf("target (%g, %g): %s, in %.2f s\n", x, y, summary(r).c_str(), r.sim_time_s);
    ASSERT_TRUE(r.finished);
    EXPECT_TRUE(converged_within(r, 10.0));
  }
  ASSERT_TRUE(sys.run_for(30 * runtime::kBasePeriodUs, {&proxy}));
  sys.stop();
  // Every measurement the controller used (the stamp its setpoints carry) is newer than the one
  // before and was at most 70 ms old when it was first used.
  int used = 0, worse = 0;
  int64_t prev = 0, oldest_use_us = 0;
  for (const auto& sp : w.servo) {
    if (sp.measurement_utime == prev) continue;
    if (sp.measurement_utime < prev) ++worse;
    oldest_use_us = std::max(oldest_use_us, sp.utime - sp.measurement_utime);
    prev = sp.measurement_utime;
    ++used;
  }
  std::printf("proxy: %d poses, %d dropped, %d duplicated, %d delayed; %d forwarded, %d not newer than one before, "
              "%d older than 70 ms. Controller: %d measurements used, %d out of order, oldest %.1f ms when used; "
              "%d refused as stale, repeated or out of order\n",
              proxy.seen, proxy.dropped, proxy.duplicated, proxy.delayed, proxy.forwarded, proxy.not_newer,
              proxy.stale, used, worse, oldest_use_us * 1e-3, w.status.measurements_rejected);
  // The proxy did what it says.
  EXPECT_GT(proxy.dropped, proxy.seen / 5);
  EXPECT_GT(proxy.duplicated, 5);
  EXPECT_GT(proxy.not_newer, 10);
  EXPECT_GT(proxy.stale, 5);
  // The controller acted on none of it, and lost nothing else.
  EXPECT_EQ(worse, 0);
  EXPECT_LE(oldest_use_us, 70000 + 1000);
  EXPECT_GE(w.status.measurements_rejected, proxy.not_newer);
  EXPECT_LE(used, proxy.forwarded - proxy.not_newer);
  EXPECT_EQ(w.status.messages_dropped, 0);
  EXPECT_EQ(w.status.inbox_overflows, 0);
}

// Largest distance between a pose measurement and the true pose of its frame, um; and how many
// poses of each status were seen.
struct PoseCheck {
  double worst_um = 0;
  int ok = 0, two = 0, none = 0, unmatched = 0;
};
PoseCheck check_poses(const Watch& w) {
  PoseCheck c;
  for (const P& m : w.poses) {
    if (m.status == P::STATUS_NO_POSE) {
      ++c.none;
      continue;
    }
    (m.status == P::STATUS_OK ? c.ok : c.two)++;
    const auto it = w.scenes.find(m.utime);
    if (it == w.scenes.end()) {
      ++c.unmatched;
      continue;
    }
    const double dx = m.x_nm * 1e-3 - it->second.x_mm * 1e3, dy = m.y_nm * 1e-3 - it->second.y_mm * 1e3;
    c.worst_um = std::max(c.worst_um, std::hypot(dx, dy));
  }
  return c;
}

// Fault row "one marker hidden for a while; stray reflections appear": poses from two markers,
// flagged; stray blobs rejected; no wrong pose reaches the controller; the move converges.
TEST_F(Faults, OneMarkerHiddenAndStrayReflectionsGiveFlaggedPosesAndNoWrongOne) {
  System sys({.vision = {"--scene-channel", kFaultyScene}});
  ASSERT_TRUE(sys.ready());
  const Watch& w = sys.watch;
  SceneFaultProxy scene(sys.lcm);
  MoveJob job = job_to(-30, 60);
  job.request_id = 401;
  // Reflections on the plate, near where the markers end up: 6 mm from the platform's centre
  // and between two of its LEDs, and one well outside the triangle.
  scene.strays = {{-30 + 6, 60 + 2}, {-30 - 4, 60 - 9}, {-30 + 30, 60 + 25}};
  MoveDriver driver(sys.lcm, job);
  const int64_t hide_from = job.start_us + 300000, hide_until = hide_from + 700000;
  ASSERT_TRUE(sys.move(driver, 40000000, {&scene},
                       [&](int64_t t) { scene.hidden = (t >= hide_from && t < hide_until) ? 0b001 : 0; }));
  sys.stop();
  const MoveResult& r = driver.result();
  const PoseCheck c = check_poses(w);
  std::printf("frames with marker 1 hidden: %d; poses: %d from 3 markers, %d from 2 (flagged), %d none, %d "
              "unmatched; worst |pose - truth| %.2f um; move %s\n",
              scene.frames_hidden, c.ok, c.two, c.none, c.unmatched, c.worst_um, summary(r).c_str());
  EXPECT_GT(scene.frames_hidden, 15);
  EXPECT_GE(c.two, scene.frames_hidden - 2);  // every frame with a hidden marker: flagged pose
  EXPECT_GT(c.ok, 0);
  EXPECT_EQ(c.unmatched, 0);
  EXPECT_LT(c.worst_um, 10.0) << "a wrong pose was published";
  for (const P& m : w.poses) {
    if (m.status == P::STATUS_TWO_MARKERS) {
      EXPECT_EQ(m.markers, 2);
    }
    if (m.status == P::STATUS_OK) {
      EXPECT_EQ(m.markers, 3);
    }
  }
  ASSERT_TRUE(r.finished);
  EXPECT_TRUE(converged_within(r, 10.0));
}

// Fault row "two or three markers hidden": no pose; the controller holds within 3 camera periods,
// waits, then gives up with the reason. With the markers back, the next move converges.
TEST_F(Faults, TwoOrThreeMarkersHiddenTheControllerWaitsThenGivesUp) {
  System sys({.vision = {"--scene-channel", kFaultyScene}});
  ASSERT_TRUE(sys.ready());
  const Watch& w = sys.watch;
  SceneFaultProxy scene(sys.lcm);
  struct Case {
    int8_t mask;
    double x, y;
  };
  for (const Case& cs : {Case{0b011, 30, 60}, Case{0b111, 60, -60}, Case{0, -30, -60}}) {
    MoveJob job = job_to(cs.x, cs.y);
    job.request_id = 500 + cs.mask;
    job.start_us += sys.t;
    MoveDriver driver(sys.lcm, job);
    const int64_t hide_from = job.start_us + 400000;
    const size_t first_status = w.statuses.size();
    rrr_msgs::stage_truth_t holding{};  // the stage 0.3 s after the markers went (holding by then)
    ASSERT_TRUE(sys.move(driver, job.start_us + 30000000, {&scene}, [&](int64_t t) {
      scene.hidden = t >= hide_from ? cs.mask : 0;
      if (t == hide_from + 300000) holding = w.truth;
    }));
    ASSERT_TRUE(sys.run_for(100000, {&scene}));  // 0.1 s after the end
    const MoveResult& r = driver.result();
    ASSERT_TRUE(r.finished);
    if (cs.mask == 0) {
      std::printf("markers back: move %s\n", summary(r).c_str());
      EXPECT_TRUE(converged_within(r, 10.0));
      continue;
    }
    // The first hold, and the end.
    const std::optional<S> hold = w.first_status(S::STATE_HOLD, hide_from, first_status);
    ASSERT_TRUE(hold) << "no hold with markers " << int(cs.mask) << " hidden";
    const std::optional<S> end = w.first_status(S::STATE_FAILED, hold->utime + 1, first_status);
    ASSERT_TRUE(end) << "the controller never gave up";
    const double hold_after_ms = (hold->utime - hold->last_measurement_utime) * 1e-3;
    const double gave_up_after_s = (end->utime - hold->utime) * 1e-6;
    // No motion from the hold on: the setpoints frozen while it holds, the stage still after it
    // gave up (the drives, disabled while holding, are enabled again where they stand).
    const double moved = moved_um(holding, w.truth);
    int64_t max_change = 0;
    for (const auto& sp : w.servo) {
      if (sp.utime < hold->utime || sp.utime >= end->utime) continue;
      for (int i = 0; i < 3; ++i) {
        max_change = std::max<int64_t>(max_change, std::llabs(static_cast<int64_t>(sp.theta_counts[i]) - hold->theta_cmd_counts[i]));
      }
    }
    std::printf("markers 0x%x hidden: hold %.1f ms after the last pose (reason %d), gave up %.2f s later: state %d "
                "reason %d; setpoints moved %lld counts while holding; the stage moved %.4f um from 0.3 s after the "
                "markers went to 0.1 s after the end\n",
                cs.mask, hold_after_ms, hold->stop_reason, gave_up_after_s, r.state, r.reason,
                static_cast<long long>(max_change), moved);
    EXPECT_LE(hold_after_ms, 3 * 33.4 + 1.0);
    EXPECT_EQ(hold->stop_reason, S::REASON_NO_POSE);
    EXPECT_EQ(r.state, S::STATE_FAILED);
    EXPECT_EQ(r.reason, S::REASON_NO_POSE);
    EXPECT_FALSE(r.converged);
    EXPECT_GE(gave_up_after_s, 1.9);
    EXPECT_LE(gave_up_after_s, 2.2);
    EXPECT_LE(max_change, 1);
    EXPECT_LT(moved, 0.1);
  }
}

// Targets at a bound, found with the double-precision model along the -x axis: the reach
// boundary by bisection, one beyond it, one back from it that the core reaches and the double
// model calls singular (the band is a fraction of a millimetre), and a parallel singularity
// with every elbow open (sine >= 0.15) that only the condition number shows: the worst
// conditioned near (-168, 0) mm at -0.6 rad on the theoretical model.
struct BoundTargets {
  double reach_x_mm = 0;
  Pose unreachable{}, singular{}, parallel{};
  bool have_unreachable = false, have_singular = false;
  double parallel_cond = 0;
};
BoundTargets bound_targets(const StageModel& model, const core::PreparedModel& pm) {
  BoundTargets b;
  double lo = 0, hi = 400;
  for (int k = 0; k < 60; ++k) {
    const double mid = 0.5 * (lo + hi);
    (inverse_kinematics(model, Pose{-mid, 0, 0}).status == IkStatus::unreachable ? hi : lo) = mid;
  }
  b.reach_x_mm = -lo;
  b.unreachable = Pose{-(hi + 0.5), 0, 0};
  b.have_unreachable = inverse_kinematics(model, b.unreachable).status == IkStatus::unreachable;
  for (double back = 0.001; back < 1.0 && !b.have_singular; back += 0.001) {
    const Pose q{-(lo - back), 0, 0};
    if (inverse_kinematics(model, q).status == IkStatus::singular &&
        core::inverse_kinematics(pm, convert::to_fixed(q)).status == core::IkStatus::ok) {
      b.singular = q;
      b.have_singular = true;
    }
  }
  for (double y = -3; y <= 3; y += 0.25) {
    const Pose q{-168, y, -0.6};
    const IkResult ik = inverse_kinematics(model, q);
    const core::IkFx fx = core::inverse_kinematics(pm, convert::to_fixed(q));
    if (ik.status != IkStatus::singular || fx.status != core::IkStatus::ok) continue;
    double sine = 2;
    for (int i = 0; i < 3; ++i) sine = std::min(sine, std::abs(double(fx.elbow_nm[i])) / double(pm.chains[i].a_nm));
    if (sine >= 0.15 && ik.condition > b.parallel_cond) {
      b.parallel = q;
      b.parallel_cond = ik.condition;
    }
  }
  return b;
}

// A move request to q with the controller's default tolerances and adjustments: 0 on the wire
// (move_message refuses 0 from a host command, so the field is set after it).
M request_to(Pose q) {
  MoveJob job;
  job.target = q;
  job.controller = M::CONTROLLER_FUZZY_PI;
  job.tolerance_xy_mm = 0;
  M m = move_message(job);
  m.max_adjustments = 0;
  return m;
}

// Fault row "a move to a pose outside the workspace or near a singularity" and the bounds of a
// command, in one run of the processes: each request that breaks a bound, then each control
// model that cannot be used, then a sane request and a model sent during its move. What the
// controller said after each is kept; a test per property of it.
class RequestsBreakingABound : public NetnsTest {
 protected:
  struct Req {
    const char* what;
    M m;
    int8_t reason, limit;
    S status{};  // the controller's, 60 ms after the request
  };
  struct ModelCase {
    const char* what;
    rrr_msgs::control_model_t m;
    int8_t result;
    S status{};  // 30 ms after the model
  };
  struct Run {
    bool complete = false;
    BoundTargets b;
    std::vector<Req> reqs;
    std::vector<ModelCase> models;
    std::vector<int32_t> start_sp;                       // the setpoint before the requests
    std::vector<std::array<int32_t, 3>> sp_refusing;     // every setpoint until the sane request
    double moved_um = 0;                                 // the stage, meanwhile (truth)
    S after_ok{}, after_busy{};                          // after the sane request; after the model during it
  };

  static void SetUpTestSuite() {
    run_ = new Run;
    if (in_private_netns()) run(*run_);
  }
  static void TearDownTestSuite() {
    delete run_;
    run_ = nullptr;
  }
  void SetUp() override {
    NetnsTest::SetUp();
    if (IsSkipped()) return;
    ASSERT_TRUE(run_->complete) << "the run did not get to its end (the failures before the first test say why)";
  }

  static void run(Run& r) {
    const StageModel model = load_model("theoretical");
    core::PreparedModel pm;
    ASSERT_EQ(core::prepare_model(convert::to_fixed(model), pm), core::ModelStatus::ok);
    const BoundTargets& b = r.b = bound_targets(model, pm);
    std::printf("reach boundary at x = %.6f mm; singular target (%.4f, 0), condition %.1f; unreachable (%.4f, 0)\n",
                b.reach_x_mm, b.singular.x_mm, inverse_kinematics(model, b.singular).condition, b.unreachable.x_mm);
    ASSERT_GT(b.parallel_cond, 100.0) << "no parallel singularity found near (-168, 0, -0.6)";
    std::printf("parallel singularity at (%.2f, %.2f, %.2f): condition %.1f\n", b.parallel.x_mm, b.parallel.y_mm,
                b.parallel.phi_rad, b.parallel_cond);
    ASSERT_TRUE(b.have_singular && b.have_unreachable);

    System sys({.controller = {"--model", "theoretical"}});
    ASSERT_TRUE(sys.ready());
    const Watch& w = sys.watch;
    ASSERT_TRUE(sys.run_for(200000));
    ASSERT_FALSE(w.servo.empty());
    const rrr_msgs::stage_truth_t start = w.truth;
    r.start_sp.assign(w.servo.back().theta_counts, w.servo.back().theta_counts + 3);
    std::vector<Req>& reqs = r.reqs;
    reqs.push_back({"unreachable target", request_to(b.unreachable), S::REASON_UNREACHABLE, S::LIMIT_REACH});
    reqs.push_back({"near a singularity", request_to(b.singular), S::REASON_SINGULAR, -1});
    reqs.push_back({"parallel singularity", request_to(b.parallel), S::REASON_SINGULAR, S::LIMIT_CONDITION});
    reqs.push_back({"150 mm off, rotated 1.5 rad", request_to(Pose{150, 0, 1.5}), S::REASON_UNREACHABLE, S::LIMIT_REACH});
    M ext = request_to(Pose{});
    ext.x_nm = INT32_MAX;
    ext.y_nm = INT32_MIN;
    ext.phi_nrad = INT32_MIN;
    reqs.push_back({"int32 extremes as a target", ext, S::REASON_UNREACHABLE, S::LIMIT_REACH});
    M tol = request_to(Pose{10, 10, 0});
    tol.tolerance_xy_nm = INT32_MAX;
    reqs.push_back({"tolerance 2.1 m", tol, S::REASON_BAD_REQUEST, S::LIMIT_TOLERANCE});
    M ntol = request_to(Pose{10, 10, 0});
    ntol.tolerance_phi_nrad = INT32_MIN;
    reqs.push_back({"negative phi tolerance", ntol, S::REASON_BAD_REQUEST, S::LIMIT_TOLERANCE});
    M adj = request_to(Pose{10, 10, 0});
    adj.max_adjustments = INT16_MAX;
    reqs.push_back({"32767 adjustments", adj, S::REASON_BAD_REQUEST, S::LIMIT_ADJUSTMENTS});
    M cmd = request_to(Pose{10, 10, 0});
    cmd.command = 77;
    reqs.push_back({"unknown command", cmd, S::REASON_BAD_REQUEST, S::LIMIT_COMMAND});
    M ctl = request_to(Pose{10, 10, 0});
    ctl.controller = -5;
    reqs.push_back({"unknown controller", ctl, S::REASON_BAD_REQUEST, S::LIMIT_COMMAND});
    int32_t id = 600;
    for (Req& rq : reqs) {
      rq.m.request_id = ++id;
      rq.m.utime = sys.t;
      rq.m.seq = id;
      sys.lcm.publish(channels::kMove, &rq.m);
      ASSERT_TRUE(sys.run_for(60000));
      const S& st = rq.status = w.status;
      std::printf("%-28s -> refused %d: reason %d, limit %d, chain %d, value %d; state %d\n", rq.what,
                  st.refused_request_id, st.refused_reason, st.refused_limit, st.refused_chain, st.refused_value, st.state);
    }
    for (const auto& sp : w.servo) r.sp_refusing.push_back({sp.theta_counts[0], sp.theta_counts[1], sp.theta_counts[2]});
    r.moved_um = moved_um(start, w.truth);
    std::printf("stage moved %.4f um while refusing %zu requests\n", r.moved_um, reqs.size());
    std::vector<ModelCase>& models = r.models;
    rrr_msgs::control_model_t neg = model_message(model, sys.t, 1, 11);
    neg.a_nm[1] = -1;
    models.push_back({"negative rod length", neg, S::MODEL_INVALID});
    rrr_msgs::control_model_t elbow = model_message(model, sys.t, 2, 12);
    elbow.elbow[2] = 0;
    models.push_back({"elbow 0", elbow, S::MODEL_INVALID});
    rrr_msgs::control_model_t far = model_message(model, sys.t, 3, 13);
    far.alpha_nrad[0] = INT64_MAX;
    models.push_back({"angle INT64_MAX nrad", far, S::MODEL_OUT_OF_RANGE});
    rrr_msgs::control_model_t apart = model_message(model, sys.t, 4, 14);
    apart.d_nm[0] = 2000000000;  // base joint 2 m out: no chain configuration closes
    models.push_back({"base joint 2 m out", apart, S::MODEL_INVALID});
    models.push_back({"the same model, valid", model_message(model, sys.t, 5, 15), S::MODEL_ACCEPTED});
    for (ModelCase& mc : models) {
      mc.m.utime = sys.t;
      sys.lcm.publish(channels::kModel, &mc.m);
      ASSERT_TRUE(sys.run_for(30000));
      const S& st = mc.status = w.status;
      std::printf("model %-24s -> last model %d: result %d; model in use %d\n", mc.what, st.last_model_id,
                  st.last_model_result, st.model_id);
    }
    M ok = request_to(Pose{10, 10, 0});
    ok.request_id = 700;
    sys.lcm.publish(channels::kMove, &ok);
    ASSERT_TRUE(sys.run_for(60000));
    r.after_ok = w.status;
    rrr_msgs::control_model_t busy = model_message(model, sys.t, 6, 16);
    sys.lcm.publish(channels::kModel, &busy);
    ASSERT_TRUE(sys.run_for(30000));
    r.after_busy = w.status;
    r.complete = true;
  }
  static Run* run_;
};

RequestsBreakingABound::Run* RequestsBreakingABound::run_ = nullptr;

// Refused before any motion, with the reason, the limit and the chain; counted, not taken up.
TEST_F(RequestsBreakingABound, EachIsRefusedWithItsReasonLimitAndChainAndCounted) {
  const BoundTargets& b = run_->b;
  int32_t id = 600;
  for (const Req& rq : run_->reqs) {
    ++id;
    const S& s = rq.status;
    EXPECT_EQ(s.refused_request_id, id) << rq.what;
    EXPECT_EQ(s.refused_reason, rq.reason) << rq.what;
    if (rq.limit >= 0) {
      EXPECT_EQ(s.refused_limit, rq.limit) << rq.what;
    } else {
      EXPECT_TRUE(s.refused_limit == S::LIMIT_CONDITION || s.refused_limit == S::LIMIT_ELBOW) << rq.what;
    }
    if (rq.limit == S::LIMIT_CONDITION) {
      EXPECT_NEAR(s.refused_value * 1e-3, b.parallel_cond, 0.01 * b.parallel_cond) << rq.what;
    }
    if (s.refused_limit == S::LIMIT_REACH || s.refused_limit == S::LIMIT_ELBOW) {
      EXPECT_GE(s.refused_chain, 1) << rq.what;
      EXPECT_LE(s.refused_chain, 3) << rq.what;
    }
    EXPECT_EQ(s.state, S::STATE_IDLE) << rq.what;
    EXPECT_NE(s.request_id, id) << rq.what << ": taken up";
    EXPECT_EQ(s.requests_refused, id - 600) << rq.what << ": not counted";
  }
}

// No motion at all while refusing (until the sane request).
TEST_F(RequestsBreakingABound, NoSetpointMovesAndTheStageStaysWhileTheyAreRefused) {
  for (const auto& sp : run_->sp_refusing) {
    for (size_t i = 0; i < 3; ++i) ASSERT_EQ(sp[i], run_->start_sp[i]) << "a setpoint moved";
  }
  EXPECT_LT(run_->moved_um, 0.1);
}

// Control models (RRR_MODEL) that cannot be used are refused and said so; the one in use stays.
TEST_F(RequestsBreakingABound, UnusableModelsAreRefusedAndTheOneInUseStays) {
  for (const ModelCase& mc : run_->models) {
    const S& s = mc.status;
    EXPECT_EQ(s.last_model_id, mc.m.model_id) << mc.what;
    EXPECT_EQ(s.last_model_result, mc.result) << mc.what;
    EXPECT_EQ(s.model_id, mc.result == S::MODEL_ACCEPTED ? mc.m.model_id : 0) << mc.what;
    EXPECT_EQ(s.state, S::STATE_IDLE) << mc.what;
  }
}

// A sane request after all that is served; a model sent during the move is refused as busy.
TEST_F(RequestsBreakingABound, ASaneRequestAfterwardsIsServedAndAModelDuringItsMoveRefusedAsBusy) {
  EXPECT_EQ(run_->after_ok.request_id, 700);
  EXPECT_EQ(run_->after_ok.state, S::STATE_MOVING);
  EXPECT_EQ(run_->after_busy.last_model_id, 16);
  EXPECT_EQ(run_->after_busy.last_model_result, S::MODEL_BUSY);
  EXPECT_EQ(run_->after_busy.model_id, 15);
}

// Fault row "errors and gains at the limits of their fixed-point formats", through the processes:
// measurements at the edges of what the controller accepts (0.5 m, 1.6 rad: errors of the
// order of 2^29 nm and 2^30 bam) arrive while it waits for a measurement. The errors reported
// are exact, without wrap-around; the core refuses to act on them (implausible error: the move
// fails); no setpoint jumps. Past the edge (int32 extremes) the poses are dropped and counted.
TEST_F(Faults, MeasurementsAtTheFormatLimitsSaturateAndStopWithoutAJump) {
  System sys({.vision = {"--pose-channel", kRawPose}});
  ASSERT_TRUE(sys.ready());
  const Watch& w = sys.watch;
  PoseForger forger(sys.lcm);
  struct Case {
    int32_t x, y, phi;
  };
  int32_t id = 800;
  for (const Case& cs : {Case{500000000, -500000000, 1600000000}, Case{-500000000, 500000000, -1600000000}}) {
    MoveJob job = job_to(30, 60);
    job.request_id = ++id;
    job.start_us += sys.t;
    MoveDriver driver(sys.lcm, job);
    forger.forge = false;
    forger.x_nm = cs.x;
    forger.y_nm = cs.y;
    forger.phi_nrad = cs.phi;
    forger.beyond = 0;
    const int32_t dropped_before = w.status.messages_dropped;
    // Forge from the first wait for a measurement on.
    ASSERT_TRUE(sys.move(driver, job.start_us + 30000000, {&forger}, [&](int64_t) {
      if (w.status.request_id == id && w.status.state == S::STATE_MEASURING) forger.forge = true;
    }));
    ASSERT_TRUE(sys.run_for(30 * runtime::kBasePeriodUs, {&forger}));
    const MoveResult& r = driver.result();
    const S& s = w.status;
    // Errors the controller reports: target - measured, exactly (phi within a bam's rounding).
    const int64_t ex = 30000000LL - cs.x, ey = 60000000LL - cs.y, ephi = -static_cast<int64_t>(cs.phi);
    const int64_t max_step = max_setpoint_step(w.servo);
    std::printf("poses at (%d nm, %d nm, %d nrad): move ended state %d reason %d; errors reported (%d, %d, %d), "
                "expected (%lld, %lld, %lld); %d poses past the edge dropped of %d sent; largest setpoint step %lld "
                "counts\n",
                cs.x, cs.y, cs.phi, r.state, r.reason, s.error_x_nm, s.error_y_nm, s.error_phi_nrad,
                static_cast<long long>(ex), static_cast<long long>(ey), static_cast<long long>(ephi),
                s.messages_dropped - dropped_before, forger.beyond, static_cast<long long>(max_step));
    ASSERT_TRUE(r.finished);
    EXPECT_FALSE(r.converged);
    EXPECT_EQ(r.state, S::STATE_FAILED);
    EXPECT_EQ(r.reason, S::REASON_IMPLAUSIBLE_ERROR);  // a bad measurement, not a bad request
    EXPECT_EQ(s.error_x_nm, ex);
    EXPECT_EQ(s.error_y_nm, ey);
    EXPECT_NEAR(static_cast<double>(s.error_phi_nrad), static_cast<double>(ephi), 2.0);
    EXPECT_GE(s.messages_dropped - dropped_before, 1);
    EXPECT_LE(max_step, 1000);  // the profile's speed limit is 932 counts a sample
  }
  EXPECT_GT(forger.forged, 0);
}

}  // namespace
}  // namespace rrr::system
