#!/usr/bin/env bash
# The demo itself (scripts/demo.sh runs it in a private network namespace).
#
# Every record it leaves is written atomically: to NAME.partial beside NAME, renamed into place
# only when the step that writes it finished cleanly. While the demo runs, OUT/PARTIAL says so
# and names the steps still missing; it goes when the last step is done. A demo killed at any
# point leaves the previous records as they were, its own unfinished ones as *.partial and the
# OUT/PARTIAL marker. The experiment keeps its own marker, OUT/experiment/PARTIAL.
#   OUT/workspace.png, workspace.csv      rrr workspace (atomic in rrr and plot_workspace.py)
#   OUT/logs/rrr-{stage,vision,controller}.log, lcm.lcmlog, moves.txt (and qemu.log with the firmware)
#                                         the live part: process output, every LCM message, moves
#   OUT/experiment/                       rrr experiment
#   OUT/identified.yaml, identified-residuals.csv, OUT/experiment-identified/, logs/self-calibration.txt
#                                         the stage identifies its own geometry (rrr calibrate
#                                         kinematics --sim, from control model modified-1), and
#                                         the experiment with that model (x86 controller)
# RRR_BUILD (default build) and RRR_OUT (default out) move the build and the records;
# RRR_DEMO_EXPERIMENT (default: the whole experiment) gives rrr experiment other options;
# RRR_DEMO_FIRMWARE=ELF makes the controller firmware under QEMU the controller (scripts/demo.sh --firmware);
# RRR_DEMO_SELF_CALIBRATION=0 leaves the self-calibration out.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${RRR_OUT:-out}
build=${RRR_BUILD:-build}
logs=$out/logs
mkdir -p "$out" "$logs"
bin=$build/host/apps
rrr=$build/host/cli/rrr
url='udpm://239.255.76.67:7667?ttl=0'
started=$(date -u +%Y-%m-%dT%H:%M:%SZ)
calib_step=", self-calibration"
[ "${RRR_DEMO_SELF_CALIBRATION:-1}" = 0 ] && calib_step=""

# OUT/PARTIAL, rewritten (atomically) as the steps finish: key,value lines like the tools'.
marker() {
  {
    echo "# scripts/demo_run.sh: an unfinished demo. Records it has not finished are NAME.partial;"
    echo "# the files without .partial are complete (this demo's or an earlier one's)."
    echo "state,$1"
    echo "started_utc,$started"
    echo "pid,$$"
    echo "missing,$2"
  } > "$out/PARTIAL.partial"
  mv -f "$out/PARTIAL.partial" "$out/PARTIAL"
}
# Renames NAME.partial to NAME: only for a step that finished cleanly.
publish() { for f in "$@"; do mv -f "$f.partial" "$f"; done; }

marker running "workspace, live moves (logs/), experiment${calib_step}"
echo "== the stage: workspace of the theoretical model"
"$rrr" workspace --model theoretical --phi 0 --out "$out/workspace.png" | grep -E 'inscribed|square_condition'

marker running "live moves (logs/), experiment${calib_step}"
echo "== starting rrr-stage, rrr-vision, rrr-controller on $url (logs in $logs/)"
names=(lcm rrr-stage rrr-vision rrr-controller)
files=("$logs/lcm.lcmlog" "$logs/rrr-stage.log" "$logs/rrr-vision.log" "$logs/rrr-controller.log")
pids=()
# SIGTERM to each process, then its exit status: 0 is a clean stop (each flushes and closes).
stop() {
  local i rc=0
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for i in "${!pids[@]}"; do
    if wait "${pids[$i]}"; then :; else echo "demo: ${names[$i]} did not stop cleanly" >&2; rc=1; fi
  done
  pids=()
  return $rc
}
trap 'stop || true' EXIT
lcm-logger -q --lcm-url="$url" -f "${files[0]}.partial" & pids+=($!)
"$bin/rrr-stage" --lcm-url "$url" --cpu 0 > "${files[1]}.partial" 2>&1 & pids+=($!)
"$bin/rrr-vision" --lcm-url "$url" --cpu 1 > "${files[2]}.partial" 2>&1 & pids+=($!)
controller=()  # the x86 core, or the firmware under QEMU behind the serial bridge
[ -n "${RRR_DEMO_FIRMWARE:-}" ] && controller=(--firmware "$RRR_DEMO_FIRMWARE" --qemu-log "$logs/qemu.log.partial")
"$bin/rrr-controller" --lcm-url "$url" --cpu 0 "${controller[@]}" > "${files[3]}.partial" 2>&1 & pids+=($!)
sleep 1

: > "$logs/moves.txt.partial"
for target in "30 60 0" "60 -60 0" "-30 0 0.05"; do
  echo "== rrr move $target (control model modified-1, fuzzy-adaptive PI)"
  echo "# rrr move $target --model modified-1" >> "$logs/moves.txt.partial"
  # A move that does not converge exits with the status of its reason (docs/command-line.md,
  # "Exit status"): the demo records it and goes on.
  rc=0
  # shellcheck disable=SC2086
  "$rrr" move $target --model modified-1 --lcm-url "$url" --timeout 20 | tee -a "$logs/moves.txt.partial" | tr '\n' ' ' || rc=$?
  echo "exit_status,$rc" >> "$logs/moves.txt.partial"
  echo "(exit status $rc)"
done
publish "$logs/moves.txt"
stop
trap - EXIT
publish "${files[@]}"
if [ -n "${RRR_DEMO_FIRMWARE:-}" ]; then publish "$logs/qemu.log"; fi

marker running "experiment (see $out/experiment/PARTIAL while it runs)${calib_step}"
echo "== the paper's experiment: 24 points x 5 control models x 2 controllers, in lockstep"
# shellcheck disable=SC2086
"$rrr" experiment ${RRR_DEMO_EXPERIMENT:---controller both --model all --points paper} \
  ${RRR_DEMO_FIRMWARE:+--firmware "$RRR_DEMO_FIRMWARE"} --out "$out/experiment"
if [ -n "$calib_step" ]; then
  marker running "self-calibration"
  echo "== the stage identifies its own geometry: rrr calibrate kinematics --sim, from control model modified-1"
  "$rrr" calibrate kinematics --sim --start-model modified-1 --out "$out/identified.yaml" \
    --residuals "$out/identified-residuals.csv" > "$logs/self-calibration.txt"
  grep -E '^(fit:|first move|identified parameters)' "$logs/self-calibration.txt"
  echo "== the experiment with the identified model: the first move lands, no correction needed"
  "$rrr" experiment --controller both --model "$out/identified.yaml" --points paper \
    --out "$out/experiment-identified" > "$logs/experiment-identified.txt"
  tail -n 3 "$logs/experiment-identified.txt"
fi
rm -f "$out/PARTIAL"
echo "demo: pictures in $out/workspace.png and $out/experiment/fig17_theoretical.png,"
echo "      fig18_modified.png, fig19_fuzzy_pi_trajectory.png, fig20_pi_trajectory.png;"
echo "      results in $out/experiment/results.csv, summary.txt; logs of the live part in $logs/"
if [ -n "$calib_step" ]; then
  echo "      the identified model in $out/identified.yaml, the experiment with it in $out/experiment-identified/"
fi
