// The judgments of rrr doctor (host/doctor checks.hpp): each verdict from given figures, and
// the line it prints.
#include <gtest/gtest.h>

#include "rrr/doctor/checks.hpp"
#include "rrr/doctor/doctor.hpp"

namespace rrr::doctor {
namespace {

TEST(DoctorChecks, TheLineNamesTheVerdictTheCheckAndOnFailureWhatToDo) {
  EXPECT_EQ(format_check({Verdict::ok, "clocks", "fine", "ignored"}), "ok    clocks: fine\n");
  EXPECT_EQ(format_check({Verdict::fail, "camera", "gone", "plug it in"}), "FAIL  camera: gone\n  -> plug it in\n");
  EXPECT_EQ(format_check({Verdict::warn, "x", "y", "z"}), "warn  x: y\n  -> z\n");
  EXPECT_TRUE(any_failed({{Verdict::ok, "a", "", ""}, {Verdict::fail, "b", "", ""}}));
  EXPECT_FALSE(any_failed({{Verdict::ok, "a", "", ""}, {Verdict::warn, "b", "", ""}}));
}

TEST(DoctorChecks, NoRouteFailsAndTtlAboveZeroWarns) {
  RouteLookup r{"239.255.76.67", false, "", "", "Network is unreachable", true};
  EXPECT_EQ(judge_route(r).verdict, Verdict::fail);
  r.routed = true;
  r.source = "127.0.0.1";
  r.interface = "lo";
  EXPECT_EQ(judge_route(r).verdict, Verdict::ok);
  EXPECT_EQ(judge_route(r).figure, "239.255.76.67 goes out on lo (source 127.0.0.1)");
  r.ttl0 = false;
  EXPECT_EQ(judge_route(r).verdict, Verdict::warn);
}

TEST(DoctorChecks, SocketBuffersBelowWhatLcmNeedsWarnWithTheFigure) {
  EXPECT_EQ(judge_socket_buffers(212992, 212992).verdict, Verdict::warn);
  EXPECT_EQ(judge_socket_buffers(kLcmBufferBytes, kLcmBufferBytes).verdict, Verdict::ok);
  EXPECT_EQ(judge_socket_buffers(4194304, 4194304).figure, "rmem_max 4 MiB, wmem_max 4 MiB (LCM needs 2 MiB)");
  // A GigE camera asking for 32 MiB of stream buffer needs that much rmem_max.
  EXPECT_EQ(judge_socket_buffers(4194304, 4194304, 33554432).verdict, Verdict::warn);
}

TEST(DoctorChecks, RealtimeLimitsShortOfADefaultFailUnlessTheUnitsGrantThem) {
  const std::vector<RealtimeNeed> needs{{"rrr-controller", 30, true}, {"rrr-vision", 10, true}};
  const Limits none{0, 8 << 20, false, false};
  const Check c = judge_shell_limits(none, needs, true);
  EXPECT_EQ(c.verdict, Verdict::fail);
  EXPECT_NE(c.figure.find("rrr-controller needs SCHED_FIFO 30 and unlimited memlock"), std::string::npos) << c.figure;
  EXPECT_EQ(judge_shell_limits(none, needs, false).verdict, Verdict::warn);
  EXPECT_EQ(judge_shell_limits({30, -1, false, false}, needs, true).verdict, Verdict::ok);
  EXPECT_EQ(judge_shell_limits({29, -1, false, false}, needs, true).verdict, Verdict::fail);
  EXPECT_EQ(judge_shell_limits({0, 0, true, true}, needs, true).verdict, Verdict::ok);  // root
  const RealtimeNeed controller{"rrr-controller", 30, true};
  EXPECT_EQ(judge_unit_grant({"rrr-controller.service", "30", "infinity", "0"}, controller, 0).verdict, Verdict::ok);
  EXPECT_EQ(judge_unit_grant({"rrr-controller.service", "20", "infinity", "0"}, controller, 0).verdict, Verdict::fail);
  EXPECT_EQ(judge_unit_grant({"rrr-controller.service", "30", "", "0"}, controller, 0).verdict, Verdict::fail);
  EXPECT_EQ(judge_unit_grant({"rrr-controller.service", "30", "infinity", "1"}, controller, 0).verdict, Verdict::fail);
}

TEST(DoctorChecks, AProcessIsOkOnlyAliveHealthyAndOnTheSameVersion) {
  const ProcessRole role{"rrr-controller", "RRR_STATUS", 20000};
  const int64_t now = 10'000'000;
  EXPECT_EQ(judge_process(role, Seen{}, now, 3'000'000, "1.0").verdict, Verdict::fail);
  Seen s;
  s.heartbeats = 3;
  s.last_heartbeat_us = now - 400000;
  s.version = "1.0";
  s.pid = 42;
  s.statuses = 150;
  s.last_status_us = now - 10000;
  s.boot_id = 7;
  s.state = "idle, last reason none";
  const Check ok = judge_process(role, s, now, 3'000'000, "1.0");
  EXPECT_EQ(ok.verdict, Verdict::ok);
  EXPECT_EQ(ok.figure, "1.0, pid 42, heartbeat 400.0 ms ago; RRR_STATUS 10.0 ms ago, boot id 7, idle, last reason none");
  EXPECT_EQ(judge_process(role, s, now, 3'000'000, "1.1").verdict, Verdict::warn);  // another version
  Seen stale = s;
  stale.last_status_us = now - 2'000'000;
  EXPECT_EQ(judge_process(role, stale, now, 3'000'000, "1.0").verdict, Verdict::warn);
  Seen sick = s;
  sick.unhealthy = true;
  EXPECT_EQ(judge_process(role, sick, now, 3'000'000, "1.0").verdict, Verdict::fail);
  // The heartbeat's stamp against the receive time: its clock's lead on this host's.
  Seen skewed = s;
  skewed.min_offset_us = 200000;
  EXPECT_EQ(judge_process(role, skewed, now, 3'000'000, "1.0").figure,
            "1.0, pid 42, heartbeat 400.0 ms ago, clock -200.0 ms from this host's; RRR_STATUS 10.0 ms ago, boot id 7, "
            "idle, last reason none");
  // A status without a heartbeat: an older version, a warning.
  Seen old = s;
  old.heartbeats = 0;
  EXPECT_EQ(judge_process(role, old, now, 3'000'000, "1.0").verdict, Verdict::warn);
  Seen mute = s;
  mute.statuses = 0;
  EXPECT_EQ(judge_process(role, mute, now, 3'000'000, "1.0").verdict, Verdict::fail);
}

TEST(DoctorChecks, ClocksBeyondTheGatesAgeFailAndBeyondAMillisecondWarn) {
  const int64_t age = 70000;
  EXPECT_EQ(judge_clocks({{"rrr-controller", 100}, {"rrr-vision", 150}}, "rrr-controller", age).verdict, Verdict::ok);
  EXPECT_EQ(judge_clocks({{"rrr-controller", 100}, {"rrr-vision", 5100}}, "rrr-controller", age).verdict, Verdict::warn);
  const Check c = judge_clocks({{"rrr-controller", 100}, {"rrr-vision", 200100}}, "rrr-controller", age);
  EXPECT_EQ(c.verdict, Verdict::fail);
  EXPECT_EQ(c.figure, "rrr-vision -200.0 ms against rrr-controller (the gate refuses poses beyond 70.0 ms: meas_max_age_us)");
  // No controller: against the doctor's own clock.
  EXPECT_EQ(judge_clocks({{"rrr-vision", -90000}}, "rrr-controller", age).verdict, Verdict::fail);
}

TEST(DoctorConfig, TheSiteFillsWhatTheDoctorChecks) {
  site::Site s = site::parse_site(
      "lcm:\n  url: memq://\ncamera:\n  source: aravis:Cam-1\ncontrol:\n  model: identified\n"
      "firmware:\n  device: /dev/ttyACM0\n  baud: 115200\nrealtime:\n  controller:\n    rt_priority: 35\n"
      "state_dir: /srv/rrr\n",
      "/etc/rrr/site.yaml");
  const DoctorConfig c = config_from_site(s, "");
  EXPECT_EQ(c.site_file, "/etc/rrr/site.yaml");
  EXPECT_EQ(c.lcm_url, "memq://");
  EXPECT_EQ(c.camera_source, "aravis:Cam-1");
  EXPECT_EQ(c.control_model, "identified");
  EXPECT_EQ(c.identified_model, "/srv/rrr/models/identified.yaml");
  EXPECT_EQ(c.serial_device, "/dev/ttyACM0");
  EXPECT_EQ(c.serial_baud, 115200);
  EXPECT_EQ(c.realtime.at("controller").rt_priority, 35);
  EXPECT_TRUE(c.site_refusal.empty());
  // No site: the built-in defaults, as the processes take them.
  const DoctorConfig d = config_from_site(site::default_site(), "F: k: refused");
  EXPECT_EQ(d.site_refusal, "F: k: refused");
  EXPECT_EQ(d.camera_source, "synthetic");
  EXPECT_EQ(d.control_model, "theoretical");
  EXPECT_EQ(expected_processes(d), (std::vector<std::string>{"rrr-vision", "rrr-controller", "rrr-stage"}));
}

}  // namespace
}  // namespace rrr::doctor
