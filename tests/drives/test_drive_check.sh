#!/usr/bin/env bash
# `rrr drives check` against rrr-stage on the real clock (udpm, ttl=0; run inside
# scripts/in_netns.sh). Arguments: BIN_DIR (rrr-stage) RRR EXPECT BREAK [restart]
#   EXPECT  healthy: exit 0, every requirement met
#           a fault name (late-feedback ...): exit 20, exactly that fault's requirement NOT MET
#           busy: a second check started while one runs is refused (exit 21), the first unharmed
#   BREAK   the stage's --break (none: a healthy stage)
#   restart the check waits for a restart (--expect-restart) and the stage is restarted then
set -euo pipefail
bin=$1 rrr=$2 expect=$3 break=$4 restart=${5:-}
url='udpm://239.255.76.67:7667?ttl=0'
# shellcheck source=../support/proc_test.sh
source "$(dirname "$0")/../support/proc_test.sh"

declare -A requirement=(
  [late-feedback]='setpoint-to-feedback latency' [no-feedback]='feedback rate' [wrong-sign]='sign'
  [no-hold]='hold when setpoints stop' [same-boot-id]='boot id' [seq-repeat]='sequence numbers'
  [wrong-scale]='counts per turn')
stage_args=(--lcm-url "$url")  # its real-time defaults, as the other process tests run it
[ "$break" = none ] || stage_args+=(--break "$break")
check_args=(drives check --allow-motion --range-deg 0.5 --duration-s 0.5 --lcm-url "$url")

start_stage() {
  spawn "stage$1.log" "$bin/rrr-stage" "${stage_args[@]}"
  stage=$spawned
  wait_for_line "$work/stage$1.log" '^rrr-stage ready: ' "$stage"
}
start_stage 1
[ "$break" = none ] || grep -q "fault injected for testing the drive check: $break" "$work/stage1.log" ||
  failure "the ready line does not name the fault: $(head -1 "$work/stage1.log")"

[ -z "$restart" ] || check_args+=(--expect-restart --restart-wait-s 10)
t0=$(date +%s.%N)
"$rrr" "${check_args[@]}" > "$work/check.out" 2> "$work/check.err" &
check=$!
if [ "$expect" = busy ]; then
  wait_for_line "$work/check.err" 'holding the drives where they stand' "$check"
  rc=0
  "$rrr" "${check_args[@]}" > "$work/second.out" 2> "$work/second.err" || rc=$?
  [ "$rc" -eq 21 ] || failure "a second check while one runs: exit $rc, expected 21 (servo-busy)"
  grep -q 'another publisher on RRR_SERVO' "$work/second.err" || failure "the refusal does not say why: $(cat "$work/second.err")"
  [ ! -s "$work/second.out" ] || failure "the refused check printed verdicts: $(cat "$work/second.out")"
  expect=healthy
fi
if [ -n "$restart" ]; then
  wait_for_line "$work/check.err" 'restart the drives now' "$check" 30
  stop "$stage"
  sleep 0.3
  start_stage 2
fi
rc=0
wait "$check" || rc=$?
echo "rrr drives check against rrr-stage --break $break: exit $rc after $(elapsed "$t0") s"
cat "$work/check.out"
not_met=$(grep -c '^NOT MET  ' "$work/check.out" || true)
met=$(grep -c '^met  ' "$work/check.out" || true)
if [ "$expect" = healthy ]; then
  [ "$rc" -eq 0 ] || failure "healthy stage: exit $rc, expected 0"
  [ "$met" -eq 10 ] && [ "$not_met" -eq 0 ] || failure "healthy stage: $met met, $not_met not met (expected 10 and 0)"
else
  want=${requirement[$expect]}
  [ "$rc" -eq 20 ] || failure "$expect: exit $rc, expected 20 (drives-not-met)"
  [ "$not_met" -eq 1 ] || failure "$expect: $not_met requirements NOT MET, expected exactly one"
  grep -q "^NOT MET  $want: " "$work/check.out" || failure "$expect: '$want' is not the one NOT MET"
fi
# The drives end where the check found them: within 4 counts (the settle tolerance).
if [ "$expect" != no-feedback ]; then
  back=$(grep -o 'back where they started: drives 1, 2, 3 at [-0-9, ]* counts' "$work/check.err" || true)
  echo "$back"
  awk -v l="${back#*at }" 'BEGIN { n = split(l, c, /, | /); ok = n >= 3; for (i = 1; i <= 3; ++i) if (c[i] > 4 || c[i] < -4) ok = 0; exit !ok }' ||
    failure "not back where it started: '${back}'"
fi
finish "drive_check.$expect"
