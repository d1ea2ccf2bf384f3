#!/usr/bin/env bash
# The controller on one host, the drives, the camera and the host tool on another: two network
# namespaces ("ctl": rrr-controller; "stg": rrr-stage, rrr-vision, rrr move and a latency
# recorder) joined by a veth pair with addresses that exist only there (10.231.0.1/30,
# 10.231.0.2/30), LCM udpm with ttl=1 and the multicast route on each veth end, as on one subnet.
# Run inside scripts/in_netns.sh: the two namespaces are made inside that private one, and the
# test checks that it holds nothing but lo once the veth ends are moved, that each inner one holds
# only lo and its veth end and has no route but the link's and multicast's, and that none of the
# three is the namespace the test was started from. Both namespaces share one kernel, hence one
# wall clock, so the controller's stamps and the camera's compare.
#
# Moves the stage to four points with `rrr move` on the real clock (each must exit 0), then prints
# the latency from a frame's capture to the first setpoint that uses it, as stamped by the
# controller and as received on the drives' side, the link's one-way time, and what crossed it.
# Arguments: BIN_DIR (rrr-stage, rrr-vision, rrr-controller), RRR, RECORDER
set -euo pipefail
bin=$1 rrr=$2 recorder=$3
url='udpm://239.255.76.67:7667?ttl=1'
ctl_if=rrr-ctl0 stg_if=rrr-stg0
ctl_ip=10.231.0.1/30 stg_ip=10.231.0.2/30
# Everything started here dies with this script: each process is started with a parent-death
# signal (setpriv --pdeathsig), so even a killed test leaves no namespace held open; on an
# ordinary exit proc_test's trap stops the processes (${pids[@]}), then netns_pair's hook the
# holders (their namespaces and the veth pair go with them).
# shellcheck source=../support/proc_test.sh
source "$(dirname "$0")/../support/proc_test.sh"
# shellcheck source=../../scripts/netns_pair.sh
source "$(dirname "$0")/../../scripts/netns_pair.sh"
t_start=$(date +%s.%N)

# The two hosts, and the checks that nothing can leave: the outer namespace has only lo; each
# inner one lo and its veth end, and routes to the link and to multicast on it, no default route
# (scripts/netns_pair.sh).
netns_pair ctl "$ctl_if" "$ctl_ip" stg "$stg_if" "$stg_ip" 1500 1
echo "namespaces: outer $outer (only lo), ctl $(readlink "/proc/$ctl/ns/net") ($ctl_if $ctl_ip)," \
     "stg $(readlink "/proc/$stg/ns/net") ($stg_if $stg_ip); LCM $url"

# Rx/tx packets and bytes of a veth end over SECONDS, from inside its namespace.
counters_line() {
  "in_$1" ip -s link show "$2" | awk -v t="$3" '
    /RX:/ { getline; rxb = $1; rxp = $2 } /TX:/ { getline; txb = $1; txp = $2 }
    END { printf "rx %d packets %d bytes, tx %d packets %d bytes in %.1f s (tx %.0f packets/s, %.0f kB/s)\n",
                 rxp, rxb, txp, txb, t, txp / t, txb / t / 1000 }'
}

# setpriv --pdeathsig: a process outlives neither this script nor its namespace's holder.
start() { # NS LOG CMD...: starts CMD in that namespace, in the background
  local ns=$1 log=$2
  shift 2
  spawn "$log" nsenter -t "${!ns}" -n setpriv --pdeathsig TERM "$@"  # one process: each execs the next
}
start ctl controller.log "$bin/rrr-controller" --lcm-url "$url"
start stg stage.log "$bin/rrr-stage" --lcm-url "$url"
start stg vision.log "$bin/rrr-vision" --lcm-url "$url"
start stg recorder.txt "$recorder" --lcm-url "$url"
recorder_pid=$spawned
t_procs=$(date +%s.%N)
sleep 1

moves=("30 60 0" "60 -60 0" "-30 0 0.05" "0 0 0")
for target in "${moves[@]}"; do
  rc=0 t0=$(date +%s.%N)
  # shellcheck disable=SC2086
  in_stg "$rrr" move $target --model modified-1 --lcm-url "$url" --timeout 20 \
    > "$work/move.out" 2> "$work/move.err" || rc=$?
  printf 'rrr move %-12s exit %d  %4.1f s  %s\n' "$target" "$rc" "$(elapsed "$t0")" \
    "$(grep -E '^(adjustments|measured_error_x_um|measured_error_y_um),' "$work/move.out" | tr '\n' ' ')"
  if [ "$rc" -ne 0 ]; then
    failure "rrr move $target exited $rc:"; tr '\r' '\n' < "$work/move.err" | tail -3
  fi
done
sleep 0.5
kill "$recorder_pid"; wait "$recorder_pid" || fail "the recorder saw no setpoint on the drives' side"
check_alive "$recorder_pid"
t_link=$(elapsed "$t_procs")
echo "link $ctl_if (controller side): $(counters_line ctl "$ctl_if" "$t_link")"
echo "link $stg_if (drives side):     $(counters_line stg "$stg_if" "$t_link")"
sed 's/^/recorder: /' "$work/recorder.txt"
value() { awk -F, -v k="$1" '$1 == k { print $2 }' "$work/recorder.txt"; }

# What the figures must show. A capture stamp cannot follow its setpoint, nor a setpoint arrive
# before it was stamped: the two hosts share one clock here, so either would be a wrong stamp.
# At 30 frames per second, 4 moves of about 2 s give well over 40 measurements used.
[ "$(value capture_to_setpoint_stamped_n)" -ge 40 ] || fail "fewer than 40 measurements reached a setpoint"
[ "$(value capture_to_setpoint_stamped_min_us)" -gt 0 ] || fail "a setpoint stamped before its frame's capture"
[ "$(value setpoint_link_min_us)" -ge 0 ] || fail "a setpoint received before it was stamped"
[ "$(value controller_messages_dropped)" -eq 0 ] || fail "the controller dropped messages that did not decode"
[ "$(value controller_inbox_overflows)" -eq 0 ] || fail "the controller's inbox overflowed"
[ "$failures" -eq 0 ] || { tail -n 3 "$work"/*.log; fail "$failures of ${#moves[@]} moves did not converge"; }
echo "two hosts test: passed in $(elapsed "$t_start") s"
