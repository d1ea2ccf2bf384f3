#!/usr/bin/env bash
# rrr-flash-firmware (scripts/flash-firmware.sh in the source tree): flashes the controller
# firmware to an STM32F405 board (reference: Olimex STM32-H405; see docs/board.md) and, with
# --boot-id, the boot record the firmware reads at start from flash sector 11 (0x080E0000), made
# by rrr-boot-record (format: target/include/rrr/shell/boot_config.hpp).
#   usage: rrr-flash-firmware [--tool openocd|st-flash]
#            [--interface stlink|olimex-arm-usb-ocd-h|olimex-arm-usb-tiny-h]
#            [--boot-id N] [--period-us P] [--elf PATH] [--dry-run]
#   --tool       openocd (default) writes the ELF; st-flash writes the .bin beside it (ST-LINK only)
#   --interface  OpenOCD's debug adapter (default stlink)
#   --boot-id    also write a boot record with this boot id (> 0); --period-us its servo period
#                (100..10000 us, default 1000). Without --boot-id the record in flash is left as it
#                is; the firmware halts at start when there is none.
#   --elf        default: installed, <prefix>/lib/rrr/firmware/rrr_mcu_firmware.elf; in the source
#                tree, $RRR_BUILD/target/mcu/rrr_mcu_firmware.elf ($RRR_BUILD: default build)
#   --version    the version (rrr-boot-record's, of the same build)
#   --dry-run    check the arguments, build the record in a temporary directory (so that its
#                values are checked too), print the commands, and touch no board.
# Writing the record erases all of sector 11 (128 KiB), which holds nothing else; writing the image
# erases only the sectors the image covers, so a record written once survives later images.
# Environment: RRR_BOOT_RECORD (the rrr-boot-record binary), OPENOCD, ST_FLASH (the tools).
# Exit: 0 flashed (or dry run); 1 a tool failed or is missing, or no ELF; 2 bad arguments.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
me=$(basename "$0")
# Installed (rrr-stage-firmware: <prefix>/bin/rrr-flash-firmware beside rrr-boot-record, the
# images in <prefix>/lib/rrr/firmware), or in the source tree (scripts/, the images in the build).
if [ -x "$here/rrr-boot-record" ] && [ -d "$here/../lib/rrr/firmware" ]; then
  images=$(cd "$here/../lib/rrr/firmware" && pwd)
  default_maker=$here/rrr-boot-record
else
  build=${RRR_BUILD:-$(cd "$here/.." && pwd)/build}
  images=$build/target/mcu
  default_maker=$build/target/rrr-boot-record
fi
readonly record_addr=0x080E0000 image_addr=0x08000000

usage() { sed -n '6,8p' "$0" | sed 's/^#   usage: /usage: /; s/^#//' >&2; }
bad() { echo "$me: $*" >&2; usage; exit 2; }
die() { echo "$me: $*" >&2; exit 1; }

tool=openocd interface= boot_id= period_us= elf=$images/rrr_mcu_firmware.elf dry_run=0
while [ $# -gt 0 ]; do
  case $1 in
    --tool|--interface|--boot-id|--period-us|--elf)
      [ $# -ge 2 ] || bad "$1 needs a value"
      case $1 in
        --tool) tool=$2 ;;
        --interface) interface=$2 ;;
        --boot-id) boot_id=$2 ;;
        --period-us) period_us=$2 ;;
        --elf) elf=$2 ;;
      esac
      shift 2 ;;
    --dry-run) dry_run=1; shift ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | grep '^#' | sed 's/^# \{0,1\}//; s/^  usage: /usage: /'; exit 0 ;;
    --version) "${RRR_BOOT_RECORD:-$default_maker}" --version | sed "s/^rrr-boot-record/$me/"; exit 0 ;;
    *) bad "unknown argument '$1'" ;;
  esac
done

