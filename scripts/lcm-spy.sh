#!/usr/bin/env bash
# Opens lcm-spy with the stage's message jar on the class path, so every channel decodes.
# Usage: scripts/lcm-spy.sh [LCM_URL]   (default: the system's host-only multicast URL)
# Debian's /usr/bin/lcm-spy passes -Xincgc, which Java 17 refuses; this starts the same
# class directly.
set -euo pipefail
cd "$(dirname "$0")/.."
url=${1:-'udpm://239.255.76.67:7667?ttl=0'}
jar=build/lcmtypes/rrr_msgs.jar
[ -f "$jar" ] || { echo "lcm-spy.sh: $jar not built (run scripts/demo.sh or cmake --build build)" >&2; exit 2; }
cp=/usr/share/java/lcm.jar:$jar
[ -f /usr/share/java/jchart2d.jar ] && cp=$cp:/usr/share/java/jchart2d.jar
exec java -Djava.net.preferIPv4Stack=true -Xmx256m -cp "$cp" lcm.spy.Spy --lcm-url="$url"
