// The controller's codes (controller_status_t's STATE_*, REASON_*, LIMIT_*) in the words that
// `rrr move`, `rrr stop` and the operator's view print. One place, so they never disagree.
#pragma once

#include <cstdint>

namespace rrr::system {

const char* state_name(int8_t state);
const char* reason_name(int8_t reason);
const char* limit_name(int8_t limit);

}  // namespace rrr::system
