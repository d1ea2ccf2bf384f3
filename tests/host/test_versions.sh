#!/usr/bin/env bash
# Every program prints "NAME VERSION" for --version, exits 0, and VERSION is the build's one
# (the first argument), which has the form the packages take (X.Y.Z, or X.Y.Z+N.gHASH).
set -euo pipefail
want="$1"
shift
[[ "$want" =~ ^[0-9]+\.[0-9]+\.[0-9]+(\+[0-9]+\.g[0-9a-f]+)?$ ]] || { echo "FAIL: build version '$want' is not X.Y.Z[+N.gHASH]"; exit 1; }
fail=0
for prog in "$@"; do
  name=$(basename "$prog")
  if ! out=$("$prog" --version); then echo "FAIL: $name --version exited non-zero"; fail=1; continue; fi
  if [ "$out" != "$name $want" ]; then echo "FAIL: $name --version printed '$out', want '$name $want'"; fail=1; continue; fi
  echo "ok: $out"
done
[ $# -ge 7 ] || { echo "FAIL: only $# programs checked"; exit 1; }
exit $fail
