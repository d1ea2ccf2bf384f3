#!/usr/bin/env bash
# One of rrr-view's refusals (or its twin, a command that is let through), against the real
# server in a private network namespace (scripts/in_netns.sh) while a listener counts what goes
# out on RRR_MOVE: a refused request must get its status and its words, be counted in the
# snapshot, and put nothing on the bus.
#   test_view_security.sh CASE RRR_VIEW VIEW_TEST_BUS
set -euo pipefail
case=$1 view=$2 bus=$3
url='udpm://239.255.76.67:7667?ttl=0'
# shellcheck source=../support/proc_test.sh
source "$(dirname "$0")/../support/proc_test.sh"

listen=127.0.0.1:8765
view_args=(--listen "$listen")
[ "$case" = read_only ] && view_args=(--listen "$listen" --read-only)
[ "$case" = listens_on_loopback_only ] && view_args=()
spawn bus.log "$bus" "$url" --count RRR_MOVE --preview-hz 5
bus_pid=$spawned
wait_for_line "$work/bus.log" 'ready' "$bus_pid"
spawn view.log "$view" --lcm-url "$url" --no-rt "${view_args[@]}"
wait_for_line "$work/view.log" 'rrr-view ready' "$spawned"
token=$(grep -o 'token [0-9a-f]*,' "$work/view.log" | head -1 | tr -d ',' | cut -d' ' -f2 || true)
base=http://$listen

