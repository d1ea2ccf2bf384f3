// Where a program finds the data installed with it (the model files, the plotting scripts, the
// firmware images): `<prefix>/share/rrr`, found from the program's own path, never from a path
// of the source or build tree compiled in. The rule: the nearest folder above the executable
// (/proc/self/exe) that holds share/rrr/: `<prefix>` for a program in `<prefix>/bin`, `build/`
// for one in the build tree, where the build stages the same data in build/share/rrr/.
// RRR_DATA_DIR overrides it (a data folder kept elsewhere).
#pragma once

#include <string>

namespace rrr {

// The data folder (absolute, no trailing slash). Throws std::runtime_error naming where it looked.
std::string data_dir();

// data_dir() found from `exe_path` instead of /proc/self/exe, looking at most `levels` folders up;
// empty when none holds share/rrr/. Pure but for the file system; for tests.
std::string find_data_dir(const std::string& exe_path, int levels = 6);

}  // namespace rrr
