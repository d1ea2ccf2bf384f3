#!/usr/bin/env bash
# Installs what is missing and builds everything (host, core, controller image) in build/.
# The build is -O2, the optimisation of RelWithDebInfo, without debug information: the same code,
# compiled in about half the time (debug information is most of the compiler's work on the
# Eigen, OpenCV and Ceres templates). For a debugger, configure by hand with
# -DCMAKE_BUILD_TYPE=RelWithDebInfo (docs: "Build by hand").
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release \
  "-DCMAKE_CXX_FLAGS_RELEASE=-O2 -DNDEBUG" "-DCMAKE_C_FLAGS_RELEASE=-O2 -DNDEBUG"
cmake --build build -j"$(nproc)"
