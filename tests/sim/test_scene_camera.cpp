// The simulator's camera (host/sim/scene_camera.hpp): frames rendered from the scenes on the
// scene channel, measured by the vision library as any camera's frames would be, and by the
// vision service (VisionNode) at 12 bits.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "rrr/sim/scene_camera.hpp"
#include "rrr/vision/pose.hpp"
#include "rrr/vision_service/vision_node.hpp"

namespace rrr::sim {
namespace {

rrr_msgs::camera_scene_t scene(int64_t utime, double x_mm, double y_mm, double phi_rad, int64_t seed) {
  rrr_msgs::camera_scene_t s{};
  s.utime = utime;
  s.seq = utime;
  s.x_mm = x_mm;
  s.y_mm = y_mm;
  s.phi_rad = phi_rad;
  s.noise_seed = seed;
  return s;
}

void publish(lcm::LCM& lcm, const rrr_msgs::camera_scene_t& s, const std::string& channel = channels::kSimScene) {
  lcm.publish(channel, &s);
  while (lcm.handleTimeout(0) > 0) {  // memq://: delivered to the inboxes now
  }
}

vision::VisionModel model_of(const vision::RenderConfig& cfg) {
  vision::VisionModel m{vision::true_camera_calibration(cfg), vision::true_stage_calibration(cfg), {}};
  m.config.detector.gain_e_per_dn = cfg.sensor.gain_e_per_dn;
  return m;
}

TEST(SceneCamera, DeliversTheNewestSceneBeforeTheTimeAndRefusesOnesThatAreNotAPose) {
  lcm::LCM lcm("memq://");
  SceneCamera cam(lcm, SceneCameraParams{});
  vision::Frame f;
  EXPECT_FALSE(cam.next_before(1000, f));
  publish(lcm, scene(100, 1, 2, 0, 1));
  publish(lcm, scene(200, 3, 4, 0, 2));
  publish(lcm, scene(5000, 5, 6, 0, 3));
  EXPECT_TRUE(cam.waiting());
  ASSERT_TRUE(cam.next_before(1000, f));  // the scene at 200; the one at 100 skipped
  EXPECT_EQ(f.exposure_us, 200);
  EXPECT_FALSE(f.windows_only);
  EXPECT_EQ(f.image.cols, 2048);
  EXPECT_EQ(cam.scenes_skipped(), 1u);
  EXPECT_TRUE(cam.waiting());  // the one at 5000 is not before 1000
  const double nan = std::numeric_limits<double>::quiet_NaN();
  publish(lcm, scene(6000, nan, 0, 0, 4));
  publish(lcm, scene(7000, 0, 600, 0, 5));  // 0.6 m away
  EXPECT_FALSE(cam.next_before(6500, f));  // 5000 skipped, 6000 refused
  EXPECT_FALSE(cam.next_before(7500, f));
  EXPECT_EQ(cam.scenes_refused(), 2u);
  EXPECT_EQ(cam.scenes_skipped(), 2u);
}

// The sparse frames the simulator uses (exact render in windows about the LEDs, the noise-free
// background elsewhere) against whole rendered frames of the same scenes: the measured poses
// differ by less than a third of the measurement's own 1-sigma (0.32 um, 19.5 urad at the
// default scene; measured: up to 0.06 um and 5 urad at these three poses).
TEST(SceneCamera, SparseFramesMeasureLikeWholeFrames) {
  lcm::LCM lcm("memq://");
  SceneCameraParams sparse_p, full_p;
  full_p.full_frames = true;
  full_p.scene_channel = "FULL_SCENE";
  SceneCamera sparse(lcm, sparse_p), full(lcm, full_p);
  const vision::VisionModel model = model_of(sparse_p.scene);
  double worst_um = 0, worst_urad = 0, sigma_um = 0, sigma_urad = 0;
  for (int k = 0; k < 3; ++k) {
    const auto s = scene(1000 * (k + 1), -40.0 + 35.0 * k, 25.0 - 20.0 * k, 0.05 * (k - 1), 50 + k);
    publish(lcm, s);
    publish(lcm, s, "FULL_SCENE");
    vision::Frame a, b;
    ASSERT_TRUE(sparse.next(a));
    ASSERT_TRUE(full.next(b));
    vision::MeasureState sa, sb;
    const vision::Measurement ma = vision::measure_frame(a.image, model, sa);
    const vision::Measurement mb = vision::measure_frame(b.image, model, sb);
    ASSERT_EQ(ma.status, vision::MeasureStatus::ok) << ma.status_text();
    ASSERT_EQ(mb.status, vision::MeasureStatus::ok) << mb.status_text();
    worst_um = std::max({worst_um, 1e3 * std::abs(ma.X_stage_platform.x_mm - mb.X_stage_platform.x_mm),
                         1e3 * std::abs(ma.X_stage_platform.y_mm - mb.X_stage_platform.y_mm)});
    worst_urad = std::max(worst_urad, 1e6 * std::abs(ma.X_stage_platform.phi_rad - mb.X_stage_platform.phi_rad));
    sigma_um = std::max({sigma_um, 1e3 * mb.sigma_x_mm(), 1e3 * mb.sigma_y_mm()});
    sigma_urad = std::max(sigma_urad, 1e6 * mb.sigma_phi_rad());
    EXPECT_LT(1e3 * std::abs(ma.X_stage_platform.x_mm - mb.X_stage_platform.x_mm), 1e3 * mb.sigma_x_mm() / 3) << k;
    EXPECT_LT(1e3 * std::abs(ma.X_stage_platform.y_mm - mb.X_stage_platform.y_mm), 1e3 * mb.sigma_y_mm() / 3) << k;
    EXPECT_LT(1e6 * std::abs(ma.X_stage_platform.phi_rad - mb.X_stage_platform.phi_rad), 1e6 * mb.sigma_phi_rad() / 3)
        << k;
    std::printf("frame %d: dx %.4f um dy %.4f um dphi %.4f urad; sigma %.3f um %.3f um %.3f urad\n", k,
                1e3 * (ma.X_stage_platform.x_mm - mb.X_stage_platform.x_mm),
                1e3 * (ma.X_stage_platform.y_mm - mb.X_stage_platform.y_mm),
                1e6 * (ma.X_stage_platform.phi_rad - mb.X_stage_platform.phi_rad), 1e3 * mb.sigma_x_mm(),
                1e3 * mb.sigma_y_mm(), 1e6 * mb.sigma_phi_rad());
  }
  std::printf("sparse vs whole frames: worst %.4f um, %.4f urad (1-sigma up to %.3f um, %.3f urad)\n", worst_um,
              worst_urad, sigma_um, sigma_urad);
  EXPECT_GT(sigma_um, 0.1);  // the bound is a fraction of a real uncertainty, not of zero
}

// Tracking windows asked for are rendered alone and exactly; complete() adds the rest.
TEST(SceneCamera, RendersOnlyTheWindowsAskedForUntilCompleted) {
  lcm::LCM lcm("memq://");
  SceneCameraParams p;
  p.full_frames = true;
  SceneCamera cam(lcm, p);
  const auto s = scene(1000, 10, -5, 0.02, 7);
  publish(lcm, s);
  const cv::Rect w(900, 1000, 65, 65);
  cam.read_windows({w});
  vision::Frame f;
  ASSERT_TRUE(cam.next(f));
  EXPECT_TRUE(f.windows_only);
  const cv::Mat truth = vision::render_frame(p.scene, Pose{10, -5, 0.02}, 7);
  EXPECT_EQ(cv::norm(f.image(w), truth(w), cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(f.image, truth, cv::NORM_INF), 0.0);  // the rest is not this exposure yet
  cam.complete(f);
  EXPECT_FALSE(f.windows_only);
  EXPECT_EQ(cv::norm(f.image, truth, cv::NORM_INF), 0.0);
}


// A 12-bit scene camera: the renderer's 0..4095 right-aligned in CV_16U, as a Mono12 camera,
// and the frame says its depth (Frame::sensor_bits), which the detector needs for its full scale
// and contrast floor.
vision::RenderConfig twelve_bit_scene() {
  vision::RenderConfig cfg = vision::default_render_config();
  cfg.sensor.bit_depth = 12;
  cfg.sensor.gain_e_per_dn = cfg.sensor.full_well_e / 4125;  // full well just above 4095, as `rrr render --bits 12`
  return cfg;
}

TEST(SceneCamera, TwelveBitFramesAreRightAlignedAndSayTheirDepth) {
  lcm::LCM lcm("memq://");
  SceneCameraParams p;
  p.scene = twelve_bit_scene();
  SceneCamera cam(lcm, p);
  publish(lcm, scene(1000, 20.0, -30.0, 0.04, 61));
  vision::Frame f;
  ASSERT_TRUE(cam.next(f));
  EXPECT_EQ(f.image.type(), CV_16UC1);
  EXPECT_EQ(f.sensor_bits, 12);
  double mx = 0;
  cv::minMaxLoc(f.image, nullptr, &mx);
  EXPECT_GT(mx, 1000);
  EXPECT_LE(mx, 4095);
  vision::VisionModel model = model_of(p.scene);
  model.config.detector.sensor_bits = f.sensor_bits;
  vision::MeasureState st;
  const vision::Measurement m = vision::measure_frame(f.image, model, st);
  ASSERT_EQ(m.status, vision::MeasureStatus::ok) << m.status_text();
  std::printf("12-bit scene camera: error x %.3f um, y %.3f um\n", (m.X_stage_platform.x_mm - 20.0) * 1e3,
              (m.X_stage_platform.y_mm + 30.0) * 1e3);
  EXPECT_NEAR(m.X_stage_platform.x_mm, 20.0, 3e-3);
  EXPECT_NEAR(m.X_stage_platform.y_mm, -30.0, 3e-3);
}

// The vision service on a 12-bit scene camera: with the detector's sensor_bits left 0 it takes
// each frame's word for the depth, and measures every pose within a few micrometres (one frame's
// noise is 0.3 um); a camera file's depth wins over the source's (here a wrong 16: no pose).
TEST(VisionNode, MeasuresTwelveBitSceneCameraFramesWithinAFewMicrometres) {
  for (const int configured_bits : {0, 16}) {
    lcm::LCM lcm("memq://");
    vision_service::VisionNodeParams p = vision_service::default_sim_params();
    p.camera.scene = twelve_bit_scene();
    p.model.camera = vision::true_camera_calibration(p.camera.scene);
    p.model.stage = vision::true_stage_calibration(p.camera.scene);
    p.model.config.detector.gain_e_per_dn = p.model.camera.gain_e_per_dn;
    p.model.config.detector.sensor_bits = configured_bits;
    vision_service::VisionNode node(lcm, p);
    double worst_um = 0;
    for (int k = 0; k < 6; ++k) {
      const double x = -30.0 + 9.0 * k, y = 15.0 - 5.0 * k, phi = 0.01 * k;
      const int64_t t = 10000 * (k + 1);
      publish(lcm, scene(t, x, y, phi, 70 + k));
      node.tick(t + 1);
      ASSERT_EQ(node.frames(), uint64_t(k + 1));
      const vision::Measurement& m = node.last();
      if (configured_bits == 16) {
        EXPECT_EQ(m.status, vision::MeasureStatus::no_pose) << "frame " << k;
        continue;
      }
      ASSERT_EQ(m.status, vision::MeasureStatus::ok) << "frame " << k << ": " << m.status_text();
      worst_um = std::max({worst_um, std::abs(m.X_stage_platform.x_mm - x) * 1e3,
                           std::abs(m.X_stage_platform.y_mm - y) * 1e3});
    }
    if (configured_bits == 0) {
      std::printf("vision node, 12-bit scene camera: worst error over 6 poses %.3f um\n", worst_um);
      EXPECT_LT(worst_um, 3.0);
    }
  }
}

}  // namespace
}  // namespace rrr::sim
