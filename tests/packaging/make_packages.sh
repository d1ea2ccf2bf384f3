#!/usr/bin/env bash
# The packages tests' fixture: the Debian packages of this build (cpack -G DEB) in PACKAGE_DIR,
# and lintian on them, which must report no error and no warning (the firmware package's
# overrides carry their reasons: packaging/debian/firmware.lintian-overrides).
#   usage: make_packages.sh BUILD_DIR PACKAGE_DIR
set -euo pipefail
build=$1 pk=$2
rm -rf "$pk"
(cd "$build" && cpack -G DEB -B "$pk") > "$pk.log" 2>&1 || { tail -30 "$pk.log"; echo "FAIL: cpack"; exit 1; }
rm -rf "$pk/_CPack_Packages"
ls -l "$pk"/*.deb
# Judged by its tags (E: error, W: warning, I: info, O: overridden): lintian's own exit status
# with --fail-on also counts the shown infos and overrides.
lintian --display-info --show-overrides "$pk"/*.deb 2>&1 | grep -v 'running with root privileges' > "$pk/lintian.txt" || true
grep -E '^[EWIO]:' "$pk/lintian.txt" || true
count() { grep -c "^$1:" "$pk/lintian.txt" || true; }
echo "lintian: $(count E) errors, $(count W) warnings, $(count I) infos, $(count O) overridden (reasons: packaging/debian/firmware.lintian-overrides)"
[ "$(grep -c '^[A-Z]:' "$pk/lintian.txt" || true)" -gt 0 ] || { cat "$pk/lintian.txt"; echo "FAIL: lintian printed no tag at all (did it run?)"; exit 1; }
[ "$(count E)" -eq 0 ] && [ "$(count W)" -eq 0 ] || { echo "FAIL: lintian found errors or warnings"; exit 1; }
