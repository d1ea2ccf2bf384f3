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
# shellcheck source=../support/proc_test.sh
source "$(dirname "$0")/../support/proc_test.sh"

# Bad input first: the simulated stage's options without --sim, --send with --sim.
rc=0; "$rrr" calibrate kinematics --start-model modified-1 --out "$work/x.yaml" --flaw-seed 3 \
  --lcm-url "$url" > /dev/null 2> "$work/usage1.err" || rc=$?
[ "$rc" -eq 2 ] && grep -q 'need --sim' "$work/usage1.err" || failure "truth options without --sim: exit $rc, $(cat "$work/usage1.err")"
rc=0; "$rrr" calibrate kinematics --start-model modified-1 --out "$work/x.yaml" --sim --send > /dev/null 2> "$work/usage2.err" || rc=$?
[ "$rc" -eq 2 ] || failure "--send with --sim: exit $rc"
# No processes: the first move times out, exit 11, nothing written.
rc=0; "$rrr" calibrate kinematics --start-model modified-1 --out "$work/none.yaml" --poses 7 --move-timeout 1.5 \
  --lcm-url "$url" > /dev/null 2> "$work/none.err" || rc=$?
[ "$rc" -eq 11 ] || failure "no processes: exit $rc, expected 11: $(tail -1 "$work/none.err")"
[ ! -e "$work/none.yaml" ] || failure "no processes: a model was written"

spawn stage.log "$bin/rrr-stage" --lcm-url "$url"
spawn vision.log "$bin/rrr-vision" --lcm-url "$url"
spawn controller.log "$bin/rrr-controller" --lcm-url "$url"
sleep 1

t0=$(date +%s.%N)
rc=0
"$rrr" calibrate kinematics --start-model modified-1 --out "$work/identified.yaml" --poses 12 --frames 5 \
  --residuals "$work/residuals.csv" --send --lcm-url "$url" > "$work/calibrate.out" 2> "$work/calibrate.err" || rc=$?
printf 'calibrate kinematics (12 poses, 5 frames, real clock): exit %d, %s s\n' "$rc" "$(elapsed "$t0")"
grep -E '^(stage time|fit|sent)' "$work/calibrate.out" || true
if [ "$rc" -ne 0 ]; then
  failure "calibrate kinematics: exit $rc"; cat "$work/calibrate.out" "$work/calibrate.err"
else
  [ "$(grep -c '^pose [0-9]*/12: target .* from 5 frames' "$work/calibrate.out")" -eq 12 ] || failure "not 12 progress lines"
  grep -q '^sent the identified model on RRR_MODEL: accepted' "$work/calibrate.out" || failure "the model was not accepted"
  [ -s "$work/identified.yaml" ] || failure "no model written"
  # The drives' play needs poses approached from both sides. Every correction ends a drive on
  # the side its first movement ended it on, so the sides are those of the moves from pose to
  # pose; where the 12 poses still leave a drive approached from one side only, 12 are visited
  # again with the model of the first 12. Either way no play may stay held at the end.
  poses=12
  if grep -q '^the play of drive .* is not identified .*; 12 poses again' "$work/calibrate.out"; then
    poses=24
    [ "$(grep -c '^pose [0-9]*/24: target .* from 5 frames' "$work/calibrate.out")" -eq 12 ] || failure "not 12 progress lines in the second round"
  fi
  echo "poses visited: $poses"
  grep -q '^chains\[.\]\.backlash_mrad .* held' "$work/calibrate.out" && failure "a drive's play still held"
  [ "$(wc -l < "$work/residuals.csv")" -eq $((poses + 1)) ] || failure "residuals: not $poses rows"
  # First moves with the model the controller now has (no --model): within the 10 um tolerance
  # by the camera with no correction, at three of the 24 paper points (none an identification pose).
  for p in "30 60 0" "-60 -30 0" "60 -60 0"; do
    # shellcheck disable=SC2086
    rc=0; "$rrr" move $p --lcm-url "$url" --timeout 15 > "$work/move.out" 2> "$work/move.err" || rc=$?
    adj=$(grep '^adjustments,' "$work/move.out" | cut -d, -f2)
    ex=$(grep '^measured_error_x_um,' "$work/move.out" | cut -d, -f2)
    ey=$(grep '^measured_error_y_um,' "$work/move.out" | cut -d, -f2)
    echo "move to ($p): exit $rc, adjustments $adj, measured error ($ex, $ey) um"
    [ "$rc" -eq 0 ] && [ "$adj" = 0 ] || failure "move to ($p) with the identified model: exit $rc, adjustments $adj"
  done
fi
check_alive
finish "live calibration test"
