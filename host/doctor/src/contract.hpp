// The version (rrr/version.hpp) and the heartbeat (rrr_msgs::process_info_t on RRR_PROCESS)
// that every process shares. Until both are in the tree the doctor builds without them: its
// version is the project's, and it sees no heartbeats.
#pragma once

#if __has_include("rrr/version.hpp")
#include "rrr/version.hpp"
#else
namespace rrr {
inline const char* version() { return RRR_DOCTOR_PROJECT_VERSION; }
}  // namespace rrr
#endif

#if __has_include("rrr_msgs/process_info_t.hpp")
#include "rrr_msgs/process_info_t.hpp"
#define RRR_DOCTOR_HEARTBEAT 1
#endif
