// The running gain estimate allocates nothing per frame after construction (online_gain.hpp's
// promise), and costs a few microseconds a frame. Counted with the replaced operator new of
// alloc_counter.hpp, in the allocation tests' own binary.
#include <chrono>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "alloc_counter.hpp"

#include "rrr/vision/online_gain.hpp"
#include "rrr/vision/pose.hpp"
#include "rrr/vision/renderer.hpp"
#include "windowed_frames.hpp"

namespace rrr::vision {
namespace {

TEST(OnlineGainAllocation, NoAllocationPerFrame) {
  const RenderConfig cfg = default_render_config();
  const Pose still{5, -3, 0.01}, moved{25, 10, -0.02};
  VisionModel model{true_camera_calibration(cfg), true_stage_calibration(cfg), MeasureConfig{}};
  std::vector<cv::Mat> frames;
  std::vector<Measurement> ms;
  test::WindowedFrames a(cfg, still, false), b(cfg, moved, false);
  MeasureState st;
  for (int k = 0; k < 40; ++k) {  // 30 still frames, then 10 at another pose (a new segment)
    frames.push_back((k < 30 ? a : b).render(k < 30 ? still : moved, 300 + std::uint64_t(k)).clone());
    ms.push_back(measure_frame(frames.back(), model, st, true));
    ASSERT_EQ(ms.back().status, MeasureStatus::ok);
  }
  OnlineGain og;
  long n = 0;
  for (size_t k = 0; k < frames.size(); ++k) n += rrr::test::allocations_in([&] { og.update(frames[k], ms[k], 0); }).cxx;
  EXPECT_EQ(n, 0);
  EXPECT_EQ(og.result().segments, 2);
  EXPECT_EQ(og.result().frames, 40);
  EXPECT_GT(og.result().gain_e_per_dn, 0);
  // A figure, not a check (timing belongs in benchmarks): the same 40 frames again, per frame,
  // the fits included.
  og.restart();
  const auto t0 = std::chrono::steady_clock::now();
  for (size_t k = 0; k < frames.size(); ++k) og.update(frames[k], ms[k], 0);
  const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  std::printf("online gain: %.2f us a frame (fit every %d frames)\n", us / double(frames.size()),
              og.config().fit_every_frames);
}

}  // namespace
}  // namespace rrr::vision
