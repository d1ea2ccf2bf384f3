#!/usr/bin/env bash
# The fake GigE Vision camera and AravisSource on two "hosts": two network namespaces ("cam":
# rrr_aravis_fake_gv_server; "host": the GvFake pose tests) joined by a veth pair with 9000-byte
# jumbo frames and addresses that exist only there (10.233.0.1/30 host, 10.233.0.2/30 camera).
# Run inside scripts/in_netns.sh: both namespaces are made inside that private one
# (scripts/netns_pair.sh, which refuses to run anywhere else and checks that nothing can leave).
# Arguments: SERVER (rrr_aravis_fake_gv_server), TEST (rrr_test_aravis_gv)
set -euo pipefail
server=$1 test=$2
host_if=rrr-ahost0 cam_if=rrr-acam0
host_ip=10.233.0.1/30 cam_ip=10.233.0.2/30 cam_addr=10.233.0.2
# $work, ${pids[@]}, spawn, fail and the exit trap: proc_test.sh.
# shellcheck source=../support/proc_test.sh
source "$(dirname "$0")/../support/proc_test.sh"
# shellcheck source=../../scripts/netns_pair.sh
source "$(dirname "$0")/../../scripts/netns_pair.sh"
# "host" and "cam", 9000-byte jumbo frames as on a camera's own NIC; every isolation check is
# netns_pair's.
netns_pair host "$host_if" "$host_ip" cam "$cam_if" "$cam_ip" 9000
in_host ip -br addr
in_cam ip -br addr

# The server checks its own namespace too (RRR_ARAVIS_GV_LINK names the one link allowed up).
# nsenter and setpriv exec, so the pid spawn keeps is the server's.
RRR_ARAVIS_GV_LINK=$cam_if spawn server.log nsenter -t "$cam" -n setpriv --pdeathsig KILL "$server" "$cam_if"
wait_for_line "$work/server.log" ready "$spawned" 10

rc=0
RRR_ARAVIS_GV_CAMERA=$cam_addr RRR_ARAVIS_GV_LINK=$host_if \
  in_host "$test" --gtest_filter='GvFake.Mono8PoseWithinOneMicrometreOverGvsp:GvFake.Mono16PoseWithinOneMicrometreOverGvsp' || rc=$?
stop "${pids[0]}"
[ "$stopped_rc" = 0 ] || { cat "$work/server.log"; fail "the fake camera exited with $stopped_rc"; }
pids=()
cat "$work/server.log"
[ "$rc" = 0 ] || fail "pose tests across the veth failed (rc $rc)"
echo "PASS: poses across the veth pair"
