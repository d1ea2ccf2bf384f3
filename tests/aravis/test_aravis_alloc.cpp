// AravisSource's next() hands out frames without allocating in the calling thread once it runs:
// every frame wraps a buffer of the preallocated pool, and the previous one goes back to the
// stream. Counted with alloc_counter.hpp's replaced operator new and interposed C allocators
// (glib's and Aravis' own allocations too; so this test is its own binary), in the calling
// thread only: Aravis' stream thread and the source's worker are not the measuring thread. On
// the in-process Fake camera, with GigEVision and USB3Vision disabled.
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <vector>

#include <arv.h>
#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "rrr/vision/aravis_source.hpp"

namespace rrr::vision {
namespace {

using test::allocations_in;
using test::Threads;

TEST(AravisAllocation, TheCountersSeeAnAllocation) {
  EXPECT_EQ(allocations_in([] { std::vector<int> v(16); (void)v; }, Threads::calling).cxx, 1);
  EXPECT_EQ(allocations_in([] { g_free(g_malloc(64)); }, Threads::calling).c, 1);
  const auto a = allocations_in(
      [] {
        void* p = nullptr;
        if (posix_memalign(&p, 64, 256) == 0) std::free(p);
      },
      Threads::calling);
  EXPECT_EQ(a.c, 1);
  // Another thread's allocation is not the calling thread's (but is one of all threads').
  auto in_another_thread = [](Threads t) {
    std::atomic<bool> go{false};
    std::thread th([&go] {
      while (!go) std::this_thread::yield();
      std::vector<int> v(16);
      (void)v;
    });
    return allocations_in([&] { go = true; th.join(); }, t).cxx;
  };
  EXPECT_EQ(in_another_thread(Threads::calling), 0);
  EXPECT_EQ(in_another_thread(Threads::all), 1);
}

TEST(AravisAllocation, NoAllocationPerFrameInTheCallingThread) {
  arv_disable_interface("GigEVision");
  arv_disable_interface("USB3Vision");
  arv_enable_interface("Fake");
  AcquisitionSettings s;
  s.pixel_format = "Mono8";
  s.roi = SensorRoi{0, 0, 640, 480};
  s.frame_rate_hz = 200;
  s.buffers = 4;
  AravisSource src("Fake_1", s);
  Frame f;
  for (int k = 0; k < 5; ++k) ASSERT_TRUE(src.next(f)) << "warm-up frame " << k;  // grows f's strings
  int got = 0;
  const auto a = allocations_in(
      [&] {
        for (int k = 0; k < 100; ++k) got += src.next(f) ? 1 : 0;
        got += src.next_before(0, f) ? 1 : 0;  // the try-pop path too
      },
      Threads::calling);
  std::printf("%d frames: %ld operator new, %ld C allocations (malloc, calloc, realloc, aligned) in the calling "
              "thread\n", got, a.cxx, a.c);
  EXPECT_GE(got, 100);
  EXPECT_EQ(a.cxx, 0);
  EXPECT_EQ(a.c, 0);
  EXPECT_EQ(f.image.cols, 640);
}

}  // namespace
}  // namespace rrr::vision
