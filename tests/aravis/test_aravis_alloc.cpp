// AravisSource's next() hands out frames without allocating in the calling thread once it runs:
// every frame wraps a buffer of the preallocated pool, and the previous one goes back to the
// stream. Counted with a replaced global operator new and an interposed malloc/calloc/realloc
// (glib's and Aravis' own allocations; so this test is its own binary), in the calling thread only: Aravis' stream thread and the source's worker are not the measuring
// thread. On the in-process Fake camera, with GigEVision and USB3Vision disabled.
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <vector>

#include <arv.h>
#include <gtest/gtest.h>

#include "rrr/vision/aravis_source.hpp"

namespace {
thread_local bool t_counting = false;
std::atomic<long> g_allocations{0};

void* counted_alloc(std::size_t n) {
  if (t_counting) g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
}  // namespace

// C allocations too (glib's, Aravis'): malloc, calloc, realloc and the aligned forms interposed
// for this binary, counted in the calling thread only, then passed to glibc's own.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
std::atomic<long> g_c_allocations{0};
thread_local bool t_counting_c = false;
void* malloc(std::size_t n) {
  if (t_counting_c) g_c_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
void* calloc(std::size_t k, std::size_t n) {
  if (t_counting_c) g_c_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(k, n);
}
void* realloc(void* p, std::size_t n) {
  if (t_counting_c) g_c_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, n);
}
// glib's slice allocator takes its slabs with posix_memalign.
void* __libc_memalign(std::size_t, std::size_t);
int posix_memalign(void** out, std::size_t align, std::size_t n) {
  if (t_counting_c) g_c_allocations.fetch_add(1, std::memory_order_relaxed);
  void* p = __libc_memalign(align, n);
  if (!p) return 12;  // ENOMEM
  *out = p;
  return 0;
}
void* aligned_alloc(std::size_t align, std::size_t n) {
  if (t_counting_c) g_c_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(align, n);
}
void* memalign(std::size_t align, std::size_t n) {
  if (t_counting_c) g_c_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(align, n);
}
}

void* operator new(std::size_t n) { return counted_alloc(n); }
void* operator new[](std::size_t n) { return counted_alloc(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try { return counted_alloc(n); } catch (...) { return nullptr; }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  try { return counted_alloc(n); } catch (...) { return nullptr; }
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace rrr::vision {
namespace {

template <class F>
long allocations_in(F&& f) {
  g_allocations = 0;
  t_counting = true;
  f();
  t_counting = false;
  return g_allocations.load();
}

// C allocation calls made while f runs (operator new's malloc included).
template <class F>
long c_allocations_in(F&& f) {
  g_c_allocations = 0;
  t_counting_c = true;
  f();
  t_counting_c = false;
  return g_c_allocations.load();
}

TEST(AravisAllocation, TheCountersSeeAnAllocation) {
  const long n = allocations_in([] { std::vector<int> v(16); (void)v; });
  EXPECT_EQ(n, 1);
  const long c = c_allocations_in([] { g_free(g_malloc(64)); });
  EXPECT_EQ(c, 1);
  const long a = c_allocations_in([] {
    void* p = nullptr;
    if (posix_memalign(&p, 64, 256) == 0) std::free(p);
  });
  EXPECT_EQ(a, 1);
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
  const long n = allocations_in([&] {
    for (int k = 0; k < 100; ++k) got += src.next(f) ? 1 : 0;
    got += src.next_before(0, f) ? 1 : 0;  // the try-pop path too
  });
  int got_c = 0;
  const long c = c_allocations_in([&] {
    for (int k = 0; k < 100; ++k) got_c += src.next(f) ? 1 : 0;
    got_c += src.next_before(0, f) ? 1 : 0;
  });
  std::printf("%d frames, %ld operator new in the calling thread; %d frames, %ld C allocations (malloc, calloc, realloc, aligned)\n", got, n,
              got_c, c);
  EXPECT_GE(got, 100);
  EXPECT_EQ(n, 0);
  EXPECT_GE(got_c, 100);
  EXPECT_EQ(c, 0);
  EXPECT_EQ(f.image.cols, 640);
}

}  // namespace
}  // namespace rrr::vision
