#!/usr/bin/env bash
# Installs the build into a scratch prefix (cmake --install), then configures, builds and runs a
# project of its own against it with find_package(rrr CONFIG): the consumer links rrr::core,
# rrr::common, rrr::runtime and rrr::version and reads the installed model file. Also checks that
# the installed rrr finds its models and scripts under the prefix with the build tree out of
# reach (RRR_* overrides cleared, run from /).
#   usage: test_consumer.sh BUILD_DIR CONSUMER_SOURCE_DIR
set -euo pipefail
build=$1 src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

cmake --install "$build" --prefix "$work/prefix" > "$work/install.log" || { cat "$work/install.log"; fail "cmake --install"; }
for f in bin/rrr bin/rrr-vision bin/rrr-controller bin/rrr-serial-bridge bin/rrr-stage bin/rrr-flash-firmware \
         share/rrr/models/theoretical.yaml share/rrr/scripts/plot_experiment.py lib/cmake/rrr/rrrConfig.cmake \
         include/rrr/core/kinematics.hpp lib/librrr_core.a share/doc/rrr-stage/README.md; do
  [ -e "$work/prefix/$f" ] || fail "not installed: $f"
done

cmake -S "$src" -B "$work/consumer" -G Ninja -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release \
  > "$work/configure.log" 2>&1 || { cat "$work/configure.log"; fail "the consumer does not configure against the prefix"; }
grep -q "rrr .* from $work/prefix/lib/cmake/rrr" "$work/configure.log" || { cat "$work/configure.log"; fail "rrr not found in the prefix"; }
cmake --build "$work/consumer" > "$work/build.log" 2>&1 || { cat "$work/build.log"; fail "the consumer does not build"; }
"$work/consumer/consumer" || fail "the consumer's run failed"

# The installed rrr: its models from the prefix, not from the build tree.
out=$(cd / && env -u RRR_MODELS_DIR -u RRR_SCRIPTS_DIR -u RRR_DATA_DIR RRR_SITE=none \
      "$work/prefix/bin/rrr" ik --model modified-1 <<< "0,0,0") || fail "installed rrr ik failed"
echo "installed rrr ik: $out"
mv "$work/prefix/share/rrr/models" "$work/models.away"
if (cd / && env -u RRR_MODELS_DIR -u RRR_DATA_DIR RRR_SITE=none "$work/prefix/bin/rrr" ik --model modified-1 <<< "0,0,0") \
     > "$work/nomodels.out" 2>&1; then
  fail "installed rrr found a model with the prefix's models moved away (a path outside the prefix?)"
fi
grep -q "$work/prefix/share/rrr/models" "$work/nomodels.out" || { cat "$work/nomodels.out"; fail "the error does not name the prefix's models folder"; }
echo "ok: consumer built and ran against $work/prefix; installed rrr reads its own share/rrr"
