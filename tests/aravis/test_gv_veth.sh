#!/usr/bin/env bash
# The fake GigE Vision camera and AravisSource on two "hosts": two network namespaces ("cam":
# rrr_aravis_fake_gv_server; "host": the GvFake pose tests) joined by a veth pair with 9000-byte
# jumbo frames and addresses that exist only there (10.233.0.1/30 host, 10.233.0.2/30 camera).
# Run inside scripts/in_netns.sh: both namespaces are made inside that private one, and the
# script refuses to run from a namespace it did not come from. Nothing it sends can leave.
# Arguments: SERVER (rrr_aravis_fake_gv_server), TEST (rrr_test_aravis_gv)
set -euo pipefail
server=$1 test=$2
host_if=rrr-ahost0 cam_if=rrr-acam0
host_ip=10.233.0.1/30 cam_ip=10.233.0.2/30 cam_addr=10.233.0.2
work=$(mktemp -d)
holders=() pids=()
fail() { echo "FAIL: $*"; exit 1; }
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  for p in "${holders[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  ip link del "$host_if" 2>/dev/null || true  # only if it never left this namespace
  rm -rf "$work"
}
trap cleanup EXIT

outer=$(readlink /proc/self/ns/net)
parent=$(readlink "/proc/$PPID/ns/net" || true)
[ -n "$parent" ] && [ "$outer" != "$parent" ] || fail "not inside a private network namespace (run under scripts/in_netns.sh)"

unshare -n setpriv --pdeathsig KILL sleep infinity & holders+=($!); hostns=$!
unshare -n setpriv --pdeathsig KILL sleep infinity & holders+=($!); camns=$!
for p in "$hostns" "$camns"; do
  for _ in $(seq 50); do [ "$(readlink "/proc/$p/ns/net")" != "$outer" ] && break; sleep 0.02; done
  [ "$(readlink "/proc/$p/ns/net")" != "$outer" ] || fail "namespace holder $p did not unshare"
done
in_host() { nsenter -t "$hostns" -n "$@"; }
in_cam() { nsenter -t "$camns" -n "$@"; }

ip link add "$host_if" type veth peer name "$cam_if"
ip link set "$host_if" netns "$hostns"
ip link set "$cam_if" netns "$camns"
in_host ip link set lo up
in_cam ip link set lo up
in_host ip addr add "$host_ip" dev "$host_if"
in_cam ip addr add "$cam_ip" dev "$cam_if"
in_host ip link set "$host_if" mtu 9000 up
in_cam ip link set "$cam_if" mtu 9000 up
# The outer namespace holds lo only once the ends have moved.
[ "$(ip -o link show | grep -vc ': lo:')" = "$(ip -o link show | grep -v ': lo:' | grep -vc 'state UP')" ] ||
  fail "an interface is up in the outer namespace"
in_host ip -br addr
in_cam ip -br addr

# The server checks its own namespace too (RRR_ARAVIS_GV_LINK names the one link allowed up).
# nsenter and setpriv exec, so the job's pid is the server's (a function would add a subshell).
RRR_ARAVIS_GV_LINK=$cam_if nsenter -t "$camns" -n setpriv --pdeathsig KILL "$server" "$cam_if" > "$work/server.log" 2>&1 & pids+=($!)
for _ in $(seq 200); do grep -q ready "$work/server.log" && break; kill -0 "${pids[0]}" 2>/dev/null || break; sleep 0.05; done
grep -q ready "$work/server.log" || { cat "$work/server.log"; fail "the fake camera did not start"; }

rc=0
RRR_ARAVIS_GV_CAMERA=$cam_addr RRR_ARAVIS_GV_LINK=$host_if \
  in_host "$test" --gtest_filter='GvFake.Mono8PoseWithinOneMicrometreOverGvsp:GvFake.Mono16PoseWithinOneMicrometreOverGvsp' || rc=$?
kill "${pids[0]}"; src=0; wait "${pids[0]}" || src=$?
[ "$src" = 0 ] || { cat "$work/server.log"; fail "the fake camera exited with $src"; }
pids=()
cat "$work/server.log"
[ "$rc" = 0 ] || fail "pose tests across the veth failed (rc $rc)"
echo "PASS: poses across the veth pair"
