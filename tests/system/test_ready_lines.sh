#!/usr/bin/env bash
# Each process started by hand says on stdout, in one line and within a few seconds, that it is
# ready: the LCM URL, the channels it takes and publishes, what it runs, its clock and each
# real-time setting taken or refused. Nothing else goes to stdout. Run inside scripts/in_netns.sh
# (the default udpm URL, ttl=0).
# Arguments: BIN_DIR (rrr-stage, rrr-vision, rrr-controller, rrr-serial-bridge)
set -euo pipefail
bin=$1
work=$(mktemp -d)
running=  # the process under test (one at a time)
holder=   # the process holding the pseudo-terminal the bridge opens
trap 'kill $running $holder 2>/dev/null || true; rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

# ready NAME STATUS PATTERN -- COMMAND...: starts it, waits up to 5 s for its first line on stdout,
# checks that line against PATTERN (an extended regex), then that the process ended with STATUS and
# nothing more on stdout.
ready() {
  local name=$1 want=$2 pattern=$3
  shift 4
  "$@" > "$work/$name.out" 2> "$work/$name.err" & running=$!
  local waited=0
  until [ -s "$work/$name.out" ] || [ "$waited" -ge 50 ]; do sleep 0.1; waited=$((waited + 1)); done
  local line
  line=$(head -1 "$work/$name.out")
  printf '%-18s after %3d ms: %s\n' "$name" "$((waited * 100))" "$line"
  [ -n "$line" ] || fail "$name: no ready line within 5 s (stderr: $(cat "$work/$name.err"))"
  grep -Eq "$pattern" <<< "$line" || fail "$name: ready line does not match /$pattern/"
  local rc=0
  wait "$running" || rc=$?
  running=
  [ "$rc" -eq "$want" ] || fail "$name: exit status $rc, expected $want: $(cat "$work/$name.err")"
  [ "$(wc -l < "$work/$name.out")" -eq 1 ] || fail "$name: more than the ready line on stdout: $(cat "$work/$name.out")"
}

url='udpm://239\.255\.76\.67:7667\?ttl=0'
rt=', real-time: (SCHED_OTHER|SCHED_FIFO [0-9]+ (taken|refused \([^)]+\))), (cpu not pinned|cpu [0-9]+ (taken|refused \([^)]+\))), (no mlockall|mlockall (taken|refused \([^)]+\))), site none$'

# The controller on the real clock with its real-time defaults: SCHED_FIFO 30, CPU 0, mlockall.
ready rrr-controller 0 "^rrr-controller ready: lcm $url, in RRR_ENCODER RRR_POSE RRR_MOVE RRR_MODEL, out RRR_SERVO RRR_STATUS RRR_PROCESS, model theoretical, clock real 1000 us, real-time: SCHED_FIFO 30 (taken|refused \([^)]+\)), cpu 0 (taken|refused \([^)]+\)), mlockall (taken|refused \([^)]+\)), site none$" \
  -- "$bin/rrr-controller" --duration 1
# A model file: named by its own name and the path given.
ready rrr-controller-file 0 "^rrr-controller ready: .*, model [^ ]+ \(.*modified-1\.yaml\), clock real 500 us, real-time: SCHED_OTHER, cpu not pinned, no mlockall, site none$" \
  -- "$bin/rrr-controller" --duration 1 --no-rt --period-us 500 --model "$(dirname "$0")/../../common/models/modified-1.yaml"
ready rrr-stage 0 "^rrr-stage ready: lcm $url, in RRR_SERVO, out RRR_ENCODER RRR_SIM_TRUTH RRR_SIM_SCENE RRR_PROCESS, camera every 33333 us, boot id [0-9]+, clock real 1000 us$rt" \
  -- "$bin/rrr-stage" --duration 1 --no-rt
# In lockstep: the clock's channels too; with no clock master it ends after --idle-timeout-ms,
# with status 1.
ready rrr-vision 1 "^rrr-vision ready: lcm $url, in RRR_SIM_SCENE RRR_SIM_TICK, out RRR_POSE RRR_VISION_STATUS RRR_VISION_PREVIEW RRR_PROCESS RRR_SIM_ACK, source synthetic, vector code [A-Z0-9_]+, clock lockstep, real-time: SCHED_OTHER, cpu not pinned, no mlockall, site none$" \
  -- "$bin/rrr-vision" --lockstep --idle-timeout-ms 1000
# A CPU that does not exist: refused, and said so on the line as in the warning.
python3 -c 'import os, pty, time; m, s = pty.openpty(); print(os.ttyname(s), flush=True); time.sleep(20)' > "$work/pty" &
holder=$!
for _ in $(seq 50); do [ -s "$work/pty" ] && break; sleep 0.1; done
ready rrr-serial-bridge 0 "^rrr-serial-bridge ready: lcm $url, in RRR_ENCODER RRR_POSE RRR_MOVE RRR_MODEL, out RRR_SERVO RRR_STATUS RRR_BRIDGE_STATUS RRR_PROCESS, device $(cat "$work/pty") at 4000000 baud, clock real 1000 us, real-time: SCHED_OTHER, cpu 4096 refused \([^)]+\), no mlockall, site none$" \
  -- "$bin/rrr-serial-bridge" --device "$(cat "$work/pty")" --duration 1 --cpu 4096
grep -q "cannot pin to CPU 4096" "$work/rrr-serial-bridge.err" || fail "rrr-serial-bridge: no warning for CPU 4096"

[ "$failures" -eq 0 ] || exit 1
echo "ok: each of the four processes printed one ready line naming its channels"
