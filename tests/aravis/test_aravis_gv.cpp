// AravisSource against ArvGvFakeCamera: real GigE Vision control (GVCP) and stream (GVSP)
// packets, the camera served from this process on `lo`, or (RRR_ARAVIS_GV_CAMERA=<address>)
// by rrr_aravis_fake_gv_server in another namespace across a veth pair (test_gv_veth.sh).
// NETWORK SAFETY: every test first checks that it runs in a private network namespace holding
// nothing up but lo (and, across the veth, the test's own link), and refuses to run otherwise;
// run it under scripts/in_netns.sh. No discovery is ever run: the camera is opened by address.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <vector>
#include <unistd.h>

#include <arv.h>
#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "led_plate.hpp"
#include "netns_guard.hpp"
#include "rrr/vision/aravis_source.hpp"

namespace rrr::vision {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// The camera address given by the veth driver, or empty (serve one here on lo).
std::string external_camera() {
  const char* a = std::getenv("RRR_ARAVIS_GV_CAMERA");
  return a ? a : "";
}

class GvFake : public ::testing::Test {
 public:  // the helpers below use it too
  static void SetUpTestSuite() {
    arv_disable_interface("USB3Vision");
    arv_disable_interface("Fake");
    plate8 = new test::LedPlate(8, 4);
    plate16 = new test::LedPlate(16, 4);
  }
  static void TearDownTestSuite() {
    delete plate8;
    delete plate16;
  }
  void SetUp() override {
    const std::string why = test::network_unsafe();
    if (!why.empty()) GTEST_FAIL() << "refusing to run GigE Vision tests: " << why << " (run under scripts/in_netns.sh)";
    camera = external_camera();
    if (camera.empty()) {
      start_camera(0.0);
      camera = "127.0.0.1";
    }
  }
  void TearDown() override { stop_camera(); }

  // Serves the fake camera on lo with the plate as its picture.
  void start_camera(double lost_ratio) {
    gv = arv_gv_fake_camera_new_full("lo", "GV01", nullptr);
    ASSERT_TRUE(arv_gv_fake_camera_is_running(gv));
    g_object_set(gv, "gvsp-lost-ratio", lost_ratio, nullptr);
    arv_fake_camera_set_fill_pattern(arv_gv_fake_camera_get_fake_camera(gv), &GvFake::fill, nullptr);
  }
  void stop_camera() {
    if (gv) g_object_unref(gv);
    gv = nullptr;
  }
  void set_loss(double ratio) { g_object_set(gv, "gvsp-lost-ratio", ratio, nullptr); }
  static void fill(ArvBuffer* b, void*, guint32 e, guint32 g, ArvPixelFormat f) {
    test::fill_led_plate(b, f == ARV_PIXEL_FORMAT_MONO_16 ? plate16 : plate8, e, g, f);
  }

  static AcquisitionSettings settings(const char* format, double fps) {
    AcquisitionSettings s;
    s.pixel_format = format;
    s.roi = SensorRoi{0, 0, 2048, 2048};
    s.frame_rate_hz = fps;
    s.frame_timeout_us = 300'000;
    s.lost_after_timeouts = 2;
    s.socket_buffer_bytes = 64 << 20;
    if (const char* p = std::getenv("RRR_ARAVIS_PACKET_SIZE")) s.packet_size_bytes = std::atoi(p);
    else s.packet_size_bytes = 8192;  // a jumbo-frame size; lo's MTU is 64 KiB
    return s;
  }

