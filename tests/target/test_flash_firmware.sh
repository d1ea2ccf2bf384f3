#!/usr/bin/env bash
# scripts/flash-firmware.sh without a board: --dry-run prints the exact OpenOCD and st-flash
# commands (the boot record's write at 0x080E0000 with --boot-id, none without) and runs no tool;
# a run with stand-in tools runs exactly the commands the dry run printed; bad arguments exit 2,
# a missing ELF or tool exits 1 naming what to build or install. Exits 0 only when all of its
# checks ran and passed.   usage: test_flash_firmware.sh FLASH_SCRIPT RRR_BOOT_RECORD
set -uo pipefail
script=$1
export RRR_BOOT_RECORD=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
checks=0 failed=0
ok() { checks=$((checks + 1)); echo "ok: $1"; }
fail() { checks=$((checks + 1)); failed=$((failed + 1)); echo "FAIL: $1"; }
# run_script ARGS...: exit status in $rc, stdout in $out, stderr in $err
run_script() {
  rc=0
  "$script" "$@" > "$tmp/out" 2> "$tmp/err" || rc=$?
  out=$(cat "$tmp/out") err=$(cat "$tmp/err")
}
# match WHAT REGEX: every line of $out against one line of the pattern (newline-separated), whole.
match() {
  local what=$1 want=$2
  local -a got_lines want_lines
  mapfile -t got_lines <<< "$out"
  mapfile -t want_lines <<< "$want"
  if [ "$rc" != 0 ]; then fail "$what: exit $rc ($err)"; return; fi
  if [ "${#got_lines[@]}" != "${#want_lines[@]}" ]; then fail "$what: ${#got_lines[@]} lines, wanted ${#want_lines[@]}: $out"; return; fi
  local k
  for k in "${!want_lines[@]}"; do
    [[ ${got_lines[k]} =~ ^${want_lines[k]}$ ]] || { fail "$what: line $((k + 1)) '${got_lines[k]}' is not /${want_lines[k]}/"; return; }
  done
  ok "$what"
}
refused() {  # WHAT RC SUBSTRING
  if [ "$rc" != "$2" ]; then fail "$1: exit $rc, wanted $2 ($err)"
  elif [[ $err != *"$3"* ]]; then fail "$1: stderr '$err' lacks '$3'"
  elif [ -n "$out" ]; then fail "$1: printed commands: $out"
  else ok "$1"; fi
}

# A stand-in image: the dry run checks that the files exist, never what is in them.
elf=$tmp/fw.elf
echo elf > "$elf"
echo bin > "$tmp/fw.bin"
q() { printf '%s' "$1" | sed 's/[][\.*^$+?(){}|/]/\\&/g'; }  # a literal in a regex
E=$(q "$elf") B=$(q "$tmp/fw.bin") M=$(q "$RRR_BOOT_RECORD")
R="(/[^ ']+/boot_record\.bin)"
ocd_head="openocd -f interface/stlink\.cfg -f board/olimex_stm32_h405\.cfg -c 'program $E verify'"
ocd_tail="-c 'reset run' -c shutdown"

# A stand-in for each tool: records its arguments; the dry runs must not call it.
for t in openocd st-flash; do
  printf '#!/bin/sh\n[ ! -s "$0.calls" ] || echo -- >> "$0.calls"\nprintf "%%s\\n" "$@" >> "$0.calls"\n' > "$tmp/$t"
  chmod +x "$tmp/$t"
done

run_script --dry-run --elf "$elf"
match "openocd, no record" "$ocd_head $ocd_tail"
run_script --dry-run --elf "$elf" --boot-id 5 --period-us 2000
match "openocd with a record at 0x080E0000" "$M --boot-id 5 --period-us 2000 -o $R
$ocd_head -c 'program $R 0x080E0000 verify' $ocd_tail"
rec=$(sed -n 1p <<< "$out" | awk '{ print $NF }')
[ -n "$rec" ] && [ ! -e "$rec" ] && ok "the dry run's record is removed after it" || fail "the dry run left $rec"
run_script --dry-run --elf "$elf" --boot-id 5 --interface olimex-arm-usb-ocd-h
match "openocd on the ARM-USB-OCD-H" "$M --boot-id 5 -o $R
openocd -f interface/ftdi/olimex-arm-usb-ocd-h\.cfg -f board/olimex_stm32_h405\.cfg -c 'program $E verify' -c 'program $R 0x080E0000 verify' $ocd_tail"
run_script --dry-run --elf "$elf" --interface olimex-arm-usb-tiny-h
match "openocd on the ARM-USB-TINY-H" "openocd -f interface/ftdi/olimex-arm-usb-tiny-h\.cfg -f board/olimex_stm32_h405\.cfg -c 'program $E verify' $ocd_tail"
run_script --dry-run --tool st-flash --elf "$elf" --boot-id 9
match "st-flash with a record, the record first" "$M --boot-id 9 -o $R
st-flash write $R 0x080E0000
st-flash --reset write $B 0x08000000"
run_script --dry-run --tool st-flash --elf "$elf"
match "st-flash, no record" "st-flash --reset write $B 0x08000000"
[ ! -e "$tmp/openocd.calls" ] && [ ! -e "$tmp/st-flash.calls" ] && ok "dry runs called no tool" ||
  fail "a dry run called a tool"

