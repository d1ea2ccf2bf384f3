// The fake GigE Vision camera's tests send real GVCP/GVSP packets: this says whether the
// process is somewhere they cannot leave (a private network namespace with nothing up but lo and
// the test's own link). Every test and the fake-camera server check it before they open a socket.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>

#include <ifaddrs.h>
#include <net/if.h>
#include <unistd.h>

namespace rrr::vision::test {

inline std::string netns_of(const std::string& pid) {
  std::error_code ec;
  return std::filesystem::read_symlink("/proc/" + pid + "/ns/net", ec).string();
}

// Empty if this process may send GigE Vision packets: it is not in PID 1's network namespace
// nor its parent's, and the only interfaces up are lo and (veth mode) the driver's own link.
inline std::string network_unsafe() {
  const std::string self = netns_of("self");
  if (self.empty()) return "cannot read /proc/self/ns/net";
  if (self == netns_of("1")) return "in PID 1's network namespace";
  if (self == netns_of(std::to_string(getppid()))) return "in the parent's network namespace";
  const char* allowed_link = std::getenv("RRR_ARAVIS_GV_LINK");
  // Asked of the kernel (netlink), not of /sys, which shows the namespace it was mounted in.
  // Some kernels put down devices (ifb0, sit0) in every new namespace: allowed while down.
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return "getifaddrs failed";
  std::string why;
  for (ifaddrs* a = list; a && why.empty(); a = a->ifa_next) {
    const std::string n = a->ifa_name;
    if (n == "lo" || (allowed_link && n == allowed_link)) continue;
    if (a->ifa_flags & IFF_UP) why = "interface " + n + " is up";
  }
  freeifaddrs(list);
  if (!why.empty()) return why;
  return "";
}

}  // namespace rrr::vision::test
