// AravisSource on Aravis' in-process Fake camera ("Fake_1"): settings applied and read back,
// refusals with the camera, feature and offer named, Mono8 and Mono16 frames of the LED plate
// rendered by the project's renderer, and the pose measured from them against the truth.
// GigEVision and USB3Vision are disabled before anything, so nothing here touches a network.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include <arv.h>
#include <gtest/gtest.h>

#include "led_plate.hpp"
#include "rrr/runtime/realtime.hpp"
#include "rrr/vision/aravis_source.hpp"

namespace rrr::vision {
namespace {

class FakeOnly : public ::testing::Environment {
 public:
  void SetUp() override {
    arv_disable_interface("GigEVision");
    arv_disable_interface("USB3Vision");
    arv_enable_interface("Fake");
  }
};
const auto* const g_env = ::testing::AddGlobalTestEnvironment(new FakeOnly);

AcquisitionSettings plate_settings(const char* format) {
  AcquisitionSettings s;
  s.pixel_format = format;
  s.roi = SensorRoi{0, 0, 2048, 2048};
  s.frame_rate_hz = 50;
  s.frame_timeout_us = 500'000;
  return s;
}

// The refusal of `s` by the Fake camera (a test failure if it opens).
CameraSettingError refusal_of(const AcquisitionSettings& s) {
  try {
    AravisSource src("Fake_1", s);
  } catch (const CameraSettingError& e) {
    std::printf("refusal: %s\n", e.what());
    return e;
  }
  ADD_FAILURE() << "the camera accepted what it should refuse";
  return CameraSettingError("", "", "", "(accepted)");
}

template <class F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no exception)";
}

TEST(AravisFake, SettingsAreAppliedAndReadBack) {
  AcquisitionSettings s;
  s.pixel_format = "Mono16";
  s.exposure_us = 2500;
  s.gain = 3;
  s.frame_rate_hz = 40;
  s.roi = SensorRoi{16, 32, 640, 480};
  s.buffers = 4;
  AravisSource src("Fake_1", s);
  const CameraReadback rb = src.readback();
  EXPECT_EQ(rb.protocol, "Fake");
  EXPECT_EQ(rb.pixel_format, "Mono16");
  EXPECT_EQ(rb.sensor_bits, 16);
  EXPECT_EQ(rb.roi, (SensorRoi{16, 32, 640, 480}));
  EXPECT_EQ(rb.sensor_width_px, 2048);
  EXPECT_EQ(rb.sensor_height_px, 2048);
  ASSERT_TRUE(rb.exposure_us && rb.gain && rb.frame_rate_hz);
  EXPECT_NEAR(*rb.exposure_us, 2500, 1e-6);
  EXPECT_NEAR(*rb.gain, 3, 1e-9);
  EXPECT_NEAR(*rb.frame_rate_hz, 40, 0.01);
  EXPECT_EQ(rb.payload_bytes, 640u * 480u * 2u);
  Frame f;
  ASSERT_TRUE(src.next(f));
  EXPECT_EQ(f.image.type(), CV_16UC1);
  EXPECT_EQ(f.image.cols, 640);
  EXPECT_EQ(f.image.rows, 480);
  EXPECT_EQ(f.sensor_bits, 16);
  EXPECT_TRUE(f.reason.empty());
  ASSERT_TRUE(f.capture_wall_us.has_value());
  // The fake stamps with the host's real-time clock: the mapped stamp is that clock's time.
  EXPECT_NEAR(double(*f.capture_wall_us), double(runtime::wall_clock_us()), 200'000.0);
  const auto st = src.status();
  ASSERT_TRUE(st.has_value());
  EXPECT_TRUE(st->connected);
  EXPECT_EQ(st->state, "streaming");
  EXPECT_GE(st->frames_completed, 1u);
  EXPECT_EQ(st->reconnects, 0u);
}

// The gain changed under the source while it streams (as another controller of the camera, or its
// auto gain, would): the frames say the new value within the source's poll, 1 s.
TEST(AravisFake, AGainChangedWhileStreamingReachesTheFrames) {
  AcquisitionSettings s = plate_settings("Mono8");
  s.roi = SensorRoi{0, 0, 64, 64};
  s.gain = 2;
  _ArvCamera* camera = nullptr;
  AravisSource src("Fake_1", s, [&](_ArvCamera* c) { camera = c; });
  ASSERT_NE(camera, nullptr);
  Frame f;
  ASSERT_TRUE(src.next(f));
  ASSERT_TRUE(f.camera_gain.has_value());
  EXPECT_NEAR(*f.camera_gain, 2, 1e-9);
  // Past the source's first poll, so that the change lands somewhere in a poll period.
  for (const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(1300);
       std::chrono::steady_clock::now() < until;)
    ASSERT_TRUE(src.next(f));
  EXPECT_NEAR(*f.camera_gain, 2, 1e-9);
  GError* e = nullptr;
  arv_camera_set_gain(camera, 7, &e);
  ASSERT_EQ(e, nullptr);
  const auto t0 = std::chrono::steady_clock::now();
  double seen = 2;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(3) && std::abs(seen - 7) > 1e-9) {
    ASSERT_TRUE(src.next(f));
    if (f.camera_gain) seen = *f.camera_gain;
  }
  const double took_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("gain 2 -> 7 under the source: the frames said %.3f after %.2f s\n", seen, took_s);
  EXPECT_NEAR(seen, 7, 1e-9);
  EXPECT_LT(took_s, 1.6);
  EXPECT_NEAR(*src.readback().gain, 7, 1e-9);
}

