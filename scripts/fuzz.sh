#!/usr/bin/env bash
# Runs every libFuzzer target (tests/fuzz) for a while over its seed corpus and prints, per
# target, the executions, the coverage and whether anything was found. The targets are built by
# the normal build when clang and libFuzzer are installed (bash scripts/install-deps.sh).
#   usage: scripts/fuzz.sh [seconds per target, default 600] [build dir, default build]
#   FUZZ_TARGETS="fuzz_model_yaml fuzz_lcm_decode" scripts/fuzz.sh 60   # a subset
# New interesting inputs are kept in <build>/tests/fuzz/long/<target>/new (not in the tree);
# reproducers of findings in <build>/tests/fuzz/long/<target>/artifacts. Exit status 1 on any finding.
set -uo pipefail
seconds=${1:-600}
root=$(cd "$(dirname "$0")/.." && pwd)
build=${2:-$root/build}
bin=$build/tests/fuzz/build
targets=${FUZZ_TARGETS:-fuzz_lcm_decode fuzz_controller_node fuzz_model_yaml fuzz_vision_calibration fuzz_measure_frame fuzz_firmware}
if [ ! -d "$bin" ]; then
  echo "fuzz: no fuzz build in $bin (is clang with libFuzzer installed? configure and build first)" >&2
  exit 2
fi
failed=0
summary=()
for t in $targets; do
  work=$build/tests/fuzz/long/$t
  echo "== $t: $seconds s"
  mkdir -p "$(dirname "$work")"
  start=$(date +%s)
  # What earlier long runs found (work/new) is kept and fuzzed again.
  if RUN_FUZZ_KEEP=1 bash "$root/tests/fuzz/run_fuzz.sh" "$bin/$t" "$root/tests/fuzz/corpus/$t" "$seconds" "$work" >"$work.out" 2>&1; then
    result="no finding"
  else
    result="FINDING (see $work/artifacts)"
    failed=1
  fi
  tail -n 3 "$work.out"
  log=$work/fuzz.log
  execs=$(sed -nE 's/^stat::number_of_executed_units: *([0-9]+).*/\1/p' "$log")
  cov=$(grep -oE "cov: [0-9]+ ft: [0-9]+" "$log" | tail -n 1)
  corp=$(grep -oE "corp: [0-9]+/[0-9]+[kKMb]*" "$log" | tail -n 1)
  summary+=("$(printf '%-26s %6ss %12s execs  %-22s %-16s %s' "$t" "$(( $(date +%s) - start ))" "${execs:-?}" "${cov:-cov: ?}" "${corp:-}" "$result")")
done
echo
echo "target                      time        executions  coverage               corpus           result"
printf '%s\n' "${summary[@]}"
exit $failed
