#!/usr/bin/env bash
# `systemd-analyze verify` on one unit of packaging/systemd as it will be installed, but with its
# ExecStart pointed at the build's program: verify refuses a unit whose binary does not exist,
# and the installed one (/usr/bin) is not there in a build. The copy is made in a scratch folder
# put first on SYSTEMD_UNIT_PATH. The unit passes only if verify exits 0 AND prints nothing:
# an unknown key (a typo) is only a warning to it, with status 0.
# Arguments: UNIT_FILE [PROGRAM]  (PROGRAM: the built program that ExecStart=/usr/bin/<name> runs)
#   --expect-refusal REGEX UNIT_FILE [PROGRAM]: the twin; passes only if verify refuses the unit
#   with a message matching REGEX.
set -euo pipefail
expect=
if [ "${1:-}" = --expect-refusal ]; then expect=$2; shift 2; fi
unit=$1
program=${2:-}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
copy="$work/$(basename "$unit")"
cp "$unit" "$copy"
if [ -n "$program" ]; then
  name=$(basename "$program")
  grep -q "^ExecStart=/usr/bin/$name\$" "$copy" || { echo "FAIL: $unit: no ExecStart=/usr/bin/$name"; exit 1; }
  sed -i "s#^ExecStart=/usr/bin/$name\$#ExecStart=$program#" "$copy"
fi
rc=0
out=$(SYSTEMD_UNIT_PATH="$work:" systemd-analyze verify --man=no "$copy" 2>&1) || rc=$?
if [ -n "$expect" ]; then
  printf '%s\n' "$out"
  if [ "$rc" -eq 0 ] && [ -z "$out" ]; then echo "FAIL: $unit was accepted"; exit 1; fi
  grep -Eq "$expect" <<< "$out" || { echo "FAIL: refused, but not with /$expect/"; exit 1; }
  echo "ok: $(basename "$unit") refused as expected (status $rc)"
  exit 0
fi
if [ "$rc" -ne 0 ] || [ -n "$out" ]; then
  printf '%s\n' "$out"
  echo "FAIL: systemd-analyze verify on $(basename "$unit"): status $rc"
  exit 1
fi
echo "ok: systemd-analyze verify $(basename "$unit"): nothing to say"
