#!/usr/bin/env bash
# rrr doctor against a healthy simulated system (rrr-stage, rrr-controller, rrr-vision on the
# synthetic camera, in this private network namespace: scripts/in_netns.sh) and against each
# fault it names: each run's FAIL (or warn) line and its exit status.
# Arguments: RRR RRR_STAGE RRR_CONTROLLER RRR_VISION FAKE_PROCESS UNITS_DIR
set -euo pipefail
rrr=$1 stage=$2 controller=$3 vision=$4 fake=$5 units=$6
# shellcheck source=../support/proc_test.sh
source "$(dirname "$0")/../support/proc_test.sh"
models="$(dirname "$0")/../../common/models"
check_failed=16  # host/cli/exit_codes.hpp: ExitCode::check_failed

# doctor NAME WANT_STATUS ARGS...: runs rrr doctor (or the command after --cmd PREFIX), its
# report in $work/NAME.out; a failure unless it exits WANT_STATUS.
doctor() {
  local name=$1 want=$2
  shift 2
  local rc=0
  "$@" > "$work/$name.out" 2> "$work/$name.err" || rc=$?
  echo "--- $name (exit $rc)"
  cat "$work/$name.out"
  [ "$rc" -eq "$want" ] || failure "$name: exit status $rc, expected $want ($(cat "$work/$name.err"))"
}
# has NAME REGEX: the report has a line matching REGEX.
has() { grep -Eq "$2" "$work/$1.out" || failure "$1: no line /$2/"; }

"$rrr" render --pose 0,0,0 --out "$work/frame.png" > /dev/null 2>&1
camera_file=$(ls "$work"/*camera*.yaml | head -1)
stage_file=$(ls "$work"/*stage*.yaml | head -1)
site=(--camera synthetic --camera-file "$camera_file" --stage-file "$stage_file" --model modified-1)

spawn stage.log "$stage" --no-rt
spawn controller.log "$controller" --no-rt
spawn vision.log "$vision" --no-rt
sleep 2
check_alive

# 1. Healthy: every line ok (the first says the version), exit 0.
doctor healthy 0 "$rrr" doctor "${site[@]}" --listen-s 2 --units-dir "$units"
head -1 "$work/healthy.out" | grep -Eq '^rrr doctor [0-9]' || failure "healthy: the first line is not the version"
if tail -n +2 "$work/healthy.out" | grep -Ev '^ok    '; then failure "healthy: a line that is not ok (above)"; fi
has healthy '^ok    multicast route: 239\.255\.76\.67 goes out on lo$'
for c in 'camera file' 'stage file' 'control model' 'multicast route' 'socket buffers' 'real-time limits here' \
         'real-time limits of rrr-controller.service' rrr-vision rrr-controller rrr-stage clocks; do
  has healthy "^ok    $c: "
done

# 2. A model file with a bad key, and a missing calibration file.
sed 's/^\([a-z_]*\):/\1_typo:/' "$models/modified-1.yaml" > "$work/bad-model.yaml"
doctor bad_files $check_failed "$rrr" doctor --camera synthetic --camera-file "$camera_file" \
  --stage-file "$work/missing-stage.yaml" --model "$work/bad-model.yaml" --listen-s 0.5 --units-dir "$units"
has bad_files '^FAIL  stage file: .*missing-stage\.yaml'
has bad_files '^FAIL  control model: .*bad-model\.yaml'
has bad_files '^  -> '

# 3. No serial device, and one that is there but silent (a pseudo-terminal nobody writes to).
doctor no_serial $check_failed "$rrr" doctor --serial-device /dev/rrr-no-such-tty --listen-s 0.5 --expect rrr-stage
has no_serial '^FAIL  serial device: /dev/rrr-no-such-tty does not exist'
python3 -c 'import os, pty, time; m, s = pty.openpty(); print(os.ttyname(s), flush=True); time.sleep(20)' > "$work/pty" &
pids+=($!)
for _ in $(seq 50); do [ -s "$work/pty" ] && break; sleep 0.1; done
doctor silent_serial $check_failed "$rrr" doctor --serial-device "$(cat "$work/pty")" --listen-s 0.5 --expect rrr-stage
has silent_serial '^FAIL  serial device: /dev/pts/[0-9]+ opens at 4000000 baud, but no frame came'

# 4. An Aravis camera id that does not answer.
doctor no_camera $check_failed "$rrr" doctor --camera aravis:RRR-NoSuchCamera --listen-s 0.5 --expect rrr-stage
has no_camera '^FAIL  camera: aravis:RRR-NoSuchCamera does not answer'

# 5. Real-time limits of 0 (and no CAP_SYS_NICE, CAP_IPC_LOCK: root would not need the limits).
doctor no_rt $check_failed prlimit --rtprio=0 --memlock=65536 \
  setpriv --bounding-set=-sys_nice,-ipc_lock --inh-caps=-sys_nice,-ipc_lock \
  "$rrr" doctor --listen-s 0.5 --expect rrr-stage
has no_rt '^FAIL  real-time limits here: RLIMIT_RTPRIO 0, RLIMIT_MEMLOCK 64 KiB: rrr-stage needs SCHED_FIFO 20 and unlimited memlock'

# 6. A process with another version, and one whose clock is 200 ms behind: a stand-in for the
# vision service on a bus of its own (another port), beside nothing else.
fake_url='udpm://239.255.76.67:7668?ttl=0'
spawn fake_version.log "$fake" "$fake_url" 0.0.0-other 0 6
doctor other_version 0 "$rrr" doctor --lcm-url "$fake_url" --listen-s 1 --expect rrr-vision
has other_version '^warn  rrr-vision: 0\.0\.0-other, .* \(this rrr is [^)]+\)'
stop "$spawned"
own_version=$(head -1 "$work/healthy.out" | cut -d' ' -f3)
spawn fake_clock.log "$fake" "$fake_url" "$own_version" -200 6
doctor stale_clock $check_failed "$rrr" doctor --lcm-url "$fake_url" --listen-s 1 --expect rrr-vision
has stale_clock '^ok    rrr-vision: '
has stale_clock '^FAIL  clocks: rrr-vision -2[0-9][0-9]\.[0-9] ms against this host'
stop "$spawned"

# 7. No multicast route: a namespace of its own with lo up and no route.
doctor no_route $check_failed unshare -n sh -c 'ip link set lo up && exec "$@"' doctor \
  "$rrr" doctor --listen-s 0.5 --expect rrr-stage
has no_route '^FAIL  multicast route: no route to 239\.255\.76\.67 \(Network is unreachable\)'

# 8. A process not running: the vision service stopped.
kill "${pids[2]}"
wait "${pids[2]}" 2> /dev/null || true
doctor vision_stopped $check_failed "$rrr" doctor --camera synthetic --listen-s 1.5 --units-dir "$units"
has vision_stopped '^FAIL  rrr-vision: not on the bus'
has vision_stopped '^ok    rrr-controller: '

finish doctor
