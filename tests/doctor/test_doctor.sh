#!/usr/bin/env bash
# rrr doctor against a healthy simulated system (rrr-stage, rrr-controller, rrr-vision on the
# synthetic camera, all reading one site file, in this private network namespace:
# scripts/in_netns.sh) and against each fault it names: each run's FAIL (or warn) line and its
# exit status.
# Arguments: RRR RRR_STAGE RRR_CONTROLLER RRR_VISION FAKE_PROCESS UNITS_DIR
# DOCTOR_ONLY=site: only the runs on the site's faults (the twin, with a doctor that ignores
# --site, runs those and must fail).
set -euo pipefail
rrr=$1 stage=$2 controller=$3 vision=$4 fake=$5 units=$6
# shellcheck source=../support/proc_test.sh
source "$(dirname "$0")/../support/proc_test.sh"
models="$(dirname "$0")/../../common/models"
check_failed=16  # host/cli/exit_codes.hpp: ExitCode::check_failed
export RRR_SITE=none  # nothing of this machine's /etc/rrr/site.yaml: each run names its site
t0=$(date +%s.%N)

# doctor NAME WANT_STATUS ARGS...: runs ARGS (rrr doctor, or a command that runs it), its report
# in $work/NAME.out; a failure unless it exits WANT_STATUS.
doctor() {
  local name=$1 want=$2
  shift 2
  local rc=0
  "$@" > "$work/$name.out" 2> "$work/$name.err" || rc=$?
  echo "--- $name (exit $rc)"
  cat "$work/$name.out"
  [ "$rc" -eq "$want" ] || failure "$name: exit status $rc, expected $want ($(cat "$work/$name.err"))"
}
# re TEXT: TEXT as an extended regular expression that matches only itself.
re() { sed 's#[]^$*+?(){}|.[]#\\&#g' <<< "$1"; }
# has NAME REGEX: the report has a line matching REGEX.
has() { grep -Eq "$2" "$work/$1.out" || failure "$1: no line /$2/"; }
# fails_only NAME CHECK...: the report's FAIL lines are those of these checks, each once.
fails_only() {
  local name=$1 c
  shift
  for c in "$@"; do has "$name" "^FAIL  $c: "; done
  [ "$(grep -c '^FAIL' "$work/$name.out")" -eq $# ] || failure "$name: FAIL lines other than those of: $*"
}
# site NAME [LINES...]: writes $work/NAME.yaml, the healthy site with LINES in place of the
# sections they name (a line "camera:" replaces the healthy camera section).
site() {
  local name=$1
  shift
  local extra
  extra=$(printf '%s\n' "$@")
  python3 - "$work/$name.yaml" "$extra" "$base_site" << 'EOF'
import sys
out, extra, base = sys.argv[1], sys.argv[2], sys.argv[3]
def sections(text):
    s, key = {}, None
    for line in text.splitlines():
        if line and not line.startswith(" "):
            key = line.split(":")[0]
            s[key] = []
        if key is not None and line:
            s[key].append(line)
    return s
b, e = sections(base), sections(extra)
b.update(e)
open(out, "w").write("".join("\n".join(v) + "\n" for v in b.values()))
EOF
}

"$rrr" render --pose 0,0,0 --out "$work/frame.png" > /dev/null 2>&1
camera_file=$work/frame-camera.yaml stage_file=$work/frame-stage.yaml  # what render writes beside its frame
mkdir -p "$work/state"
base_site="lcm:
  url: udpm://239.255.76.67:7667?ttl=0
camera:
  source: synthetic
  calibration: $camera_file
stage:
  calibration: $stage_file
control:
  model: modified-1
state_dir: $work/state"
site healthy
healthy_site=$work/healthy.yaml

spawn stage.log "$stage" --site "$healthy_site" --no-rt
spawn controller.log "$controller" --site "$healthy_site" --no-rt
spawn vision.log "$vision" --site "$healthy_site" --no-rt
sleep 2
check_alive

if [ "${DOCTOR_ONLY:-}" != site ]; then
  # 1. Healthy: every line ok (the first says the version), exit 0; what it checks is the site's.
  doctor healthy 0 "$rrr" --site "$healthy_site" doctor --listen-s 2 --units-dir "$units"
  own_version=$(head -1 "$work/healthy.out" | cut -d' ' -f3)
  [ "$(head -1 "$work/healthy.out")" = "rrr doctor $("$rrr" --version | awk '{print $NF}')" ] ||
    failure "healthy: the first line is not rrr doctor and rrr --version's version"
  if tail -n +2 "$work/healthy.out" | grep -Ev '^ok    '; then failure "healthy: a line that is not ok (above)"; fi
  has healthy "^ok    site file: $healthy_site loads$"
  has healthy "^ok    camera file: $camera_file parses"
  has healthy "^ok    stage file: $stage_file parses"
  has healthy '^ok    control model: modified-1 loads'
  has healthy '^ok    multicast route: 239\.255\.76\.67 goes out on lo$'
  for c in 'socket buffers' 'real-time limits here' 'real-time limits of rrr-controller.service' clocks; do
    has healthy "^ok    $c: "
  done
  for p in rrr-vision rrr-controller rrr-stage; do
    has healthy "^ok    $p: $(re "$own_version"), pid [0-9]+ on [^ ,]+, heartbeat [0-9.]+ (us|ms|s) ago, clock [-+][0-9.]+ (us|ms|s) from this host's; "
  done
  has healthy '^ok    clocks: .* against rrr-controller \(the gate refuses poses beyond 70\.0 ms'
fi

# 2. The site's faults. A bad key: the loader's own refusal, and the rest checked on the defaults.
site bad_key 'camera:' '  source: synthetic' '  exposur_us: 100'
doctor bad_key $check_failed "$rrr" --site "$work/bad_key.yaml" doctor --listen-s 0.5 --units-dir "$units"
has bad_key "^FAIL  site file: $work/bad_key\.yaml: camera\.exposur_us: unknown key \(allowed: source, exposure_us, gain, frame_rate_hz, calibration, preview_hz\); the checks below use the built-in defaults$"
fails_only bad_key 'site file'
has bad_key '^  -> fix that key'
# A calibration file the site names that is not there: the loader refuses it too.
site missing_file 'stage:' "  calibration: $work/no-such-stage.yaml"
doctor missing_file $check_failed "$rrr" --site "$work/missing_file.yaml" doctor --listen-s 0.5 --units-dir "$units"
has missing_file "^FAIL  site file: $work/missing_file\.yaml: stage\.calibration: no file '$work/no-such-stage\.yaml'"
fails_only missing_file 'site file'
# Files the site names that are there but do not parse, or are not yet stored: the state folder's
# camera file (`stored`) and the identified model; a model file with a bad key.
sed 's/^\([a-z_]*\):/\1_typo:/' "$models/modified-1.yaml" > "$work/bad-model.yaml"
site bad_files 'camera:' '  source: synthetic' '  calibration: stored' 'control:' "  model: $work/bad-model.yaml"
doctor bad_files $check_failed "$rrr" --site "$work/bad_files.yaml" doctor --listen-s 0.5 --units-dir "$units"
has bad_files "^FAIL  camera file: .*$work/state/calibration/camera\.yaml"
has bad_files "^FAIL  control model: .*bad-model\.yaml"
has bad_files "^ok    stage file: $stage_file parses"
fails_only bad_files 'camera file' 'control model'
site identified 'control:' '  model: identified'
doctor not_identified $check_failed "$rrr" --site "$work/identified.yaml" doctor --listen-s 0.5 --units-dir "$units"
has not_identified "^FAIL  control model: identified: no identified model at $work/state/models/identified\.yaml$"
has not_identified '^  -> identify it: rrr calibrate kinematics --store'
fails_only not_identified 'control model'
mkdir -p "$work/state/models"
cp "$models/modified-1.yaml" "$work/state/models/identified.yaml"
doctor identified 0 "$rrr" --site "$work/identified.yaml" doctor --listen-s 0.5 --units-dir "$units"
has identified "^ok    control model: identified: $work/state/models/identified\.yaml loads"
# The command line wins over the site: --model given, the site's bad model is not checked.
doctor model_given 0 "$rrr" --site "$work/identified.yaml" doctor --model theoretical --listen-s 0.5 --units-dir "$units"
has model_given '^ok    control model: theoretical loads'
[ "${DOCTOR_ONLY:-}" = site ] && finish doctor_site_faults && exit 0

# 3. The serial line the site names: no such device, and one that is there but silent (a
# pseudo-terminal nobody writes to), at the site's baud.
site no_serial 'firmware:' '  device: /dev/rrr-no-such-tty'
doctor no_serial $check_failed "$rrr" --site "$work/no_serial.yaml" doctor --listen-s 0.5 --expect rrr-stage
has no_serial '^FAIL  serial device: /dev/rrr-no-such-tty does not exist'
python3 -c 'import os, pty, time; m, s = pty.openpty(); print(os.ttyname(s), flush=True); time.sleep(30)' > "$work/pty" &
pids+=($!)
for _ in $(seq 50); do [ -s "$work/pty" ] && break; sleep 0.1; done
site silent_serial 'firmware:' "  device: $(cat "$work/pty")" '  baud: 115200'
doctor silent_serial $check_failed "$rrr" --site "$work/silent_serial.yaml" doctor --listen-s 0.5 --expect rrr-stage
has silent_serial '^FAIL  serial device: /dev/pts/[0-9]+ opens at 115200 baud, but no frame came'
fails_only silent_serial 'serial device'

# 4. An Aravis camera id that does not answer (the site's camera.source).
site no_camera 'camera:' '  source: aravis:RRR-NoSuchCamera'
doctor no_camera $check_failed "$rrr" --site "$work/no_camera.yaml" doctor --listen-s 0.5 --expect rrr-stage
has no_camera '^FAIL  camera: aravis:RRR-NoSuchCamera does not answer'
fails_only no_camera camera

# 5. Real-time limits of 0 (and no CAP_SYS_NICE, CAP_IPC_LOCK: root would not need the limits),
# with the controller's priority the site's; and that priority above what its unit grants.
site rt 'realtime:' '  controller:' '    rt_priority: 35'
doctor no_rt $check_failed prlimit --rtprio=0 --memlock=65536 \
  setpriv --bounding-set=-sys_nice,-ipc_lock --inh-caps=-sys_nice,-ipc_lock \
  "$rrr" --site "$work/rt.yaml" doctor --listen-s 0.5 --units-dir "$work/no-units"
has no_rt '^FAIL  real-time limits here: RLIMIT_RTPRIO 0, RLIMIT_MEMLOCK 64 KiB: .*rrr-controller needs SCHED_FIFO 35 and unlimited memlock'
fails_only no_rt 'real-time limits here'
doctor unit_short $check_failed "$rrr" --site "$work/rt.yaml" doctor --listen-s 0.5 --units-dir "$units"
has unit_short '^FAIL  real-time limits of rrr-controller\.service: LimitRTPRIO 30, .*; rrr-controller runs SCHED_FIFO 35'
fails_only unit_short 'real-time limits of rrr-controller\.service'

# 6. A stand-in for the vision service on a bus of its own (another port, given on the command
# line over the site's): another version (warn), no heartbeat (warn), a clock 200 ms behind (FAIL).
fake_url='udpm://239.255.76.67:7668?ttl=0'
own_version=$("$rrr" --version | awk '{print $NF}')
spawn fake_version.log "$fake" "$fake_url" 0.0.0-other 0 6
doctor other_version 0 "$rrr" --site "$healthy_site" doctor --lcm-url "$fake_url" --listen-s 1 --expect rrr-vision
has other_version '^warn  rrr-vision: 0\.0\.0-other, pid [0-9]+ on fake, .* \(this rrr is [^)]+\)'
stop "$spawned"
spawn fake_none.log "$fake" "$fake_url" none 0 6
doctor no_heartbeat 0 "$rrr" --site "$healthy_site" doctor --lcm-url "$fake_url" --listen-s 1 --expect rrr-vision
has no_heartbeat '^warn  rrr-vision: no heartbeat on RRR_PROCESS; RRR_VISION_STATUS '
stop "$spawned"
spawn fake_clock.log "$fake" "$fake_url" "$own_version" -200 6
doctor stale_clock $check_failed "$rrr" --site "$healthy_site" doctor --lcm-url "$fake_url" --listen-s 1 --expect rrr-vision
has stale_clock '^ok    rrr-vision: .*, clock -2[0-9][0-9]\.[0-9] ms from this host'
has stale_clock '^FAIL  clocks: rrr-vision -2[0-9][0-9]\.[0-9] ms against this host'
fails_only stale_clock clocks
stop "$spawned"

# 7. No multicast route: a namespace of its own with lo up and no route.
doctor no_route $check_failed unshare -n sh -c 'ip link set lo up && exec "$@"' doctor \
  "$rrr" --site "$healthy_site" doctor --listen-s 0.5 --units-dir "$units"
has no_route '^FAIL  multicast route: no route to 239\.255\.76\.67 \(Network is unreachable\)'

# 8. A process not running: the vision service stopped.
kill "${pids[2]}"
wait "${pids[2]}" 2> /dev/null || true
doctor vision_stopped $check_failed "$rrr" --site "$healthy_site" doctor --listen-s 1.5 --units-dir "$units"
has vision_stopped '^FAIL  rrr-vision: not on the bus'
has vision_stopped '^ok    rrr-controller: '
fails_only vision_stopped rrr-vision

echo "doctor runs took $(elapsed "$t0") s"
finish doctor