TEST(AravisFake, RefusesMono12WhichTheFakeLacks) {
  AcquisitionSettings s;
  s.pixel_format = "Mono12";
  const CameraSettingError e = refusal_of(s);
  EXPECT_EQ(e.camera(), "Fake_1");
  EXPECT_EQ(e.feature(), "PixelFormat");
  EXPECT_NE(std::string(e.what()).find("aravis:Fake_1: PixelFormat: no Mono12"), std::string::npos);
  EXPECT_NE(e.offers().find("Mono8"), std::string::npos);
  EXPECT_NE(e.offers().find("Mono16"), std::string::npos);
}

TEST(AravisFake, RefusesARegionOutsideTheSensor) {
  AcquisitionSettings s;
  s.roi = SensorRoi{1024, 0, 2048, 2048};  // within the width bounds, but past the sensor's edge
  const CameraSettingError e = refusal_of(s);
  EXPECT_EQ(e.feature(), "Region");
  EXPECT_NE(std::string(e.what()).find("outside the sensor"), std::string::npos);
  EXPECT_NE(e.offers().find("sensor 2048x2048"), std::string::npos);
}

TEST(AravisFake, RefusesAValueOutOfTheCamerasRange) {
  AcquisitionSettings s;
  s.gain = 50;  // the fake's GainRaw is [0, 10]
  const CameraSettingError e = refusal_of(s);
  EXPECT_EQ(e.feature(), "Gain");
  EXPECT_EQ(e.offers(), "[0, 10]");
}

TEST(AravisFake, RefusesGigESettingsOnACameraThatIsNot) {
  // GevSCPSPacketSize belongs to GigE Vision cameras; the fake has none.
  AcquisitionSettings s;
  s.packet_size_bytes = 9000;
  const CameraSettingError e = refusal_of(s);
  EXPECT_EQ(e.camera(), "Fake_1");
  EXPECT_NE(std::string(e.what()).find("not a GigE Vision camera"), std::string::npos);
}

