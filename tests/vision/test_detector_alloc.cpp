// detect_blobs and detect_in_windows allocate nothing per frame once the caller's Detection and
// DetectScratch have grown on a first frame (detector.hpp's promise). Counted with a replaced
// global operator new (alloc_counter.hpp), so this test is its own binary.
#include <algorithm>
#include <vector>

#include <gtest/gtest.h>

#include "alloc_counter.hpp"

#include "rrr/vision/detector.hpp"
#include "rrr/vision/pose.hpp"
#include "rrr/vision/renderer.hpp"

namespace rrr::vision {
namespace {

// operator new calls made while f runs, in any thread.
template <class F>
long allocations_in(F&& f) {
  return test::allocations_in(f).cxx;
}

TEST(DetectorAllocation, TheCounterSeesAnAllocation) {
  // The counter itself must be able to fail the tests below.
  const long n = allocations_in([] { std::vector<int> v(16); (void)v; });
  EXPECT_EQ(n, 1);
}

TEST(DetectorAllocation, NoAllocationPerFrameAfterTheFirst) {
  const RenderConfig cfg = default_render_config();
  // Frames first (rendering allocates): the platform at five poses, each with its own noise.
  std::vector<cv::Mat> frames;
  for (int k = 0; k < 5; ++k) {
    frames.push_back(render_frame(cfg, Pose{-20.0 + 10.0 * k, 15.0 - 7.0 * k, 0.02 * k},
                                  static_cast<uint64_t>(100 + k)));
  }
  DetectorConfig dc;
  dc.gain_e_per_dn = cfg.sensor.gain_e_per_dn;
  DetectScratch scratch;
  Detection d;
  detect_blobs(frames[0], dc, scratch, d);  // grows the storage
  ASSERT_EQ(d.blobs.size(), 3u);
  for (size_t k = 1; k < frames.size(); ++k) {
    const long n = allocations_in([&] { detect_blobs(frames[k], dc, scratch, d); });
    EXPECT_EQ(n, 0) << "frame " << k;
    EXPECT_EQ(d.blobs.size(), 3u) << "frame " << k;  // and it still finds the three markers
  }

  // Tracking: windows around the markers of the last whole-frame detection.
  std::vector<cv::Rect> windows;
  for (const Blob& b : d.blobs) {
    windows.emplace_back(static_cast<int>(b.p_image_px.x()) - 40, static_cast<int>(b.p_image_px.y()) - 40, 81, 81);
  }
  std::vector<bool> found;
  Detection w;
  detect_in_windows(frames.back(), dc, windows, d.background_dn, d.noise_dn, d.threshold_dn, scratch, w, found);
  ASSERT_EQ(w.blobs.size(), 3u);
  for (int k = 0; k < 4; ++k) {
    const long n = allocations_in([&] {
      detect_in_windows(frames.back(), dc, windows, d.background_dn, d.noise_dn, d.threshold_dn, scratch, w, found);
    });
    EXPECT_EQ(n, 0) << "tracking frame " << k;
    EXPECT_EQ(std::count(found.begin(), found.end(), true), 3) << "tracking frame " << k;
  }
}

}  // namespace
}  // namespace rrr::vision
