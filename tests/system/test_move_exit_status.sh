#!/usr/bin/env bash
# `rrr move` against the three processes on the real clock, as a script runs it: the exit status
# names the outcome (host/cli/exit_codes.hpp). Run inside scripts/in_netns.sh (udpm, ttl=0).
#   no process at all                 -> 11 timed-out, "no controller status", within 2 s
#   rrr-controller alone (no drives)  -> 7  feedback-lost, "no drive feedback", within 2 s
#   the three, a reachable target     -> 0  converged, the control model named
#   the three, a target out of reach  -> 3  refused, the chain named, no adjustments or errors
#   the three, PI with one correction -> 4  max-adjustments (at 60,-60: 30-50 um left after it)
#   a move, then another one          -> 15 superseded, the second's request id named
#   a move, then `rrr stop`           -> 9  stopped (the abort command); rrr stop 0
#   a move, then SIGINT               -> 130 interrupted, one line
# Arguments: BIN_DIR (rrr-stage, rrr-vision, rrr-controller), RRR
set -euo pipefail
bin=$1 rrr=$2
url='udpm://239.255.76.67:7667?ttl=0'
work=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
failures=0

# expect NAME STATUS STDERR_PATTERN -- rrr move ARGS...: runs it, checks the status and that the
# last line on stderr matches.
expect() {
  local name=$1 want=$2 pattern=$3
  shift 4
  local rc=0 t0 t1
  t0=$(date +%s.%N)
  "$rrr" move "$@" --lcm-url "$url" > "$work/$name.out" 2> "$work/$name.err" || rc=$?
  t1=$(date +%s.%N)
  elapsed=$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')
  check "$name" "$rc" "$want" "$pattern"
}

# check NAME STATUS WANT PATTERN: the status and the last line on stderr of run NAME.
check() {
  local name=$1 rc=$2 want=$3 pattern=$4 last
  last=$(tr '\r' '\n' < "$work/$name.err" | grep -v '^ *$' | tail -1)
  printf '%-22s exit %3d (want %3d) %5.1f s  %s\n' "$name" "$rc" "$want" "$elapsed" "$last"
  if [ "$rc" -ne "$want" ]; then
    echo "FAIL: $name: exit status $rc, expected $want"; cat "$work/$name.out" "$work/$name.err"; failures=$((failures + 1))
  elif ! grep -Eq "$pattern" <<< "$last"; then
    echo "FAIL: $name: last stderr line does not match /$pattern/"; failures=$((failures + 1))
  fi
}

# within MAX_S seconds, or a failure
within() {
  awk -v e="$elapsed" -v m="$2" 'BEGIN { exit !(e < m) }' || { echo "FAIL: $1: $elapsed s, more than $2 s"; failures=$((failures + 1)); }
}

# The default time-out is 60 s: a silent bus or a controller without drives is known in 2.
expect no_controller 11 'no controller status on udpm://.* within 2 s' -- 30 60 0
within no_controller 4
expect no_controller_short 11 'no controller status on udpm://.* within 1.5 s' -- 30 60 0 --timeout 1.5

"$bin/rrr-controller" --lcm-url "$url" --no-rt > "$work/controller_alone.log" 2>&1 & pids+=($!)
sleep 0.5
expect controller_no_drives 7 'no drives: .*no drive feedback.*rrr-stage' -- 30 60 0
within controller_no_drives 4
kill "${pids[0]}" 2>/dev/null || { echo "FAIL: rrr-controller alone had exited:"; cat "$work/controller_alone.log"; failures=$((failures + 1)); }
wait "${pids[0]}" 2>/dev/null || true
pids=()

