// ARM semihosting (bkpt 0xAB): the image's only I/O, for the golden output and the exit code.
#pragma once

namespace rrr::mcu {

inline int semihost_call(int op, const void* arg) {
  register int r0 asm("r0") = op;
  register const void* r1 asm("r1") = arg;
  asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

inline void semihost_write0(const char* s) { semihost_call(0x04, s); }  // SYS_WRITE0

// SYS_EXIT_EXTENDED: reason ADP_Stopped_ApplicationExit with an exit status (QEMU returns it).
[[noreturn]] inline void semihost_exit(int status) {
  const unsigned block[2] = {0x20026u, static_cast<unsigned>(status)};
  semihost_call(0x20, block);
  for (;;) {
  }
}

// "# stack: used N of M bytes" (a '#' line: not part of the golden comparison).
inline void report_stack_use(unsigned used, unsigned total) {
  char buf[64] = "# stack high-water: ";
  unsigned n = 20;
  auto put_num = [&](unsigned v) {
    char tmp[12];
    int k = 0;
    do {
      tmp[k++] = static_cast<char>('0' + static_cast<int>(v % 10));
      v /= 10;
    } while (v != 0);
    while (k > 0) buf[n++] = tmp[--k];
  };
  put_num(used);
  for (const char* t = " of "; *t != '\0'; ++t) buf[n++] = *t;
  put_num(total);
  for (const char* t = " bytes\n"; *t != '\0'; ++t) buf[n++] = *t;
  buf[n] = '\0';
  semihost_write0(buf);
}

}  // namespace rrr::mcu
