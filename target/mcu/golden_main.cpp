// The Cortex-M4 image: runs the golden scenarios and prints them over semihosting, one line at
// a time, for ctest to compare with the x86 run of the same code.
#include "golden.hpp"
#include "semihosting.hpp"

namespace {

void write_line(void*, const char* line) {
  char buf[260];
  unsigned n = 0;
  while (line[n] != '\0' && n < sizeof buf - 2) {
    buf[n] = line[n];
    ++n;
  }
  buf[n++] = '\n';
  buf[n] = '\0';
  rrr::mcu::semihost_write0(buf);
}

}  // namespace

int main() {
  rrr::golden::Sink sink;
  sink.write_line = write_line;
  rrr::golden::run_golden(sink);
  return 0;
}
