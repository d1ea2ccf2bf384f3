#!/usr/bin/python3
"""The tolerance curve (scripts/tolerance-curve.sh): reads OUT_DIR/MODEL/TOL/results.csv, writes
OUT_DIR/tolerance_curve.csv (tolerance, model, controller, runs, converged, mean and max
adjustments, worst final error by the truth, runs ended early) and draws
OUT_DIR/tolerance_curve.png: mean (line) and max (dashed) adjustments against the tolerance per
model and controller, the 3-adjustment bound, and the share of runs converged.

usage: plot_tolerance_curve.py OUT_DIR"""
import csv
import os
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402



def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    rows = []
    for model in sorted(os.listdir(out)):
        mdir = os.path.join(out, model)
        if not os.path.isdir(mdir):
            continue
        for tol in os.listdir(mdir):
            path = os.path.join(mdir, tol, "results.csv")
            if not os.path.exists(path):
                continue
            with open(path, newline="") as f:
                runs = list(csv.DictReader(f))
            for controller in sorted({r["controller"] for r in runs}):
                rr = [r for r in runs if r["controller"] == controller]
                adj = [int(r["adjustments"]) for r in rr]
                final = [max(abs(float(r["final_error_x_um"])), abs(float(r["final_error_y_um"]))) for r in rr]
                rows.append({"tolerance_um": float(tol), "model": model, "controller": controller, "runs": len(rr),
                             "converged": sum(int(r["converged"]) for r in rr),
                             "mean_adjustments": sum(adj) / len(adj), "max_adjustments": max(adj),
                             "worst_final_um": max(final)})
    if not rows:
        sys.exit(f"plot_tolerance_curve: no results under {out}")
    rows.sort(key=lambda r: (r["model"], r["controller"], -r["tolerance_um"]))
    with open(os.path.join(out, "tolerance_curve.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.3f}" if isinstance(v, float) else v) for k, v in r.items()})
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(7.5, 6.5), sharex=True, height_ratios=[3, 1.3],
                                  layout="constrained")
    colours = {"fuzzy-pi": "tab:blue", "pi": "tab:orange"}
    markers = {}
    for key in sorted({(r["model"], r["controller"]) for r in rows}):
        rr = [r for r in rows if (r["model"], r["controller"]) == key]
        tol = [r["tolerance_um"] for r in rr]
        m = markers.setdefault(key[0], "o^sv"[len(markers) % 4])
        label = f"{key[1]}, {key[0]}"
        ax.plot(tol, [r["mean_adjustments"] for r in rr], marker=m, color=colours.get(key[1]), label=label + " (mean)")
        ax.plot(tol, [r["max_adjustments"] for r in rr], marker=m, ls="--", color=colours.get(key[1]), alpha=0.6,
                label=label + " (max)")
        ax2.plot(tol, [100.0 * r["converged"] / r["runs"] for r in rr], marker=m, color=colours.get(key[1]),
                 label=label)
    ax.axhline(3, color="red", lw=0.8, ls=":", label="bound: 3 adjustments")
    ax.set_xscale("log")
    ax.invert_xaxis()
    ax.set_ylabel("adjustments (24 paper points)")
    ax.set_title("Adjustments against the tolerance asked for, default simulated stage", fontsize=10)
    ax.legend(fontsize=7, ncol=2)
    ax.grid(True, which="both", alpha=0.3)
    ax2.set_ylabel("converged (%)")
    ax2.set_xlabel("tolerance |e_x|, |e_y| (um); phi: the same over h, or 50 urad (_phi50urad)")
    ax2.set_ylim(-5, 105)
    ax2.grid(True, which="both", alpha=0.3)
    path = os.path.join(out, "tolerance_curve.png")
    fig.savefig(path, dpi=110)
    print(f"plot_tolerance_curve: {path} and tolerance_curve.csv")


if __name__ == "__main__":
    main()
