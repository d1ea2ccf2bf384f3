// The drive check's verdicts from records made by hand: each requirement fails on the record
// that breaks it, and only that one.
#include <gtest/gtest.h>

#include <string>

#include "rrr/drive_check/drive_check.hpp"

namespace dc = rrr::drive_check;

namespace {

// Readings at the servo rate, seq +1 each, one boot id; a move of +1000 counts read back whole.
dc::Record healthy(int64_t n = 500) {
  dc::Record r;
  for (int64_t k = 0; k < n; ++k) {
    dc::Reading x;
    x.t_us = 1000 * k;
    x.utime = x.t_us;
    x.seq = k + 1;
    x.boot_id = 7;
    x.phase = dc::Phase::moving;
    r.readings.push_back(x);
  }
  dc::Move m;
  m.to = 1000;
  m.away = true;
  m.read_after = 1000;
  m.settled = true;
  m.response_us = 2000;
  r.moves.push_back(m);
  r.holds.push_back({0, 100000, 300000});  // every reading's following error 0: holding
  return r;
}

dc::CheckOptions options() {
  dc::CheckOptions o;
  o.range_deg = 0.5;
  o.req = dc::default_requirements(1000);
  return o;
}

std::string not_met(const dc::Record& r, const dc::CheckOptions& o) {
  std::string s;
  for (const dc::Verdict& v : dc::evaluate(r, o)) {
    if (!v.met) s += (s.empty() ? "" : ", ") + v.requirement;
  }
  return s;
}

}  // namespace

TEST(Evaluate, TheContractsFiguresComeFromTheController) {
  const dc::Requirements q = dc::default_requirements(1000);
  EXPECT_EQ(q.max_gap_us, 50000);              // feedback_timeout_us
  EXPECT_EQ(q.drive_hold_us, 20000);           // drive_hold_us
  EXPECT_EQ(q.settle_counts, 4);               // settle_tolerance_bam 1024
  EXPECT_EQ(q.max_following_error_counts, 93206);  // 2 deg
}

TEST(Evaluate, AHealthyRecordMeetsEveryRequirement) { EXPECT_EQ(not_met(healthy(), options()), ""); }

TEST(Evaluate, ARestartWithTheSameBootIdIsTheBootIdsFaultNotTheSequences) {
  dc::Record r = healthy();
  for (size_t k = 300; k < r.readings.size(); ++k) {
    r.readings[k].t_us += 200000;  // 200 ms silent, then seq from 1 again
    r.readings[k].seq = static_cast<int64_t>(k) - 299;
    r.readings[k].phase = dc::Phase::restart;  // the check's wait for a restart: no rate there
  }
  EXPECT_EQ(not_met(r, options()), "boot id");
  for (size_t k = 300; k < r.readings.size(); ++k) r.readings[k].boot_id = 8;
  dc::CheckOptions o = options();
  o.expect_restart = true;
  EXPECT_EQ(not_met(r, o), "");
  o.expect_restart = true;
  for (size_t k = 300; k < r.readings.size(); ++k) r.readings[k].boot_id = 7;
  r.readings.resize(300);  // no restart at all while it waited
  EXPECT_EQ(not_met(r, o), "boot id");
}

TEST(Evaluate, ARepeatedSequenceNumberWithoutASilenceIsTheSequencesFault) {
  dc::Record r = healthy();
  r.readings[100].seq = r.readings[99].seq;
  EXPECT_EQ(not_met(r, options()), "sequence numbers");
}

TEST(Evaluate, AMoveReadTheOtherWayIsTheSignsFaultAndHalfOfItTheScales) {
  dc::Record r = healthy();
  r.moves[0].read_after = -1000;
  EXPECT_EQ(not_met(r, options()), "sign");
  r.moves[0].read_after = 500;
  EXPECT_EQ(not_met(r, options()), "counts per turn");
}

TEST(Evaluate, ADriveThatNeverHoldsAndLateReadingsAreTheirOwnFaults) {
  dc::Record r = healthy();
  for (dc::Reading& x : r.readings) {
    if (x.t_us > 100000) x.fe[0] = 500;
  }
  EXPECT_EQ(not_met(r, options()), "hold when setpoints stop");
  r = healthy();
  r.moves[0].response_us = 30000;
  EXPECT_EQ(not_met(r, options()), "setpoint-to-feedback latency");
}

// The drive holds 20 ms after the last setpoint (t = 100 ms), but the check ran late and took
// the readings of 100..150 ms in one burst at 150 ms: the drive's own timestamps place the hold.
TEST(Evaluate, ACheckThatRanLateDoesNotMakeTheDriveLateToHold) {
  const auto record = [](int64_t held_at_us) {
    dc::Record r = healthy();
    for (dc::Reading& x : r.readings) {
      if (x.utime > 100000 && x.utime < held_at_us) x.fe[0] = 500;
      if (x.utime > 100000 && x.utime < 150000) x.t_us = 150000;
    }
    return r;
  };
  EXPECT_EQ(not_met(record(120000), options()), "");
  EXPECT_EQ(not_met(record(145000), options()), "hold when setpoints stop");  // really 45 ms late
}

TEST(Evaluate, WithoutFeedbackOnlyTheFeedbackIsAFinding) {
  const auto v = dc::evaluate(dc::Record{}, options());
  ASSERT_EQ(v.size(), 10u);
  EXPECT_FALSE(v[0].met);
  for (size_t k = 1; k < v.size(); ++k) EXPECT_FALSE(v[k].checked) << v[k].requirement;
  EXPECT_EQ(dc::format_verdict(v[0]).rfind("NOT MET  feedback rate: ", 0), 0u);
}
