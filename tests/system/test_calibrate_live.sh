#!/usr/bin/env bash
# Self-calibration through the running processes, on the real clock (as a commissioning engineer
# runs it): `rrr calibrate kinematics` without --sim visits the designed poses with the three
# processes over LCM, fits, writes the model and with --send gives it to the controller. Then
# first moves to paper points with the model the controller now has need no correction.
# Run inside scripts/in_netns.sh (udpm, ttl=0). Arguments: BIN_DIR (rrr-stage, rrr-vision,
# rrr-controller), RRR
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
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

# Bad input first: the simulated stage's options without --sim, --send with --sim.
rc=0; "$rrr" calibrate kinematics --start-model modified-1 --out "$work/x.yaml" --flaw-seed 3 \
  --lcm-url "$url" > /dev/null 2> "$work/usage1.err" || rc=$?
[ "$rc" -eq 2 ] && grep -q 'need --sim' "$work/usage1.err" || fail "truth options without --sim: exit $rc, $(cat "$work/usage1.err")"
rc=0; "$rrr" calibrate kinematics --start-model modified-1 --out "$work/x.yaml" --sim --send > /dev/null 2> "$work/usage2.err" || rc=$?
[ "$rc" -eq 2 ] || fail "--send with --sim: exit $rc"
# No processes: the first move times out, exit 11, nothing written.
rc=0; "$rrr" calibrate kinematics --start-model modified-1 --out "$work/none.yaml" --poses 7 --move-timeout 1.5 \
  --lcm-url "$url" > /dev/null 2> "$work/none.err" || rc=$?
[ "$rc" -eq 11 ] || fail "no processes: exit $rc, expected 11: $(tail -1 "$work/none.err")"
[ ! -e "$work/none.yaml" ] || fail "no processes: a model was written"

"$bin/rrr-stage" --lcm-url "$url" > "$work/stage.log" 2>&1 & pids+=($!)
"$bin/rrr-vision" --lcm-url "$url" > "$work/vision.log" 2>&1 & pids+=($!)
"$bin/rrr-controller" --lcm-url "$url" > "$work/controller.log" 2>&1 & pids+=($!)
sleep 1

t0=$(date +%s.%N)
rc=0
"$rrr" calibrate kinematics --start-model modified-1 --out "$work/identified.yaml" --poses 12 --frames 5 \
  --residuals "$work/residuals.csv" --send --lcm-url "$url" > "$work/calibrate.out" 2> "$work/calibrate.err" || rc=$?
t1=$(date +%s.%N)
printf 'calibrate kinematics (12 poses, 5 frames, real clock): exit %d, %.1f s\n' "$rc" "$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')"
grep -E '^(stage time|fit|sent)' "$work/calibrate.out" || true
if [ "$rc" -ne 0 ]; then
  fail "calibrate kinematics: exit $rc"; cat "$work/calibrate.out" "$work/calibrate.err"
else
  [ "$(grep -c '^pose [0-9]*/12: target .* from 5 frames' "$work/calibrate.out")" -eq 12 ] || fail "not 12 progress lines"
  grep -q '^sent the identified model on RRR_MODEL: accepted' "$work/calibrate.out" || fail "the model was not accepted"
  [ -s "$work/identified.yaml" ] || fail "no model written"
  # The drives' play needs poses approached from both sides. Every correction ends a drive on
  # the side its first movement ended it on, so the sides are those of the moves from pose to
  # pose; where the 12 poses still leave a drive approached from one side only, 12 are visited
  # again with the model of the first 12. Either way no play may stay held at the end.
  poses=12
  if grep -q '^the play of drive .* is not identified .*; 12 poses again' "$work/calibrate.out"; then
    poses=24
    [ "$(grep -c '^pose [0-9]*/24: target .* from 5 frames' "$work/calibrate.out")" -eq 12 ] || fail "not 12 progress lines in the second round"
  fi
  echo "poses visited: $poses"
  grep -q '^chains\[.\]\.backlash_mrad .* held' "$work/calibrate.out" && fail "a drive's play still held"
  [ "$(wc -l < "$work/residuals.csv")" -eq $((poses + 1)) ] || fail "residuals: not $poses rows"
  # First moves with the model the controller now has (no --model): within the 10 um tolerance
  # by the camera with no correction, at three of the 24 paper points (none an identification pose).
  for p in "30 60 0" "-60 -30 0" "60 -60 0"; do
    # shellcheck disable=SC2086
    rc=0; "$rrr" move $p --lcm-url "$url" --timeout 15 > "$work/move.out" 2> "$work/move.err" || rc=$?
    adj=$(grep '^adjustments,' "$work/move.out" | cut -d, -f2)
    ex=$(grep '^measured_error_x_um,' "$work/move.out" | cut -d, -f2)
    ey=$(grep '^measured_error_y_um,' "$work/move.out" | cut -d, -f2)
    echo "move to ($p): exit $rc, adjustments $adj, measured error ($ex, $ey) um"
    [ "$rc" -eq 0 ] && [ "$adj" = 0 ] || fail "move to ($p) with the identified model: exit $rc, adjustments $adj"
  done
fi
for p in "${pids[@]}"; do
  kill -0 "$p" 2>/dev/null || fail "a process died during the test (pid $p)"
done
if [ "$failures" -ne 0 ]; then
  echo "logs:"; tail -n 5 "$work"/*.log
  echo "live calibration test: $failures failed"; exit 1
fi
echo "live calibration test: passed"