"$bin/rrr-stage" --lcm-url "$url" > "$work/stage.log" 2>&1 & pids+=($!)
"$bin/rrr-vision" --lcm-url "$url" > "$work/vision.log" 2>&1 & pids+=($!)
"$bin/rrr-controller" --lcm-url "$url" > "$work/controller.log" 2>&1 & pids+=($!)
sleep 1
expect converged 0 '' -- 30 60 0 --model modified-1 --timeout 15
grep -q '^result,converged$' "$work/converged.out" || { echo "FAIL: converged: no result,converged"; failures=$((failures + 1)); }
grep -q '^model,modified-1 (model_id [0-9-]*)$' "$work/converged.out" || { echo "FAIL: converged: the model not named"; failures=$((failures + 1)); }
grep -q 'keeps for the moves after' "$work/converged.err" || { echo "FAIL: converged: not said that the model stays"; failures=$((failures + 1)); }
expect refused 3 '^rrr: error: request refused by the controller .*reach limit, chain [123]$' -- 400 0 0 --timeout 5
# A refusal is its own: no progress line, no adjustments or errors of the move before it.
if grep -q 'adjustment' "$work/refused.err" || grep -q '^adjustments,\|^measured_error' "$work/refused.out"; then
  echo "FAIL: refused: reports a move's progress or errors"; cat "$work/refused.out" "$work/refused.err"; failures=$((failures + 1))
fi
expect max_adjustments 4 '^rrr: error: move not converged: maximum adjustments reached' -- \
  60 -60 0 --model modified-1 --controller pi --max-adjustments 1 --timeout 15

# background NAME ARGS...: `rrr move ARGS` in the background, its pid in $bg
background() {
  local name=$1
  shift
  t_bg=$(date +%s.%N)
  "$rrr" move "$@" --lcm-url "$url" > "$work/$name.out" 2> "$work/$name.err" & bg=$!
  # until the controller serves it (its progress line), at most 5 s
  for _ in $(seq 50); do
    grep -q 'adjustment' "$work/$name.err" && return
    sleep 0.1
  done
  echo "FAIL: $name: no progress within 5 s"; failures=$((failures + 1))
}
# finish NAME WANT PATTERN: waits for the background move and checks it
finish() {
  local rc=0
  wait "$bg" || rc=$?
  elapsed=$(awk -v a="$t_bg" -v b="$(date +%s.%N)" 'BEGIN { print b - a }')
  check "$1" "$rc" "$2" "$3"
}
# A move across the stage takes seconds: time to pre-empt, stop or interrupt it (each goes
# where the stage is not).
slow=(--model modified-1 --controller pi --timeout 30)
background superseded -60 30 0 "${slow[@]}"
expect superseding 0 '' -- 30 60 0 --timeout 15
finish superseded 15 '^rrr: error: superseded by request [0-9-]+: another move request took the controller over$'
within superseded 6
background stopped 60 -60 0 "${slow[@]}"
rc=0; "$rrr" stop --lcm-url "$url" > "$work/stop.out" 2> "$work/stop.err" || rc=$?
[ "$rc" -eq 0 ] && grep -q '^reason,aborted$' "$work/stop.out" || { echo "FAIL: rrr stop: exit $rc"; cat "$work/stop.out" "$work/stop.err"; failures=$((failures + 1)); }
finish stopped 9 '^rrr: error: move not converged: aborted \(reason 7\)'
within stopped 6
background interrupted -60 30 0 "${slow[@]}"
kill -INT "$bg"
finish interrupted 130 '^rrr: error: interrupted: the controller may still be moving \(rrr stop stops it\)$'
"$rrr" stop --lcm-url "$url" > /dev/null 2>&1 || { echo "FAIL: rrr stop after the interrupted move"; failures=$((failures + 1)); }

for p in "${pids[@]}"; do
  kill -0 "$p" 2>/dev/null || { echo "FAIL: a process died during the test (pid $p)"; failures=$((failures + 1)); }
done
if [ "$failures" -ne 0 ]; then
  echo "logs:"; tail -n 5 "$work"/*.log
  echo "move exit status test: $failures failed"; exit 1
fi
echo "move exit status test: passed"
