#include "rrr/system/calibration_stage.hpp"

#include "rrr/convert/convert.hpp"
#include "rrr/runtime/channels.hpp"
#include "rrr/runtime/inbox.hpp"
#include "rrr/runtime/realtime.hpp"
#include "rrr/system/controller_commands.hpp"
#include "rrr/system/live_move.hpp"

namespace rrr::system {
namespace {

// A difference of two 24-bit encoder counts wrapped to half a turn, [-2^23, 2^23).
int64_t wrapped_counts(int64_t d) { return ((d + (1 << 23)) % (1 << 24) + (1 << 24)) % (1 << 24) - (1 << 23); }

// Which way a drive last moved: one that moves this far past the point where it last turned (or
// started) has turned. Below that (an encoder's dither at rest, a reversal too small to cross a
// drive's play) it has not.
constexpr int64_t kDirectionCounts = 4;

constexpr int64_t kSettleUs = 100000;      // after a move's end, before its frames count
constexpr int64_t kFrameUs = 34000;        // a frame of the 30 Hz vision, and some
constexpr int64_t kUploadTimeoutUs = 3000000;

}  // namespace

PoseRecorder::PoseRecorder(lcm::LCM& lcm) {
  lcm.subscribe(channels::kPose, &PoseRecorder::on_pose, this)->setQueueCapacity(runtime::kLcmQueueMessages);
  lcm.subscribe(channels::kEncoder, &PoseRecorder::on_encoder, this)->setQueueCapacity(runtime::kLcmQueueMessages);
}

void PoseRecorder::open(int64_t from_us, int64_t to_us, int max_frames) {
  from_us_ = from_us;
  to_us_ = to_us;
  max_frames_ = max_frames;
  frames_ = frames_refused_ = readings_ = 0;
  x_mm_ = y_mm_ = phi_rad_ = sigma_xy_mm_ = sigma_phi_rad_ = 0;
  first_counts_ = {};
  sum_dcounts_ = {};
  approach_ = {};
}

calibration::PoseMeans PoseRecorder::means() const {
  calibration::PoseMeans m;
  m.frames = frames_;
  m.frames_refused = frames_refused_;
  m.readings = readings_;
  if (!m.usable()) return m;
  m.observation.pose_stage = {x_mm_ / frames_, y_mm_ / frames_, phi_rad_ / frames_};
  m.observation.approach = approach_;
  for (int i = 0; i < 3; ++i) {
    m.observation.theta_joint_rad[i] = convert::rad_from_counts(first_counts_[i]) +
                                       convert::rad_from_counts(sum_dcounts_[i]) / readings_;
  }
  m.sigma_xy_mm = sigma_xy_mm_ / frames_;
  m.sigma_phi_rad = sigma_phi_rad_ / frames_;
  return m;
}

void PoseRecorder::on_pose(const lcm::ReceiveBuffer*, const std::string&, const rrr_msgs::pose_measurement_t* m) {
  if (m->utime < from_us_ || m->utime >= to_us_ || frames_ >= max_frames_) return;
  // A pose from two markers is flagged: it is left out of the mean, not averaged in.
  if (m->status != rrr_msgs::pose_measurement_t::STATUS_OK) {
    ++frames_refused_;
    return;
  }
  ++frames_;
  x_mm_ += m->x_nm * 1e-6;
  y_mm_ += m->y_nm * 1e-6;
  phi_rad_ += m->phi_nrad * 1e-9;
  sigma_xy_mm_ += 0.5 * (m->sigma_x_nm + m->sigma_y_nm) * 1e-6;
  sigma_phi_rad_ += m->sigma_phi_nrad * 1e-9;
}

void PoseRecorder::on_encoder(const lcm::ReceiveBuffer*, const std::string&, const rrr_msgs::encoder_feedback_t* m) {
  if (m->fault != 0) return;
  track_direction(m->theta_counts);
  if (m->utime < from_us_ || m->utime >= to_us_) return;
  approach_ = direction_;
  for (int i = 0; i < 3; ++i) {
    if (readings_ == 0) first_counts_[i] = m->theta_counts[i];
    // Differences from the first reading, wrapped to half a turn: a mean across +-pi.
    sum_dcounts_[i] += wrapped_counts(static_cast<int64_t>(m->theta_counts[i]) - first_counts_[i]);
  }
  ++readings_;
}

void PoseRecorder::track_direction(const int32_t (&counts)[3]) {
  for (int i = 0; i < 3; ++i) {
    if (!tracking_) turn_counts_[i] = counts[i];
    const int64_t d = wrapped_counts(static_cast<int64_t>(counts[i]) - turn_counts_[i]);
    if (d >= kDirectionCounts || d <= -kDirectionCounts) {
      direction_[i] = d > 0 ? 1 : -1;
      turn_counts_[i] = counts[i];
    }
  }
  tracking_ = true;
}

StageSession::StageSession(lcm::LCM& lcm, const CalibrationStageOptions& o)
    : options_(o), recorder_(lcm), lcm_(lcm) {}

calibration::Visit StageSession::visit(const calibration::VisitRequest& rq) {
  MoveJob job;
  job.target = rq.goal;
  if (rq.model != nullptr) job.model = *rq.model;
  job.request_id = request_id(rq.number);
  job.max_adjustments = 1;  // only to get near the pose: where it stands is measured
  job.tolerance_xy_mm = 1.0;
  job.timeout_us = options_.move_timeout_us;
  job.trajectory_period_us = 0;
  const int64_t t0 = now_us(), hold_us = kSettleUs + (options_.frames + 3) * kFrameUs;
  recorder_.open(t0 + kSettleUs, t0 + hold_us, options_.frames);
  measuring(rq.pose, t0 + kSettleUs, t0 + hold_us);
  const MoveResult r = move(job, hold_us);
  calibration::Visit v;
  v.ended = r.finished;
  if (rq.pose != 0) v.measured = recorder_.means();
  return v;
}

std::string StageSession::upload(const StageModel& model) {
  ModelUpload up(lcm_, model, model_id(), now_us(), kUploadTimeoutUs);
  run_for({&up}, kUploadTimeoutUs + 1000000, [&] { return up.done(); });
  if (!up.answered()) return "no answer from the controller within " + std::to_string(kUploadTimeoutUs / 1000000) + " s";
  return up.refusal();
}

SimWorldHolder::SimWorldHolder(WorldParams wp, const SceneEvents& events) : window(std::make_shared<Window>()) {
  window->events = events;
  if (events.hide_pose != 0 || events.offset_pose != 0) {
    std::shared_ptr<const Window> w = window;
    wp.stage.scene_events = [w](rrr_msgs::camera_scene_t& sc) {
      if (w->pose == 0 || sc.utime < w->from_us || sc.utime >= w->to_us) return;
      if (w->pose == w->events.hide_pose) {
        sc.hidden_markers = static_cast<int8_t>(sc.hidden_markers | (1 << (w->events.hide_led - 1)));
      }
      if (w->pose == w->events.offset_pose) {
        sc.x_mm += w->events.offset_um * 1e-3;
        sc.y_mm += w->events.offset_um * 1e-3;
      }
    };
  }
  world = std::make_unique<World>(wp);
}

SimCalibrationStage::SimCalibrationStage(WorldParams wp, const CalibrationStageOptions& o, const SceneEvents& events)
    : SimWorldHolder(std::move(wp), events), StageSession(world->lcm(), o) {}

MoveResult SimCalibrationStage::move(const MoveJob& job, int64_t lead_us) {
  MoveJob j = job;
  j.start_us = lead_us;  // the world's runs count from its present
  return world->run(j);
}

void SimCalibrationStage::run_for(const std::vector<runtime::Node*>& nodes, int64_t duration_us,
                                  const std::function<bool()>& until) {
  world->run_until(nodes, duration_us, until);
}

void SimCalibrationStage::measuring(size_t pose, int64_t from_us, int64_t to_us) {
  window->pose = pose;
  window->from_us = from_us;
  window->to_us = to_us;
}

LiveCalibrationStage::LiveCalibrationStage(lcm::LCM& lcm, const std::string& url, const CalibrationStageOptions& o,
                                           std::function<bool()> interrupted, std::function<int32_t()> next_id)
    : StageSession(lcm, o),
      lcm_(lcm),
      url_(url),
      interrupted_(std::move(interrupted)),
      next_id_(std::move(next_id)) {}

int64_t LiveCalibrationStage::now_us() { return runtime::wall_clock_us(); }

MoveResult LiveCalibrationStage::move(const MoveJob& job, int64_t lead_us) {
  const auto r = run_live_move(lcm_, job, lead_us, {}, interrupted_);
  if (!r) throw Interrupted("interrupted: the controller may still be moving; nothing written");
  return *r;
}

void LiveCalibrationStage::run_for(const std::vector<runtime::Node*>& nodes, int64_t duration_us,
                                   const std::function<bool()>& until) {
  const int64_t end_us = runtime::wall_clock_us() + duration_us;
  if (!run_on_wall_clock(lcm_, nodes, [&] { return until() || runtime::wall_clock_us() >= end_us; }, interrupted_)) {
    throw Interrupted("interrupted: the controller may still be moving; nothing written");
  }
}

}  // namespace rrr::system
