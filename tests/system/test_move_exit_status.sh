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
# shellcheck source=../support/proc_test.sh
source "$(dirname "$0")/../support/proc_test.sh"

# expect NAME STATUS STDERR_PATTERN -- rrr move ARGS...: runs it, checks the status and that the
# last line on stderr matches.
expect() {
  local name=$1 want=$2 pattern=$3
  shift 4
  local rc=0 t0
  t0=$(date +%s.%N)
  "$rrr" move "$@" --lcm-url "$url" > "$work/$name.out" 2> "$work/$name.err" || rc=$?
  took=$(elapsed "$t0")
  check "$name" "$rc" "$want" "$pattern"
}

# check NAME STATUS WANT PATTERN: the status and the last line on stderr of run NAME.
check() {
  local name=$1 rc=$2 want=$3 pattern=$4 last
  last=$(tr '\r' '\n' < "$work/$name.err" | grep -v '^ *$' | tail -1)
  printf '%-22s exit %3d (want %3d) %5.1f s  %s\n' "$name" "$rc" "$want" "$took" "$last"
  if [ "$rc" -ne "$want" ]; then
    failure "$name: exit status $rc, expected $want"; cat "$work/$name.out" "$work/$name.err"
  elif ! grep -Eq "$pattern" <<< "$last"; then
    failure "$name: last stderr line does not match /$pattern/"
  fi
}

# within NAME MAX_S: the last run took less than MAX_S seconds, or a failure
within() {
  awk -v e="$took" -v m="$2" 'BEGIN { exit !(e < m) }' || failure "$1: $took s, more than $2 s"
}

# The default time-out is 60 s: a silent bus or a controller without drives is known in 2.
expect no_controller 11 'no controller status on udpm://.* within 2 s' -- 30 60 0
within no_controller 4
expect no_controller_short 11 'no controller status on udpm://.* within 1.5 s' -- 30 60 0 --timeout 1.5

spawn controller_alone.log "$bin/rrr-controller" --lcm-url "$url" --no-rt
sleep 0.5
expect controller_no_drives 7 'no drives: .*no drive feedback.*rrr-stage' -- 30 60 0
within controller_no_drives 4
kill -0 "$spawned" 2>/dev/null || { failure "rrr-controller alone had exited:"; cat "$work/controller_alone.log"; }
stop "$spawned"
pids=()

spawn stage.log "$bin/rrr-stage" --lcm-url "$url"
spawn vision.log "$bin/rrr-vision" --lcm-url "$url"
spawn controller.log "$bin/rrr-controller" --lcm-url "$url"
sleep 1
expect converged 0 '' -- 30 60 0 --model modified-1 --timeout 15
grep -q '^result,converged$' "$work/converged.out" || failure "converged: no result,converged"
grep -q '^model,modified-1 (model_id [0-9-]*)$' "$work/converged.out" || failure "converged: the model not named"
grep -q 'keeps for the moves after' "$work/converged.err" || failure "converged: not said that the model stays"
expect refused 3 '^rrr: error: request refused by the controller .*reach limit, chain [123]$' -- 400 0 0 --timeout 5
# A refusal is its own: no progress line, no adjustments or errors of the move before it.
if grep -q 'adjustment' "$work/refused.err" || grep -q '^adjustments,\|^measured_error' "$work/refused.out"; then
  failure "refused: reports a move's progress or errors"; cat "$work/refused.out" "$work/refused.err"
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
  failure "$name: no progress within 5 s"
}
# end_background NAME WANT PATTERN: waits for the background move and checks it
end_background() {
  local rc=0
  wait "$bg" || rc=$?
  took=$(elapsed "$t_bg")
  check "$1" "$rc" "$2" "$3"
}
# A move across the stage takes seconds: time to pre-empt, stop or interrupt it (each goes
# where the stage is not).
slow=(--model modified-1 --controller pi --timeout 30)
background superseded -60 30 0 "${slow[@]}"
expect superseding 0 '' -- 30 60 0 --timeout 15
end_background superseded 15 '^rrr: error: superseded by request [0-9-]+: another move request took the controller over$'
within superseded 6
background stopped 60 -60 0 "${slow[@]}"
rc=0; "$rrr" stop --lcm-url "$url" > "$work/stop.out" 2> "$work/stop.err" || rc=$?
[ "$rc" -eq 0 ] && grep -q '^reason,aborted$' "$work/stop.out" || { failure "rrr stop: exit $rc"; cat "$work/stop.out" "$work/stop.err"; }
end_background stopped 9 '^rrr: error: move not converged: aborted \(reason 7\)'
within stopped 6
background interrupted -60 30 0 "${slow[@]}"
kill -INT "$bg"
end_background interrupted 130 '^rrr: error: interrupted: the controller may still be moving \(rrr stop stops it\)$'
"$rrr" stop --lcm-url "$url" > /dev/null 2>&1 || failure "rrr stop after the interrupted move"

check_alive
finish "move exit status test"
