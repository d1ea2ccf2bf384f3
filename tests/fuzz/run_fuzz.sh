#!/usr/bin/env bash
# Runs one libFuzzer target for a bounded time over its seed corpus (read-only: new inputs go to
# a scratch directory) and fails on any crash, leak, timeout, out-of-memory or sanitizer report,
# or when the target did not run. Used by ctest (tests/fuzz/CMakeLists.txt) and scripts/fuzz.sh.
# usage: run_fuzz.sh <fuzzer> <seed corpus dir> <seconds> <work dir>
# RUN_FUZZ_KEEP=1 keeps <work dir>/new (what earlier runs found) as a second corpus.
set -uo pipefail
fuzzer=$1 seeds=$2 seconds=$3 work=$4
if [ ! -x "$fuzzer" ]; then echo "run_fuzz: no executable $fuzzer" >&2; exit 2; fi
if [ ! -d "$seeds" ]; then echo "run_fuzz: no seed corpus $seeds" >&2; exit 2; fi
if [ "${RUN_FUZZ_KEEP:-0}" = 1 ]; then
  rm -rf "$work/artifacts" "$work/fuzz.log"
else
  rm -rf "$work"
fi
mkdir -p "$work/new" "$work/artifacts"
log=$work/fuzz.log
# -timeout: one input taking longer is a hang (a finding). -rss_limit_mb: a leak or blow-up.
# RUN_FUZZ_SEED fixes the input sequence (ctest: the same run on every CI machine); unset, each
# run explores afresh (scripts/fuzz.sh).
seed_flag=()
[ -n "${RUN_FUZZ_SEED:-}" ] && seed_flag=(-seed="$RUN_FUZZ_SEED")
"$fuzzer" "${seed_flag[@]}" -max_total_time="$seconds" -timeout=5 -rss_limit_mb=2048 -print_final_stats=1 \
  -artifact_prefix="$work/artifacts/" "$work/new" "$seeds" >"$log" 2>&1
rc=$?
tail -n 25 "$log"
if [ $rc -ne 0 ]; then
  echo "run_fuzz: $(basename "$fuzzer") FAILED (exit $rc); reproducer(s) in $work/artifacts:" >&2
  ls -l "$work/artifacts" >&2
  exit 1
fi
if grep -qE "ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error:" "$log"; then
  echo "run_fuzz: sanitizer report in $log" >&2
  exit 1
fi
if ! grep -qE "^Done [0-9]+ runs" "$log"; then
  echo "run_fuzz: the fuzzer did not finish a run" >&2
  exit 1
fi
execs=$(sed -nE 's/^stat::number_of_executed_units: *([0-9]+).*/\1/p' "$log")
cov=$(grep -oE "cov: [0-9]+" "$log" | tail -n 1)
echo "run_fuzz: $(basename "$fuzzer"): ${execs:-?} executions in ${seconds} s, ${cov:-cov: ?}, no finding"
