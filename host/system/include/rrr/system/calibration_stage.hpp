// The stage as the calibration procedure (rrr/calibration/procedure.hpp) uses it: a move with the
// move client, then the vision's poses and the encoders' angles averaged while it holds, and the
// model upload. Two clocks under one set of rules: the simulated world in lockstep in this
// process, or the running processes over LCM on the wall clock.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "rrr/calibration/procedure.hpp"
#include "rrr/runtime/node.hpp"
#include "rrr/system/move_client.hpp"
#include "rrr/system/world.hpp"
#include "rrr_msgs/encoder_feedback_t.hpp"
#include "rrr_msgs/pose_measurement_t.hpp"

namespace rrr::system {

// What the vision and the encoders report inside a window of stage time, summed for the mean;
// and, from every encoder reading, which way each drive last moved.
class PoseRecorder {
 public:
  explicit PoseRecorder(lcm::LCM& lcm);
  // Starts a new window [from_us, to_us) of stage time, keeping at most max_frames frames.
  void open(int64_t from_us, int64_t to_us, int max_frames);
  calibration::PoseMeans means() const;

 private:
  void on_pose(const lcm::ReceiveBuffer*, const std::string&, const rrr_msgs::pose_measurement_t* m);
  void on_encoder(const lcm::ReceiveBuffer*, const std::string&, const rrr_msgs::encoder_feedback_t* m);
  void track_direction(const int32_t (&counts)[3]);
  int frames_ = 0, frames_refused_ = 0, readings_ = 0;
  double x_mm_ = 0, y_mm_ = 0, phi_rad_ = 0, sigma_xy_mm_ = 0, sigma_phi_rad_ = 0;
  std::array<int64_t, 3> first_counts_{}, sum_dcounts_{};
  std::array<int, 3> approach_{};  // each drive's last direction of motion at the window's readings
  bool tracking_ = false;
  std::array<int64_t, 3> turn_counts_{};
  std::array<int, 3> direction_{};
  int64_t from_us_ = 0, to_us_ = 0;
  int max_frames_ = 0;
};

struct CalibrationStageOptions {
  int frames = 10;               // vision frames averaged per pose
  int64_t move_timeout_us = 20000000;
};

// The rules both clocks share: each visit is a hold and a move (one correction at most: only to
// get near the pose). The move's request goes out after the hold, in which the pose the stage
// stands at is measured from 100 ms after the move before ended (settled) until the frames are
// in (the vision runs at 30 Hz).
class StageSession : public calibration::CalibrationStage {
 public:
  calibration::Visit visit(const calibration::VisitRequest& request) override;
  std::string upload(const StageModel& model) override;

 protected:
  StageSession(lcm::LCM& lcm, const CalibrationStageOptions& o);
  // Runs one move to its end for the host; its request goes out lead_us from now.
  virtual MoveResult move(const MoveJob& job, int64_t lead_us) = 0;
  // Runs the stage's clock with `nodes` until until() or for duration_us.
  virtual void run_for(const std::vector<runtime::Node*>& nodes, int64_t duration_us,
                       const std::function<bool()>& until) = 0;
  virtual int32_t request_id(int32_t number) = 0;  // the id of the procedure's move `number`
  virtual int32_t model_id() = 0;                  // a fresh control_model_t::model_id
  // The window in which pose `pose` is measured (the simulated camera's events use it).
  virtual void measuring(size_t /*pose*/, int64_t /*from_us*/, int64_t /*to_us*/) {}
  CalibrationStageOptions options_;

 private:
  PoseRecorder recorder_;
  lcm::LCM& lcm_;
};

// The simulated stage in lockstep. Events in front of its camera while the stage holds a pose:
// an LED hidden (1..3), the plate seen displaced by offset_um in x and y (a knock, a loose plate).
struct SceneEvents {
  size_t hide_pose = 0;
  int hide_led = 0;
  size_t offset_pose = 0;
  double offset_um = 0;
};

// The world and what its camera is shown, made before the session that uses its bus.
struct SimWorldHolder {
  struct Window {
    SceneEvents events;
    size_t pose = 0;
    int64_t from_us = 0, to_us = 0;
  };
  SimWorldHolder(WorldParams wp, const SceneEvents& events);
  std::shared_ptr<Window> window;
  std::unique_ptr<World> world;
};

class SimCalibrationStage final : private SimWorldHolder, public StageSession {
 public:
  SimCalibrationStage(WorldParams wp, const CalibrationStageOptions& o, const SceneEvents& events = {});
  int64_t now_us() override { return world->now_us(); }
  World& simulated_world() { return *world; }

 private:
  MoveResult move(const MoveJob& job, int64_t lead_us) override;
  void run_for(const std::vector<runtime::Node*>& nodes, int64_t duration_us,
               const std::function<bool()>& until) override;
  int32_t request_id(int32_t number) override { return number; }
  int32_t model_id() override { return ++model_ids_; }
  void measuring(size_t pose, int64_t from_us, int64_t to_us) override;
  int32_t model_ids_ = 1000000;
};

// The running processes on the wall clock; interrupted() is checked while waiting (the
// procedure then ends with Interrupted), next_id() gives each request a fresh id.
class LiveCalibrationStage final : public StageSession {
 public:
  LiveCalibrationStage(lcm::LCM& lcm, const std::string& url, const CalibrationStageOptions& o,
                       std::function<bool()> interrupted, std::function<int32_t()> next_id);
  int64_t now_us() override;

 private:
  MoveResult move(const MoveJob& job, int64_t lead_us) override;
  void run_for(const std::vector<runtime::Node*>& nodes, int64_t duration_us,
               const std::function<bool()>& until) override;
  int32_t request_id(int32_t) override { return next_id_(); }
  int32_t model_id() override { return next_id_(); }
  lcm::LCM& lcm_;
  std::string url_;
  std::function<bool()> interrupted_;
  std::function<int32_t()> next_id_;
};

}  // namespace rrr::system
