#!/usr/bin/python3
"""Why the paper's conventional PI needed 12-41 adjustments (docs/pi_adjustments.md).

--collect RUNS_DIR: reads RUNS_DIR/NAME/results.csv of every run listed in
docs/data/pi_adjustments_runs.tsv (name, explanation, size, the `rrr experiment` options) and
writes docs/data/pi_adjustments.csv: per run set, controller and control model, the runs,
converged runs, mean, min and max adjustments and the worst final error by the simulator's truth.
Without --collect it draws docs/images/pi_adjustments.png from that CSV: mean (bar) and max
(whisker) adjustments over the modified control models for both controllers per explanation,
and the share of those runs that converged."""
import argparse
import csv
import os
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RUNS_TSV = os.path.join(ROOT, "docs", "data", "pi_adjustments_runs.tsv")
CSV = os.path.join(ROOT, "docs", "data", "pi_adjustments.csv")
PNG = os.path.join(ROOT, "docs", "images", "pi_adjustments.png")
FIELDS = ["name", "explanation", "size", "options", "controller", "model", "runs", "converged",
          "mean_adjustments", "min_adjustments", "max_adjustments", "max_final_error_um"]
MODIFIED = "modified"  # the models whose name starts with it


def run_sets():
    with open(RUNS_TSV, newline="") as f:
        return list(csv.DictReader(f, delimiter="\t"))


def collect(runs_dir):
    rows = []
    for rs in run_sets():
        path = os.path.join(runs_dir, rs["name"], "results.csv")
        if not os.path.exists(path):
            print(f"missing: {path}", file=sys.stderr)
            continue
        groups = {}
        with open(path, newline="") as f:
            for r in csv.DictReader(f):
                groups.setdefault((r["controller"], r["model"]), []).append(r)
        for (controller, model), rr in sorted(groups.items()):
            adj = [int(r["adjustments"]) for r in rr]
            final = [max(abs(float(r["final_error_x_um"])), abs(float(r["final_error_y_um"]))) for r in rr]
            rows.append({"name": rs["name"], "explanation": rs["explanation"], "size": rs["size"],
                         "options": rs["options"], "controller": controller, "model": model,
                         "runs": len(rr), "converged": sum(int(r["converged"]) for r in rr),
                         "mean_adjustments": f"{np.mean(adj):.2f}", "min_adjustments": min(adj),
                         "max_adjustments": max(adj),
                         "max_final_error_um": f"{max(final):.2f}"})
    with open(CSV, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        w.writerows(rows)
    print(f"{len(rows)} rows in {CSV}")


def plot():
    with open(CSV, newline="") as f:
        rows = list(csv.DictReader(f))
    names = []
    for r in rows:
        if r["name"] not in names:
            names.append(r["name"])
    labels, stats = [], {c: [] for c in ("fuzzy-pi", "pi")}
    for n in names:
        rr = [r for r in rows if r["name"] == n and r["model"].startswith(MODIFIED)]
        if not rr:
            continue
        labels.append(f"{rr[0]['explanation']}\n{rr[0]['size']}")
        for c in stats:
            cr = [r for r in rr if r["controller"] == c]
            runs = sum(int(r["runs"]) for r in cr)
            mean = sum(float(r["mean_adjustments"]) * int(r["runs"]) for r in cr) / runs
            stats[c].append((mean, max(int(r["max_adjustments"]) for r in cr),
                             sum(int(r["converged"]) for r in cr) / runs))
    x = np.arange(len(labels))
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(13, 8.5), sharex=True,
                                  gridspec_kw={"height_ratios": [3, 1]})
    colours = {"fuzzy-pi": "tab:blue", "pi": "tab:red"}
    for k, (c, s) in enumerate(stats.items()):
        mean = np.array([v[0] for v in s])
        mx = np.array([v[1] for v in s])
        conv = np.array([v[2] for v in s])
        off = (k - 0.5) * 0.38
        ax.bar(x + off, mean, 0.36, color=colours[c], label=f"{c}: mean (bar), max (whisker)")
        ax.errorbar(x + off, mean, yerr=[np.zeros_like(mean), mx - mean], fmt="none", ecolor="black", capsize=3)
        ax2.bar(x + off, 100 * conv, 0.36, color=colours[c])
        for xi, m, cv in zip(x + off, mean, conv):
            if cv == 0:
                ax.text(xi, m + 1, "none converged", rotation=90, ha="center", va="bottom", fontsize=7)
    ax.axhline(12, color="tab:red", ls="--", lw=1, label="paper, PI: 12 to 41")
    ax.axhline(3, color="tab:blue", ls="--", lw=1, label="paper, fuzzy-PI: 3 or fewer")
    ax.set_ylabel("adjustments (the run's limit: 50 unless named)")
    ax.set_title("Adjustments with the modified control models (4 models x 24 points) under each explanation")
    ax.legend(loc="upper left")
    ax.grid(axis="y", alpha=0.3)
    ax2.set_ylabel("converged (%)")
    ax2.set_ylim(0, 105)
    ax2.grid(axis="y", alpha=0.3)
    ax2.set_xticks(x)
    ax2.set_xticklabels(labels, rotation=55, ha="right", fontsize=8)
    fig.tight_layout()
    tmp = PNG + ".partial.png"
    fig.savefig(tmp, format="png", dpi=90)
    os.replace(tmp, PNG)
    print(f"wrote {PNG}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--collect", metavar="RUNS_DIR", help="write the CSV from these runs' results.csv first")
    a = ap.parse_args()
    if a.collect:
        collect(a.collect)
    plot()


if __name__ == "__main__":
    main()