// A camera without exposure control: the fake with its GenICam description edited so that it has
// neither ExposureTime nor ExposureTimeAbs (renamed ShutterTicks).
TEST(AravisFake, RefusesExposureOnACameraWithoutIt) {
  std::string xml;
  {
    GError* e = nullptr;
    ArvCamera* cam = arv_camera_new("Fake_1", &e);
    ASSERT_NE(cam, nullptr);
    std::size_t size = 0;
    const char* text = arv_device_get_genicam_xml(arv_camera_get_device(cam), &size);
    ASSERT_NE(text, nullptr);
    xml.assign(text, size);
    g_object_unref(cam);
  }
  for (std::size_t at = xml.find("ExposureTimeAbs"); at != std::string::npos; at = xml.find("ExposureTimeAbs", at))
    xml.replace(at, 15, "ShutterTicks");
  const std::string path = (std::filesystem::temp_directory_path() / "rrr_aravis_fake_no_exposure.xml").string();
  std::ofstream(path) << xml;
  arv_set_fake_camera_genicam_filename(path.c_str());
  AcquisitionSettings s;
  s.exposure_us = 500;
  const CameraSettingError e = refusal_of(s);
  arv_set_fake_camera_genicam_filename(nullptr);  // the fake's own description again
  EXPECT_EQ(e.camera(), "Fake_1");
  EXPECT_EQ(e.feature(), "ExposureTime");
  EXPECT_EQ(e.offers(), "no ExposureTime or ExposureTimeAbs");
  EXPECT_EQ(std::string(e.what()),
            "aravis:Fake_1: ExposureTime: the camera has no such feature (camera offers no ExposureTime or ExposureTimeAbs)");
  // Without exposure_us the same camera opens: a feature that is not asked for is not needed.
  arv_set_fake_camera_genicam_filename(path.c_str());
  EXPECT_NO_THROW(AravisSource("Fake_1", AcquisitionSettings{}));
  arv_set_fake_camera_genicam_filename(nullptr);
  EXPECT_NO_THROW(AravisSource("Fake_1", s));
}

TEST(AravisFake, AnUnknownCameraIsRefusedWithItsId) {
  const std::string m = message_of([] { AravisSource src("Fake_42", AcquisitionSettings{}); });
  std::printf("refusal: %s\n", m.c_str());
  EXPECT_NE(m.find("aravis:Fake_42: cannot open the camera"), std::string::npos) << m;
}

// Twelve frames of the plate through AravisSource and measure_frame, against the truth.
void expect_pose_within_1um(const char* format, int bits) {
  test::LedPlate plate(bits, 4);
  ASSERT_EQ(plate.width(), 2048);  // the scene camera's sensor is the fake's
  ASSERT_EQ(plate.height(), 2048);
  AravisSource src("Fake_1", plate_settings(format), test::in_process_fill(plate));
  MeasureState state;
  Frame f;
  double sx = 0, sy = 0, sphi = 0, worst = 0;
  int n = 0;
  for (int tries = 0; n < 12 && tries < 100; ++tries) {
    if (!src.next(f)) continue;
    ASSERT_EQ(f.image.type(), bits == 8 ? CV_8UC1 : CV_16UC1);
    ASSERT_EQ(f.sensor_bits, bits);
    const Measurement m = measure_frame(f.image, plate.model, state, true);
    ASSERT_EQ(m.status, MeasureStatus::ok) << m.status_text();
    const double e = test::LedPlate::error_um(m.X_stage_platform);
    worst = std::max(worst, e);
    sx += m.X_stage_platform.x_mm, sy += m.X_stage_platform.y_mm, sphi += m.X_stage_platform.phi_rad;
    ++n;
  }
  ASSERT_EQ(n, 12);
  const Pose mean{sx / n, sy / n, sphi / n};
  const double e_mean = test::LedPlate::error_um(mean);
  std::printf("%s in-process: mean of %d poses %.4f um from the truth (x %+.4f um, y %+.4f um, phi %+.3f urad), "
              "worst single frame %.4f um; fills %u, mismatched %u\n",
              format, n, e_mean, (mean.x_mm - test::kTruth.x_mm) * 1e3, (mean.y_mm - test::kTruth.y_mm) * 1e3,
              (mean.phi_rad - test::kTruth.phi_rad) * 1e6, worst, plate.fills.load(), plate.mismatched.load());
  EXPECT_LT(e_mean, test::kTolUm);
  EXPECT_LT(worst, test::kTolUm);
  EXPECT_EQ(plate.mismatched.load(), 0u);
}

TEST(AravisFake, Mono8PoseWithinOneMicrometreOfTheTruth) { expect_pose_within_1um("Mono8", 8); }
TEST(AravisFake, Mono16PoseWithinOneMicrometreOfTheTruth) { expect_pose_within_1um("Mono16", 16); }

