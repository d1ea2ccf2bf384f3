#!/usr/bin/env bash
# rrr experiment writes its records atomically. Four runs into one directory:
#  1. killed (SIGKILL) after a few rows, into an empty directory: no final file at all, the
#     run marked unfinished (DIR/PARTIAL) with its rows so far in DIR/results.csv.partial;
#  2. complete: results.csv, summary.txt, trajectories and figures, marker and rows file gone;
#  3. killed after a few rows (a second writer meanwhile refused): every file of run 2
#     byte-identical, nothing of run 3 under a final name, run 3 marked unfinished;
#  4. complete with fewer models: marker gone, run 2's trajectory and figures it did not
#     redraw removed, so the directory holds one run's files.
# Arguments: RRR (the rrr binary).
set -euo pipefail
export LC_ALL=C
rrr=$1
# shellcheck source=../../support/proc_test.sh
source "$(dirname "$0")/../../support/proc_test.sh"
dir=$work/ex
pid=  # the run being killed: SIGKILL at exit too
kill_run() { [ -z "$pid" ] || kill -9 "$pid" 2>/dev/null || true; }
proc_test_exit_hooks+=(kill_run)
fail() { echo "FAIL: $*"; ls -la "$dir" 2>/dev/null || true; exit 1; }
run=(experiment --controller fuzzy-pi --model modified-1 --threads 2)

# Waits until FILE holds N complete lines (the header and N-1 rows) while PID runs.
wait_lines() {
  local file=$1 n=$2 t
  for t in $(seq 600); do
    [ -f "$file" ] && [ "$(grep -c '' "$file")" -ge "$n" ] && return 0
    kill -0 "$pid" 2>/dev/null || fail "the run ended before $file had $n lines"
    sleep 0.05
  done
  fail "no $n lines in $file after 30 s"
}
# The names in DIR other than the unfinished-run ones (PARTIAL, anything with .partial).
finals() { (cd "$dir" && ls -1A | grep -v -e '^PARTIAL$' -e '\.partial' || true); }
field() { grep "^$1," "$dir/PARTIAL" | cut -d, -f2-; }
# The marker and the rows of an unfinished run: counts agree, every row is whole.
check_unfinished() {
  [ -f "$dir/PARTIAL" ] || fail "the killed run left no PARTIAL marker"
  [ "$(field state)" = running ] || fail "PARTIAL state is '$(field state)', expected running"
  [ "$(field runs_planned)" = 24 ] || fail "PARTIAL runs_planned is '$(field runs_planned)', expected 24"
  local rows done
  rows=$(($(grep -c '' "$dir/results.csv.partial") - 1))
  done=$(field runs_done)
  [ "$rows" -ge 2 ] || fail "results.csv.partial holds $rows rows, expected at least 2"
  # The marker is rewritten just after each row: a kill in between leaves it one behind.
  [ "$done" -le "$rows" ] && [ "$done" -ge $((rows - 1)) ] ||
    fail "PARTIAL says $done runs done, results.csv.partial holds $rows rows"
  [ -z "$(tail -c1 "$dir/results.csv.partial")" ] || fail "results.csv.partial ends inside a line"
  awk -F, 'NF != 14 { exit 1 }' "$dir/results.csv.partial" || fail "a row of results.csv.partial is not whole"
  echo "  unfinished run: PARTIAL says $done of 24 runs done, results.csv.partial holds $rows rows"
}

echo "== 1. first run killed after 2 rows"
"$rrr" "${run[@]}" --out "$dir" >"$work/run1.out" 2>&1 & pid=$!
wait_lines "$dir/results.csv.partial" 3
kill -9 "$pid"; wait "$pid" 2>/dev/null || true; pid=
check_unfinished
[ -z "$(finals)" ] || fail "a killed first run left final files: $(finals | tr '\n' ' ')"

echo "== 2. complete run"
"$rrr" "${run[@]}" --out "$dir" >"$work/run2.out" 2>"$work/run2.err" || { cat "$work/run2.err"; fail "run 2 failed"; }
for f in PARTIAL results.csv.partial staged.partial; do [ ! -e "$dir/$f" ] || fail "$f left after a complete run"; done
expected="fig18_modified.png fig19_fuzzy_pi_trajectory.png results.csv summary.txt trajectory_fuzzy-pi_modified-1_point4.csv trajectory_fuzzy-pi_modified-1_point4_evaluations.csv"
[ "$(finals | tr '\n' ' ')" = "$expected " ] || fail "files after run 2: $(finals | tr '\n' ' '), expected $expected"
[ "$(grep -c '' "$dir/results.csv")" = 25 ] || fail "results.csv has $(grep -c '' "$dir/results.csv") lines, expected 25"
grep -q 'modified-1 ' "$dir/summary.txt" || fail "summary.txt has no modified-1 line"
diff <(grep '^fuzzy-pi' "$work/run2.out") <(grep '^fuzzy-pi' "$dir/summary.txt") >/dev/null ||
  fail "summary.txt is not the summary printed"
(cd "$dir" && sha256sum -- *) >"$work/run2.sum"

echo "== 3. second run killed after 2 rows"
"$rrr" "${run[@]}" --out "$dir" >"$work/run3.out" 2>&1 & pid=$!
wait_lines "$dir/results.csv.partial" 3
rc=0; "$rrr" "${run[@]}" --out "$dir" >/dev/null 2>"$work/second.err" || rc=$?
[ "$rc" = 2 ] && grep -q 'another rrr experiment is writing' "$work/second.err" ||
  fail "a second writer to the same directory was not refused (status $rc: $(cat "$work/second.err"))"
kill -9 "$pid"; wait "$pid" 2>/dev/null || true; pid=
(cd "$dir" && sha256sum --quiet -c "$work/run2.sum") || fail "the killed run changed the previous results"
[ "$(finals | tr '\n' ' ')" = "$expected " ] || fail "files after the killed run 3: $(finals | tr '\n' ' ')"
[ ! -e "$dir/staged.partial" ] || fail "staged.partial exists, though the run was killed before staging"
check_unfinished
echo "  results.csv, summary.txt, trajectories and figures of run 2: byte-identical"

echo "== 4. complete run of the theoretical model only"
"$rrr" experiment --controller fuzzy-pi --model theoretical --threads 2 --out "$dir" >/dev/null 2>"$work/run4.err" ||
  { cat "$work/run4.err"; fail "run 4 failed"; }
for f in PARTIAL results.csv.partial staged.partial; do [ ! -e "$dir/$f" ] || fail "$f left after a complete run"; done
expected="fig17_theoretical.png results.csv summary.txt"
[ "$(finals | tr '\n' ' ')" = "$expected " ] || fail "files after run 4: $(finals | tr '\n' ' '), expected $expected"
[ "$(cut -d, -f2 "$dir/results.csv" | sort -u | tr '\n' ' ')" = "model theoretical " ] ||
  fail "results.csv of run 4 holds other models"
echo "atomic experiment records: passed"
