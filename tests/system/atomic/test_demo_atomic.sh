#!/usr/bin/env bash
# scripts/demo_run.sh writes its records atomically. A complete demo (a short experiment), then
# a second one into the same directory killed with SIGKILL, every process of it at once,
# after its first move: the first demo's logs and experiment must be byte-identical, the second
# one's logs present only as *.partial, and OUT/PARTIAL must name the steps still missing.
# Arguments: REPO_DIR BUILD_DIR. Runs its own private network namespace (in_netns.sh).
set -euo pipefail
export LC_ALL=C
repo=$1 build=$2
# shellcheck source=../../support/proc_test.sh
source "$(dirname "$0")/../../support/proc_test.sh"
out=$work/out
pgid=  # the demo being killed, every process of it: SIGKILL at exit too
kill_demo() { [ -z "$pgid" ] || kill -9 -- "-$pgid" 2>/dev/null || true; }
proc_test_exit_hooks+=(kill_demo)
fail() { echo "FAIL: $*"; (cd "$out" && ls -laR) 2>/dev/null || true; exit 1; }
export RRR_OUT=$out RRR_BUILD=$build RRR_DEMO_EXPERIMENT="--controller fuzzy-pi --model theoretical" RRR_DEMO_SELF_CALIBRATION=0
logs="lcm.lcmlog moves.txt rrr-controller.log rrr-stage.log rrr-vision.log"

echo "== 1. complete demo"
bash "$repo/scripts/in_netns.sh" bash "$repo/scripts/demo_run.sh" >"$work/demo1.out" 2>&1 ||
  { tail -30 "$work/demo1.out"; fail "the first demo failed"; }
[ ! -e "$out/PARTIAL" ] || fail "OUT/PARTIAL left after a complete demo"
[ "$(ls "$out/logs" | tr '\n' ' ')" = "$logs " ] || fail "logs after demo 1: $(ls "$out/logs" | tr '\n' ' ')"
[ -s "$out/logs/lcm.lcmlog" ] || fail "empty lcm.lcmlog"
[ "$(grep -c '^result,' "$out/logs/moves.txt")" = 3 ] || fail "moves.txt does not hold three results"
[ -s "$out/experiment/results.csv" ] && [ ! -e "$out/experiment/PARTIAL" ] || fail "no complete experiment"
(cd "$out" && sha256sum -- logs/* experiment/*) >"$work/demo1.sum"

echo "== 2. demo killed after its first move"
setsid bash "$repo/scripts/in_netns.sh" bash "$repo/scripts/demo_run.sh" >"$work/demo2.out" 2>&1 &
pid=$!
pgid=$(ps -o pgid= "$pid" | tr -d ' ')
for t in $(seq 1200); do
  grep -q '^result,' "$out/logs/moves.txt.partial" 2>/dev/null && break
  kill -0 "$pid" 2>/dev/null || { tail -30 "$work/demo2.out"; fail "demo 2 ended before its first move"; }
  sleep 0.05
done
grep -q '^result,' "$out/logs/moves.txt.partial" || fail "no move finished in demo 2 within 60 s"
kill -9 -- "-$pgid"; wait "$pid" 2>/dev/null || true; pgid=
(cd "$out" && sha256sum --quiet -c "$work/demo1.sum") || fail "the killed demo changed the first demo's records"
for f in $logs; do [ -f "$out/logs/$f.partial" ] || fail "no $f.partial from the killed demo"; done
[ -f "$out/PARTIAL" ] || fail "the killed demo left no OUT/PARTIAL"
grep -q '^state,running' "$out/PARTIAL" && grep -q '^missing,live moves.*experiment' "$out/PARTIAL" ||
  fail "OUT/PARTIAL does not name the missing steps: $(cat "$out/PARTIAL")"
for f in workspace.png workspace.csv; do [ -s "$out/$f" ] || fail "no whole $f"; done
[ -z "$(ls -A "$out" | grep '^workspace.*partial')" ] || fail "a workspace temporary was left"
echo "atomic demo records: passed"
