// The software's version, one for every program, library and package of the stage: from git
// (cmake/RrrVersion.cmake), e.g. "0.1.0+612.g9052477". `--version` of every program prints it,
// and every host process carries it in its heartbeat on RRR_PROCESS.
#pragma once

#include <string>

namespace rrr {

const char* version();
// "rrr-vision 0.1.0+612.g9052477": what `--version` prints; `program` may be a path (argv[0]).
std::string version_line(const std::string& program);

}  // namespace rrr
