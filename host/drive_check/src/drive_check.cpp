// The drive check's node: listens, holds the drives where they stand, moves one drive at a time
// (+range and back, -range and back, then a ramp whose setpoints stop half way), and records.
#include <sys/select.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "rrr/convert/convert.hpp"
#include "rrr/drive_check/drive_check.hpp"
#include "rrr/runtime/channels.hpp"
#include "rrr/runtime/realtime.hpp"

namespace rrr::drive_check {
namespace {
using convert::counts_diff;
using convert::wrap_counts;
constexpr int64_t kSettleWindowUs = 50000;   // still for this long: settled (the controller's settle_time_us)
constexpr int64_t kSettleTimeoutUs = 2000000;  // the controller's settle_timeout_us
constexpr int64_t kSettleMinReadings = 10;

int64_t us_of(double s) { return static_cast<int64_t>(std::llround(s * 1e6)); }
}  // namespace

std::string check_options_error(const CheckOptions& o) {
  if (!(o.range_deg > 0)) return "--range-deg must be given and above 0";
  if (o.range_deg > kMaxRangeDeg) {
    return "--range-deg " + std::to_string(o.range_deg) + " is above the hard limit of " + std::to_string(kMaxRangeDeg) + " deg";
  }
  if (!(o.speed_deg_s > 0) || o.speed_deg_s > kMaxSpeedDegS) {
    return "--speed-deg-s must be above 0 and at most " + std::to_string(kMaxSpeedDegS) + " (the controller's profile speed)";
  }
  if (!(o.duration_s >= 0.2) || o.duration_s > 600) return "--duration-s must be within 0.2..600";
  if (!(o.listen_s >= 0.1) || o.listen_s > 10) return "the listening time must be within 0.1..10 s";
  if (!(o.restart_wait_s > 0) || o.restart_wait_s > 3600) return "--restart-wait-s must be within 0..3600";
  if (o.req.period_us < 100 || o.req.period_us > 10000) return "--period-us must be within 100..10000";
  return "";
}

DriveCheckNode::DriveCheckNode(lcm::LCM& lcm, const CheckOptions& o, std::function<void(const std::string&)> say)
    : lcm_(lcm), o_(o), say_(std::move(say)), encoder_(lcm, channels::kEncoder, 8192), servo_(lcm, channels::kServo, 8192) {}

void DriveCheckNode::plan() {
  const int32_t d = static_cast<int32_t>(std::llround(o_.range_deg * kCountsPerDeg));
  plan_.push_back({Kind::still, 0, 0, false, us_of(o_.duration_s)});
  for (int i = 0; i < 3; ++i) {
    const int32_t s = start_[i];
    for (int32_t to : {wrap_counts(int64_t{s} + d), wrap_counts(int64_t{s} - d)}) {
      plan_.push_back({Kind::ramp, i, to, true, 0});
      plan_.push_back({Kind::settle, i, 0, false, 0});
      plan_.push_back({Kind::ramp, i, s, false, 0});
      plan_.push_back({Kind::settle, i, 0, false, 0});
    }
    // Setpoints stop half way to +range: the drive must hold within drive_hold_us.
    plan_.push_back({Kind::half_ramp, i, wrap_counts(int64_t{s} + d), false, 0});
    plan_.push_back({Kind::silent, i, 0, false, o_.req.drive_hold_us + o_.req.hold_margin_us + o_.req.hold_observe_us});
    plan_.push_back({Kind::resume, i, 0, false, 0});
    plan_.push_back({Kind::ramp, i, s, false, 0});
    plan_.push_back({Kind::settle, i, 0, false, 0});
  }
  if (o_.expect_restart) plan_.push_back({Kind::restart_wait, 0, 0, false, us_of(o_.restart_wait_s)});
}

void DriveCheckNode::take_messages(int64_t t_us) {
  servo_.take_all([&](const rrr_msgs::servo_setpoint_t& m) {
    const bool ours = m.seq >= 1 && m.seq <= static_cast<int64_t>(sent_utime_.size()) &&
                      sent_utime_[static_cast<size_t>(m.seq - 1)] == m.utime;
    if (!ours) ++rec_.foreign_setpoints;
  });
  const Phase phase = t0_us_ == INT64_MIN || at_ >= plan_.size() ? Phase::listen
                      : plan_[at_].kind == Kind::restart_wait     ? Phase::restart
                      : plan_[at_].kind == Kind::silent           ? Phase::silent
                      : plan_[at_].kind == Kind::still            ? Phase::still
                                                                  : Phase::moving;
  encoder_.take_all([&](const rrr_msgs::encoder_feedback_t& m) {
    Reading x;
    x.t_us = t_us;
    x.utime = m.utime;
    x.seq = m.seq;
    x.boot_id = m.boot_id;
    x.fault = m.fault;
    x.phase = phase;
    x.commanded = commanded_;
    for (int i = 0; i < 3; ++i) {
      x.theta[i] = m.theta_counts[i];
      x.fe[i] = m.following_error_counts[i];
    }
    rec_.readings.push_back(x);
    if (!rec_.moves.empty() && rec_.moves.back().response_us < 0 && phase == Phase::moving) {
      Move& mv = rec_.moves.back();
      const int32_t demand = wrap_counts(int64_t{x.theta[mv.drive]} + x.fe[mv.drive]);
      if (std::abs(counts_diff(demand, mv.demand_before)) > o_.req.settle_counts) mv.response_us = t_us - mv.t_start_us;
    }
  });
}

void DriveCheckNode::begin_step(int64_t t_us) {
  step_t0_us_ = t_us;
  if (at_ >= plan_.size()) return;
  const Step& s = plan_[at_];
  const Reading& last = rec_.readings.back();
  switch (s.kind) {
    case Kind::ramp:
    case Kind::half_ramp: {
      ramp_from_ = commanded_[s.drive];
      Move m;
      m.drive = s.drive;
      m.t_start_us = t_us;
      m.from = ramp_from_;
      m.to = s.to;
      m.away = s.away;
      m.read_before = last.theta[s.drive];
      m.demand_before = wrap_counts(int64_t{last.theta[s.drive]} + last.fe[s.drive]);
      rec_.moves.push_back(m);
      break;
    }
    case Kind::silent: rec_.holds.push_back({s.drive, last_sent_us_, t_us + s.us}); break;
    case Kind::restart_wait:
      rec_.restart_asked = true;
      rec_.restart_wait_us = s.us;
      restart_from_ = rec_.readings.size();
      say_("restart the drives now (their gateway, or rrr-stage): waiting up to " + std::to_string(s.us / 1000000) +
           " s for readings with a new boot id; nothing is sent meanwhile");
      break;
    default: break;
  }
}

bool DriveCheckNode::settled(int64_t t_us) const {
  const int d = plan_[at_].drive;
  int64_t n = 0, lo = 0, hi = 0;
  const int32_t ref = rec_.readings.back().theta[d];
  for (auto it = rec_.readings.rbegin(); it != rec_.readings.rend() && it->t_us > t_us - kSettleWindowUs; ++it) {
    const int64_t e = counts_diff(it->theta[d], ref);
    lo = std::min(lo, e);
    hi = std::max(hi, e);
    ++n;
  }
  return t_us - step_t0_us_ >= kSettleWindowUs && n >= kSettleMinReadings && hi - lo <= o_.req.settle_counts;
}

bool DriveCheckNode::restart_seen() const {
  for (size_t k = std::max<size_t>(restart_from_, 1); k < rec_.readings.size(); ++k) {
    if (is_restart(rec_.readings[k - 1], rec_.readings[k], o_.req.max_gap_us)) return true;
  }
  return false;
}

bool DriveCheckNode::run_step(int64_t t_us) {
  const Step& s = plan_[at_];
  const int64_t dt = t_us - step_t0_us_;
  switch (s.kind) {
    case Kind::still:
    case Kind::silent: return dt >= s.us;
    case Kind::ramp:
    case Kind::half_ramp: {
      const int64_t total = counts_diff(s.to, ramp_from_);
      const int64_t stop = s.kind == Kind::half_ramp ? total / 2 : total;
      const double per_us = o_.speed_deg_s * kCountsPerDeg * 1e-6;
      const int64_t done = std::min<int64_t>(std::llround(per_us * static_cast<double>(dt)), std::abs(stop));
      commanded_[s.drive] = wrap_counts(int64_t{ramp_from_} + (stop < 0 ? -done : done));
      return done >= std::abs(stop);
    }
    case Kind::settle: {
      const bool over = settled(t_us) || dt >= kSettleTimeoutUs;
      if (over && !rec_.moves.empty()) {
        rec_.moves.back().read_after = rec_.readings.back().theta[s.drive];
        rec_.moves.back().settled = dt < kSettleTimeoutUs;
      }
      return over;
    }
    case Kind::resume:
      // Setpoints again from where the drives stand, as the controller does after a hold.
      commanded_ = rec_.readings.back().theta;
      return true;
    case Kind::restart_wait: return restart_seen() || dt >= s.us;
  }
  return true;
}

void DriveCheckNode::publish(int64_t t_us) {
  rrr_msgs::servo_setpoint_t m{};
  m.utime = t_us;
  m.seq = ++seq_;
  for (int i = 0; i < 3; ++i) m.theta_counts[i] = commanded_[i];
  m.enabled = 1;
  m.measurement_utime = 0;
  sent_utime_.push_back(t_us);
  last_sent_us_ = t_us;
  lcm_.publish(channels::kServo, &m);
}

void DriveCheckNode::tick(int64_t t_us) {
  if (outcome_ != Outcome::running) return;
  if (t0_us_ == INT64_MIN) {
    t0_us_ = t_us;
    say_("listening on RRR_SERVO and RRR_ENCODER for " + std::to_string(us_of(o_.listen_s) / 1000) + " ms");
  }
  take_messages(t_us);
  if (rec_.foreign_setpoints > 0) {
    outcome_ = plan_.empty() ? Outcome::servo_busy : Outcome::foreign_publisher;
    return;
  }
  if (plan_.empty()) {
    if (t_us - t0_us_ < us_of(o_.listen_s)) return;
    if (rec_.readings.empty()) {
      outcome_ = Outcome::no_feedback;
      return;
    }
    start_ = commanded_ = rec_.readings.back().theta;
    plan();
    char range[32];
    std::snprintf(range, sizeof range, "%g", o_.range_deg);
    say_("holding the drives where they stand, then moving each by +-" + std::string(range) + " deg");
    begin_step(t_us);
  }
  // Steps that end at once hand over to the next within the same tick.
  while (at_ < plan_.size() && run_step(t_us)) {
    ++at_;
    begin_step(t_us);
  }
  if (at_ >= plan_.size()) {
    outcome_ = Outcome::completed;
    return;
  }
  const Kind k = plan_[at_].kind;
  if (k != Kind::silent && k != Kind::restart_wait) publish(t_us);
}

void run_on_real_clock(lcm::LCM& lcm, DriveCheckNode& node, int64_t period_us) {
  const int fd = lcm.getFileno();
  int64_t next = runtime::wall_clock_us() + period_us;
  while (node.busy() && !runtime::stop_requested()) {
    for (int64_t now = runtime::wall_clock_us(); now < next; now = runtime::wall_clock_us()) {
      fd_set fds;
      FD_ZERO(&fds);
      FD_SET(fd, &fds);
      timeval tv{0, static_cast<suseconds_t>(next - now)};
      if (select(fd + 1, &fds, nullptr, nullptr, &tv) > 0) lcm.handle();
    }
    while (lcm.handleTimeout(0) > 0) {
    }
    node.tick(next);
    next += period_us;
    const int64_t now = runtime::wall_clock_us();
    if (now - next > period_us) next = now;  // late: skip the missed ticks, never burst
  }
}

}  // namespace rrr::drive_check
