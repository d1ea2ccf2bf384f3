// The verdicts of the drive check: one per requirement of docs/drives.md, a pure function of
// what the check sent and read.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "rrr/core/controller.hpp"
#include "rrr/core/intake.hpp"
#include "rrr/drive_check/drive_check.hpp"
#include "rrr/convert/convert.hpp"

namespace rrr::drive_check {
namespace {
using convert::counts_diff;


std::string num(double v, int decimals) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}
std::string ms(int64_t us) { return num(static_cast<double>(us) * 1e-3, 1) + " ms"; }
std::string deg(int64_t counts) { return num(static_cast<double>(counts) / kCountsPerDeg, 3) + " deg"; }

Verdict verdict(std::string requirement, bool met, std::string figure, std::string required) {
  return Verdict{std::move(requirement), std::move(figure), std::move(required), true, met};
}

// The readings the check took while it was sending or listening (not during the restart wait).
std::vector<const Reading*> before_restart(const Record& r) {
  std::vector<const Reading*> v;
  for (const Reading& x : r.readings) {
    if (x.phase != Phase::restart) v.push_back(&x);
  }
  return v;
}

Verdict feedback_rate(const Record& r, const Requirements& q) {
  const auto v = before_restart(r);
  const std::string required = num(1e6 / static_cast<double>(q.period_us), 0) + " Hz +- " +
                               num(q.rate_tolerance * 100, 0) + "%";
  if (v.size() < 2) return verdict("feedback rate", false, "no reading on RRR_ENCODER", required);
  const double span_us = static_cast<double>(v.back()->t_us - v.front()->t_us);
  const double mean_us = span_us / static_cast<double>(v.size() - 1);
  const bool met = std::abs(mean_us - static_cast<double>(q.period_us)) <= q.rate_tolerance * static_cast<double>(q.period_us);
  return verdict("feedback rate", met,
                 num(1e6 / mean_us, 1) + " Hz (" + std::to_string(v.size()) + " readings in " + num(span_us * 1e-6, 2) + " s)",
                 required);
}

Verdict feedback_jitter(const Record& r, const Requirements& q) {
  const auto v = before_restart(r);
  std::vector<int64_t> gaps;
  for (size_t k = 1; k < v.size(); ++k) gaps.push_back(v[k]->t_us - v[k - 1]->t_us);
  const std::string required = "longest gap <= " + ms(q.max_gap_us) + ", feedback_timeout_us";
  if (gaps.empty()) return verdict("feedback jitter", false, "no reading on RRR_ENCODER", required);
  std::sort(gaps.begin(), gaps.end());
  const int64_t p99 = gaps[(gaps.size() - 1) * 99 / 100];
  return verdict("feedback jitter", gaps.back() <= q.max_gap_us,
                 "longest gap " + ms(gaps.back()) + ", 99% within " + ms(p99), required);
}

int64_t median_latency_us(const Record& r) {
  std::vector<int64_t> v;
  for (const Move& m : r.moves) {
    if (m.response_us >= 0) v.push_back(m.response_us);
  }
  if (v.empty()) return -1;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

Verdict latency(const Record& r, const Requirements& q) {
  int64_t worst = -1, answered = 0;
  for (const Move& m : r.moves) {
    if (m.response_us < 0) continue;
    ++answered;
    worst = std::max(worst, m.response_us);
  }
  const std::string required = "median <= " + ms(q.max_latency_us);
  const int64_t med = median_latency_us(r);
  if (med < 0) return verdict("setpoint-to-feedback latency", false, "no reading reflected a setpoint", required);
  return verdict("setpoint-to-feedback latency", med <= q.max_latency_us,
                 "median " + ms(med) + ", longest " + ms(worst) + " over " + std::to_string(answered) + " of " +
                     std::to_string(r.moves.size()) + " moves",
                 required);
}

Verdict sign(const Record& r) {
  int wrong = 0, n = 0;
  std::string first;
  for (const Move& m : r.moves) {
    if (!m.away) continue;
    ++n;
    const int64_t cmd = counts_diff(m.to, m.from), read = counts_diff(m.read_after, m.read_before);
    if ((cmd > 0) != (read > 0) || read == 0) {
      if (wrong++ == 0) first = "drive " + std::to_string(m.drive + 1) + " told " + deg(cmd) + " read " + deg(read);
    }
  }
  const std::string required = "a + move reads +, a - move reads -";
  if (n == 0) return verdict("sign", false, "no move", required);
  if (wrong == 0) return verdict("sign", true, std::to_string(n) + " of " + std::to_string(n) + " moves read their own sign", required);
  return verdict("sign", false, std::to_string(wrong) + " of " + std::to_string(n) + " moves the other way (" + first + ")", required);
}

Verdict scale(const Record& r, const Requirements& q) {
  double lo = 1e300, hi = -1e300;
  int unsettled = 0, n = 0;
  for (const Move& m : r.moves) {
    if (!m.away) continue;
    ++n;
    if (!m.settled) ++unsettled;
    const double cmd = std::abs(static_cast<double>(counts_diff(m.to, m.from)));
    const double read = std::abs(static_cast<double>(counts_diff(m.read_after, m.read_before)));
    const double k = cmd > 0 ? read / cmd : 0;
    lo = std::min(lo, k);
    hi = std::max(hi, k);
  }
  const std::string required = "1 +- " + num(q.scale_tolerance, 2) + ", 2^24 counts per turn, settled";
  if (n == 0) return verdict("counts per turn", false, "no move", required);
  std::string figure = "each move read back x" + num(lo, 4) + " to x" + num(hi, 4) + " of its size";
  if (unsettled > 0) figure += ", " + std::to_string(unsettled) + " not settled";
  const bool met = unsettled == 0 && lo >= 1 - q.scale_tolerance && hi <= 1 + q.scale_tolerance;
  return verdict("counts per turn", met, figure, required);
}

int64_t span_counts(const std::vector<int32_t>& v) {
  int64_t lo = 0, hi = 0;
  for (int32_t c : v) {
    const int64_t d = counts_diff(c, v.front());
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  return hi - lo;
}

// One silence: when the drive began to hold (its following error within the settle tolerance,
// less the latency of the readings) and how far it moved once it should have been holding.
// The reading that shows the hold is placed by the drive's own timestamp, aligned to the check's
// clock by the least-delayed reading of that boot: a check process that ran late on a busy PC
// (its readings arriving in a burst) does not make the drive look late to hold.
struct HoldFigures {
  int64_t began_us = -1;
  int64_t drift_counts = 0;
  int64_t watched_us = 0;
};
int64_t least_arrival_delay_us(const Record& r, int64_t boot_id) {
  int64_t least = INT64_MAX;
  for (const Reading& x : r.readings) {
    if (x.boot_id == boot_id) least = std::min(least, x.t_us - x.utime);
  }
  return least;
}

HoldFigures hold_figures(const Record& r, const HoldTrial& h, const Requirements& q, int64_t latency_us) {
  HoldFigures f;
  const int64_t lat = std::max<int64_t>(latency_us, 0);
  const int64_t from_us = h.t_last_us + q.drive_hold_us + q.hold_margin_us + lat;
  std::vector<int32_t> after;
  int64_t first_us = 0, last_us = 0;
  for (const Reading& x : r.readings) {
    if (x.t_us <= h.t_last_us || x.t_us > h.t_end_us) continue;
    if (f.began_us < 0 && std::abs(x.fe[h.drive]) <= q.settle_counts) {
      const int64_t taken_us = std::min(x.t_us, x.utime + least_arrival_delay_us(r, x.boot_id));
      f.began_us = std::max<int64_t>(0, taken_us - h.t_last_us - lat);
    }
    if (x.t_us >= from_us) {
      if (after.empty()) first_us = x.t_us;
      last_us = x.t_us;
      after.push_back(x.theta[h.drive]);
    }
  }
  if (!after.empty()) {
    f.drift_counts = span_counts(after);
    f.watched_us = last_us - first_us;
  }
  return f;
}

Verdict hold(const Record& r, const Requirements& q) {
  const std::string required = "holding within " + ms(q.drive_hold_us + q.hold_margin_us) + " (drive_hold_us " +
                               ms(q.drive_hold_us) + "), then within " + std::to_string(q.hold_drift_counts) + " counts";
  if (r.holds.empty()) return verdict("hold when setpoints stop", false, "no silence tried", required);
  const int64_t lat = median_latency_us(r);
  int64_t worst_began = 0, worst_drift = 0, watched = 0;
  bool never = false;
  for (const HoldTrial& h : r.holds) {
    const HoldFigures f = hold_figures(r, h, q, lat);
    never = never || f.began_us < 0;
    worst_began = std::max(worst_began, f.began_us);
    worst_drift = std::max(worst_drift, f.drift_counts);
    watched = std::max(watched, f.watched_us);
  }
  const bool met = !never && worst_began <= q.drive_hold_us + q.hold_margin_us && worst_drift <= q.hold_drift_counts;
  const std::string began = never ? "never held (following error never within " + std::to_string(q.settle_counts) + " counts)"
                                  : "held " + ms(worst_began) + " after the last setpoint";
  return verdict("hold when setpoints stop", met,
                 began + ", then moved " + std::to_string(worst_drift) + " counts in " + ms(watched) + " (" +
                     std::to_string(r.holds.size()) + " silences)",
                 required);
}

Verdict following_error(const Record& r, const Requirements& q) {
  int64_t worst = 0, worst_reported = 0;
  int drive = 0;
  for (const Reading& x : r.readings) {
    if (x.phase != Phase::still && x.phase != Phase::moving) continue;
    for (int i = 0; i < 3; ++i) {
      const int64_t e = std::abs(static_cast<int64_t>(counts_diff(x.commanded[i], x.theta[i])));
      if (e > worst) {
        worst = e;
        drive = i;
      }
      worst_reported = std::max<int64_t>(worst_reported, std::abs(static_cast<int64_t>(x.fe[i])));
    }
  }
  return verdict("following error", worst <= q.max_following_error_counts && worst_reported <= q.max_following_error_counts,
                 "largest " + deg(worst) + " (drive " + std::to_string(drive + 1) + "), reported " + deg(worst_reported),
                 "<= " + deg(q.max_following_error_counts) + ", max_following_error_bam");
}

Verdict fault(const Record& r) {
  int64_t n = 0, total = 0;
  for (const Reading& x : r.readings) {
    if (x.phase == Phase::restart) continue;
    ++total;
    if (x.fault != 0) ++n;
  }
  return verdict("fault", n == 0, std::to_string(n) + " of " + std::to_string(total) + " readings with fault set",
                 "0 while the drives follow");
}

Verdict sequence(const Record& r, const Requirements& q) {
  int64_t bad = 0, skipped = 0, first_seq = 0, first_prev = 0;
  for (size_t k = 1; k < r.readings.size(); ++k) {
    const Reading &a = r.readings[k - 1], &b = r.readings[k];
    if (is_restart(a, b, q.max_gap_us)) continue;  // a new boot starts its own sequence
    if (b.seq <= a.seq) {
      if (bad++ == 0) {
        first_prev = a.seq;
        first_seq = b.seq;
      }
    } else {
      skipped += b.seq - a.seq - 1;
    }
  }
  std::string figure = std::to_string(bad) + " repeated or back";
  if (bad > 0) figure += " (first " + std::to_string(first_seq) + " after " + std::to_string(first_prev) + ")";
  figure += ", " + std::to_string(skipped) + " skipped";
  return verdict("sequence numbers", bad == 0, figure, "+1 per reading within a boot, never repeated or back");
}

Verdict boot_id(const Record& r, const CheckOptions& o) {
  const std::string required = o.expect_restart ? "a new boot id on the restart" : "constant without a restart";
  if (r.readings.empty()) return verdict("boot id", false, "no reading", required);
  int changed = 0;
  std::string same;
  for (size_t k = 1; k < r.readings.size(); ++k) {
    const Reading &a = r.readings[k - 1], &b = r.readings[k];
    if (!is_restart(a, b, o.req.max_gap_us)) continue;
    if (b.boot_id != a.boot_id) {
      ++changed;
    } else if (same.empty()) {
      same = "a restart (readings stopped " + ms(b.t_us - a.t_us) + ", seq back from " + std::to_string(a.seq) + " to " +
             std::to_string(b.seq) + ") kept boot id " + std::to_string(b.boot_id);
    }
  }
  const std::string first = std::to_string(r.readings.front().boot_id), last = std::to_string(r.readings.back().boot_id);
  if (!same.empty()) return verdict("boot id", false, same, required);
  if (changed > 0) return verdict("boot id", true, first + " -> " + last + " on the restart", required);
  if (o.expect_restart) {
    return verdict("boot id", false, "no restart seen within " + ms(r.restart_wait_us) + " (boot id " + first + ")", required);
  }
  return verdict("boot id", true, first + " throughout; its change on a restart not checked (--expect-restart)", required);
}

}  // namespace

bool is_restart(const Reading& before, const Reading& after, int64_t max_gap_us) {
  if (after.boot_id != before.boot_id) return true;
  return after.seq < before.seq && after.t_us - before.t_us > max_gap_us;
}

Requirements default_requirements(int64_t period_us) {
  Requirements q;
  q.period_us = period_us;
  q.max_gap_us = core::IntakeLimits{}.feedback_timeout_us;
  const core::ControllerParams p{};
  q.drive_hold_us = p.drive_hold_us;
  q.settle_counts = p.settle_tolerance_bam >> 8;  // 2^32 bam, 2^24 counts per turn
  q.max_following_error_counts = p.max_following_error_bam >> 8;
  return q;
}


std::vector<Verdict> evaluate(const Record& r, const CheckOptions& o) {
  const Requirements& q = o.req;
  std::vector<Verdict> v{feedback_rate(r, q), feedback_jitter(r, q), latency(r, q),     sign(r),
                         scale(r, q),         hold(r, q),   following_error(r, q),
                         fault(r),    sequence(r, q), boot_id(r, o)};
  if (before_restart(r).size() < 2) {
    // Without feedback the check moved nothing: only the feedback itself is a finding.
    for (size_t k = 1; k < v.size(); ++k) {
      v[k].checked = false;
      v[k].figure = "no feedback: nothing moved";
    }
  }
  return v;
}

std::vector<int32_t> offset_from_start(const Record& r, const std::array<int32_t, 3>& start) {
  const auto v = before_restart(r);
  if (v.empty()) return {};
  std::vector<int32_t> off;
  for (int i = 0; i < 3; ++i) off.push_back(counts_diff(v.back()->theta[i], start[i]));
  return off;
}

std::string format_verdict(const Verdict& v) {
  const char* tag = !v.checked ? "not checked  " : v.met ? "met  " : "NOT MET  ";
  return tag + v.requirement + ": " + v.figure + " (required " + v.required + ")";
}

}  // namespace rrr::drive_check
