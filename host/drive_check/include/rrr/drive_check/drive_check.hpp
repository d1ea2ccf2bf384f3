// The drive check: whatever answers on RRR_SERVO / RRR_ENCODER (rrr-stage, or a lab's gateway to
// its own drives) exercised against the drive contract of docs/drives.md. It MOVES the drives:
// small ramps of one drive at a time within a range the caller gives, a hold when its setpoints
// stop, and back to where they started. It never runs while another publisher (a controller) is
// on RRR_SERVO. The node only records what it sends and reads (it never reads a clock); the
// verdicts are a pure function of that record (evaluate()), one per requirement.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "rrr/runtime/inbox.hpp"
#include "rrr/runtime/node.hpp"
#include "rrr_msgs/encoder_feedback_t.hpp"
#include "rrr_msgs/servo_setpoint_t.hpp"

namespace rrr::drive_check {

inline constexpr double kCountsPerTurn = 16777216.0;  // 2^24, the contract's encoder (docs/conventions.md)
inline constexpr double kCountsPerDeg = kCountsPerTurn / 360.0;
// Hard limits of what the caller may ask: the check refuses beyond them.
inline constexpr double kMaxRangeDeg = 5.0;
inline constexpr double kMaxSpeedDegS = 20.0;  // the controller's own joint profile speed

// The contract's bounds (docs/drives.md), each from the controller's constant it protects.
struct Requirements {
  int64_t period_us = 1000;            // the servo period the drives publish at (ServiceConfig::servo_period_us)
  double rate_tolerance = 0.20;        // mean reading interval within this of the period
  int64_t max_gap_us = 50000;          // core::IntakeLimits::feedback_timeout_us: longer, feedback is lost
  int64_t max_latency_us = 10000;      // median setpoint-to-reading latency
  int64_t drive_hold_us = 20000;       // core::ControllerParams::drive_hold_us
  int64_t hold_margin_us = 10000;      // the hold may begin this much after drive_hold_us
  int64_t hold_observe_us = 150000;    // how long a hold is watched once it should have begun
  int32_t hold_drift_counts = 10;      // a holding drive moves no more than this meanwhile
  int32_t settle_counts = 4;           // core::ControllerParams::settle_tolerance_bam (1024 bam)
  double scale_tolerance = 0.02;       // a move reads back within this of its commanded size
  int32_t max_following_error_counts = 93206;  // core::ControllerParams::max_following_error_bam (2 deg)
};
Requirements default_requirements(int64_t period_us);

struct CheckOptions {
  double range_deg = 0;       // each drive moves +- this from where it stands (0 < range <= kMaxRangeDeg)
  double speed_deg_s = 5;     // the ramps' speed (0 < speed <= kMaxSpeedDegS)
  double duration_s = 2;      // the still phase at the start: rate and jitter over it (and the moves)
  double listen_s = 0.5;      // listening before anything is sent: other publishers, first readings
  bool expect_restart = false;  // at the end, wait for the drives to restart and see their boot id change
  double restart_wait_s = 30;
  Requirements req{};
};
// Empty, or what is wrong with the options (a usage error).
std::string check_options_error(const CheckOptions& o);

enum class Phase : uint8_t { listen, still, moving, silent, restart };

struct Reading {
  int64_t t_us = 0;  // when the check took it (its tick)
  int64_t utime = 0, seq = 0, boot_id = 0;
  std::array<int32_t, 3> theta{}, fe{};
  int8_t fault = 0;
  Phase phase = Phase::listen;
  std::array<int32_t, 3> commanded{};  // the check's setpoint when it arrived
};
struct Move {
  int drive = 0;
  int64_t t_start_us = 0;
  int32_t from = 0, to = 0;     // commanded, counts
  bool away = false;            // away from the start: its sign and size are checked
  int32_t read_before = 0, read_after = 0;
  int32_t demand_before = 0;    // theta + following error when it started: the drive's own demand
  bool settled = false;
  int64_t response_us = -1;     // first reading whose demand changed, after the start; -1: none
};
struct HoldTrial {
  int drive = 0;
  int64_t t_last_us = 0;        // the last setpoint before the silence
  int64_t t_end_us = 0;         // setpoints again
};
struct Record {
  std::vector<Reading> readings;
  std::vector<Move> moves;
  std::vector<HoldTrial> holds;
  int64_t foreign_setpoints = 0;  // setpoints on RRR_SERVO the check did not send
  bool restart_asked = false;
  int64_t restart_wait_us = 0;
};

// A restart of the drives between two readings in arrival order: a new boot id, or (the same
// boot id) a sequence number that went back after a silence longer than max_gap_us.
bool is_restart(const Reading& before, const Reading& after, int64_t max_gap_us);

struct Verdict {
  std::string requirement, figure, required;
  bool checked = true;  // false: could not be checked (no feedback)
  bool met = false;
};
std::vector<Verdict> evaluate(const Record& r, const CheckOptions& o);
// Where the drives ended, counts from where the check found them (the last reading before any
// restart wait); empty when there was no reading.
std::vector<int32_t> offset_from_start(const Record& r, const std::array<int32_t, 3>& start);

// "met  feedback rate: 1000.1 Hz (required 1000 Hz +- 10%)", "NOT MET  ...", "not checked  ...".
std::string format_verdict(const Verdict& v);

enum class Outcome : uint8_t {
  running,
  completed,          // every step ran: the verdicts say the rest
  no_feedback,        // nothing on RRR_ENCODER while listening: nothing sent
  servo_busy,         // another publisher on RRR_SERVO while listening: nothing sent
  foreign_publisher,  // one appeared during the run: the check stopped sending at once
};

// The check as a node on the servo clock. `say` gets the lines meant for the person at the
// stage (what it does now, when to restart the drives).
class DriveCheckNode : public runtime::Node {
 public:
  DriveCheckNode(lcm::LCM& lcm, const CheckOptions& o, std::function<void(const std::string&)> say);
  const char* name() const override { return "drive-check"; }
  int8_t id() const override { return 0; }
  void tick(int64_t t_us) override;
  bool busy() const override { return outcome_ == Outcome::running; }

