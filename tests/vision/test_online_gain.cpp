// The running gain estimate (online_gain.hpp): on static frames with no gain given it becomes
// usable after N frames (printed), after which the centroid is within 1.1 x the Cramer-Rao
// bound for 8-, 12- and 16-bit sensors; the same frames without a gain stay farther from it.
// Moves start new still segments, and the segments combine.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "rrr/vision/online_gain.hpp"
#include "rrr/vision/pose.hpp"
#include "rrr/vision/renderer.hpp"
#include "windowed_frames.hpp"

namespace rrr::vision {
namespace {

using test::Stats;
using test::WindowedFrames;

// The sensors `rrr render --bits` makes: full well at full scale (12 and 16 bits) or above it (8).
RenderConfig sensor(int bits) {
  RenderConfig cfg = default_render_config();
  cfg.sensor.bit_depth = bits;
  if (bits == 12) cfg.sensor.gain_e_per_dn = cfg.sensor.full_well_e / 4125.0;
  if (bits == 16) cfg.sensor.gain_e_per_dn = cfg.sensor.full_well_e / 66000.0;
  cfg.camera = true_camera_calibration(cfg);
  return cfg;
}

VisionModel model_without_gain(const RenderConfig& cfg) {
  VisionModel m{true_camera_calibration(cfg), true_stage_calibration(cfg), MeasureConfig{}};
  m.config.detector.gain_e_per_dn = 0;
  m.config.detector.sensor_bits = m.camera.sensor_bits;
  return m;
}

struct RunResult {
  std::int64_t n_usable = -1;  // frames until the estimate was usable
  double gain = 0, rel_sigma = 0;
  double worst_ratio = 0;      // centroid sd / CRB, worst of the markers' u and v
  int segments = 0;
};

// Frames of one still pose: the estimate fed after every measurement and, once usable (if
// use_estimate), handed to the detector as the service does; then 1,000 frames more measured
// against the bound.
RunResult run(int bits, bool use_estimate, std::uint64_t seed0) {
  const RenderConfig cfg = sensor(bits);
  const Pose truth{-50.0, 60.0, -0.1};
  const auto uv_true = marker_image_truth(cfg, truth);
  VisionModel model = model_without_gain(cfg);
  // A whole frame first: the tracking windows take the noise from it (outside them a black
  // frame would say 0 DN, which spoils the 12- and 16-bit weights: 1.2-1.3 x the bound).
  WindowedFrames wf(cfg, truth, true);
  MeasureState st;
  OnlineGain og;
  RunResult r;
  Stats eu[3], ev[3];
  std::uint64_t seed = seed0;
  for (std::int64_t k = 0; k < 400 && r.n_usable < 0; ++k) {
    const Measurement m = measure_frame(wf.render(truth, seed++), model, st, true);
    EXPECT_EQ(m.status, MeasureStatus::ok) << m.status_text();
    if (og.update(wf.frame, m, model.config.detector.sensor_bits).usable()) r.n_usable = og.result().frames;
  }
  for (int k = 0; k < 1000; ++k) {
    if (use_estimate && og.result().usable()) model.config.detector.gain_e_per_dn = og.result().gain_e_per_dn;
    const Measurement m = measure_frame(wf.render(truth, seed++), model, st, true);
    EXPECT_EQ(m.status, MeasureStatus::ok) << m.status_text();
    og.update(wf.frame, m, model.config.detector.sensor_bits);
    for (size_t i = 0; i < 3; ++i) {
      eu[i].add(m.marker[i].p_image_px.x() - uv_true[i].x());
      ev[i].add(m.marker[i].p_image_px.y() - uv_true[i].y());
    }
  }
  r.gain = og.result().gain_e_per_dn;
  r.rel_sigma = og.result().gain_rel_sigma;
  r.segments = og.result().segments;
  for (int i = 0; i < 3; ++i) {
    const double crb = centroid_crb_px(cfg, truth, i);
    r.worst_ratio = std::max({r.worst_ratio, eu[i].sd() / crb, ev[i].sd() / crb});
  }
  std::printf("%2d bits, renderer gain %.4f e-/DN, %s: usable after %lld frames; after 1,000 more %.4f e-/DN "
              "(%+.2f %%, sigma %.2f %%, %d segment(s)); centroid worst %.3f x CRB\n",
              bits, cfg.sensor.gain_e_per_dn, use_estimate ? "estimate used" : "gain left unknown",
              static_cast<long long>(r.n_usable), r.gain, 100 * (r.gain / cfg.sensor.gain_e_per_dn - 1),
              100 * r.rel_sigma, r.segments, r.worst_ratio);
  return r;
}

class OnlineGainBits : public ::testing::TestWithParam<int> {};

TEST_P(OnlineGainBits, UsableOnStaticFramesThenCentroidWithinTenPercentOfCramerRao) {
  const int bits = GetParam();
  const RunResult r = run(bits, true, 40000);
  ASSERT_GT(r.n_usable, 0) << "never usable in 400 frames";
  EXPECT_LE(r.n_usable, bits == 8 ? 200 : 40);
  EXPECT_NEAR(r.gain / sensor(bits).sensor.gain_e_per_dn, 1.0, 0.05);
  EXPECT_LE(r.worst_ratio, 1.1);
  EXPECT_EQ(r.segments, 1);  // one still pose: no step seen where there is none
}

// The twin: the same frames with the gain left unknown. The centroid is worse than 1.1 x the
// bound, so the row above can fail.
TEST_P(OnlineGainBits, WithoutTheGainTheCentroidIsFartherFromTheBound) {
  const int bits = GetParam();
  const RunResult r = run(bits, false, 40000);
  EXPECT_GT(r.worst_ratio, 1.1);
}

INSTANTIATE_TEST_SUITE_P(Sensors, OnlineGainBits, ::testing::Values(8, 12, 16),
                         [](const ::testing::TestParamInfo<int>& i) { return std::to_string(i.param) + "bit"; });

// A move starts a new still segment; the segments' pixels combine (more frames, smaller
// sigma), and the frames while moving add nothing.
TEST(OnlineGain, MovesStartNewSegmentsThatCombine) {
  const RenderConfig cfg = sensor(12);
  VisionModel model = model_without_gain(cfg);
  OnlineGain og;
  std::uint64_t seed = 900;
  double sigma_after_first = 0;
  for (const Pose& pose : {Pose{10, 5, 0.02}, Pose{-30, 40, -0.05}, Pose{60, -20, 0.1}}) {
    WindowedFrames wf(cfg, pose, false);
    MeasureState st;
    for (int k = 0; k < 12; ++k) {
      const Measurement m = measure_frame(wf.render(pose, seed++), model, st, true);
      ASSERT_EQ(m.status, MeasureStatus::ok);
      og.update(wf.frame, m, model.config.detector.sensor_bits);
    }
    if (sigma_after_first == 0) sigma_after_first = og.result().gain_rel_sigma;
  }
  EXPECT_EQ(og.result().segments, 3);
  EXPECT_EQ(og.result().frames, 36);
  EXPECT_GT(sigma_after_first, 0);
  EXPECT_LT(og.result().gain_rel_sigma, 0.7 * sigma_after_first);  // 3 segments: ~1/sqrt(3)
  EXPECT_NEAR(og.result().gain_e_per_dn / cfg.sensor.gain_e_per_dn, 1.0, 0.05);
  // Said to be moving: nothing added, and the next still frame opens a fourth segment.
  const Pose pose{0, 0, 0};
  WindowedFrames wf(cfg, pose, false);
  MeasureState st;
  const Measurement m = measure_frame(wf.render(pose, seed++), model, st, true);
  og.update(wf.frame, m, model.config.detector.sensor_bits, Motion::moving);
  EXPECT_EQ(og.result().frames, 36);
  og.update(wf.frame, m, model.config.detector.sensor_bits, Motion::unknown);
  EXPECT_EQ(og.result().segments, 4);
  og.restart();
  EXPECT_EQ(og.result().frames, 0);
  EXPECT_EQ(og.result().state, OnlineGainState::none);
}

}  // namespace
}  // namespace rrr::vision
