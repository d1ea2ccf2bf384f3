// The systemd units grant each process the real-time settings it takes by default
// (host/apps/app_common.hpp): LimitRTPRIO its SCHED_FIFO priority, LimitMEMLOCK=infinity when it
// locks its memory, CPUAffinity the CPU it pins itself to. A change of a default without its
// unit (or of a unit without the default) fails here.
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "app_common.hpp"

namespace rrr::apps {
namespace {

// The [Service] section's keys, last value wins (as systemd reads them); comments skipped.
std::map<std::string, std::string> service_keys(const std::string& text) {
  std::map<std::string, std::string> keys;
  std::istringstream in(text);
  std::string section;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#' || line[0] == ';') continue;
    if (line[0] == '[') {
      section = line;
      continue;
    }
    const size_t eq = line.find('=');
    if (section == "[Service]" && eq != std::string::npos) keys[line.substr(0, eq)] = line.substr(eq + 1);
  }
  return keys;
}

// What disagrees between a unit's text and a process's defaults, one line each; empty: none.
std::vector<std::string> disagreements(const std::string& unit_text, const RealtimeDefaults& d) {
  const auto keys = service_keys(unit_text);
  auto value = [&](const std::string& k) {
    const auto it = keys.find(k);
    return it == keys.end() ? std::string("(none)") : it->second;
  };
  std::vector<std::string> out;
  auto expect = [&](const std::string& key, const std::string& want) {
    if (value(key) != want) out.push_back(key + " is " + value(key) + ", the default needs " + want);
  };
  expect("LimitRTPRIO", d.rt_priority > 0 ? std::to_string(d.rt_priority) : "(none)");
  expect("LimitMEMLOCK", d.lock_memory ? "infinity" : "(none)");
  expect("CPUAffinity", d.cpu >= 0 ? std::to_string(d.cpu) : "(none)");
  // SCHED_FIFO must not be forbidden by the sandbox.
  if (d.rt_priority > 0) expect("RestrictRealtime", "no");
  return out;
}

std::string read_unit(const std::string& name) {
  const std::string path = std::string(RRR_UNITS_DIR) + "/" + name;
  std::ifstream f(path);
  EXPECT_TRUE(f) << "cannot read " << path;
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

struct Case {
  const char* unit;
  RealtimeDefaults defaults;
};
const Case kCases[] = {
    {"rrr-controller.service", kControllerRealtime},
    {"rrr-stage.service", kStageRealtime},
    {"rrr-vision.service", kVisionRealtime},
    {"rrr-serial-bridge.service", kNoRealtime},  // the bridge's main passes kNoRealtime
};

TEST(SystemdUnits, GrantEachProcessItsRealtimeDefaults) {
  for (const Case& c : kCases) {
    for (const std::string& d : disagreements(read_unit(c.unit), c.defaults)) ADD_FAILURE() << c.unit << ": " << d;
  }
}

// The check itself can fail: a unit one priority short, one unpinned, one without the memory
// lock, each is named.
TEST(SystemdUnits, AUnitThatDisagreesIsNamed) {
  const std::string unit = read_unit("rrr-controller.service");
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string t = unit;
    const size_t at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return at == std::string::npos ? t : t.replace(at, from.size(), to);
  };
  ASSERT_TRUE(disagreements(unit, kControllerRealtime).empty());
  const auto low = disagreements(replaced("LimitRTPRIO=30", "LimitRTPRIO=29"), kControllerRealtime);
  ASSERT_EQ(low.size(), 1u);
  EXPECT_EQ(low[0], "LimitRTPRIO is 29, the default needs 30");
  EXPECT_EQ(disagreements(replaced("CPUAffinity=0\n", ""), kControllerRealtime).size(), 1u);
  EXPECT_EQ(disagreements(replaced("LimitMEMLOCK=infinity", "LimitMEMLOCK=64K"), kControllerRealtime).size(), 1u);
  EXPECT_EQ(disagreements(replaced("RestrictRealtime=no", "RestrictRealtime=yes"), kControllerRealtime).size(), 1u);
  // A default changed without its unit.
  EXPECT_EQ(disagreements(unit, RealtimeDefaults{0, 31, true}).size(), 1u);
}

}  // namespace
}  // namespace rrr::apps
