#!/usr/bin/env bash
# Builds the Debian packages of the stage software (rrr-stage, rrr-stage-firmware,
# rrr-stage-dev) from the tested build (scripts/build.sh) and runs lintian on them.
#   usage: scripts/package.sh [OUT_DIR]      (default: build/packages)
# Environment: RRR_BUILD (the build folder, default build/).
# Exit: 0 packages built and lintian ran (its findings are printed; the ones we keep are named
# with their reason in packaging/debian/lintian-overrides.md); 1 a step failed.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${RRR_BUILD:-$root/build}
out=${1:-$build/packages}
"$root/scripts/build.sh"
mkdir -p "$out"
echo "package.sh: cpack -G DEB into $out"
(cd "$build" && cpack -G DEB -B "$out") | sed 's/^/  /'
rm -rf "$out/_CPack_Packages"
ls -l "$out"/*.deb
if command -v lintian >/dev/null; then
  echo "package.sh: lintian"
  lintian --info --display-info --suppress-tags-from-file "$root/packaging/debian/lintian-suppressed" "$out"/*.deb || true
else
  echo "package.sh: lintian not installed (scripts/install-deps.sh installs it)" >&2
  exit 1
fi
