#!/usr/bin/env bash
# The load test (tests/system/test_load.cpp) for SECONDS (default 600; ctest runs it for 120 s
# as load.twice_normal_rates_nothing_dropped_memory_flat) in a private network namespace: the
# three processes at twice their normal rates, with the stall monitor's report. Give it the
# machine: nothing else should run. Extra arguments go to the test binary (e.g. --warmup-s 60).
#   scripts/load-test.sh 600 | tee load-600.txt
# Build dir: $RRR_BUILD (default build; the target rrr_test_load).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
secs=${1:-600}
[ $# -gt 0 ] && shift
bin=${RRR_BUILD:-$root/build}/tests/system/rrr_test_load
if [ ! -x "$bin" ]; then
  echo "load-test.sh: no $bin (build the target rrr_test_load, or set RRR_BUILD)" >&2
  exit 2
fi
exec "$root/scripts/in_netns.sh" "$bin" --duration-s "$secs" "$@"
