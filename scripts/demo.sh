#!/usr/bin/env bash
# The main job: install what is missing, build, then run the positioning system: the three
# processes (simulated stage, vision service, controller) over LCM udpm with ttl=0 inside a
# private network namespace, moves to a few test points with live progress, the paper's
# experiment, and the pictures. Its records are written atomically (scripts/demo_run.sh says
# how): a demo killed at any point leaves the previous ones and marks its own OUT/PARTIAL.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build build -j"$(nproc)"
exec bash scripts/in_netns.sh bash scripts/demo_run.sh
