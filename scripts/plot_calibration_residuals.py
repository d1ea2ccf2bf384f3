#!/usr/bin/python3
"""Picture of self-calibration's loop residuals over the workspace, from the CSV that
`rrr calibrate kinematics --residuals FILE` writes: each identification pose where the camera
measured it, coloured by the largest of its three loop-closure residuals, at the start model
(left) and with the identified model (right; ringed: the poses the robust loss down-weighted).
The design repeats positions at several rotations: those poses are drawn on a small circle
around their position; the marker points up for a positive rotation, down for a negative one.
Each panel has its own colour scale, since the two differ by two to three orders of magnitude.
  usage: scripts/plot_calibration_residuals.py CSV [CSV ...] PNG
         one row of panels per CSV. Atomic: drawn to PNG.partial.png, then renamed."""
import csv
import math
import os
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COLUMNS = ["pose", "x_mm", "y_mm", "phi_deg", "start_r1_um", "start_r2_um", "start_r3_um", "identified_r1_um",
           "identified_r2_um", "identified_r3_um", "down_weighted"]


def fail(msg):
    sys.exit(f"plot_calibration_residuals: {msg}")


def read(path):
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        fail(f"cannot read {path}: {e}")
    if not rows:
        fail(f"{path}: no rows")
    missing = [c for c in COLUMNS if c not in rows[0]]
    if missing:
        fail(f"{path}: missing columns {', '.join(missing)} (written by rrr calibrate kinematics --residuals)")
    return rows


def worst(r, which):
    return max(abs(float(r[f"{which}_r{i}_um"])) for i in (1, 2, 3))


def spread(rows, radius_mm=5.0):
    """Plot positions: poses that share a position (to 1 mm) on a circle around it, by rotation."""
    groups = {}
    for i, r in enumerate(rows):
        groups.setdefault((round(float(r["x_mm"])), round(float(r["y_mm"]))), []).append(i)
    xy = [None] * len(rows)
    for members in groups.values():
        members.sort(key=lambda i: float(rows[i]["phi_deg"]))
        for k, i in enumerate(members):
            x, y = float(rows[i]["x_mm"]), float(rows[i]["y_mm"])
            if len(members) > 1:
                a = 2 * math.pi * k / len(members) + math.pi / 2
                x, y = x + radius_mm * math.cos(a), y + radius_mm * math.sin(a)
            xy[i] = (x, y)
    return xy


def main():
    if len(sys.argv) < 3:
        fail("usage: plot_calibration_residuals.py CSV [CSV ...] PNG")
    srcs, dst = sys.argv[1:-1], sys.argv[-1]
    tables = [(os.path.splitext(os.path.basename(s))[0], read(s)) for s in srcs]
    fig, axs = plt.subplots(len(tables), 2, figsize=(12, 5.0 * len(tables)), dpi=100, squeeze=False)
    for row, (name, rows) in enumerate(tables):
        xy = spread(rows)
        x = [p[0] for p in xy]
        y = [p[1] for p in xy]
        for col, (which, title) in enumerate([("start", "at the start model"), ("identified", "identified")]):
            ax = axs[row][col]
            v = [worst(r, which) for r in rows]
            # Marker by rotation: up for positive, down for negative, a circle near zero.
            sc = None
            for mk, keep in (("^", lambda p: p > 0.5), ("v", lambda p: p < -0.5), ("o", lambda p: abs(p) <= 0.5)):
                idx = [i for i, r in enumerate(rows) if keep(float(r["phi_deg"]))]
                if idx:
                    sc = ax.scatter([x[i] for i in idx], [y[i] for i in idx], c=[v[i] for i in idx], cmap="viridis",
                                    marker=mk, s=80, edgecolors="k", linewidths=0.4, vmin=0, vmax=max(v))
            cb = fig.colorbar(sc, ax=ax)
            cb.set_label("largest loop residual of the pose (um)")
            if which == "identified":
                dw = [(xi, yi) for xi, yi, r in zip(x, y, rows) if r["down_weighted"] == "1"]
                if dw:
                    ax.scatter([p[0] for p in dw], [p[1] for p in dw], s=260, facecolors="none",
                               edgecolors="tab:red", linewidths=1.5)
            for xi, yi, r in zip(x, y, rows):
                ax.annotate(r["pose"], (xi, yi), textcoords="offset points", xytext=(5, 3), fontsize=6)
            v_sorted = sorted(v)
            med = 0.5 * (v_sorted[(len(v) - 1) // 2] + v_sorted[len(v) // 2])
            note = ""
            if which == "identified":
                dwn = [r["pose"] for r in rows if r["down_weighted"] == "1"]
                note = f"; down-weighted (red ring): {', '.join(dwn) if dwn else 'none'}"
            ax.set_title(f"{name}: {title}\nmedian {med:.3g} um, worst {max(v):.3g} um{note}", fontsize=10)
            ax.set_xlabel("x (mm); rotation +, -: marker up, down; one position's poses spread 5 mm")
            ax.set_ylabel("y (mm)")
            ax.set_aspect("equal")
            ax.grid(alpha=0.3)
    fig.tight_layout()
    tmp = dst + ".partial.png"
    os.makedirs(os.path.dirname(os.path.abspath(dst)) or ".", exist_ok=True)
    fig.savefig(tmp, format="png")
    plt.close(fig)
    os.replace(tmp, dst)
    print(f"wrote {dst}")


if __name__ == "__main__":
    main()
