// The heartbeat on RRR_PROCESS: every second of the process's clock and at its first tick, with
// who the process is and the version it runs; the wrapped node is ticked at every tick.
#include <gtest/gtest.h>

#include <unistd.h>

#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "rrr/runtime/channels.hpp"
#include "rrr/runtime/heartbeat.hpp"
#include "rrr/version.hpp"

namespace {

class CountingNode final : public rrr::runtime::Node {
 public:
  const char* name() const override { return "counting"; }
  int8_t id() const override { return 7; }
  void tick(int64_t) override { ++ticks; }
  bool busy() const override { return true; }
  int ticks = 0;
};

struct Received {
  std::vector<rrr_msgs::process_info_t> msgs;
  void on(const lcm::ReceiveBuffer*, const std::string&, const rrr_msgs::process_info_t* m) { msgs.push_back(*m); }
};

TEST(Heartbeat, OncePerSecondOfTheClockWithTheProcessAndItsVersion) {
  lcm::LCM lcm("memq://");
  ASSERT_TRUE(lcm.good());
  Received rx;
  lcm.subscribe(rrr::channels::kProcess, &Received::on, &rx);
  int64_t wall_us = 1'700'000'000'000'000;
  auto inner = std::make_unique<CountingNode>();
  CountingNode* counting = inner.get();
  rrr::runtime::HeartbeatNode hb(lcm, {"rrr-test", rrr::version(), "lockstep", rrr::channels::kProcess,
                                       [&wall_us] { return wall_us; }},
                                 std::move(inner));
  EXPECT_STREQ(hb.name(), "counting");
  EXPECT_EQ(hb.id(), 7);
  EXPECT_TRUE(hb.busy());
  for (int64_t t_us = 1000; t_us <= 2'500'000; t_us += 1000) {
    wall_us += 1000;
    hb.tick(t_us);
    while (lcm.handleTimeout(0) > 0) {
    }
  }
  EXPECT_EQ(counting->ticks, 2500);
  ASSERT_EQ(rx.msgs.size(), 3u);  // t = 1 ms, 1.001 s, 2.001 s
  EXPECT_EQ(hb.sent(), 3);
  for (const auto& m : rx.msgs) {
    EXPECT_EQ(m.name, "rrr-test");
    EXPECT_EQ(m.version, rrr::version());
    EXPECT_EQ(m.clock, "lockstep");
    EXPECT_EQ(m.pid, static_cast<int64_t>(::getpid()));
    EXPECT_FALSE(m.hostname.empty());
    EXPECT_EQ(m.started_utime, 1'700'000'000'000'000);
  }
  EXPECT_EQ(rx.msgs[1].utime - rx.msgs[0].utime, 1'000'000);
  EXPECT_EQ(rx.msgs[2].utime - rx.msgs[1].utime, 1'000'000);
}

}  // namespace
