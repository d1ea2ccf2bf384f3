#!/usr/bin/env bash
# The page in a real browser against the simulated system (rrr-stage, rrr-vision, rrr-controller,
# rrr-view) in a private network namespace (scripts/in_netns.sh). PREVIEW: `vision`, the
# preview rrr-vision publishes; `synthetic`, rrr-vision's turned off and view_test_bus's instead
# (a frame with a saturated marker: the page without the vision service's preview). Screenshots
# are kept in SHOTS (printed). `firmware`: the vision service's preview, and the controller
# firmware under QEMU (rrr-serial-bridge --firmware ELF) as the controller instead of rrr-controller.
#   test_view_browser.sh PREVIEW BIN_DIR VIEW_TEST_BUS SHOTS [FIRMWARE_ELF]
set -euo pipefail
preview=$1 bin=$2 bus=$3 shots=$4 elf=${5:-}
url='udpm://239.255.76.67:7667?ttl=0'
# shellcheck source=../support/proc_test.sh
source "$(dirname "$0")/../support/proc_test.sh"
mkdir -p "$shots"
rm -f "$shots"/*.png
echo "screenshots: $shots"

spawn stage.log "$bin/rrr-stage" --lcm-url "$url"
if [ "$preview" = synthetic ]; then
  spawn vision.log "$bin/rrr-vision" --lcm-url "$url" --preview-hz 0
  spawn bus.log "$bus" "$url" --preview-hz 4
else
  spawn vision.log "$bin/rrr-vision" --lcm-url "$url"
fi
if [ "$preview" = firmware ]; then
  [ -f "$elf" ] || fail "no firmware image at '$elf'"
  spawn controller.log "$bin/rrr-serial-bridge" --lcm-url "$url" --firmware "$elf"
else
  spawn controller.log "$bin/rrr-controller" --lcm-url "$url"
fi
spawn view.log "$bin/rrr-view" --lcm-url "$url" --no-rt --listen 127.0.0.1:8080
wait_for_line "$work/view.log" 'rrr-view ready' "$spawned"
token=$(grep -o 'token [0-9a-f]*,' "$work/view.log" | head -1 | tr -d ',' | cut -d' ' -f2)
sleep 1
/usr/bin/python3 "$(dirname "$0")/view_browser.py" http://127.0.0.1:8080 "$token" "$shots" "$preview" || failure "the browser test"
check_alive
finish view.browser
