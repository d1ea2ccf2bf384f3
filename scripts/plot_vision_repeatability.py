#!/usr/bin/python3
"""Repeatability of the vision measurement (like Fig. 15 of the paper): the measured x and y of a
static platform, frame by frame, as deviations from their mean (or from a given true pose), in
micrometres, with the 1-sigma in the titles. Input: the CSV `rrr measure` writes; rows without a
pose are counted and left out."""
import argparse
import csv
import math

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--csv", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--true-x-mm", type=float, default=math.nan)
    ap.add_argument("--true-y-mm", type=float, default=math.nan)
    a = ap.parse_args()

    xs, ys, skipped = [], [], 0
    with open(a.csv, newline="") as f:
        for row in csv.DictReader(f):
            if row["x_mm"] == "":
                skipped += 1
                continue
            xs.append(float(row["x_mm"]))
            ys.append(float(row["y_mm"]))
    if not xs:
        raise SystemExit("no rows with a pose in " + a.csv)
    x, y = np.array(xs), np.array(ys)
    ref = "mean"
    cx, cy = x.mean(), y.mean()
    if not math.isnan(a.true_x_mm) and not math.isnan(a.true_y_mm):
        cx, cy, ref = a.true_x_mm, a.true_y_mm, "true pose"
    dx, dy = (x - cx) * 1e3, (y - cy) * 1e3
    sx, sy = dx.std(ddof=1) if len(dx) > 1 else 0.0, dy.std(ddof=1) if len(dy) > 1 else 0.0

    fig, ax = plt.subplots(1, 3, figsize=(13, 4), gridspec_kw={"width_ratios": [2, 2, 1.4]})
    n = np.arange(len(dx))
    ax[0].plot(n, dx, ".", ms=3)
    ax[0].set_title(f"x - {ref}: 1 sigma {sx:.3f} um, mean {dx.mean():+.3f} um")
    ax[1].plot(n, dy, ".", ms=3, color="tab:orange")
    ax[1].set_title(f"y - {ref}: 1 sigma {sy:.3f} um, mean {dy.mean():+.3f} um")
    for k in (0, 1):
        ax[k].set_xlabel("frame")
        ax[k].set_ylabel("um")
        ax[k].axhline(0, color="k", lw=0.5)
        ax[k].grid(alpha=0.3)
    lim = max(1.0, 1.1 * max(np.abs(dx).max(), np.abs(dy).max()))
    ax[2].plot(dx, dy, ".", ms=3, color="tab:green")
    ax[2].set_xlim(-lim, lim)
    ax[2].set_ylim(-lim, lim)
    ax[2].set_aspect("equal")
    ax[2].set_xlabel("x, um")
    ax[2].set_ylabel("y, um")
    ax[2].set_title("x-y")
    ax[2].grid(alpha=0.3)
    note = f"{len(dx)} frames" + (f", {skipped} without a pose" if skipped else "")
    fig.suptitle(f"Vision repeatability, static platform ({note})")
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)


if __name__ == "__main__":
    main()
