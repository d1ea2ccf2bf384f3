#!/usr/bin/env bash
# The main job: install what is missing, build, then run the positioning system: the three
# processes (simulated stage, vision service, controller) over LCM udpm with ttl=0 inside a
# private network namespace, moves to a few test points with live progress, the paper's
# experiment, and the pictures. Its records are written atomically (scripts/demo_run.sh says
# how): a demo killed at any point leaves the previous ones and marks its own OUT/PARTIAL.
#
#   bash scripts/demo.sh              the controller is the x86 core (rrr-controller)
#   bash scripts/demo.sh --firmware   the controller is the Cortex-M4 firmware under QEMU
#                                     (rrr-controller --firmware build/target/mcu/rrr_mcu_firmware.elf),
#                                     in the live moves and in every run of the experiment
set -euo pipefail
cd "$(dirname "$0")/.."
for arg in "$@"; do
  case $arg in
    --firmware) export RRR_DEMO_FIRMWARE=build/target/mcu/rrr_mcu_firmware.elf ;;
    *) echo "usage: bash scripts/demo.sh [--firmware]" >&2; exit 2 ;;
  esac
done
bash scripts/build.sh
if [ -n "${RRR_DEMO_FIRMWARE:-}" ] && [ ! -f "$RRR_DEMO_FIRMWARE" ]; then
  echo "demo: --firmware: $RRR_DEMO_FIRMWARE was not built (arm-none-eabi-gcc missing?)" >&2
  exit 1
fi
exec bash scripts/in_netns.sh bash scripts/demo_run.sh
