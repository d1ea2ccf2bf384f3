#!/usr/bin/env bash
# The ctest rows vision.aarch64_kernels.* (tests/vision/CMakeLists.txt): the detector's vector
# kernels and their agreement test cross-compiled for aarch64 (tests/vision/aarch64) and run on
# this x86 host under qemu-user.
#
#   run.sh build SOURCE_ROOT BUILD_DIR [LAUNCHER]
#       configure (once) and build the cross project with -j2, then check that no binary needs
#       libhwy (NEEDED, undefined hwy:: symbols) and that no object read a header from
#       /usr/include (x86's: Highway comes from the build's staged copy, the C++ and C
#       libraries from /usr/aarch64-linux-gnu); and that the kernels compiled as a native arm64
#       build would (run-time dispatch) hold all five of Highway's aarch64 targets.
#   run.sh run  BUILD_DIR FLAVOUR CPU TARGET LANES
#       run rrr_test_scan_kernels_FLAVOUR under `qemu-aarch64 -cpu CPU`: every test passes, and
#       the vector code says it is Highway's TARGET with LANES doubles per vector (the vector
#       length qemu was asked for really is the one the kernels ran at).
#   run.sh twin BUILD_DIR FLAVOUR CPU TARGET LANES
#       the same for a twin (kernels with a bug put in): it must fail, and by the agreement test
#       the bug breaks (ScanKernels.FirstAboveAgreesWithScalar8And16Bit), not by a crash.
#
# Exits 0 when the row holds, 1 otherwise, with a one-line reason. Without the cross compiler or
# qemu-user the rows fail: scripts/install-deps.sh installs them.
set -uo pipefail

me="vision.aarch64_kernels"
fail() { echo "$me: error: $*" >&2; exit 1; }

need_tools() {
  local t
  for t in "$@"; do
    command -v "$t" >/dev/null ||
      fail "$t not found (the aarch64 rows need g++-aarch64-linux-gnu and qemu-user; bash scripts/install-deps.sh installs them)"
  done
}

build() {
  local root=$1 dir=$2 launcher=${3:-}
  need_tools aarch64-linux-gnu-g++ aarch64-linux-gnu-readelf aarch64-linux-gnu-nm qemu-aarch64 ninja
  local t0=$SECONDS
  if [ ! -f "$dir/build.ninja" ]; then
    cmake -S "$root/tests/vision/aarch64" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_TOOLCHAIN_FILE="$root/cmake/aarch64-linux-gnu.cmake" \
      ${launcher:+-DCMAKE_CXX_COMPILER_LAUNCHER=$launcher -DCMAKE_C_COMPILER_LAUNCHER=$launcher} ||
      fail "configuring the aarch64 project in $dir failed (see above)"
  fi
  cmake --build "$dir" -j2 || fail "building the aarch64 kernels and test failed (see above)"
  echo "$me: configured and built in $((SECONDS - t0)) s"

  local bins=("$dir"/rrr_test_scan_kernels_*) b
  [ -x "${bins[0]}" ] || fail "no test binary in $dir"
  local needed undefined
  for b in "${bins[@]}"; do
    needed=$(aarch64-linux-gnu-readelf -d "$b" | grep NEEDED)
    if grep -q hwy <<<"$needed"; then
      fail "$(basename "$b") needs libhwy (HWY_COMPILE_ONLY_STATIC should leave nothing to link)"
    fi
    undefined=$(aarch64-linux-gnu-nm -C --undefined-only "$b" | grep 'hwy::')
    [ -z "$undefined" ] || fail "$(basename "$b") has undefined hwy:: symbols: $(head -3 <<<"$undefined" | tr -s ' ' | tr '\n' ';')"
  done
  local obj target
  obj=$(find "$dir/CMakeFiles/rrr_a64_kernels_dispatch.dir" -name 'scan_kernels.cpp.o' | head -1)
  [ -n "$obj" ] || fail "no object of the kernels with run-time dispatch in $dir"
  local syms
  syms=$(aarch64-linux-gnu-nm -C "$obj")
  for target in NEON SVE SVE2 SVE_256 SVE2_128; do
    grep -qF "N_$target::" <<<"$syms" ||
      fail "the kernels compiled with run-time dispatch have no $target code"
  done
  local x86
  x86=$(ninja -C "$dir" -t deps | grep -E '^ +/usr/include/' | sort -u | head -3 | tr -s ' ' | tr '\n' ';')
  [ -z "$x86" ] || fail "the aarch64 objects read headers from the host's /usr/include (x86's; Highway must come from the staged copy):$x86"
  echo "$me: ${#bins[@]} binaries, none needs libhwy, no header read from /usr/include;" \
    "with run-time dispatch the kernels compile for NEON SVE SVE2 SVE_256 SVE2_128"
}

# Runs one binary under qemu; sets `out` (its output) and `rc` (its exit code).
run_binary() {
  local dir=$1 flavour=$2 cpu=$3
  need_tools qemu-aarch64
  local bin="$dir/rrr_test_scan_kernels_$flavour"
  [ -x "$bin" ] || fail "$bin not built (a twin is not built when its bug no longer applies: see the build row's warning)"
  local t0=$SECONDS
  out=$(qemu-aarch64 -L /usr/aarch64-linux-gnu -cpu "$cpu" "$bin" 2>&1)
  rc=$?
  echo "$out"
  echo "$me: $flavour on -cpu $cpu: exit $rc in $((SECONDS - t0)) s"
}

check_target() {
  local target=$1 lanes=$2 want="vector code: $1, $2 doubles per vector"
  grep -qxF "$want" <<<"$out" ||
    fail "expected '$want', the test printed '$(grep '^vector code' <<<"$out")'"
}

mode=${1:-}
shift || true
case "$mode" in
  build) [ $# -ge 2 ] || fail "usage: run.sh build SOURCE_ROOT BUILD_DIR [LAUNCHER]"; build "$@" ;;
  run)
    [ $# -eq 5 ] || fail "usage: run.sh run BUILD_DIR FLAVOUR CPU TARGET LANES"
    run_binary "$1" "$2" "$3"
    [ "$rc" -eq 0 ] || fail "the agreement test failed on $2 at -cpu $3 (exit $rc)"
    check_target "$4" "$5"
    ;;
  twin)
    [ $# -eq 5 ] || fail "usage: run.sh twin BUILD_DIR FLAVOUR CPU TARGET LANES"
    run_binary "$1" "$2" "$3"
    [ "$rc" -eq 1 ] || fail "the twin with a bug in first_above should fail its test (exit 1), it exited $rc"
    grep -qF "[  FAILED  ] ScanKernels.FirstAboveAgreesWithScalar8And16Bit" <<<"$out" ||
      fail "the twin failed, but not by ScanKernels.FirstAboveAgreesWithScalar8And16Bit"
    check_target "$4" "$5"
    echo "$me: the twin fails as it must"
    ;;
  *) fail "usage: run.sh build|run|twin ..." ;;
esac
