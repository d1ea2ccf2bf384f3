# shellcheck shell=bash
# What every process test starts with, in one place: sourced (not run) by the test scripts that
# start processes (tests/system/*.sh and atomic/, tests/aravis/test_gv_veth.sh), after
# `set -euo pipefail`.
# Each script then says only what it tests. Sourcing it gives:
#
#   $work          a temporary folder, removed at exit
#   ${pids[@]}     the processes the test started (spawn appends; a test may append its own): at
#                  exit each is stopped (TERM) and waited for, then the exit hooks run
#                  (proc_test_exit_hooks+=(FUNCTION), e.g. scripts/netns_pair.sh's), then
#                  $work is removed
#   fail MSG       says why and exits 1 (the exit trap cleans up)
#   failure MSG    says why, counts it in $failures and goes on; finish ends the test
#   spawn LOG CMD  starts CMD in the background, its output in $work/LOG, its pid appended to
#                  ${pids[@]} and in $spawned
#   stop PID       TERM, then waits for it; its exit status in $stopped_rc
#   wait_for_line FILE REGEX PID [SECONDS]
#                  waits (default 10 s) until FILE has a line matching REGEX while PID runs;
#                  fails if it never does, with FILE's content
#   check_alive [PID...]
#                  a failure for each process of ${pids[@]} (but those PIDs) that has exited
#   elapsed T0     seconds since T0 (date +%s.%N), one decimal
#   finish NAME    with failures: the last lines of each log in $work, "NAME: N failed", exit 1;
#                  else "NAME: passed"

work=$(mktemp -d)
pids=()
failures=0
proc_test_exit_hooks=()

fail() { echo "FAIL: $*"; exit 1; }
failure() { echo "FAIL: $*"; failures=$((failures + 1)); }

proc_test_exit() {
  local p h
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  for h in "${proc_test_exit_hooks[@]}"; do "$h"; done
  wait 2>/dev/null || true
  rm -rf "$work"
}
trap proc_test_exit EXIT

spawn() {
  local log=$1
  shift
  "$@" > "$work/$log" 2>&1 &
  spawned=$!
  pids+=("$spawned")
}

stop() {
  kill "$1" 2>/dev/null || true
  stopped_rc=0
  wait "$1" 2>/dev/null || stopped_rc=$?
}

wait_for_line() {
  local file=$1 regex=$2 pid=$3 seconds=${4:-10} k
  for ((k = 0; k < seconds * 20; ++k)); do
    grep -Eq "$regex" "$file" 2>/dev/null && return 0
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.05
  done
  grep -Eq "$regex" "$file" 2>/dev/null && return 0
  cat "$file" 2>/dev/null || true
  fail "no line /$regex/ in $file (process $pid $(kill -0 "$pid" 2>/dev/null && echo running || echo exited))"
}

check_alive() {
  local p
  for p in "${pids[@]}"; do
    [[ " $* " == *" $p "* ]] && continue
    kill -0 "$p" 2>/dev/null || failure "a process died during the test (pid $p)"
  done
}

elapsed() { awk -v a="$1" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }'; }

finish() {
  if [ "$failures" -ne 0 ]; then
    echo "logs:"
    tail -n 5 "$work"/*.log 2>/dev/null || true
    echo "$1: $failures failed"
    exit 1
  fi
  echo "$1: passed"
}
