// A stand-in for rrr-vision on the bus, for rrr doctor's faults that a real process will not
// show: its heartbeat (RRR_PROCESS) with another version, or stamped by a clock that is off, or
// none at all (VERSION "none": an older build), and its RRR_VISION_STATUS.
// Arguments: LCM_URL VERSION CLOCK_OFFSET_MS DURATION_S.
#include <sys/time.h>
#include <unistd.h>

#include <cstdlib>
#include <iostream>
#include <string>

#include <lcm/lcm-cpp.hpp>

#include "rrr/runtime/channels.hpp"
#include "rrr_msgs/process_info_t.hpp"
#include "rrr_msgs/vision_status_t.hpp"

int main(int argc, char** argv) {
  if (argc != 5) {
    std::cerr << "usage: rrr_test_doctor_fake_process LCM_URL VERSION CLOCK_OFFSET_MS DURATION_S\n";
    return 2;
  }
  lcm::LCM lcm(argv[1]);
  if (!lcm.good()) return 1;
  const int64_t offset_us = std::atoll(argv[3]) * 1000;
  const int64_t ticks = std::atoll(argv[4]) * 10;
  auto now_us = [] {
    timeval tv{};
    gettimeofday(&tv, nullptr);
    return static_cast<int64_t>(tv.tv_sec) * 1000000 + tv.tv_usec;
  };
  rrr_msgs::process_info_t hb{};
  hb.name = "rrr-vision";
  hb.version = argv[2];
  hb.pid = getpid();
  hb.hostname = "fake";
  hb.started_utime = now_us() + offset_us;
  hb.clock = "real";
  rrr_msgs::vision_status_t st{};
  st.source = "synthetic";
  st.connected = 1;
  st.state = "streaming";
  const bool heartbeat = hb.version != "none";
  std::cout << "fake rrr-vision ready" << std::endl;
  for (int64_t k = 0; k < ticks; ++k) {  // every 100 ms: both messages at 10 Hz
    hb.utime = now_us() + offset_us;
    if (heartbeat) lcm.publish(rrr::channels::kProcess, &hb);
    st.utime = hb.utime;
    st.seq = k + 1;
    lcm.publish(rrr::channels::kVisionStatus, &st);
    usleep(100000);
  }
  return 0;
}
