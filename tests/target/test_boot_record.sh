#!/usr/bin/env bash
# rrr-boot-record: a record written is read back with the same values; values the firmware's
# parser refuses are refused when writing, with the parser's message (exit 2) and no file; a
# damaged, short or erased record is refused when reading (exit 1). Exits 0 only when all of its
# checks ran and passed.   usage: test_boot_record.sh RRR_BOOT_RECORD
set -uo pipefail
tool=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
checks=0 failed=0
ok() { checks=$((checks + 1)); echo "ok: $1"; }
fail() { checks=$((checks + 1)); failed=$((failed + 1)); echo "FAIL: $1"; }
# expect WHAT RC_WANTED STDOUT_WANTED STDERR_SUBSTRING -- command...
expect() {
  local what=$1 rc_want=$2 out_want=$3 err_want=$4 rc=0
  shift 5
  "$@" > "$tmp/out" 2> "$tmp/err" || rc=$?
  local out err
  out=$(cat "$tmp/out") err=$(cat "$tmp/err")
  if [ "$rc" != "$rc_want" ]; then fail "$what: exit $rc, wanted $rc_want (stderr: $err)"; return; fi
  if [ -n "$out_want" ] && [ "$out" != "$out_want" ]; then fail "$what: printed '$out', wanted '$out_want'"; return; fi
  if [ -n "$err_want" ] && [[ $err != *"$err_want"* ]]; then fail "$what: stderr '$err' lacks '$err_want'"; return; fi
  ok "$what"
}

# Round trips, the period at both of its bounds and a boot id above 2^32.
expect "write boot id 123456789012, 250 us" 0 "" "" -- "$tool" --boot-id 123456789012 --period-us 250 -o "$tmp/a.bin"
[ "$(stat -c %s "$tmp/a.bin" 2>/dev/null)" = 32 ] && ok "the record is 32 bytes" || fail "the record is not 32 bytes"
expect "read it back" 0 $'boot_id 123456789012\nservo_period_us 250\nlockstep 0' "" -- "$tool" --read "$tmp/a.bin"
expect "write 100 us, lockstep" 0 "" "" -- "$tool" --boot-id 1 --period-us 100 --lockstep -o "$tmp/b.bin"
expect "read 100 us, lockstep" 0 $'boot_id 1\nservo_period_us 100\nlockstep 1' "" -- "$tool" --read "$tmp/b.bin"
expect "write 10000 us" 0 "" "" -- "$tool" --boot-id 9223372036854775807 --period-us 10000 -o "$tmp/c.bin"
expect "read 10000 us, boot id 2^63 - 1" 0 $'boot_id 9223372036854775807\nservo_period_us 10000\nlockstep 0' "" \
  -- "$tool" --read "$tmp/c.bin"
expect "write with the default period" 0 "" "" -- "$tool" --boot-id 42 -o "$tmp/d.bin"
expect "the default period is 1000 us" 0 $'boot_id 42\nservo_period_us 1000\nlockstep 0' "" -- "$tool" --read "$tmp/d.bin"

# Refused when writing: the parser's own messages (boot_config.cpp), and no file left behind.
expect "period 99 us refused" 2 "" "boot record: servo period outside 100..10000 us" \
  -- "$tool" --boot-id 1 --period-us 99 -o "$tmp/bad.bin"
expect "period 10001 us refused" 2 "" "boot record: servo period outside 100..10000 us" \
  -- "$tool" --boot-id 1 --period-us 10001 -o "$tmp/bad.bin"
expect "period 2^32 + 1000 us refused, not wrapped" 2 "" "boot record: servo period outside 100..10000 us" \
  -- "$tool" --boot-id 1 --period-us 4294968296 -o "$tmp/bad.bin"
expect "boot id 0 refused" 2 "" "boot record: boot id must be > 0 and below 2^63" -- "$tool" --boot-id 0 -o "$tmp/bad.bin"
expect "boot id 2^63 refused" 2 "" "boot record: boot id must be > 0 and below 2^63" \
  -- "$tool" --boot-id 9223372036854775808 -o "$tmp/bad.bin"
[ ! -e "$tmp/bad.bin" ] && ok "no file written for a refused record" || fail "a refused record left $tmp/bad.bin"
expect "a negative boot id refused" 2 "" "--boot-id: '-3' is not a whole decimal number" -- "$tool" --boot-id -3 -o "$tmp/bad.bin"
expect "an unknown argument refused" 2 "" "unknown argument '--frob'" -- "$tool" --frob
expect "no -o refused" 2 "" "-o FILE is required" -- "$tool" --boot-id 1
expect "no --boot-id refused" 2 "" "--boot-id is required" -- "$tool" -o "$tmp/bad.bin"

# Refused when reading.
cp "$tmp/a.bin" "$tmp/crc.bin"
printf '\x55' | dd of="$tmp/crc.bin" bs=1 seek=9 conv=notrunc status=none
expect "a damaged boot id refused" 1 "" "boot record: CRC mismatch" -- "$tool" --read "$tmp/crc.bin"
cp "$tmp/a.bin" "$tmp/magic.bin"
printf 'X' | dd of="$tmp/magic.bin" bs=1 seek=0 conv=notrunc status=none
expect "a damaged magic refused" 1 "" "boot record: bad magic" -- "$tool" --read "$tmp/magic.bin"
head -c 31 "$tmp/a.bin" > "$tmp/short.bin"
expect "a short record refused" 1 "" "boot record: shorter than 32 bytes" -- "$tool" --read "$tmp/short.bin"
head -c 32 /dev/zero | tr '\0' '\377' > "$tmp/erased.bin"
expect "an erased sector refused" 1 "" "no boot record in flash" -- "$tool" --read "$tmp/erased.bin"
expect "a missing file refused" 1 "" "cannot open" -- "$tool" --read "$tmp/none.bin"

want=24
echo "$checks checks, $failed failed"
[ "$checks" = "$want" ] || { echo "FAIL: $checks checks ran, $want expected"; exit 1; }
[ "$failed" = 0 ]