TEST(AravisFake, NextBeforeNeverWaits) {
  AcquisitionSettings s;
  s.frame_rate_hz = 2;  // a frame every 500 ms
  s.roi = SensorRoi{0, 0, 64, 64};
  AravisSource src("Fake_1", s);
  Frame f;
  ASSERT_TRUE(src.next(f));
  const auto t0 = std::chrono::steady_clock::now();
  const bool got = src.next_before(0, f);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_FALSE(got);
  EXPECT_LT(ms, 20.0);
  // next() waits up to its timeout, then says "no frame" (false): a camera never ends.
  AcquisitionSettings t = s;
  t.frame_timeout_us = 100'000;
  AravisSource slow("Fake_1", t);
  bool first = false;
  for (int k = 0; k < 20 && !first; ++k) first = slow.next(f);
  ASSERT_TRUE(first);
  const auto t1 = std::chrono::steady_clock::now();
  EXPECT_FALSE(slow.next(f));
  const double waited = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
  EXPECT_GT(waited, 90.0);
  EXPECT_LT(waited, 400.0);
}

// ---------------------------------------------------------------------------------------------
std::string write_file(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / ("rrr_aravis_" + name + ".yml");
  std::ofstream(p) << text;
  return p.string();
}

const char* kCameraHead =
    "%YAML:1.0\n---\nimage_width: 2048\nimage_height: 2048\n";

