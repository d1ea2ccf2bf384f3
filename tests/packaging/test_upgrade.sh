#!/usr/bin/env bash
# What the site learns survives a package upgrade. In a throw-away root (an overlay over this
# machine's /, its changes on a tmpfs, in a private mount and network namespace; nothing on the
# machine changes) with the source and build trees hidden:
#   install rrr-stage with dpkg (postinst: the rrr user, /var/lib/rrr), let the stage identify its
#   geometry (rrr calibrate kinematics --sim --store into /var/lib/rrr/models), point the site at
#   the identified model (/etc/rrr/site.yaml, a conffile the admin edits), then upgrade to a
#   later version of the package (dpkg -i over it): the identified model is the same file, the
#   edited site file is kept, and a controller started after the upgrade runs the identified model.
#   usage: test_upgrade.sh BUILD_DIR SOURCE_DIR VERSION PACKAGE_DIR
set -euo pipefail
build=$(cd "$1" && pwd) src=$(cd "$2" && pwd) version=$3 pk=$4
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

# The later version: the same package rebuilt as VERSION.1 (dpkg compares it as newer).
v1=$pk/rrr-stage_${version}_amd64.deb
[ -f "$v1" ] || fail "no package $v1"
next=${version}.1
dpkg-deb -R "$v1" "$work/next"
sed -i "s/^Version: .*/Version: $next/" "$work/next/DEBIAN/control"
dpkg-deb --root-owner-group -Zxz -b "$work/next" "$work/rrr-stage_${next}_amd64.deb" > /dev/null
dpkg --compare-versions "$next" gt "$version" || fail "$next is not later than $version"
mkdir -p "$work/debs" && cp "$v1" "$work/rrr-stage_${next}_amd64.deb" "$work/debs/"

cat > "$work/in_root.sh" <<'ROOT'
set -euo pipefail
version=$1 next=$2
fail() { echo "FAIL: $*"; exit 1; }
export RRR_SITE=/etc/rrr/site.yaml PATH=/usr/bin:/bin:/usr/sbin:/sbin
unset RRR_MODELS_DIR RRR_SCRIPTS_DIR RRR_DATA_DIR
dpkg -i /debs/rrr-stage_${version}_amd64.deb > /tmp/install.log 2>&1 || { cat /tmp/install.log; fail "dpkg -i $version"; }
[ "$(dpkg-query -W -f='${Version}' rrr-stage)" = "$version" ] || fail "not installed"
getent passwd rrr > /dev/null || fail "postinst made no rrr user"
[ -d /var/lib/rrr/models ] || fail "postinst made no /var/lib/rrr/models"
[ -f /etc/rrr/site.yaml ] || fail "no /etc/rrr/site.yaml"
grep -qx /etc/rrr/site.yaml /var/lib/dpkg/info/rrr-stage.conffiles || fail "/etc/rrr/site.yaml is not a conffile"
rrr --version
cd /tmp
rrr calibrate kinematics --sim --store --poses 12 --frames 2 --approach-poses 0 > /tmp/cal.log 2>&1 \
  || { tail /tmp/cal.log; fail "rrr calibrate kinematics --sim --store"; }
tail -2 /tmp/cal.log
[ -f /var/lib/rrr/models/identified.yaml ] || fail "no identified model in /var/lib/rrr/models"
# Then the admin's edit: the identified model runs the stage; the bus stays on this PC.
sed -i 's/^  model: .*/  model: identified/' /etc/rrr/site.yaml
grep -q '^  model: identified$' /etc/rrr/site.yaml || fail "could not set control.model in the site file"
before=$(sha256sum /var/lib/rrr/models/identified.yaml | cut -d' ' -f1)
dpkg -i /debs/rrr-stage_${next}_amd64.deb > /tmp/upgrade.log 2>&1 || { cat /tmp/upgrade.log; fail "dpkg -i $next (the upgrade)"; }
[ "$(dpkg-query -W -f='${Version}' rrr-stage)" = "$next" ] || fail "not upgraded"
after=$(sha256sum /var/lib/rrr/models/identified.yaml | cut -d' ' -f1)
[ "$before" = "$after" ] || fail "the identified model changed in the upgrade"
grep -q '^  model: identified$' /etc/rrr/site.yaml || fail "the upgrade replaced the edited site file"
ip link set lo up && ip route add 224.0.0.0/4 dev lo
rrr-controller --duration 1 --no-rt > /tmp/controller.log 2>&1 || { cat /tmp/controller.log; fail "rrr-controller after the upgrade"; }
grep -q 'model .*identified.*/var/lib/rrr/models/identified.yaml' /tmp/controller.log \
  || { cat /tmp/controller.log; fail "the controller does not run the identified model after the upgrade"; }
grep 'ready:' /tmp/controller.log
echo "ok: upgraded $version -> $next, identified model $after kept and in use"
ROOT

cat > "$work/ns.sh" <<'NS'
set -euo pipefail
work=$1 src=$2 build=$3 version=$4 next=$5
m=$work/ov/m
mkdir -p "$work/ov"
mount -t tmpfs -o size=2g rrr-upper "$work/ov"
mkdir -p "$work/ov/u" "$work/ov/w" "$m"
mount -t overlay rrr-root -o "lowerdir=/,upperdir=$work/ov/u,workdir=$work/ov/w" "$m"
for d in proc dev sys; do mount --rbind "/$d" "$m/$d"; done
mount -t tmpfs -o size=1m,mode=0 rrr-hidden "$m$src"
case "$build" in "$src"/*) ;; *) mount -t tmpfs -o size=1m,mode=0 rrr-hidden "$m$build" ;; esac
mount -t tmpfs rrr-tmp "$m/tmp"
mkdir -p "$m/debs" && cp "$work/debs/"*.deb "$m/debs/"
cp "$work/in_root.sh" "$m/in_root.sh"
exec chroot "$m" /bin/bash /in_root.sh "$version" "$next"
NS
unshare -m -n --propagation private bash "$work/ns.sh" "$work" "$src" "$build" "$version" "$next" \
  || fail "install, calibrate, upgrade (above)"
