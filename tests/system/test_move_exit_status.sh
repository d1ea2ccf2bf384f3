#!/usr/bin/env bash
# `rrr move` against the three processes on the real clock, as a script runs it: the exit status
# names the outcome (host/cli/exit_codes.hpp). Run inside scripts/in_netns.sh (udpm, ttl=0).
#   no process at all                 -> 11 timed-out, "no controller status"
#   rrr-controller alone (no drives)  -> 7  feedback-lost, "no drive feedback"
#   the three, a reachable target     -> 0  converged
#   the three, a target out of reach  -> 3  refused, the chain named
#   the three, PI with one correction -> 4  max-adjustments (at 60,-60: 30-50 um left after it)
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
  local rc=0 t0 took last
  t0=$(date +%s.%N)
  "$rrr" move "$@" --lcm-url "$url" > "$work/$name.out" 2> "$work/$name.err" || rc=$?
  took=$(elapsed "$t0")
  last=$(tr '\r' '\n' < "$work/$name.err" | grep -v '^ *$' | tail -1)
  printf '%-22s exit %3d (want %3d) %5.1f s  %s\n' "$name" "$rc" "$want" "$took" "$last"
  if [ "$rc" -ne "$want" ]; then
    failure "$name: exit status $rc, expected $want"; cat "$work/$name.out" "$work/$name.err"
  elif ! grep -Eq "$pattern" <<< "$last"; then
    failure "$name: last stderr line does not match /$pattern/"
  fi
}

expect no_controller 11 'no controller status on udpm://' -- 30 60 0 --timeout 1.5

spawn controller_alone.log "$bin/rrr-controller" --lcm-url "$url" --no-rt
sleep 0.5
expect controller_no_drives 7 'no drive feedback.*rrr-stage' -- 30 60 0 --timeout 1.5
kill -0 "$spawned" 2>/dev/null || { failure "rrr-controller alone had exited:"; cat "$work/controller_alone.log"; }
stop "$spawned"
pids=()

spawn stage.log "$bin/rrr-stage" --lcm-url "$url"
spawn vision.log "$bin/rrr-vision" --lcm-url "$url"
spawn controller.log "$bin/rrr-controller" --lcm-url "$url"
sleep 1
expect converged 0 '' -- 30 60 0 --model modified-1 --timeout 15
grep -q '^result,converged$' "$work/converged.out" || failure "converged: no result,converged"
expect refused 3 '^rrr: error: request refused by the controller .*reach limit, chain [123]$' -- 400 0 0 --timeout 5
expect max_adjustments 4 '^rrr: error: move not converged: maximum adjustments reached' -- \
  60 -60 0 --model modified-1 --controller pi --max-adjustments 1 --timeout 15

check_alive
finish "move exit status test"
