# Two "hosts" for a test: two network namespaces joined by a veth pair, made inside the private
# namespace of scripts/in_netns.sh, at addresses that exist only there. Sourced (not run) by the
# tests that need two stacks (tests/system/test_two_hosts.sh, tests/aravis/test_gv_veth.sh),
# after tests/support/proc_test.sh (the process tests' $work, ${pids[@]}, fail and exit trap):
# at exit, once the test's processes are stopped, the pair is removed, then the folder.
#
#   netns_pair A IF_A CIDR_A B IF_B CIDR_B [MTU] [MULTICAST]
#
# makes the namespaces, each held by a sleeping process whose pid lands in $A and $B, the
# functions in_A and in_B (nsenter into one), and the veth pair IF_A (in A) - IF_B (in B), up,
# with MTU (default 1500) and, MULTICAST=1, a route to 224.0.0.0/4 on each end. Then it checks
# that nothing can leave: this (outer) namespace is neither the parent's nor holds anything but lo;
# each inner one is its own, holds lo and its veth end only, and routes only to the link (and
# multicast on it). Sets $outer and $parent (namespace ids) and ${holders[@]}. Start each
# process in them with `setpriv --pdeathsig` so that none outlives the test, even a killed one.

holders=()
declare -F proc_test_exit > /dev/null || { echo "netns_pair.sh: source tests/support/proc_test.sh first" >&2; exit 1; }
proc_test_exit_hooks+=(netns_pair_cleanup)

netns_links() { ip -o link show | awk -F': ' '{ sub(/@.*/, "", $2); print $2 }' | sort | tr '\n' ' '; }

netns_pair() {
  local a=$1 if_a=$2 ip_a=$3 b=$4 if_b=$5 ip_b=$6 mtu=${7:-1500} multicast=${8:-0}
  outer=$(readlink /proc/self/ns/net)
  parent=$(readlink "/proc/$PPID/ns/net" || true)
  [ -n "$parent" ] && [ "$outer" != "$parent" ] || fail "not inside a private network namespace (run under scripts/in_netns.sh)"
  local n pid
  for n in "$a" "$b"; do
    unshare -n setpriv --pdeathsig KILL sleep infinity &
    pid=$!
    holders+=("$pid")
    printf -v "$n" '%s' "$pid"
    for _ in $(seq 50); do [ "$(readlink "/proc/$pid/ns/net")" != "$outer" ] && break; sleep 0.02; done
    eval "in_$n() { nsenter -t \"\$$n\" -n \"\$@\"; }"
  done
  _netns_pair_outer_if=$if_a
  ip link add "$if_a" type veth peer name "$if_b"
  ip link set "$if_a" netns "${!a}"
  ip link set "$if_b" netns "${!b}"
  local side ifn cidr
  for side in "$a $if_a $ip_a" "$b $if_b $ip_b"; do
    read -r n ifn cidr <<< "$side"
    "in_$n" ip link set lo up
    "in_$n" ip addr add "$cidr" dev "$ifn"
    "in_$n" ip link set "$ifn" mtu "$mtu" up
    [ "$multicast" = 1 ] && "in_$n" ip route add 224.0.0.0/4 dev "$ifn"
  done
  [ "$(netns_links)" = "lo " ] || fail "outer namespace holds more than lo: $(netns_links)"
  local ns_id links routes link_route
  for side in "$a $if_a" "$b $if_b"; do
    read -r n ifn <<< "$side"
    ns_id=$(readlink "/proc/${!n}/ns/net")
    [ "$ns_id" != "$outer" ] && [ "$ns_id" != "$parent" ] || fail "$n is not a namespace of its own"
    links=$("in_$n" bash -c "$(declare -f netns_links); netns_links")
    [ "$links" = "lo $ifn " ] || fail "$n namespace holds $links"
    link_route=$("in_$n" ip -4 route show proto kernel dev "$ifn" | awk '{print $1}')
    routes=$("in_$n" ip -4 route show | awk '{print $1}' | sort | tr '\n' ' ')
    local want="$link_route "
    [ "$multicast" = 1 ] && want=$(printf '%s\n%s\n' "$link_route" 224.0.0.0/4 | sort | tr '\n' ' ')
    [ "$routes" = "$want" ] || fail "$n routes: $("in_$n" ip -4 route show)"
  done
}

netns_pair_cleanup() {
  local p
  for p in "${holders[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${holders[@]}"; do wait "$p" 2>/dev/null || true; done
  # Only if it never left this namespace (the holders' namespaces take their ends with them).
  [ -n "${_netns_pair_outer_if:-}" ] && ip link del "$_netns_pair_outer_if" 2>/dev/null || true
}
