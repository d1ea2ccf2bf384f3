#!/usr/bin/env bash
# lcm-logger records a short real-clock run of the three processes and a move; lcm-logplayer
# replays the log while a second logger records the replay; every event of both logs decodes
# with the generated Java classes (what lcm-spy relies on). Run inside in_netns.sh.
# Arguments: BIN_DIR (rrr-stage, rrr-vision, rrr-controller), rrr, TYPES_JAR, LCM_JAR, DECODER_DIR
set -euo pipefail
bin=$1 rrr=$2 jar=$3 lcmjar=$4 classes=$5
url='udpm://239.255.76.67:7667?ttl=0'
# shellcheck source=../support/proc_test.sh
source "$(dirname "$0")/../support/proc_test.sh"

spawn logger.log lcm-logger --lcm-url="$url" -f "$work/run.lcmlog"
logger=$spawned
"$bin/rrr-stage" --lcm-url "$url" --duration 8 & pids+=($!)
"$bin/rrr-vision" --lcm-url "$url" --duration 8 & pids+=($!)
"$bin/rrr-controller" --lcm-url "$url" --duration 8 & pids+=($!)
sleep 1
"$rrr" move 30 60 0 --model modified-1 --lcm-url "$url" --timeout 6 > "$work/move.txt"
grep -q '^result,converged' "$work/move.txt" || { cat "$work/move.txt"; fail "move did not converge"; }
sleep 0.5
stop "$logger"
for p in "${pids[@]:1}"; do wait "$p" 2>/dev/null || true; done
pids=()

java -cp "$lcmjar:$jar:$classes" DecodeLog "$jar" "$work/run.lcmlog" | tee "$work/decoded.txt"
for ch in RRR_POSE RRR_MOVE RRR_STATUS RRR_SERVO RRR_ENCODER RRR_MODEL RRR_SIM_TRUTH RRR_SIM_SCENE RRR_VISION_STATUS RRR_VISION_PREVIEW; do
  grep -q "^$ch " "$work/decoded.txt" || fail "no $ch events in the log"
done

spawn replay_logger.log lcm-logger --lcm-url="$url" -f "$work/replay.lcmlog"
sleep 0.3
lcm-logplayer --lcm-url="$url" --speed=1 "$work/run.lcmlog"
sleep 0.5
stop "$spawned"
pids=()
java -cp "$lcmjar:$jar:$classes" DecodeLog "$jar" "$work/replay.lcmlog" | tail -1
orig=$(tail -1 "$work/decoded.txt" | cut -d' ' -f1)
again=$(java -cp "$lcmjar:$jar:$classes" DecodeLog "$jar" "$work/replay.lcmlog" | tail -1 | cut -d' ' -f1)
echo "recorded $orig events, replay recorded $again"
# UDP on loopback can drop under load: the replay must bring back nearly all of it.
[ "$again" -ge $((orig * 95 / 100)) ] || fail "replay lost more than 5 % of the events"
echo "lcm log test: passed"
