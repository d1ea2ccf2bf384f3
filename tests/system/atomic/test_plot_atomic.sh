#!/usr/bin/env bash
# The plotting scripts replace their pictures whole. On synthetic inputs, after a first complete
# plot, each of these must leave every earlier picture byte-identical and no temporary behind
# (or, after a kill, only a *.partial.* one):
#   plot_experiment.py: a truncated results.csv; a corrupt trajectory (fails after two figures
#   were drawn); SIGKILL inside the second savefig; a PARTIAL marker without results.csv.
#   plot_workspace.py: a truncated grid; SIGKILL inside savefig.
# Also: with a PARTIAL marker the script says it draws the last complete run, and --partial
# draws the unfinished rows into partial_fig*.png only.
# Arguments: SCRIPTS_DIR. RRR_PYTHON overrides /usr/bin/python3 (it needs matplotlib).
set -euo pipefail
export LC_ALL=C
scripts=$1
here=$(cd "$(dirname "$0")" && pwd)
py=${RRR_PYTHON:-/usr/bin/python3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; ls -la "$work"/* 2>/dev/null || true; exit 1; }
d=$work/ex

header=controller,model,point,x_mm,y_mm,first_move_error_um,adjustments,final_error_x_um,final_error_y_um,final_error_phi_urad,measured_error_x_um,measured_error_y_um,converged,sim_time_s
# results.csv with every point for theoretical and modified-1; ADJ adjustments each.
results() {
  echo "$header"
  for m in theoretical modified-1; do
    for p in $(seq 24); do echo "fuzzy-pi,$m,$p,30.000,60.000,120.000,$1,1.0000,-1.0000,0.5000,1.0000,-1.0000,1,2.5000"; done
  done
}
trajectory() {
  echo "t_s,x_mm,y_mm,phi_rad"
  for k in $(seq 0 200); do
    awk -v k="$k" 'BEGIN { printf "%.4f,%.7f,%.7f,%.9f\n", k * 0.01, 30 * (1 - exp(-k / 20)), 60 * (1 - exp(-k / 20)), 0 }'
  done
}
temporaries() { (cd "$1" && ls -1A | grep '\.partial' || true); }
same_as_first() { (cd "$d" && sha256sum --quiet -c "$work/first.sum") || fail "$1: the earlier pictures changed"; }

mkdir -p "$d"
results 1 >"$d/results.csv"
trajectory >"$d/trajectory_fuzzy-pi_modified-1_point4.csv"
head -4 "$d/trajectory_fuzzy-pi_modified-1_point4.csv" >"$d/trajectory_fuzzy-pi_modified-1_point4_evaluations.csv"
"$py" "$scripts/plot_experiment.py" --dir "$d" 2>"$work/err" || { cat "$work/err"; fail "first plot failed"; }
for f in fig17_theoretical.png fig18_modified.png fig19_fuzzy_pi_trajectory.png; do [ -s "$d/$f" ] || fail "no $f"; done
[ -z "$(temporaries "$d")" ] || fail "temporaries after a complete plot: $(temporaries "$d")"
(cd "$d" && sha256sum -- fig*.png) >"$work/first.sum"
cp "$d/results.csv" "$work/results.good"
results 7 >"$work/results.other"  # other data: a figure drawn from it would differ

echo "== plot_experiment.py on a truncated results.csv"
head -c -30 "$work/results.other" >"$d/results.csv"
if "$py" "$scripts/plot_experiment.py" --dir "$d" 2>"$work/err"; then fail "a truncated results.csv was plotted"; fi
grep -q 'incomplete' "$work/err" || fail "no word of the incomplete line: $(cat "$work/err")"
same_as_first "truncated results.csv"
[ -z "$(temporaries "$d")" ] || fail "temporaries left: $(temporaries "$d")"

echo "== plot_experiment.py failing after two figures (a corrupt trajectory file)"
cp "$work/results.other" "$d/results.csv"
cp "$d/trajectory_fuzzy-pi_modified-1_point4.csv" "$work/trajectory.good"
echo "1.0,2.0" >>"$d/trajectory_fuzzy-pi_modified-1_point4.csv"
if "$py" "$scripts/plot_experiment.py" --dir "$d" 2>"$work/err"; then fail "a corrupt trajectory was plotted"; fi
same_as_first "corrupt trajectory"
[ -z "$(temporaries "$d")" ] || fail "temporaries left: $(temporaries "$d")"
cp "$work/trajectory.good" "$d/trajectory_fuzzy-pi_modified-1_point4.csv"

echo "== plot_experiment.py killed inside the second savefig"
rc=0; "$py" "$here/kill_in_savefig.py" 2 "$scripts/plot_experiment.py" --dir "$d" 2>"$work/err" || rc=$?
[ "$rc" = 137 ] || fail "the kill did not happen (status $rc): $(cat "$work/err")"
same_as_first "kill in savefig"
[ "$(temporaries "$d" | tr '\n' ' ')" = "fig17_theoretical.png.partial.png fig18_modified.png.partial.png " ] ||
  fail "after the kill expected the two drawn figures as .partial.png, found: $(temporaries "$d" | tr '\n' ' ')"
rm -f "$d"/*.partial.png

echo "== plot_experiment.py beside an unfinished run (DIR/PARTIAL)"
cp "$work/results.good" "$d/results.csv"
printf '# unfinished\nstate,running\nruns_planned,48\nruns_done,3\n' >"$d/PARTIAL"
head -4 "$work/results.other" >"$d/results.csv.partial"
"$py" "$scripts/plot_experiment.py" --dir "$d" 2>"$work/err" || { cat "$work/err"; fail "plot beside PARTIAL failed"; }
grep -q 'did not finish.*drawing the last complete run' "$work/err" || fail "no word of the unfinished run: $(cat "$work/err")"
"$py" "$scripts/plot_experiment.py" --dir "$d" --partial 2>"$work/err" || { cat "$work/err"; fail "--partial failed"; }
grep -q '3 of 48 runs.*marked PARTIAL' "$work/err" || fail "--partial did not say so: $(cat "$work/err")"
[ -s "$d/partial_fig17_theoretical.png" ] || fail "--partial drew no partial_fig17_theoretical.png"
same_as_first "--partial"
mv "$d/results.csv" "$work/results.kept"
if "$py" "$scripts/plot_experiment.py" --dir "$d" 2>"$work/err"; then fail "plotted with no complete results.csv"; fi
grep -q 'no complete results' "$work/err" || fail "no word of the missing results: $(cat "$work/err")"
same_as_first "no results.csv"

echo "== plot_workspace.py"
w=$work/ws
mkdir -p "$w"
{ echo "x_mm,y_mm,status,condition"
  for y in -2 0 2; do for x in -2 0 2; do echo "$x,$y,ok,$((3 + x + y))"; done; done; } >"$w/grid.csv"
ws=("$scripts/plot_workspace.py" --grid "$w/grid.csv" --out "$w/workspace.png" --inscribed-mm 1)
"$py" "${ws[@]}" 2>"$work/err" || { cat "$work/err"; fail "first workspace plot failed"; }
sum=$(sha256sum <"$w/workspace.png")
sed -i 's/,ok,/,singular,/' "$w/grid.csv"  # other data
cp "$w/grid.csv" "$work/grid.other"
head -c -3 "$work/grid.other" >"$w/grid.csv"
if "$py" "${ws[@]}" 2>"$work/err"; then fail "a truncated grid was plotted"; fi
[ "$(sha256sum <"$w/workspace.png")" = "$sum" ] || fail "a truncated grid changed workspace.png"
[ -z "$(temporaries "$w")" ] || fail "temporaries left: $(temporaries "$w")"
cp "$work/grid.other" "$w/grid.csv"
rc=0; "$py" "$here/kill_in_savefig.py" 1 "${ws[@]}" 2>"$work/err" || rc=$?
[ "$rc" = 137 ] || fail "the kill did not happen (status $rc): $(cat "$work/err")"
[ "$(sha256sum <"$w/workspace.png")" = "$sum" ] || fail "a kill in savefig changed workspace.png"
[ "$(temporaries "$w")" = "workspace.partial.png" ] || fail "after the kill: $(temporaries "$w")"
echo "atomic plot scripts: passed"
