#!/usr/bin/env bash
# The Debian packages (made by make_packages.sh, the fixture), used the way a lab PC uses them,
# with the source and build trees out of reach:
#   1. rrr-stage, rrr-stage-firmware and rrr-stage-dev have the build's version and dependencies
#      computed by dpkg-shlibdeps;
#   2. each unpacked (dpkg-deb -x) into a scratch root;
#   3. in a private mount namespace, a tmpfs over the source tree and over the build tree (so
#      nothing there can be read), and a private network namespace: the installed `rrr
#      --version`, a short `rrr experiment` (one point, both controllers), and the installed
#      processes (rrr-stage, rrr-vision, rrr-controller) on the real clock, which an installed
#      `rrr move` drives to a target: converged.
#   usage: test_packages.sh BUILD_DIR SOURCE_DIR VERSION PACKAGE_DIR
set -euo pipefail
build=$(cd "$1" && pwd) src=$(cd "$2" && pwd) version=$3 pk=$4
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

for p in rrr-stage rrr-stage-firmware rrr-stage-dev; do
  deb=$pk/${p}_${version}_amd64.deb
  [ -f "$deb" ] || { ls "$work/pk"; fail "no $p package of version $version"; }
  [ "$(dpkg-deb -f "$deb" Version)" = "$version" ] || fail "$p: version $(dpkg-deb -f "$deb" Version), want $version"
  dpkg-deb -x "$deb" "$work/root"
done
deps=$(dpkg-deb -f "$pk/rrr-stage_${version}_amd64.deb" Depends)
for lib in liblcm1 libopencv-core libyaml-cpp libaravis; do
  grep -q "$lib" <<< "$deps" || fail "rrr-stage: no dependency on $lib (dpkg-shlibdeps): $deps"
done
echo "rrr-stage depends on: $deps"

# What runs inside the namespaces: a copy, outside the trees that get hidden.
cat > "$work/inside.sh" <<'INSIDE'
set -euo pipefail
root=$1 src=$2 build=$3 out=$4
fail() { echo "FAIL: $*"; exit 1; }
mount -t tmpfs -o size=1m,mode=0 rrr-hidden "$src"
[ "$build" = "$src" ] || case "$build" in "$src"/*) ;; *) mount -t tmpfs -o size=1m,mode=0 rrr-hidden "$build" ;; esac
[ -z "$(ls -A "$src")" ] || fail "the source tree is still visible"
ip link set lo up
ip route add 224.0.0.0/4 dev lo
unset RRR_MODELS_DIR RRR_SCRIPTS_DIR RRR_DATA_DIR
export RRR_SITE=none PATH=$root/usr/bin:/usr/bin:/bin
cd "$out"
rrr --version
rrr-flash-firmware --version
rrr experiment --point-ids 4 --model modified-1 --no-plots --threads 1 --out "$out/experiment" > "$out/experiment.log" 2>&1 \
  || { tail "$out/experiment.log"; fail "installed rrr experiment"; }
tail -3 "$out/experiment.log"
url='udpm://239.255.76.67:7667?ttl=0'
rrr-stage --lcm-url "$url" --no-rt > "$out/stage.log" 2>&1 &
rrr-vision --lcm-url "$url" --no-rt > "$out/vision.log" 2>&1 &
rrr-controller --lcm-url "$url" --no-rt > "$out/controller.log" 2>&1 &
sleep 1.5
rc=0
rrr move 30 60 0 --model modified-1 --timeout 20 --lcm-url "$url" > "$out/move.out" 2> "$out/move.err" || rc=$?
kill %1 %2 %3 2>/dev/null || true
wait || true
cat "$out/move.out"
[ "$rc" -eq 0 ] || { cat "$out/move.err" "$out/controller.log" "$out/stage.log" "$out/vision.log"; fail "installed rrr move exit $rc"; }
grep -q '^result,converged$' "$out/move.out" || fail "the move did not converge"
for p in rrr-stage rrr-vision rrr-controller; do
  grep -q "^$p ready: .*" "$out/${p#rrr-}.log" || fail "$p: no ready line"
done
echo "ok: installed programs with the trees hidden"
INSIDE
mkdir -p "$work/out"
echo "== installed, source and build trees hidden, private network"
unshare -m -n --propagation private bash "$work/inside.sh" "$work/root" "$src" "$build" "$work/out" \
  || fail "the installed programs (see above)"
# The data they used was the scratch root's: the experiment's files name no tree path.
if grep -rqs -- "$src" "$work/out/experiment"; then fail "the experiment's output names the source tree"; fi
[ -s "$work/out/experiment/runs.csv" ] || [ -n "$(ls "$work/out/experiment")" ] || fail "no experiment output"
echo "ok: packages $version built, unpacked and run with the trees hidden"
