#include "alloc_counter.hpp"

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace {
std::atomic<bool> g_all{false};
thread_local bool t_calling = false;
std::atomic<long> g_cxx{0}, g_c{0};

bool counting() { return g_all.load(std::memory_order_relaxed) || t_calling; }

void* counted_new(std::size_t n) {
  if (counting()) g_cxx.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
}  // namespace

namespace rrr::test::detail {
void begin_counting(Threads t) {
  g_cxx = 0;
  g_c = 0;
  if (t == Threads::all) g_all = true;
  else t_calling = true;
}
void end_counting(long& cxx, long& c) {
  g_all = false;
  t_calling = false;
  cxx = g_cxx.load();
  c = g_c.load();
}
}  // namespace rrr::test::detail

void* operator new(std::size_t n) { return counted_new(n); }
void* operator new[](std::size_t n) { return counted_new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try { return counted_new(n); } catch (...) { return nullptr; }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  try { return counted_new(n); } catch (...) { return nullptr; }
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

// The C allocators, counted, then passed to glibc's own (__libc_*). glib's slice allocator takes
// its slabs with posix_memalign.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);

static void count_c() {
  if (counting()) g_c.fetch_add(1, std::memory_order_relaxed);
}
void* malloc(std::size_t n) {
  count_c();
  return __libc_malloc(n);
}
void* calloc(std::size_t k, std::size_t n) {
  count_c();
  return __libc_calloc(k, n);
}
void* realloc(void* p, std::size_t n) {
  count_c();
  return __libc_realloc(p, n);
}
int posix_memalign(void** out, std::size_t align, std::size_t n) {
  count_c();
  void* p = __libc_memalign(align, n);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
void* aligned_alloc(std::size_t align, std::size_t n) {
  count_c();
  return __libc_memalign(align, n);
}
void* memalign(std::size_t align, std::size_t n) {
  count_c();
  return __libc_memalign(align, n);
}
}
