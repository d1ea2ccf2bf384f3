// The machine's side of the checks: the kernel's route for the bus's group, /proc/sys values,
// this process's limits and capabilities, and the installed units' grants.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "probes.hpp"

namespace rrr::doctor {

int64_t wall_us() {
  timeval tv{};
  gettimeofday(&tv, nullptr);  // the clock LCM stamps receive times with
  return static_cast<int64_t>(tv.tv_sec) * 1000000 + tv.tv_usec;
}

namespace {

// The interface of the main table's longest-prefix route to `dst` (/proc/net/route: hex
// destination and mask in network order), "" when none matches.
std::string route_interface(const in_addr& dst) {
  std::ifstream f("/proc/net/route");
  std::string line, best;
  int best_bits = -1;
  std::getline(f, line);  // the header
  while (std::getline(f, line)) {
    std::istringstream in(line);
    std::string iface, dest_hex, gw_hex, flags, refcnt, use, metric, mask_hex;
    if (!(in >> iface >> dest_hex >> gw_hex >> flags >> refcnt >> use >> metric >> mask_hex)) continue;
    const auto dest = static_cast<uint32_t>(std::strtoul(dest_hex.c_str(), nullptr, 16));
    const auto mask = static_cast<uint32_t>(std::strtoul(mask_hex.c_str(), nullptr, 16));
    const int bits = __builtin_popcount(mask);
    if ((dst.s_addr & mask) == dest && bits > best_bits) {
      best = iface;
      best_bits = bits;
    }
  }
  return best;
}

}  // namespace

std::optional<RouteLookup> lookup_route(const std::string& lcm_url) {
  const std::string scheme = "udpm://";
  if (lcm_url.rfind(scheme, 0) != 0) return std::nullopt;
  RouteLookup r;
  const std::string rest = lcm_url.substr(scheme.size());
  const size_t end = rest.find_first_of(":?");
  r.group = rest.substr(0, end);
  const size_t q = rest.find('?');
  r.ttl0 = q != std::string::npos && (rest.find("ttl=0", q) != std::string::npos);
  sockaddr_in dst{};
  dst.sin_family = AF_INET;
  dst.sin_port = htons(7667);
  if (inet_pton(AF_INET, r.group.c_str(), &dst.sin_addr) != 1) {
    r.error = "not an IPv4 address";
    return r;
  }
  // A UDP socket's connect() asks the kernel for the route (as `ip route get` does) and sends
  // nothing; getsockname() then gives the source address it chose.
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    r.error = std::strerror(errno);
    return r;
  }
  if (connect(fd, reinterpret_cast<const sockaddr*>(&dst), sizeof dst) != 0) {
    r.error = std::strerror(errno);
  } else {
    sockaddr_in src{};
    socklen_t n = sizeof src;
    getsockname(fd, reinterpret_cast<sockaddr*>(&src), &n);
    char text[INET_ADDRSTRLEN] = {};
    inet_ntop(AF_INET, &src.sin_addr, text, sizeof text);
    r.routed = true;
    r.source = text;
    r.interface = route_interface(dst.sin_addr);
  }
  close(fd);
  return r;
}

int64_t read_proc_integer(const std::string& path) {
  std::ifstream f(path);
  int64_t v = -1;
  return f >> v ? v : -1;
}

Limits this_process_limits() {
  Limits l;
  rlimit rl{};
  if (getrlimit(RLIMIT_RTPRIO, &rl) == 0) l.rtprio = rl.rlim_cur == RLIM_INFINITY ? 99 : static_cast<int64_t>(rl.rlim_cur);
  if (getrlimit(RLIMIT_MEMLOCK, &rl) == 0) {
    l.memlock_bytes = rl.rlim_cur == RLIM_INFINITY ? -1 : static_cast<int64_t>(rl.rlim_cur);
  }
  std::ifstream f("/proc/self/status");
  for (std::string line; std::getline(f, line);) {
    if (line.rfind("CapEff:", 0) != 0) continue;
    const unsigned long long caps = std::strtoull(line.c_str() + 7, nullptr, 16);
    constexpr int kCapIpcLock = 14, kCapSysNice = 23;  // linux/capability.h
    l.cap_ipc_lock = (caps >> kCapIpcLock) & 1u;
    l.cap_sys_nice = (caps >> kCapSysNice) & 1u;
  }
  return l;
}

std::optional<UnitGrant> read_unit_grant(const std::string& units_dir, const std::string& unit) {
  std::ifstream f(units_dir + "/" + unit);
  if (!f) return std::nullopt;
  UnitGrant g;
  g.unit = unit;
  for (std::string line; std::getline(f, line);) {
    auto take = [&](const char* key, std::string& into) {
      const std::string k = std::string(key) + "=";
      if (line.rfind(k, 0) == 0) into = line.substr(k.size());
    };
    take("LimitRTPRIO", g.rtprio);
    take("LimitMEMLOCK", g.memlock);
    take("CPUAffinity", g.cpu_affinity);
  }
  return g;
}

}  // namespace rrr::doctor
