#!/usr/bin/env bash
# The real programs reading a site file: each refusal is one line naming the file, the key and
# the allowed range, with status 1 (the processes) or 2 (`rrr`, usage), before anything runs;
# the site fills the options not given and the command line wins; a process's ready line names
# the site read; `rrr calibrate kinematics --sim --store` keeps the identified model (and the
# previous one) in the state folder, and `identified` then names it. LCM is memq:// throughout.
# Arguments: RRR RRR_CONTROLLER RRR_VISION RRR_STAGE RRR_SERIAL_BRIDGE MODELS_DIR
set -uo pipefail
rrr=$1 controller=$2 vision=$3 stage=$4 bridge=$5 models=$6
work=$(mktemp -d /tmp/rrr_site_programs_XXXXXX)
trap 'rm -rf "$work"' EXIT
cd "$work"
export RRR_SITE=none  # what the lab PC's /etc/rrr/site.yaml says is no part of this test
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

# refused WANT_STATUS SITE_TEXT EXPECT_SUBSTRING... -- COMMAND...: the command, with --site of a
# file holding SITE_TEXT, exits WANT_STATUS with one line on stderr holding every substring.
refused() {
  local want=$1 text=$2
  shift 2
  local expect=()
  while [ "$1" != "--" ]; do expect+=("$1"); shift; done
  shift
  printf '%s' "$text" > "$work/site.yaml"
  local rc=0
  timeout 20 "$@" > "$work/out" 2> "$work/err" || rc=$?
  local line
  line=$(cat "$work/err")
  echo "[$rc] $(basename "$1"): $line"
  [ "$rc" -eq "$want" ] || fail "$*: status $rc, expected $want"
  [ "$(wc -l < "$work/err")" -eq 1 ] || fail "$*: not one line on stderr"
  [ ! -s "$work/out" ] || fail "$*: something on stdout (it ran): $(cat "$work/out")"
  for e in "${expect[@]}"; do
    grep -qF -- "$e" "$work/err" || fail "$*: stderr does not say '$e'"
  done
}

site=$work/site.yaml
# Every refusal through each kind of program: the processes (status 1) and rrr (status 2).
for p in "$controller" "$vision" "$stage"; do
  refused 1 $'camera:\n  exposure_us: -5\n' "$site: camera.exposure_us: -5 is out of range" "(allowed: a number > 0, us)" \
    -- "$p" --site "$site" --duration 0.1
done
refused 1 $'firmware:\n  baud: 123\n' "$site: firmware.baud: 123 is not a rate" "(allowed: 9600, 19200" \
  -- "$bridge" --site "$site" --socket "$work/none" --duration 0.1
refused 2 $'lcm:\n  url: 239.255.76.67:7667\n' "$site: lcm.url: '239.255.76.67:7667' is not an LCM URL" \
  "(allowed: udpm://" -- "$rrr" --site "$site" stop
refused 2 $'colour: blue\n' "$site: colour: unknown key (allowed: lcm, camera" -- "$rrr" --site "$site" site show
refused 2 $'realtime:\n  vision:\n    cpus: 1\n' "$site: realtime.vision.cpus: unknown key (allowed: cpu, rt_priority" \
  -- "$rrr" --site "$site" site show
refused 1 $'realtime:\n  vision:\n    lock_memory: 3\n' "$site: realtime.vision.lock_memory: '3' is not true or false" \
  -- "$vision" --site "$site" --duration 0.1
refused 1 $'realtime:\n  controller:\n    rt_priority: 100\n' "$site: realtime.controller.rt_priority: 100 is out of range" \
  "(allowed: 0 (SCHED_OTHER) to 99" -- "$controller" --site "$site" --duration 0.1
refused 2 $'camera:\n  frame_rate_hz: fast\n' "$site: camera.frame_rate_hz: 'fast' is not a number" \
  -- "$rrr" --site "$site" site show
refused 2 $'stage:\n  calibration: gone.yaml\n' "$site: stage.calibration: no file '$work/gone.yaml'" \
  "(allowed: stored, or a stage calibration" -- "$rrr" --site "$site" site show
refused 1 $'control:\n  model: my-model.yaml\n' "$site: control.model: no file '$work/my-model.yaml'" \
  -- "$controller" --site "$site" --duration 0.1
refused 2 '' "$work/absent.yaml: cannot read the site file" -- "$rrr" --site "$work/absent.yaml" site show
refused 1 '' "$work/absent.yaml: cannot read the site file" -- "$controller" --site "$work/absent.yaml" --duration 0.1
RRR_SITE=$work/absent.yaml refused 1 '' "$work/absent.yaml: cannot read the site file" -- "$stage" --duration 0.1