  struct Run {
    int poses = 0, bad = 0;
    double worst_um = 0, sx = 0, sy = 0;
  };
  // Measures every frame delivered within `seconds` (or until `frames`): each pose against the truth.
  static Run measure_for(AravisSource& src, double seconds, int frames, int bits) {
    Run r;
    MeasureState state;
    Frame f;
    const auto t0 = Clock::now();
    while (seconds_since(t0) < seconds && r.poses < frames) {
      if (!src.next(f)) continue;
      const test::LedPlate& plate = bits == 16 ? *plate16 : *plate8;
      const Measurement m = measure_frame(f.image, plate.model, state, true);
      if (m.status != MeasureStatus::ok) {
        ++r.bad;
        continue;
      }
      const double e = test::LedPlate::error_um(m.X_stage_platform);
      r.worst_um = std::max(r.worst_um, e);
      if (e >= test::kTolUm) ++r.bad;
      r.sx += m.X_stage_platform.x_mm, r.sy += m.X_stage_platform.y_mm;
      ++r.poses;
    }
    return r;
  }
  // Asks for frames (those already received may still come out) until the source says it is
  // disconnected: the seconds since t0, or -1 if not within limit_s.
  static double seconds_until_disconnected(AravisSource& src, Clock::time_point t0, double limit_s) {
    Frame f;
    while (seconds_since(t0) < limit_s) {
      src.next(f);
      if (!src.status()->connected) return seconds_since(t0);
    }
    return -1;
  }
  static void print(const char* what, const SourceStatus& s) {
    std::printf("%s: connected %d completed %llu incomplete %llu underruns %llu missing_packets %llu "
                "resend_requests %llu resent %llu reconnects %llu state '%s'\n",
                what, s.connected, (unsigned long long)s.frames_completed, (unsigned long long)s.frames_incomplete,
                (unsigned long long)s.underruns, (unsigned long long)s.missing_packets,
                (unsigned long long)s.resend_requests, (unsigned long long)s.resent_packets,
                (unsigned long long)s.reconnects, s.state.c_str());
  }

