#!/usr/bin/env bash
# Self-calibration over simulated stages: `rrr calibrate kinematics --sim` (30 poses) from every
# start model (theoretical, modified-1..4), on stages with the default flaws and ten times them,
# for several flaw seeds. One CSV row per run: the first move to the 24 paper points with the
# identified model against the simulator's geometry (rigid, time 0): worst, median and worst per
# axis, and the same with the start model; the fit's down-weighted poses and sigma scale; how
# many of the free parameters lie within 3 reported sigmas of the simulator's.
# With EXPERIMENT=1 each identified model also runs `rrr experiment --model` on the same stage
# (both controllers, 24 points), adding for each controller the points that needed 0
# adjustments, the most any run needed, and the experiment's own first move (the simulator's
# truth with every flaw: play, drift, the camera) at its worst and median over the 48 runs.
#   usage: scripts/calibration-sweep.sh [OUT.csv]   (default docs/data/calibration_sweep.csv)
#   build dir: $RRR_BUILD (default build; or the binary itself in $RRR); SCALES="1 10", SEEDS="1 2 3", MODELS="theoretical ..."
#   override. Exit 1 if a run fails; the rows written so far stay in OUT.csv.partial.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$root/docs/data/calibration_sweep.csv}
build=${RRR_BUILD:-$root/build}
rrr=${RRR:-$build/host/cli/rrr}
[ -x "$rrr" ] || { echo "calibration-sweep.sh: no $rrr (build it, or set RRR_BUILD)" >&2; exit 2; }
read -r -a scales <<< "${SCALES:-1 10}"
read -r -a seeds <<< "${SEEDS:-1 2 3}"
read -r -a models <<< "${MODELS:-theoretical modified-1 modified-2 modified-3 modified-4}"
experiment=${EXPERIMENT:-0}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$(dirname "$out")"
rows=$out.partial
echo "flaw_scale,flaw_seed,start_model,first_move_max_um,first_move_median_um,max_abs_dx_um,max_abs_dy_um,start_max_um,start_median_um,down_weighted,sigma_scale,params_within_3_sigma,params_free,fuzzy_points_0_adjustments,pi_points_0_adjustments,max_adjustments,experiment_first_move_max_um,experiment_first_move_median_um" > "$rows"
total=$(( ${#scales[@]} * ${#seeds[@]} * ${#models[@]} ))
done_runs=0
for scale in "${scales[@]}"; do
  for seed in "${seeds[@]}"; do
    for model in "${models[@]}"; do
      log=$tmp/run.txt
      if ! "$rrr" calibrate kinematics --sim --start-model "$model" --flaw-seed "$seed" --flaw-scale "$scale" \
           --out "$tmp/model.yaml" > "$log" 2>&1; then
        echo "calibration-sweep.sh: $model seed $seed scale $scale failed:" >&2
        tail -5 "$log" >&2
        exit 1
      fi
      fm=$(grep -m1 '^first move to the 24 paper points' "$log")
      start_max=$(sed -n 's/.*: with .* max \([0-9.]*\) um, median \([0-9.]*\) um; identified.*/\1/p' <<< "$fm")
      start_med=$(sed -n 's/.*: with .* max \([0-9.]*\) um, median \([0-9.]*\) um; identified.*/\2/p' <<< "$fm")
      id_max=$(sed -n 's/.*identified max \([0-9.]*\) um, median \([0-9.]*\) um.*/\1/p' <<< "$fm")
      id_med=$(sed -n 's/.*identified max \([0-9.]*\) um, median \([0-9.]*\) um.*/\2/p' <<< "$fm")
      dx=$(sed -n 's/.*per axis: |dx| \([0-9.]*\) um, |dy| \([0-9.]*\) um.*/\1/p' <<< "$fm")
      dy=$(sed -n 's/.*per axis: |dx| \([0-9.]*\) um, |dy| \([0-9.]*\) um.*/\2/p' <<< "$fm")
      ss=$(sed -n 's/^fit: .* sigma scale \([^,]*\),.*/\1/p' "$log")
      dw=$(sed -n 's/^fit: [0-9]* poses, \([0-9]*\) down-weighted.*/\1/p' "$log")
      pl=$(grep -m1 '^identified parameters against the simulator' "$log" || true)
      pw=$(sed -n 's/.*: \([0-9]*\) of \([0-9]*\) free parameters within 3 sigma.*/\1/p' <<< "$pl")
      pf=$(sed -n 's/.*: \([0-9]*\) of \([0-9]*\) free parameters within 3 sigma.*/\2/p' <<< "$pl")
      for v in "$start_max" "$start_med" "$id_max" "$id_med" "$dx" "$dy" "$ss" "$dw" "$pw" "$pf"; do
        [ -n "$v" ] || { echo "calibration-sweep.sh: could not read the output:" >&2; cat "$log" >&2; exit 1; }
      done
      fuzzy0="" pi0="" most="" efm_max="" efm_med=""
      if [ "$experiment" = 1 ]; then
        # The experiment's exit status is non-zero when a run did not converge: read its CSV anyway.
        "$rrr" experiment --model "$tmp/model.yaml" --flaw-seed "$seed" --flaw-scale "$scale" --no-plots \
          --out "$tmp/exp" > "$tmp/exp.txt" 2>&1 || true
        csv=$tmp/exp/results.csv
        [ -s "$csv" ] || { echo "calibration-sweep.sh: no results.csv from the experiment:" >&2; tail -5 "$tmp/exp.txt" >&2; exit 1; }
        read -r fuzzy0 pi0 most efm_max efm_med < <(/usr/bin/python3 - "$csv" <<'PY'
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1])))
def zero(c):
    return sum(1 for r in rows if r["controller"] == c and int(r["adjustments"]) == 0)
fm = [float(r["first_move_error_um"]) for r in rows]
print(zero("fuzzy-pi"), zero("pi"), max(int(r["adjustments"]) for r in rows), "%.2f" % max(fm),
      "%.2f" % statistics.median(fm))
PY
)
        rm -rf "$tmp/exp"
      fi
      done_runs=$((done_runs + 1))
      echo "$scale,$seed,$model,$id_max,$id_med,$dx,$dy,$start_max,$start_med,$dw,$ss,$pw,$pf,$fuzzy0,$pi0,$most,$efm_max,$efm_med" >> "$rows"
      printf '[%d/%d] scale %s seed %s from %-11s first move max %7s um (|dx| %s, |dy| %s), median %s um; %s of %s parameters within 3 sigma%s\n' \
        "$done_runs" "$total" "$scale" "$seed" "$model" "$id_max" "$dx" "$dy" "$id_med" "$pw" "$pf" \
        "${most:+; experiment: 0 adjustments at $fuzzy0 (fuzzy-PI) and $pi0 (PI) of 24 points, at most $most, first move max $efm_max um}" >&2
    done
  done
done
mv "$rows" "$out"
echo "wrote $out"