TEST(AcquisitionSettingsFile, ReadsTheAcquisitionMap) {
  const std::string p = write_file("ok", std::string(kCameraHead) +
                                             "acquisition:\n  pixel_format: Mono12\n  exposure_us: 800.5\n  gain: 2\n"
                                             "  frame_rate_hz: 100\n  roi: [ 8, 16, 1024, 512 ]\n  buffers: 12\n"
                                             "  frame_timeout_ms: 250\n  packet_resend: 0\n  packet_size_bytes: 8192\n"
                                             "  socket_buffer_bytes: 33554432\n  frame_retention_us: 20000\n");
  const AcquisitionSettings s = load_acquisition_settings(p);
  EXPECT_EQ(s.pixel_format, "Mono12");
  EXPECT_EQ(s.exposure_us, 800.5);
  EXPECT_EQ(s.gain, 2);
  EXPECT_EQ(s.frame_rate_hz, 100);
  EXPECT_EQ(s.roi, (SensorRoi{8, 16, 1024, 512}));
  EXPECT_EQ(s.buffers, 12);
  EXPECT_EQ(s.frame_timeout_us, 250'000);
  EXPECT_FALSE(s.packet_resend);
  EXPECT_EQ(s.packet_size_bytes, 8192);
  EXPECT_EQ(s.socket_buffer_bytes, 33554432);
  EXPECT_EQ(s.frame_retention_us, 20000);
  // No map: the defaults.
  EXPECT_EQ(load_acquisition_settings(write_file("none", kCameraHead)), AcquisitionSettings{});
}

TEST(AcquisitionSettingsFile, RefusesUnknownKeysAndBadValues) {
  const struct {
    const char* body;
    const char* expect;
  } cases[] = {
      {"  exposure: 100\n", "field 'acquisition.exposure': unknown acquisition setting"},
      {"  pixel_format: Mono12p\n", "field 'acquisition.pixel_format': 'Mono12p' is not one of"},
      {"  pixel_format: RGB8\n", "field 'acquisition.pixel_format': 'RGB8' is not one of Mono8, Mono12, Mono16 (packed"},
      {"  exposure_us: -5\n", "field 'acquisition.exposure_us': must be > 0 (is -5)"},
      {"  gain: -1\n", "field 'acquisition.gain': must be >= 0 (is -1)"},
      {"  frame_timeout_ms: 0\n", "field 'acquisition.frame_timeout_ms': out of range [1, 60000] (is 0)"},
      {"  exposure_us: .nan\n", "field 'acquisition.exposure_us': not finite"},
      {"  gain: loud\n", "field 'acquisition.gain': not a number: 'loud'"},
      {"  roi: [ 0, 0, 100 ]\n", "field 'acquisition.roi': not [x, y, width, height]"},
      {"  roi: [ 0, 0, 0, 100 ]\n", "field 'acquisition.roi': width and height must be >= 1"},
      {"  roi: [ -4, 0, 10, 100 ]\n", "field 'acquisition.roi': offsets must be >= 0"},
      {"  packet_size_bytes: 100000\n", "field 'acquisition.packet_size_bytes': out of range [576, 65000] (is 100000)"},
      {"  buffers: 1\n", "field 'acquisition.buffers': out of range [2, 64] (is 1)"},
      {"  buffers: 4.5\n", "field 'acquisition.buffers': not an integer"},
      {"  packet_resend: maybe\n", "field 'acquisition.packet_resend': not 0/1"},
  };
  for (const auto& c : cases) {
    const std::string p = write_file("bad", std::string(kCameraHead) + "acquisition:\n" + c.body);
    const std::string m = message_of([&] { load_acquisition_settings(p); });
    EXPECT_NE(m.find(p + ": " + c.expect), std::string::npos) << c.body << " -> " << m;
  }
  const std::string p = write_file("notmap", std::string(kCameraHead) + "acquisition: 3\n");
  EXPECT_NE(message_of([&] { load_acquisition_settings(p); }).find("field 'acquisition': not a map"), std::string::npos);
  EXPECT_NE(message_of([] { load_acquisition_settings("/nonexistent/camera.yml"); }).find("no such file"),
            std::string::npos);
}

TEST(AcquisitionSettingsFile, CommandLineValuesWinOverTheFile) {
  AcquisitionSettings s = load_acquisition_settings(
      write_file("overlay", std::string(kCameraHead) + "acquisition:\n  exposure_us: 800\n  pixel_format: Mono8\n"));
  apply_acquisition_option(s, "exposure_us=1200");
  apply_acquisition_option(s, "roi=0,0,2048,1024");
  apply_acquisition_option(s, "packet_resend=off");
  EXPECT_EQ(s.exposure_us, 1200);
  EXPECT_EQ(s.pixel_format, "Mono8");
  EXPECT_EQ(s.roi, (SensorRoi{0, 0, 2048, 1024}));
  EXPECT_FALSE(s.packet_resend);
  EXPECT_EQ(message_of([&] { apply_acquisition_option(s, "exposure_us"); }), "--acquisition: 'exposure_us': not key=value");
  EXPECT_EQ(message_of([&] { apply_acquisition_option(s, "roi=0,0,x,4", "--camera-option"); }),
            "--camera-option: 'roi': not a number: 'x'");
  EXPECT_EQ(message_of([&] { apply_acquisition_option(s, "speed=3"); }).rfind("--acquisition: 'speed': unknown", 0), 0u);
}

TEST(AcquisitionSettingsFile, SettingsBuiltInCodeAreCheckedByTheSameRules) {
  AcquisitionSettings s;
  EXPECT_FALSE(check_acquisition_settings(s).has_value());
  s.buffers = 1;
  const auto p = check_acquisition_settings(s);
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->key, "buffers");
  EXPECT_EQ(p->why, "out of range [2, 64] (is 1)");
  // The constructor refuses them before it touches a camera.
  EXPECT_EQ(message_of([&] { AravisSource src("Fake_1", s); }),
            "aravis:Fake_1: acquisition setting 'buffers': out of range [2, 64] (is 1)");
  s.buffers = 8;
  s.pixel_format = "Mono10";
  EXPECT_EQ(check_acquisition_settings(s)->key, "pixel_format");
}

TEST(ClockOffset, LowerEnvelopeOverTheWindow) {
  ClockOffsetEstimator c(4);
  EXPECT_FALSE(c.offset_ns().has_value());
  EXPECT_EQ(c.add(1000, 0), 1000);   // delays 1000, 300, 700 ns over a true offset of 0
  EXPECT_EQ(c.add(1300, 1000), 300);
  EXPECT_EQ(c.add(2700, 2000), 300);
  EXPECT_EQ(c.add(3900, 3000), 300);
  EXPECT_EQ(c.add(4800, 4000), 300);  // 1000 leaves: 300 is still in
  EXPECT_EQ(c.add(5500, 5000), 500);  // 300 leaves: the least of 700, 900, 800, 500
  c.reset();
  EXPECT_FALSE(c.offset_ns().has_value());
  EXPECT_EQ(c.add(10, 1'000'000'000), 10 - 1'000'000'000);  // a camera clock restarted elsewhere
}

}  // namespace
}  // namespace rrr::vision
