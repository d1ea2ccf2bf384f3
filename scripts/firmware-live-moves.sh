#!/usr/bin/env bash
# Live moves with the controller firmware under QEMU as the controller, on the real clock: the
# three processes (rrr-controller --firmware) in a private network namespace of their own, then
# N moves with `rrr move` over the paper's points (fuzzy-PI, control model modified-1), each
# with its exit status, adjustments and error, and a summary line; the bridge's status (its
# worst encoder gap) at the end. Under QEMU the emulated CPU misses servo ticks and its UART
# stalls, so this measures how the firmware rides that out (docs/core-and-firmware.md, "The
# firmware as the controller"). Exit 0 if every move converged, 1 otherwise.
#   usage: scripts/firmware-live-moves.sh [N]   (default 12; build dir $RRR_BUILD, default build)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
n=${1:-12}
build=${RRR_BUILD:-$root/build}
bin=$build/host/apps
rrr=$build/host/cli/rrr
elf=$build/target/mcu/rrr_mcu_firmware.elf
for f in "$bin/rrr-stage" "$bin/rrr-vision" "$bin/rrr-controller" "$rrr" "$elf"; do
  [ -e "$f" ] || { echo "firmware-live-moves.sh: no $f (build it, or set RRR_BUILD)" >&2; exit 2; }
done
if [ -z "${RRR_IN_NETNS:-}" ]; then
  RRR_IN_NETNS=1 exec "$root/scripts/in_netns.sh" "$0" "$@"
fi
url='udpm://239.255.76.67:7667?ttl=0'
work=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
"$bin/rrr-stage" --lcm-url "$url" > "$work/stage.log" 2>&1 & pids+=($!)
"$bin/rrr-vision" --lcm-url "$url" > "$work/vision.log" 2>&1 & pids+=($!)
"$bin/rrr-controller" --lcm-url "$url" --firmware "$elf" > "$work/controller.log" 2>&1 & pids+=($!)
sleep 2
points=("30 60" "-60 -30" "60 -60" "-30 30" "0 60" "60 0" "-60 60" "30 -30" "-30 -60" "60 30" "0 -30" "-60 0")
converged=0
for ((k = 0; k < n; ++k)); do
  p=${points[$((k % ${#points[@]}))]}
  t0=$(date +%s.%N)
  # shellcheck disable=SC2086
  rc=0; "$rrr" move $p 0 --model modified-1 --lcm-url "$url" --timeout 60 > "$work/move.out" 2> "$work/move.err" || rc=$?
  t1=$(date +%s.%N)
  adj=$(grep '^adjustments,' "$work/move.out" | cut -d, -f2 || true)
  reason=$(grep '^reason,' "$work/move.out" | cut -d, -f2 || true)
  [ "$rc" -eq 0 ] && converged=$((converged + 1))
  printf 'move %2d/%d to (%s): exit %2d, %s, %s adjustments, %.1f s\n' "$((k + 1))" "$n" "$p" "$rc" \
    "${reason:-$(tr '\r' '\n' < "$work/move.err" | grep -v '^ *$' | tail -1)}" "${adj:--}" \
    "$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')"
done
echo "firmware live moves: $converged of $n converged"
tail -n 3 "$work/controller.log" | sed 's/^/controller: /'
[ "$converged" -eq "$n" ]
