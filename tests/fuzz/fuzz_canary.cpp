// Crashes on any input that starts with "CRASH" (its seed): the ctest that runs it is WILL_FAIL,
// proving that run_fuzz.sh reports a finding as a failure.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size >= 5 && std::memcmp(data, "CRASH", 5) == 0) std::abort();
  return 0;
}