# request WANT_STATUS WANT_BODY_REGEX CURL_ARGS...: one request; its status and body checked.
request() {
  local want=$1 pattern=$2 code
  shift 2
  code=$(curl -s -o "$work/body" -w '%{http_code}' "$@" || true)
  printf '%-28s HTTP %s (want %s)  %s\n' "$case" "$code" "$want" "$(head -c 160 "$work/body" | tr '\n' ' ')"
  [ "$code" = "$want" ] || failure "HTTP $code, expected $want"
  grep -Eq "$pattern" "$work/body" || failure "body does not match /$pattern/"
}
# counted KEY N: the snapshot's server.KEY is N.
counted() {
  sleep 0.4  # a snapshot every 200 ms
  curl -s "$base/snapshot.json" > "$work/snap"
  grep -q "\"$1\":$2[,}]" "$work/snap" || failure "snapshot: $1 is not $2: $(grep -o "\"$1\":[0-9]*" "$work/snap")"
}
move=(-X POST -d x_mm=30 -d y_mm=60)
auth=(-H "Authorization: Bearer $token")
want_moves=0
case $case in
  no_token) request 401 'need the token' "${move[@]}" "$base/move"; counted refused_no_token 1 ;;
  stop_without_token) request 401 'need the token' -X POST -d '' "$base/stop"; counted refused_no_token 1 ;;
  wrong_token) request 403 'wrong token' -H "Authorization: Bearer 0123456789abcdef0123456789abcdef" "${move[@]}" "$base/move"
               counted refused_bad_token 1 ;;
  wrong_token_field) request 403 'wrong token' "${move[@]}" -d token=nope "$base/move"; counted refused_bad_token 1 ;;
  foreign_host) request 403 "Host 'rebound.example:8765' is not" -H 'Host: rebound.example:8765' "${auth[@]}" "${move[@]}" "$base/move"
                counted refused_host 1 ;;
  foreign_host_read) request 403 "is not this server" -H 'Host: rebound.example:8765' "$base/snapshot.json"
                     counted refused_host 1 ;;
  cross_origin) request 403 "Origin 'http://evil.example' is not" -H 'Origin: http://evil.example' "${auth[@]}" "${move[@]}" "$base/move"
                counted refused_origin 1 ;;
  oversized_body) head -c 5000 /dev/zero | tr '\0' 7 > "$work/big"
                  request 413 'over 4096 bytes' "${auth[@]}" -X POST --data-binary "@$work/big" "$base/move"
                  counted refused_malformed 1 ;;
  bad_number) request 400 "'x_mm': 'thirty' is not a number" "${auth[@]}" -X POST -d x_mm=thirty -d y_mm=60 "$base/move"
              counted refused_malformed 1 ;;
  not_finite) request 400 "'y_mm': 'nan' is not a number" "${auth[@]}" -X POST -d x_mm=30 -d y_mm=nan "$base/move"
              counted refused_malformed 1 ;;
  out_of_range) request 400 "'x_mm': 1e\+09 is outside \[-500, 500\]" "${auth[@]}" -X POST -d x_mm=1e9 -d y_mm=60 "$base/move"
                counted refused_malformed 1 ;;
  bad_tolerance) request 400 "'tolerance_um': 0 is outside \(0, 1000\]" "${auth[@]}" "${move[@]}" -d tolerance_um=0 "$base/move"
                 counted refused_malformed 1 ;;
  unknown_field) request 400 "unknown field 'speed'" "${auth[@]}" "${move[@]}" -d speed=9 "$base/move"; counted refused_malformed 1 ;;
  unknown_controller) request 400 "'controller': 'bang-bang'" "${auth[@]}" "${move[@]}" -d controller=bang-bang "$base/move"
                      counted refused_malformed 1 ;;
  not_a_form) request 415 'must be a form' "${auth[@]}" -X POST -H 'Content-Type: application/json' -d '{"x_mm":30}' "$base/move"
              counted refused_malformed 1 ;;
  read_only) grep -q 'token' "$work/view.log" && failure "read-only, yet a token was printed"
             request 404 'read-only: no commands' -X POST "${move[@]}" "$base/move"
             request 404 'read-only: no commands' -X POST -d '' "$base/stop"
             request 200 'read_only":true' "$base/snapshot.json" ;;
  listens_on_loopback_only)
    # Another address of this (private) machine: nothing answers there unless --listen says so.
    ip link add rrrview0 type dummy && ip addr add 10.77.0.1/24 dev rrrview0 && ip link set rrrview0 up
    grep -q 'page http://127.0.0.1:8080/' "$work/view.log" || failure "the default is not 127.0.0.1:8080"
    code=$(curl -s -o /dev/null -w '%{http_code}' --max-time 2 http://10.77.0.1:8080/ || true)
    echo "listens_on_loopback_only    HTTP $code from 10.77.0.1:8080 (want 000: no connection)"
    [ "$code" = 000 ] || failure "rrr-view answered on 10.77.0.1 without --listen"
    base=http://127.0.0.1:8080
    request 200 '"processes"' "$base/snapshot.json" ;;
  watching_needs_nothing)
    sleep 0.6  # a preview or two from the bus
    request 200 'operator' "$base/"
    request 200 '"preview":\{"age_ms"' "$base/snapshot.json"
    curl -s -o "$work/p.jpg" "$base/preview.jpg"
    [ "$(head -c 3 "$work/p.jpg" | od -An -tx1 | tr -d ' ')" = ffd8ff ] || failure "/preview.jpg is not a JPEG"
    curl -s -o "$work/c.png" "$base/crop/2.png"
    [ "$(head -c 4 "$work/c.png" | od -An -tx1 | tr -d ' ')" = 89504e47 ] || failure "/crop/2.png is not a PNG"
    timeout 1 curl -s -N "$base/feed" > "$work/feed" || true
    n=$(grep -c '^data: {' "$work/feed" || true)
    echo "watching_needs_nothing      feed: $n snapshots in 1 s"
    [ "$n" -ge 3 ] && [ "$n" -le 7 ] || failure "the feed sent $n snapshots in 1 s, not ~5" ;;
  accepted_move_reaches_the_bus)  # the twin: the listener does see what a command sends
    request 200 'move accepted' "${auth[@]}" -H "Origin: $base" "${move[@]}" "$base/move"
    request 200 'stop accepted' -X POST -d "token=$token" "$base/stop"
    counted moves_sent 1
    want_moves=1 ;;
  *) fail "unknown case $case" ;;
esac

sleep 0.3
stop "$bus_pid"
moves=$(awk '$1 == "RRR_MOVE" { print $2 }' "$work/bus.log")
echo "$case: $moves messages on RRR_MOVE"
if [ "$want_moves" -eq 0 ]; then
  [ "$moves" = 0 ] || failure "a refused request put $moves messages on RRR_MOVE"
else
  [ -n "$moves" ] && [ "$moves" -ge 1 ] || failure "an accepted move put nothing on RRR_MOVE"
fi
check_alive "$bus_pid"
finish "view.$case"
