#!/usr/bin/env bash
# The page in a real browser against the simulated system (rrr-stage, rrr-vision, rrr-controller,
# rrr-view) in a private network namespace (scripts/in_netns.sh). The preview comes from
# view_test_bus while rrr-vision publishes none. Screenshots are kept in SHOTS (printed).
#   test_view_browser.sh BIN_DIR VIEW_TEST_BUS SHOTS
set -euo pipefail
bin=$1 bus=$2 shots=$3
url='udpm://239.255.76.67:7667?ttl=0'
# shellcheck source=../support/proc_test.sh
source "$(dirname "$0")/../support/proc_test.sh"
mkdir -p "$shots"
rm -f "$shots"/*.png
echo "screenshots: $shots"

spawn stage.log "$bin/rrr-stage" --lcm-url "$url"
spawn vision.log "$bin/rrr-vision" --lcm-url "$url"
spawn controller.log "$bin/rrr-controller" --lcm-url "$url"
if ! "$bin/rrr-vision" --help | grep -q -- --preview-hz; then
  spawn bus.log "$bus" "$url" --preview-hz 4
fi
spawn view.log "$bin/rrr-view" --lcm-url "$url" --no-rt --listen 127.0.0.1:8080
wait_for_line "$work/view.log" 'rrr-view ready' "$spawned"
token=$(grep -o 'token [0-9a-f]*,' "$work/view.log" | head -1 | tr -d ',' | cut -d' ' -f2)
sleep 1
/usr/bin/python3 "$(dirname "$0")/view_browser.py" http://127.0.0.1:8080 "$token" "$shots" || failure "the browser test"
check_alive
finish view.browser
