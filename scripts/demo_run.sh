#!/usr/bin/env bash
# The demo itself (scripts/demo.sh runs it in a private network namespace).
set -euo pipefail
cd "$(dirname "$0")/.."
out=out
mkdir -p "$out"
bin=build/host/apps
rrr=build/host/cli/rrr
url='udpm://239.255.76.67:7667?ttl=0'

echo "== the stage: workspace of the theoretical model"
"$rrr" workspace --model theoretical --phi 0 --out "$out/workspace.png" | grep -E 'inscribed|square_condition'

echo "== starting rrr-stage, rrr-vision, rrr-controller on $url"
pids=()
stop() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; }
trap stop EXIT
"$bin/rrr-stage" --lcm-url "$url" --cpu 0 & pids+=($!)
"$bin/rrr-vision" --lcm-url "$url" --cpu 1 & pids+=($!)
"$bin/rrr-controller" --lcm-url "$url" --cpu 0 & pids+=($!)
sleep 1

for target in "30 60 0" "60 -60 0" "-30 0 0.05"; do
  echo "== rrr move $target (control model modified-1, fuzzy-adaptive PI)"
  # shellcheck disable=SC2086
  "$rrr" move $target --model modified-1 --lcm-url "$url" --timeout 20 | tr '\n' ' '
  echo
done
stop
trap - EXIT

echo "== the paper's experiment: 24 points x 5 control models x 2 controllers, in lockstep"
"$rrr" experiment --controller both --model all --points paper --out "$out/experiment"
echo "demo: pictures in $out/workspace.png and $out/experiment/fig17_theoretical.png,"
echo "      fig18_modified.png, fig19_fuzzy_pi_trajectory.png, fig20_pi_trajectory.png;"
echo "      results in $out/experiment/results.csv"
