#!/usr/bin/env bash
# Installs every Debian 12 package the stage software needs to build, test, plot and
# cross-compile. Idempotent and non-interactive: packages already present are skipped, and
# apt is not touched at all when nothing is missing.
set -euo pipefail

packages=(
  # build
  build-essential cmake ninja-build pkg-config git
  # host and shared libraries
  libeigen3-dev libopencv-dev libyaml-cpp-dev libcli11-dev
  # the stall probe reads the kernel's configuration from /proc/config.gz
  zlib1g-dev
  # kinematic self-calibration: nonlinear least squares with automatic derivatives
  libceres-dev
  # the detector's vector loops: Google Highway, portable SIMD with run-time dispatch
  libhwy-dev
  # industrial cameras (GigE Vision, USB3 Vision) through Aravis; its pkg-config file needs
  # libusb's, and aravis-tools has arv-viewer-0.8 and the fake GigE camera
  libaravis-dev aravis-tools libusb-1.0-0-dev
  # messages: library, lcm-gen, the Java jar for lcm-spy, and a JDK to build the types' jar
  liblcm-dev liblcm-bin liblcm-java libjchart2d-java default-jdk-headless
  # tests and benchmarks
  googletest libgtest-dev libgmock-dev libbenchmark-dev
  # pictures (matplotlib from Debian, driven by scripts/plot_*.py)
  python3 python3-matplotlib python3-numpy
  # the controller image: Cortex-M4 cross toolchain with newlib, and QEMU to run it
  gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib qemu-system-arm
  # the vision kernels for aarch64 hosts (a Jetson, a Raspberry Pi 5): Debian's cross compiler,
  # and qemu-user to run their agreement test on x86 (ctest -R aarch64_kernels)
  g++-aarch64-linux-gnu qemu-user
  # flashing a board (scripts/flash-firmware.sh): OpenOCD, or st-flash from stlink-tools
  openocd stlink-tools
  # Debian packages (scripts/package.sh): their manual pages from --help, and lintian on them
  help2man lintian
  # loopback tests in a private network namespace
  iproute2 util-linux
  # the operator's view (rrr-view): cpp-httplib, a small, well-kept HTTP server (threads, SSE
  # through chunked responses) in Debian; docs/operator-view.md says why this one
  libcpp-httplib-dev
  # its browser test: Debian's headless Chromium driven by Selenium through chromium-driver
  chromium chromium-driver python3-selenium
  # fuzz targets (tests/fuzz): clang and its libFuzzer and sanitizer runtimes
  clang libclang-rt-14-dev
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${#missing[@]} missing packages: ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
echo "install-deps: done"
