#!/usr/bin/env bash
# Builds the Debian packages of the stage software (rrr-stage, rrr-stage-firmware,
# rrr-stage-dev) from the tested build (scripts/build.sh) and runs lintian on them.
#   usage: scripts/package.sh [OUT_DIR]      (default: build/packages)
# Environment: RRR_BUILD (the build folder, default build/).
# Exit: 0 packages built and lintian found no error and no warning (its infos and overrides are
# printed; the overrides' reasons: packaging/debian/firmware.lintian-overrides); 1 a step failed.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${RRR_BUILD:-$root/build}
out=${1:-$build/packages}
"$root/scripts/build.sh"
exec bash "$root/tests/packaging/make_packages.sh" "$build" "$out"