  Outcome outcome() const { return outcome_; }
  const Record& record() const { return rec_; }
  std::array<int32_t, 3> start() const { return start_; }

 private:
  enum class Kind : uint8_t { still, ramp, half_ramp, settle, silent, resume, restart_wait };
  struct Step {
    Kind kind;
    int drive = 0;
    int32_t to = 0;
    bool away = false;
    int64_t us = 0;
  };
  void take_messages(int64_t t_us);
  void plan();
  void begin_step(int64_t t_us);
  bool run_step(int64_t t_us);  // true when the step is over
  bool settled(int64_t t_us) const;
  bool restart_seen() const;
  void publish(int64_t t_us);

  lcm::LCM& lcm_;
  CheckOptions o_;
  std::function<void(const std::string&)> say_;
  runtime::Inbox<rrr_msgs::encoder_feedback_t> encoder_;
  runtime::Inbox<rrr_msgs::servo_setpoint_t> servo_;
  Record rec_;
  Outcome outcome_ = Outcome::running;
  int64_t t0_us_ = INT64_MIN, step_t0_us_ = 0, seq_ = 0, last_sent_us_ = INT64_MIN;
  size_t restart_from_ = 0;   // readings before the restart wait
  std::vector<int64_t> sent_utime_;  // by seq - 1: what the check itself published
  std::vector<Step> plan_;
  size_t at_ = 0;
  std::array<int32_t, 3> start_{}, commanded_{};
  int32_t ramp_from_ = 0;
};

// Runs the node on the wall clock at o.req.period_us until it is done or SIGINT/SIGTERM
// (runtime::stop_requested()).
void run_on_real_clock(lcm::LCM& lcm, DriveCheckNode& node, int64_t period_us);

}  // namespace rrr::drive_check
