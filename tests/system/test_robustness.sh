#!/usr/bin/env bash
# The correction cycle whatever the model gets wrong (rrr robustness, rrr experiment), on the
# simulated stage in lockstep. One case per invocation, each named in ctest:
#   identify DIR          the two models the cases use, identified by rrr calibrate kinematics --sim:
#                         DIR/identified.yaml (flaw seed 1, 0.3 mrad of play) and
#                         DIR/identified_large_flaws.yaml (the same with ten times the geometric flaws)
#   play_cases DIR        identified.yaml on that stage with less and more play than it says
#   play_cases_before DIR the same with corrections straight to their goal (the behaviour before
#                         the unidirectional approach): must miss, each run ending early (exit 4)
#   sibling DIR           identified_large_flaws.yaml on a sibling with the default flaws, points 4, 17
#   map_short DIR         the map's short version: 4 stages x 3 model plays x 2 stage plays, 4 points
#   early_end DIR         rrr experiment whose loop cannot progress ends every run early: exit 14
#   tolerance DIR         a 1 um tolerance (phi 50 urad) at four points, within 3 adjustments
#   firmware DIR ELF QEMU a row of the map with the firmware as the controller: every run's record
#                         byte for byte the x86 controller's
# Usage: test_robustness.sh RRR CASE DIR [ELF QEMU]
set -euo pipefail
rrr=$1 case=$2 dir=$3
mkdir -p "$dir"
model="$dir/identified.yaml" large="$dir/identified_large_flaws.yaml"
stage=(--flaw-seed 1 --backlash-rad 3e-4)

need_models() {
  for f in "$model" "$large"; do
    [ -s "$f" ] || { echo "FAIL: $f missing (the identify case makes it)" >&2; exit 1; }
  done
}

# Runs rrr, expecting exit status $1; the rest is the command.
expect() {
  local want=$1 rc=0
  shift
  "$rrr" "$@" || rc=$?
  if [ "$rc" -ne "$want" ]; then
    echo "FAIL: exit status $rc, $want expected: rrr $*" >&2
    exit 1
  fi
}

# Column $2 of CSV $1 summed over its rows (the header skipped).
column_sum() {
  awk -F, -v col="$2" 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == col) c = i; next } { s += $c } END { print s + 0 }' "$1"
}