# Not dry: the stand-ins are run with exactly the words the dry run printed (read back as a shell
# would read them), but for the record's temporary directory, which differs from run to run.
words() { local -a w; eval "w=($1)"; printf '%s\n' "${w[@]:1}"; }
norm() { sed -E 's#^/[^ ]+/boot_record\.bin#RECORD#'; }
run_script --dry-run --elf "$elf" --boot-id 6
want=$(words "$(sed -n 2p <<< "$out")" | sed -E 's#^program /[^ ]+/boot_record\.bin#program RECORD#')
OPENOCD=$tmp/openocd run_script --elf "$elf" --boot-id 6
got=$(sed -E 's#^program /[^ ]+/boot_record\.bin#program RECORD#' "$tmp/openocd.calls" 2>/dev/null)
[ "$rc" = 0 ] && [ -n "$want" ] && [ "$got" = "$want" ] && ok "openocd is run with the printed command" ||
  fail "openocd ran '$got' (exit $rc), the dry run printed '$want'"
run_script --dry-run --tool st-flash --elf "$elf" --boot-id 6
want=$( (words "$(sed -n 2p <<< "$out")"; echo --; words "$(sed -n 3p <<< "$out")") | norm)
ST_FLASH=$tmp/st-flash run_script --tool st-flash --elf "$elf" --boot-id 6
got=$(norm < "$tmp/st-flash.calls" 2>/dev/null)
[ "$rc" = 0 ] && [ "$got" = "$want" ] && [ "$(grep -c . <<< "$got")" = 8 ] &&
  ok "st-flash is run with the printed commands" || fail "st-flash ran '$got' (exit $rc), the dry run printed '$want'"

# Refusals.
run_script --dry-run --elf "$elf" --interface jlink
refused "a bad --interface" 2 "--interface 'jlink': expected stlink, olimex-arm-usb-ocd-h or olimex-arm-usb-tiny-h"
run_script --dry-run --tool st-flash --elf "$elf" --interface olimex-arm-usb-tiny-h
refused "an Olimex adapter with st-flash" 2 "st-flash drives an ST-LINK only"
run_script --dry-run --tool pyocd --elf "$elf"
refused "a bad --tool" 2 "--tool 'pyocd': expected openocd or st-flash"
run_script --dry-run --elf "$elf" --boot-id 1 --period-us 20000
refused "a bad period, with the parser's message" 2 "boot record: servo period outside 100..10000 us"
run_script --dry-run --elf "$elf" --period-us 500
refused "--period-us without --boot-id" 2 "--period-us needs --boot-id"
run_script --dry-run --elf "$elf" --boot-id
refused "--boot-id without a value" 2 "--boot-id needs a value"
run_script --dry-run --elf "$tmp/none.elf"
refused "a missing ELF" 1 "no firmware ELF at $tmp/none.elf"
rm "$tmp/fw.bin"
run_script --dry-run --tool st-flash --elf "$elf"
refused "st-flash without the .bin" 1 "there is no $tmp/fw.bin beside the ELF"
OPENOCD=$tmp/no-openocd run_script --elf "$elf"
refused "a missing openocd" 1 "no-openocd not found (Debian package: openocd"
echo bin > "$tmp/fw.bin"
ST_FLASH=$tmp/no-st-flash run_script --tool st-flash --elf "$elf"
refused "a missing st-flash" 1 "no-st-flash not found (Debian package: stlink-tools"

want=20
echo "$checks checks, $failed failed"
[ "$checks" = "$want" ] || { echo "FAIL: $checks checks ran, $want expected"; exit 1; }
[ "$failed" = 0 ]
