#!/usr/bin/env bash
# How tight a tolerance the correction cycle reaches: `rrr experiment` (both controllers, the 24
# paper points) on the default simulated stage at tolerances from 10 um down, with the
# theoretical model and with the model `rrr calibrate kinematics --sim` identifies on that stage
# (from modified-1), at most 10 adjustments a run; each with phi's tolerance the xy one over the
# platform radius h (the default) and with phi held at 50 urad. Writes OUT_DIR/tolerance_curve.csv (per
# tolerance, model and controller: converged runs, mean and max adjustments, worst final error
# by the truth, runs ended early for want of progress) and draws OUT_DIR/tolerance_curve.png.
#   usage: scripts/tolerance-curve.sh [OUT_DIR]   (default out/tolerance)
#   build dir: $RRR_BUILD (default build); TOLERANCES="10 5 ..." overrides the list (um).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$root/out/tolerance}
build=${RRR_BUILD:-$root/build}
rrr=${RRR:-$build/host/cli/rrr}
[ -x "$rrr" ] || { echo "tolerance-curve.sh: no $rrr (build it, or set RRR_BUILD)" >&2; exit 2; }
read -r -a tolerances <<< "${TOLERANCES:-10 5 3 2 1.5 1 0.7 0.5 0.4 0.3 0.2}"
mkdir -p "$out"
identified=$out/identified.yaml
echo "tolerance-curve.sh: identifying the default simulated stage (from modified-1)" >&2
"$rrr" calibrate kinematics --sim --start-model modified-1 --out "$identified" > "$out/identify.log" 2>&1 ||
  { tail -5 "$out/identify.log" >&2; exit 1; }
# Each model twice: phi's tolerance the xy one over h (the default), and phi held at 50 urad.
total=$(( ${#tolerances[@]} * 4 )) n=0
for model in theoretical "$identified"; do
  for phi in h 50; do
  name=$(basename "$model" .yaml)
  phi_args=()
  if [ "$phi" != h ]; then name=${name}_phi${phi}urad; phi_args=(--tolerance-urad "$phi"); fi
  for tol in "${tolerances[@]}"; do
    n=$((n + 1))
    dir=$out/$name/$tol
    mkdir -p "$out/$name"
    rc=0
    "$rrr" experiment --controller both --model "$model" --tolerance-um "$tol" "${phi_args[@]}" --max-adjustments 10 \
      --no-plots --out "$dir" > "$dir.summary" 2> "$dir.log" || rc=$?
    # Exit 0: every run converged; 4 and 14: some did not (a result, recorded); anything else failed.
    case $rc in 0|4|14) ;; *) echo "tolerance-curve.sh: $name at $tol um failed (exit $rc)" >&2; tail -3 "$dir.log" >&2; exit 1 ;; esac
    printf '  [%2d/%d] %-22s %5s um: %s\n' "$n" "$total" "$name" "$tol" \
      "$(awk -F, 'NR > 1 { c += $13; a += $7; if ($7 > m) m = $7 } END { printf "%d/%d converged, mean %.2f, max %d adjustments", c, NR - 1, a / (NR - 1), m }' "$dir/results.csv")" >&2
  done
  done
done
/usr/bin/python3 "$root/scripts/plot_tolerance_curve.py" "$out"