# ready PATTERN -- COMMAND...: the process's first stdout line matches PATTERN (extended regex).
ready() {
  local pattern=$1
  shift 2
  local line
  line=$(timeout 20 "$@" 2> "$work/err" | head -1)
  echo "ready: $line"
  grep -Eq -- "$pattern" <<< "$line" || fail "$*: ready line does not match /$pattern/ (stderr: $(cat "$work/err"))"
}

# Precedence: the site's values where the command line says nothing; the command line's where it does.
mkdir -p "$work/lab"
cp "$models/modified-1.yaml" "$work/lab/my-model.yaml"
cat > "$work/lab/site.yaml" << 'EOF'
lcm:
  url: memq://
control:
  model: my-model.yaml
realtime:
  controller: {cpu: -1, rt_priority: 0, lock_memory: false}
  stage: {cpu: -1, rt_priority: 0, lock_memory: false}
state_dir: state
EOF
lab=$work/lab/site.yaml
ready "^rrr-controller ready: lcm memq://, .*, model modified-1 \($work/lab/my-model.yaml\), clock real 1000 us, real-time: SCHED_OTHER, cpu not pinned, no mlockall, site $lab$" \
  -- "$controller" --site "$lab" --duration 0.2
ready "^rrr-controller ready: lcm memq://\?cli, .*, model modified-2, .*, real-time: SCHED_OTHER, cpu not pinned, mlockall (taken|refused \([^)]+\)), site $lab$" \
  -- "$controller" --site "$lab" --duration 0.2 --lcm-url 'memq://?cli' --model modified-2 --lock-memory
ready "^rrr-stage ready: lcm memq://, .*real-time: SCHED_OTHER, cpu not pinned, no mlockall, site $lab$" \
  -- "$stage" --site "$lab" --duration 0.2
RRR_SITE=$lab ready "^rrr-stage ready: lcm memq://, .*, site $lab$" -- "$stage" --duration 0.2
ready "^rrr-stage ready: lcm memq://, .*, site none$" -- "$stage" --duration 0.2 --lcm-url memq:// --no-rt
out=$("$rrr" --site "$lab" site show)
grep -qxF "lcm.url = memq://  (file $lab)" <<< "$out" || fail "site show: lcm.url not from the file: $out"
grep -qxF "firmware.baud = 4000000  (default)" <<< "$out" || fail "site show: firmware.baud not the default: $out"

# The state folder: identified before any calibration says how to make it; two calibrations keep
# the second as identified.yaml and the first as its .prev; identified then is that model.
sed -i 's/model: my-model.yaml/model: identified/' "$lab"
rc=0; "$controller" --site "$lab" --duration 0.1 > /dev/null 2> "$work/err" || rc=$?
[ "$rc" -eq 1 ] || fail "controller with identified and none: status $rc, expected 1"
grep -qF "$lab: control.model: identified: no identified model at $work/lab/state/models/identified.yaml" "$work/err" &&
  grep -qF 'rrr calibrate kinematics --store' "$work/err" || fail "controller: $(cat "$work/err")"
cat "$work/err"
rc=0; echo 1,2,0.01 | "$rrr" --site "$lab" ik > /dev/null 2> "$work/err" || rc=$?
[ "$rc" -eq 2 ] || fail "rrr ik with identified and none: status $rc, expected 2"
cal() {
  "$rrr" --site "$lab" calibrate kinematics --sim --store --start-model "$1" --poses 12 --frames 2 --approach-poses 0 \
    > "$work/cal.out" 2>&1 || fail "calibrate kinematics --store: $(tail -3 "$work/cal.out")"
  grep -F "stored $work/lab/state/models/identified.yaml" "$work/cal.out" || fail "no 'stored' line"
}
cal modified-1
first=$(cat "$work/lab/state/models/identified.yaml")
cal modified-3
[ "$(cat "$work/lab/state/models/identified.yaml.prev")" = "$first" ] || fail "identified.yaml.prev is not the first model"
cmp -s "$work/lab/state/models/identified.yaml" "$work/lab/state/models/identified.yaml.prev" &&
  fail "the second calibration did not replace the first"
ls "$work/lab/state/models" | grep -q partial && fail "a temporary left in the state folder"
ready "^rrr-controller ready: .*, model [^ ]+ \($work/lab/state/models/identified.yaml\), .*, site $lab$" \
  -- "$controller" --site "$lab" --duration 0.2
# The command line's --model identified means the same (here without the site naming it).
ready "model [^ ]+ \($work/lab/state/models/identified.yaml\)" \
  -- "$controller" --site "$lab" --duration 0.2 --model identified

echo "$failures failures"
[ "$failures" -eq 0 ]
