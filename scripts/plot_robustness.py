#!/usr/bin/python3
"""The robustness map (rrr robustness): one panel per stage variant and controller, the model's
play across and the stage's play up; each cell coloured by its mean adjustments, labelled with
the mean, the maximum and the converged runs, and crossed out where a run did not converge or
the fuzzy-PI needed more than the bound.

usage: plot_robustness.py ROBUSTNESS.csv OUT.png [--bound 3]"""
import argparse
import csv
import sys
from collections import OrderedDict

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv")
    ap.add_argument("png")
    ap.add_argument("--bound", type=int, default=3)
    a = ap.parse_args()
    with open(a.csv, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"plot_robustness: no cells in {a.csv}")
    variants = list(OrderedDict.fromkeys(r["variant"] for r in rows))
    controllers = list(OrderedDict.fromkeys(r["controller"] for r in rows))
    # The model's own play ("identified") first, then the plays it was given, in order.
    mplays = sorted({r["model_play_urad"] for r in rows},
                    key=lambda m: (-1.0 if m == "identified" else float(m)))
    splays = sorted({float(r["stage_play_urad"]) for r in rows})
    vmax = max(3.0, max(float(r["mean_adjustments"]) for r in rows))
    fig, axes = plt.subplots(len(variants), len(controllers), squeeze=False,
                             figsize=(2.4 + 0.85 * len(mplays) * len(controllers),
                                      1.0 + 0.6 * len(splays) * len(variants)), layout="constrained")
    image = None
    for vi, v in enumerate(variants):
        for ci, c in enumerate(controllers):
            ax = axes[vi][ci]
            grid = np.full((len(splays), len(mplays)), np.nan)
            cells = [r for r in rows if r["variant"] == v and r["controller"] == c]
            for r in cells:
                i = splays.index(float(r["stage_play_urad"]))
                j = mplays.index(r["model_play_urad"])
                grid[i, j] = float(r["mean_adjustments"])
            image = ax.imshow(grid, origin="lower", cmap="viridis", vmin=0, vmax=vmax, aspect="auto")
            for r in cells:
                i = splays.index(float(r["stage_play_urad"]))
                j = mplays.index(r["model_play_urad"])
                runs, conv = int(r["runs"]), int(r["converged"])
                mean, mx = float(r["mean_adjustments"]), int(r["max_adjustments"])
                ok = int(r["meets_bound"]) == 1
                colour = "white" if mean < 0.6 * vmax else "black"
                text = f"{mean:.2f}/{mx}" + ("" if conv == runs else f"\n{conv}/{runs} conv")
                ax.text(j, i, text, ha="center", va="center", fontsize=7, color=colour if ok else "red",
                        fontweight="normal" if ok else "bold")
                if not ok:
                    ax.plot([j - 0.45, j + 0.45], [i - 0.45, i + 0.45], color="red", lw=1)
            ax.set_xticks(range(len(mplays)))
            ax.set_xticklabels(["as\nidentified" if m == "identified" else f"{float(m) / 1000:g}" for m in mplays],
                               fontsize=7)
            ax.set_yticks(range(len(splays)))
            ax.set_yticklabels([f"{s / 1000:g}" for s in splays], fontsize=7)
            if vi == len(variants) - 1:
                ax.set_xlabel("model's play (mrad)", fontsize=8)
            if ci == 0:
                ax.set_ylabel(f"{v}\nstage's play (mrad)", fontsize=8)
            runs = int(cells[0]["runs"]) if cells else 0
            ax.set_title(f"{c}, {v} ({runs} runs a cell)", fontsize=8)
    fig.colorbar(image, ax=axes.ravel().tolist(), shrink=0.6, label="mean adjustments (label: mean/max)")
    fig.suptitle(f"Convergence to tolerance over what the model gets wrong (bound: fuzzy-PI <= {a.bound} "
                 "adjustments, every run converged; red: missed)", fontsize=9)
    fig.savefig(a.png, dpi=110)
    print(f"plot_robustness: {a.png}")


if __name__ == "__main__":
    main()
