#!/usr/bin/python3
"""Draws the stage's workspace at one orientation (like Fig. 12 of the paper): the reachable
region coloured by the condition number of the homogeneous Jacobian, singular cells, the
inscribed circle about home and the 150 mm test square. Input: the grid CSV `rrr workspace`
writes (x_mm,y_mm,status,condition).

Atomic: the picture is drawn to OUT.partial.EXT beside OUT and renamed into place only when
complete; a grid that is incomplete or foreign stops the script before anything is written."""
import argparse
import csv
import math
import os
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap, LogNorm  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--grid", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--model", default="")
    ap.add_argument("--phi-rad", type=float, default=0.0)
    ap.add_argument("--inscribed-mm", type=float, required=True)
    ap.add_argument("--square-mm", type=float, default=150.0)
    ap.add_argument("--singular-bound", type=float, default=100.0)
    a = ap.parse_args()

    xs, ys, st, cond = [], [], [], []
    try:
        with open(a.grid, newline="") as f:
            text = f.read()
    except OSError as e:
        sys.exit(f"plot_workspace: cannot read {a.grid}: {e.strerror}")
    if not text.endswith("\n"):
        sys.exit(f"plot_workspace: {a.grid}: the last line is incomplete: not a finished grid")
    reader = csv.reader(text.splitlines())
    if next(reader, None) != ["x_mm", "y_mm", "status", "condition"]:
        sys.exit(f"plot_workspace: {a.grid}: header is not x_mm,y_mm,status,condition")
    for n, row in enumerate(reader, start=2):
        try:
            if len(row) != 4:
                raise ValueError(f"{len(row)} fields, expected 4")
            xs.append(float(row[0]))
            ys.append(float(row[1]))
            st.append(row[2])
            cond.append(float(row[3]))
        except ValueError as e:
            sys.exit(f"plot_workspace: {a.grid}: line {n} is not a complete row ({e})")
    if not xs:
        sys.exit(f"plot_workspace: {a.grid}: no cells")
    ux, uy = sorted(set(xs)), sorted(set(ys))
    ix = {v: i for i, v in enumerate(ux)}
    iy = {v: i for i, v in enumerate(uy)}
    k = np.full((len(uy), len(ux)), np.nan)
    sing = np.zeros((len(uy), len(ux)))
    for x, y, s, c in zip(xs, ys, st, cond):
        if s == "ok":
            k[iy[y], ix[x]] = c
        elif s == "singular":
            sing[iy[y], ix[x]] = 1.0
    step = ux[1] - ux[0] if len(ux) > 1 else 1.0
    ext = [ux[0] - step / 2, ux[-1] + step / 2, uy[0] - step / 2, uy[-1] + step / 2]

    fig, ax = plt.subplots(figsize=(7.5, 6.5), dpi=120)
    im = ax.imshow(k, origin="lower", extent=ext, cmap="viridis_r",
                   norm=LogNorm(vmin=1.0, vmax=a.singular_bound), interpolation="nearest")
    sing_masked = np.ma.masked_where(sing == 0, sing)
    ax.imshow(sing_masked, origin="lower", extent=ext, cmap=ListedColormap(["red"]), vmin=0, vmax=1,
              interpolation="nearest")
    cb = fig.colorbar(im, ax=ax, shrink=0.85)
    cb.set_label("condition number of J diag(1, 1, 1/h)  (log)")
    t = np.linspace(0, 2 * math.pi, 721)
    r = a.inscribed_mm
    ax.plot(r * np.cos(t), r * np.sin(t), "--", color="magenta", lw=1.5,
            label=f"inscribed circle r = {r:.2f} mm")
    s = a.square_mm / 2
    ax.plot([-s, s, s, -s, -s], [-s, -s, s, s, -s], "-", color="black", lw=1.5,
            label=f"test square {a.square_mm:.0f} mm")
    g = [-60, -30, 0, 30, 60]
    px = [x for x in g for y in g if (x, y) != (0, 0)]
    py = [y for x in g for y in g if (x, y) != (0, 0)]
    ax.plot(px, py, "k+", ms=6, label="24 test points")
    ax.plot([], [], "s", color="red", label=f"singular (condition > {a.singular_bound:g})")
    ax.set_xlabel("x (mm, stage frame)")
    ax.set_ylabel("y (mm, stage frame)")
    ax.set_aspect("equal")
    ax.set_title(f"Workspace of model '{a.model}' at phi = {math.degrees(a.phi_rad):.2f} deg")
    ax.legend(loc="lower right", fontsize=8, framealpha=0.85)
    fig.tight_layout()
    # Written beside the target and renamed, so a killed run never leaves half a picture.
    root, ext = os.path.splitext(a.out)
    fmt = ext[1:].lower() or "png"
    tmp = f"{root}.partial.{fmt}"
    try:
        fig.savefig(tmp, format=fmt)
        plt.close(fig)
        os.replace(tmp, a.out)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


if __name__ == "__main__":
    main()