case $case in
  identify)
    "$rrr" calibrate kinematics --sim "${stage[@]}" --start-model theoretical --out "$model" | tail -n 4
    "$rrr" calibrate kinematics --sim "${stage[@]}" --link-sigma-mm 0.5 --joint-sigma-rad 2e-3 \
      --zero-offset-sigma-rad 2e-3 --start-model theoretical --out "$large" | tail -n 4
    grep -c backlash_deg "$model" | grep -qx 3 || { echo "FAIL: no play in $model" >&2; exit 1; }
    ;;
  play_cases)
    need_models
    expect 0 robustness --model "$model" "${stage[@]}" --variants identified --model-plays-mrad identified \
      --stage-plays-mrad 0,0.15,0.2,0.3,0.4,1 --no-plots --out "$dir/play_cases"
    [ "$(column_sum "$dir/play_cases/robustness.csv" runs)" -eq 288 ] || { echo "FAIL: not 288 runs" >&2; exit 1; }
    ;;
  play_cases_before)
    need_models
    expect 4 robustness --model "$model" "${stage[@]}" --variants identified --model-plays-mrad identified \
      --stage-plays-mrad 0,0.15 --approach-overtravel-mrad 0 --no-plots --out "$dir/play_cases_before"
    ended_early=$(column_sum "$dir/play_cases_before/robustness.csv" no_progress)
    converged=$(column_sum "$dir/play_cases_before/robustness.csv" converged)
    echo "before the unidirectional approach: $converged of 96 runs converged, $ended_early ended early (no progress)"
    [ "$converged" -le 48 ] || { echo "FAIL: the behaviour before should miss most of these" >&2; exit 1; }
    ;;
  sibling)
    need_models
    expect 0 robustness --model "$large" --flaw-seed 1 --variants identified,sibling-2 --model-plays-mrad identified \
      --stage-plays-mrad 0.004 --point-ids 4,17 --no-plots --out "$dir/sibling"
    ;;
  map_short)
    need_models
    expect 0 robustness --model "$model" "${stage[@]}" --variants identified,sibling-2,rehomed,grown \
      --model-plays-mrad identified,0,1 --stage-plays-mrad 0,1 --point-ids 4,10,17,21 --out "$dir/map_short"
    [ "$(column_sum "$dir/map_short/robustness.csv" runs)" -eq 192 ] || { echo "FAIL: not 192 runs" >&2; exit 1; }
    [ -s "$dir/map_short/robustness.png" ] || { echo "FAIL: no picture" >&2; exit 1; }
    ;;
  early_end)
    need_models
    # The model says 1 mrad, the stage has none, and corrections cross the modelled play on
    # every reversal: the loop cannot progress, and every run ends early with its reason.
    rc=0
    "$rrr" experiment --controller fuzzy-pi --model "$model" --flaw-seed 1 --backlash-rad 0 --point-ids 4,17 \
      --approach-overtravel-mrad 0 --no-plots --out "$dir/early_end" 2> "$dir/early_end.err" || rc=$?
    cat "$dir/early_end.err" | grep 'not converged' || true
    [ "$rc" -eq 14 ] || { echo "FAIL: exit status $rc, 14 (no progress) expected" >&2; exit 1; }
    max_adj=$(awk -F, 'NR > 1 && $7 > m { m = $7 } END { print m + 0 }' "$dir/early_end/results.csv")
    echo "runs ended after at most $max_adj adjustments (of 50 allowed)"
    [ "$max_adj" -le 10 ] || { echo "FAIL: not ended early" >&2; exit 1; }
    ;;
  tolerance)
    need_models
    expect 0 experiment --controller both --model "$model" "${stage[@]}" --point-ids 4,10,17,21 --tolerance-um 1 --tolerance-urad 50 \
      --max-adjustments 3 --no-plots --out "$dir/tolerance_1um"
    cut -d, -f1,3,7,8,9,11,12 "$dir/tolerance_1um/results.csv"
    # From the theoretical model (a first move 130 um off) the fuzzy-PI's corrections get there too.
    expect 0 experiment --controller fuzzy-pi --model theoretical --point-ids 4,10,17,21 --tolerance-um 1 \
      --tolerance-urad 50 --max-adjustments 3 --no-plots --out "$dir/tolerance_1um_theoretical"
    cut -d, -f1,3,7,8,9,11,12 "$dir/tolerance_1um_theoretical/results.csv"
    ;;
  firmware)
    need_models
    elf=$4 qemu=$5
    cell=(robustness --model "$model" "${stage[@]}" --variants identified --model-plays-mrad identified,1
          --stage-plays-mrad 0 --point-ids 4,17 --no-plots)
    expect 0 "${cell[@]}" --out "$dir/firmware_x86"
    expect 0 "${cell[@]}" --firmware "$elf" --qemu "$qemu" --out "$dir/firmware_fw"
    rows=$(($(wc -l < "$dir/firmware_x86/robustness_runs.csv") - 1))
    [ "$rows" -eq 8 ] || { echo "FAIL: $rows runs, 8 expected" >&2; exit 1; }
    if ! cmp "$dir/firmware_x86/robustness_runs.csv" "$dir/firmware_fw/robustness_runs.csv"; then
      diff "$dir/firmware_x86/robustness_runs.csv" "$dir/firmware_fw/robustness_runs.csv" >&2 || true
      echo "FAIL: the firmware's runs differ from the x86 controller's" >&2
      exit 1
    fi
    cat "$dir/firmware_fw/robustness_runs.csv"
    echo "robustness_runs.csv identical: $rows runs"
    ;;
  *)
    echo "unknown case '$case'" >&2
    exit 2
    ;;
esac
