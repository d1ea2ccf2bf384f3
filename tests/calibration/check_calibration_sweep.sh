#!/usr/bin/env bash
# The short version of scripts/calibration-sweep.sh in ctest: default flaws, two seeds, two start
# models, with the experiment. Every run must meet the self-calibration targets: after identification
# the first move to each of the 24 paper points misses by at most 10 um in x and in y, median at
# most 3 um; at least 95 % of the free parameters lie within 3 reported sigmas of the simulator's;
# and `rrr experiment --model` needs 0 adjustments at 22 or more of the 24 points with each
# controller and at most 1 at any, its own first moves (the simulator's truth, every flaw) within
# 10 um. Arguments: SOURCE_DIR RRR (the rrr binary)
set -euo pipefail
src=$1 rrr=$2
out=$(mktemp)
trap 'rm -f "$out" "$out.partial"' EXIT
RRR=$rrr SCALES="${SCALES:-1}" SEEDS="${SEEDS:-2 3}" MODELS="${MODELS:-theoretical modified-3}" EXPERIMENT=1 \
  "$src/scripts/calibration-sweep.sh" "$out"
cat "$out"
awk -F, 'NR > 1 {
  n++
  bad = ""
  if ($6 > 10) bad = bad " |dx| " $6 " um"
  if ($7 > 10) bad = bad " |dy| " $7 " um"
  if ($5 > 3) bad = bad " median " $5 " um"
  if ($12 * 100 < 95 * $13) bad = bad " only " $12 " of " $13 " parameters within 3 sigma"
  if ($14 < 22) bad = bad " fuzzy-PI 0 adjustments at only " $14 " points"
  if ($15 < 22) bad = bad " PI 0 adjustments at only " $15 " points"
  if ($16 > 1) bad = bad " " $16 " adjustments"
  if ($17 > 10) bad = bad " the experiment'"'"'s first move " $17 " um"
  if (bad != "") { print "FAIL: scale " $1 " seed " $2 " from " $3 ":" bad; failed++ }
}
END {
  if (n == 0) { print "FAIL: no rows"; exit 1 }
  if (failed) exit 1
  print "calibration sweep (short): " n " runs within the bounds"
}' "$out"