case $tool in
  openocd)
    case ${interface:-stlink} in
      stlink) interface_cfg=interface/stlink.cfg ;;
      olimex-arm-usb-ocd-h|olimex-arm-usb-tiny-h) interface_cfg=interface/ftdi/$interface.cfg ;;
      *) bad "--interface '$interface': expected stlink, olimex-arm-usb-ocd-h or olimex-arm-usb-tiny-h" ;;
    esac
    program=${OPENOCD:-openocd} package=openocd ;;
  st-flash)
    [ -z "$interface" ] || [ "$interface" = stlink ] ||
      bad "--interface '$interface': st-flash drives an ST-LINK only (use --tool openocd for the Olimex adapters)"
    program=${ST_FLASH:-st-flash} package=stlink-tools ;;
  *) bad "--tool '$tool': expected openocd or st-flash" ;;
esac
[ -n "$boot_id" ] || [ -z "$period_us" ] || bad "--period-us needs --boot-id (the period is a field of the boot record)"

[ -f "$elf" ] || die "no firmware ELF at $elf (build it: cmake --build build --target rrr_mcu, which needs gcc-arm-none-eabi; or give --elf)"
bin=${elf%.elf}.bin
[ "$tool" != st-flash ] || [ -f "$bin" ] || die "st-flash writes the binary image, and there is no $bin beside the ELF (the build writes it with the ELF)"
if ! command -v "$program" > /dev/null; then
  msg="$program not found (Debian package: $package; scripts/install-deps.sh installs it)"
  [ "$dry_run" = 1 ] || die "$msg"
  echo "$me: note: $msg" >&2
fi

# OpenOCD reads each -c as Tcl: a path with blanks or Tcl's special characters would split or expand.
tcl_safe() {
  local special='{}[]$\";' k
  local why="$2 '$1': OpenOCD's -c cannot take a path with blanks or any of $special (move or link the file)"
  [[ $1 != *[[:space:]]* ]] || die "$why"
  for ((k = 0; k < ${#special}; k++)); do [[ $1 != *"${special:k:1}"* ]] || die "$why"; done
}
[ "$tool" != openocd ] || tcl_safe "$elf" "--elf"

# One word of a command as a shell would need it typed.
quote() {
  case $1 in
    *[!A-Za-z0-9_./:=+-]*|'') printf "'%s'" "${1//\'/\'\\\'\'}" ;;
    *) printf '%s' "$1" ;;
  esac
}
show() {
  local first=1 w
  for w in "$@"; do
    [ $first = 1 ] || printf ' '
    quote "$w"
    first=0
  done
  printf '\n'
}
run() {
  if [ "$dry_run" = 1 ]; then show "$@"; return; fi
  show "$@" >&2
  "$@" || die "$1 failed (exit $?)"
}

record=
if [ -n "$boot_id" ]; then
  maker=${RRR_BOOT_RECORD:-$default_maker}
  [ -x "$maker" ] || die "no rrr-boot-record at $maker (build it: cmake --build build --target rrr-boot-record; or set RRR_BOOT_RECORD)"
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  record=$tmp/boot_record.bin
  [ "$tool" != openocd ] || tcl_safe "$record" "the temporary directory"
  make_args=(--boot-id "$boot_id")
  [ -z "$period_us" ] || make_args+=(--period-us "$period_us")
  # Run in a dry run too: rrr-boot-record refuses what the firmware's parser would (exit 2).
  rc=0
  "$maker" "${make_args[@]}" -o "$record" > /dev/null || rc=$?
  [ $rc = 0 ] || { [ $rc = 2 ] && exit 2; die "rrr-boot-record failed (exit $rc)"; }
  [ "$dry_run" = 0 ] || show "$maker" "${make_args[@]}" -o "$record"
else
  echo "$me: no --boot-id: the boot record at $record_addr is left as it is" >&2
fi

if [ "$tool" = openocd ]; then
  # The board file sources only target/stm32f4x.cfg; the adapter comes from the interface file.
  # `program` erases what it writes (flash write_image erase); the record's sector is 11.
  cmds=(-f "$interface_cfg" -f board/olimex_stm32_h405.cfg -c "program $elf verify")
  [ -z "$record" ] || cmds+=(-c "program $record $record_addr verify")
  run "$program" "${cmds[@]}" -c "reset run" -c shutdown
else
  # The record first, so that the reset after the image starts the firmware with it in place.
  [ -z "$record" ] || run "$program" write "$record" "$record_addr"
  run "$program" --reset write "$bin" "$image_addr"
fi
[ "$dry_run" = 0 ] || echo "$me: dry run: nothing was flashed" >&2