  static test::LedPlate* plate8;
  static test::LedPlate* plate16;
  ArvGvFakeCamera* gv = nullptr;
  std::string camera;
};
test::LedPlate* GvFake::plate8 = nullptr;
test::LedPlate* GvFake::plate16 = nullptr;

// The pose over GVSP, 12 frames, each within 1 um of the truth.
void expect_pose(GvFake& t, const char* format, int bits, const GvFake::Run& r, const AravisSource& src) {
  (void)t;
  const auto st = src.status();
  GvFake::print(format, *st);
  const CameraReadback rb = src.readback();
  const double n = r.poses;
  const double e_mean = test::LedPlate::error_um(Pose{r.sx / n, r.sy / n, test::kTruth.phi_rad});
  std::printf("%s over GVSP (%s, packet %d B): %d poses, mean %.4f um from the truth, worst %.4f um, %d bad\n", format,
              rb.device_id.c_str(), rb.packet_size_bytes, r.poses, e_mean, r.worst_um, r.bad);
  EXPECT_EQ(rb.protocol, "GigEVision");
  EXPECT_EQ(rb.sensor_bits, bits);
  EXPECT_EQ(r.poses, 12);
  EXPECT_EQ(r.bad, 0);
  EXPECT_LT(e_mean, test::kTolUm);
  EXPECT_LT(r.worst_um, test::kTolUm);
}

TEST_F(GvFake, Mono8PoseWithinOneMicrometreOverGvsp) {
  AravisSource src(camera, settings("Mono8", 20));
  const Run r = measure_for(src, 10, 12, 8);
  expect_pose(*this, "Mono8", 8, r, src);
}

TEST_F(GvFake, Mono16PoseWithinOneMicrometreOverGvsp) {
  AravisSource src(camera, settings("Mono16", 10));
  const Run r = measure_for(src, 10, 12, 16);
  expect_pose(*this, "Mono16", 16, r, src);
}

// The GigE stream's path allocates nothing per frame in the calling thread either (the
// in-process case is test_aravis_alloc.cpp).
TEST_F(GvFake, NoAllocationPerFrameOverGvsp) {
  AravisSource src(camera, settings("Mono8", 50));
  Frame f;
  for (int k = 0; k < 5; ++k) ASSERT_TRUE(src.next(f)) << "warm-up frame " << k;
  int got = 0;
  const auto a = rrr::test::allocations_in(
      [&] {
        for (int k = 0; k < 20; ++k) got += src.next(f) ? 1 : 0;
      },
      rrr::test::Threads::calling);
  std::printf("%d frames over GVSP: %ld operator new, %ld C allocations in the calling thread\n", got, a.cxx, a.c);
  EXPECT_GE(got, 18);
  EXPECT_EQ(a.cxx, 0);
  EXPECT_EQ(a.c, 0);
}

// Lost GVSP packets: a frame with a hole is resent (not by this fake, which ignores resend
// requests) or counted as incomplete; it is never measured, so no delivered pose is wrong.
// The packets are 65000 bytes (lo's MTU is 64 KiB; a real link would use 9000-byte jumbo
// frames): 65 packets a frame, so about half the frames survive 1 % loss whole; at 10 % about
// 1 in 1000 does. The fake never answers a resend request.
void lossy_run(GvFake& t, double ratio, bool resend) {
  AcquisitionSettings s = GvFake::settings("Mono8", 20);
  s.packet_size_bytes = 65000;
  s.packet_resend = resend;
  s.frame_retention_us = 60'000;
  s.lost_after_timeouts = 20;  // a lossy link is not a lost camera
  AravisSource src("127.0.0.1", s);
  const auto before = *src.status();
  t.set_loss(ratio);
  const GvFake::Run r = GvFake::measure_for(src, 3.0, 1000, 8);
  const auto st = *src.status();
  char what[64];
  std::snprintf(what, sizeof what, "loss %.0f %%, resend %s", ratio * 100, resend ? "on" : "off");
  GvFake::print(what, st);
  const auto incomplete = st.frames_incomplete - before.frames_incomplete;
  std::printf("%s: %d poses delivered (worst %.4f um from the truth, %d bad), %llu frames incomplete, "
              "%llu packets missing at give-up\n",
              what, r.poses, r.worst_um, r.bad, (unsigned long long)incomplete,
              (unsigned long long)(st.missing_packets - before.missing_packets));
  EXPECT_EQ(r.bad, 0);
  EXPECT_LT(r.worst_um, test::kTolUm);
  EXPECT_GT(incomplete, 0u);
  EXPECT_GT(st.missing_packets, before.missing_packets);
  EXPECT_TRUE(st.connected);
  EXPECT_EQ(st.reconnects, 0u);
  if (resend) {
    EXPECT_GT(st.resend_requests, before.resend_requests);
  }
  if (ratio < 0.05) {
    EXPECT_GT(r.poses, 0);  // whole frames still come through, and are measured
  }
}

TEST_F(GvFake, OnePercentPacketLossNeverGivesAWrongPose) {
  if (!external_camera().empty()) GTEST_SKIP() << "needs the camera served here";
  lossy_run(*this, 0.01, true);
}

TEST_F(GvFake, TenPercentPacketLossNeverGivesAWrongPose) {
  if (!external_camera().empty()) GTEST_SKIP() << "needs the camera served here";
  lossy_run(*this, 0.10, false);
}

// The camera goes away (power cut: the fake destroyed) and comes back: the source says it is
// disconnected, delivers nothing meanwhile, reopens in its worker and measures again.
TEST_F(GvFake, CameraStoppedAndStartedAgainIsReopened) {
  if (!external_camera().empty()) GTEST_SKIP() << "needs the camera served here";
  AravisSource src("127.0.0.1", settings("Mono8", 20));
  Run r = measure_for(src, 5, 5, 8);
  ASSERT_EQ(r.poses, 5);
  ASSERT_EQ(r.bad, 0);
  const auto t_stop = Clock::now();
  stop_camera();
  // Frames stop at once (those already received may still come out); the source notices
  // within lost_after_timeouts x frame_timeout.
  Frame f;
  int delivered_while_down = 0;
  const double t_disconnected = seconds_until_disconnected(src, t_stop, 5);
  print("after stop", *src.status());
  ASSERT_GT(t_disconnected, 0) << "never reported disconnected";
  // The measuring thread never blocks longer than a frame timeout while the camera is away.
  // Down for 3 s in all: the old session is torn down meanwhile (each state printed with its
  // time since the stop).
  double worst_call_s = 0;
  std::vector<std::string> states{src.status()->state};
  auto note_state = [&] {
    if (const std::string st = src.status()->state; st != states.back()) {
      states.push_back(st);
      std::printf("  %.2f s after the stop: '%s'\n", seconds_since(t_stop), st.c_str());
    }
  };
  // RRR_ARAVIS_DOWN_S=<s> keeps it down longer, to watch the teardown against a dead camera.
  const double down_s = std::getenv("RRR_ARAVIS_DOWN_S") ? std::atof(std::getenv("RRR_ARAVIS_DOWN_S")) : 3.0;
  while (seconds_since(t_stop) < down_s) {
    const auto t0 = Clock::now();
    if (src.next_before(0, f) || src.next(f)) ++delivered_while_down;
    worst_call_s = std::max(worst_call_s, seconds_since(t0));
    note_state();
  }
  EXPECT_FALSE(src.status()->connected);
  const auto counted_while_down = *src.status();
  EXPECT_GE(counted_while_down.frames_completed, 5u);  // counters never go back while it is away
  const auto t_start = Clock::now();
  start_camera(0.0);
  double t_back = -1;
  while (seconds_since(t_start) < 30) {
    const auto t0 = Clock::now();
    const bool got = src.next(f);
    worst_call_s = std::max(worst_call_s, seconds_since(t0));
    note_state();
    if (got) {
      t_back = seconds_since(t_start);
      break;
    }
  }
  print("after restart", *src.status());
  EXPECT_EQ(states.back(), "streaming");
  std::printf("restart: disconnected %.2f s after the stop; camera down %.2f s; first frame %.2f s after the "
              "camera came back; longest next() %.3f s; %d frames while down\n",
              t_disconnected, std::chrono::duration<double>(t_start - t_stop).count(), t_back, worst_call_s,
              delivered_while_down);
  ASSERT_GT(t_back, 0) << "never came back";
  EXPECT_EQ(delivered_while_down, 0);
  EXPECT_LT(worst_call_s, 0.35);  // frame_timeout 300 ms
  const auto st = *src.status();
  EXPECT_TRUE(st.connected);
  EXPECT_EQ(st.reconnects, 1u);
  EXPECT_EQ(st.state, "streaming");
  r = measure_for(src, 5, 5, 8);
  EXPECT_EQ(r.poses, 5);
  EXPECT_EQ(r.bad, 0);
  EXPECT_LT(r.worst_um, test::kTolUm);
}

// With a watchdog longer than Aravis' heartbeat, the loss is seen by control-lost instead
// (about 5.5 s after the camera stops, research notes item 5), then reopened the same way.
TEST_F(GvFake, ControlLostIsSeenWithoutTheWatchdog) {
  if (!external_camera().empty()) GTEST_SKIP() << "needs the camera served here";
  AcquisitionSettings s = settings("Mono8", 20);
  s.lost_after_timeouts = 60;  // 18 s: the watchdog stays out of it
  AravisSource src("127.0.0.1", s);
  ASSERT_EQ(measure_for(src, 5, 3, 8).poses, 3);
  const auto t_stop = Clock::now();
  stop_camera();
  Frame f;
  const double t_lost = seconds_until_disconnected(src, t_stop, 12);
  const auto lost = *src.status();
  print("control lost", lost);
  ASSERT_GT(t_lost, 0) << "never reported lost";
  EXPECT_EQ(lost.state, "lost: control lost");
  EXPECT_LT(t_lost, 10.0);
  const auto t_start = Clock::now();
  start_camera(0.0);
  double t_back = -1;
  while (seconds_since(t_start) < 20 && t_back < 0)
    if (src.next(f)) t_back = seconds_since(t_start);
  std::printf("control-lost %.2f s after the stop; first frame %.2f s after the camera came back\n", t_lost, t_back);
  ASSERT_GT(t_back, 0);
  EXPECT_EQ(src.status()->reconnects, 1u);
  const Run r = measure_for(src, 5, 3, 8);
  EXPECT_EQ(r.poses, 3);
  EXPECT_EQ(r.bad, 0);
}

}  // namespace
}  // namespace rrr::vision
