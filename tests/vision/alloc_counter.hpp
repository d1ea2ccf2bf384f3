// Counts the allocations a piece of code makes, for the tests that prove "no allocation per
// frame": a replaced global operator new (all its forms) and interposed C allocators (malloc,
// calloc, realloc and the aligned ones, so glib's and other C libraries' count too). Link
// rrr_test_alloc_counter into a test binary of its own: the replacement sees the whole binary.
#pragma once

namespace rrr::test {

enum class Threads { all, calling };  // count in every thread, or in the calling one alone

namespace detail {
void begin_counting(Threads t);
void end_counting(long& cxx, long& c);
}  // namespace detail

struct Allocations {
  long cxx = 0;  // operator new / new[]
  long c = 0;    // malloc, calloc, realloc, posix_memalign, aligned_alloc, memalign (new's own included)
};

template <class F>
Allocations allocations_in(F&& f, Threads t = Threads::all) {
  Allocations a;
  detail::begin_counting(t);
  f();
  detail::end_counting(a.cxx, a.c);
  return a;
}

}  // namespace rrr::test
