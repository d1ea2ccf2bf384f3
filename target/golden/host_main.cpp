// The golden scenarios on the build machine: the reference output the MCU image must match.
#include <cstdio>

#include "golden.hpp"

int main() {
  rrr::golden::Sink sink;
  sink.write_line = [](void*, const char* line) { std::printf("%s\n", line); };
  rrr::golden::run_golden(sink);
  return 0;
}
