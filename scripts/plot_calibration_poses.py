#!/usr/bin/python3
"""Picture of how many poses self-calibration takes, from docs/data/calibration_poses.csv
(scripts/calibration-poses-sweep.sh): left, the first move to the 24 paper points with the
identified model (worst and median) against the number of poses measured (the design's, and
the second round the drives' play may need: hollow grey rings mark the runs that had one), per
start model and flaw seed; right, the stage-clock time the identification's moves and frames take.
  usage: scripts/plot_calibration_poses.py [CSV] [PNG]   (defaults docs/data/calibration_poses.csv,
         docs/images/calibration_poses.png). Atomic: drawn to PNG.partial.png, then renamed."""
import csv
import os
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COLUMNS = ["start_model", "flaw_seed", "poses", "poses_measured", "first_move_max_um", "first_move_median_um",
           "stage_time_s"]
COLOURS = {"theoretical": "tab:blue", "modified-1": "tab:orange"}
MARKERS = ["o", "s", "^", "D"]


def fail(msg):
    sys.exit(f"plot_calibration_poses: {msg}")


def main():
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    src = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "docs", "data", "calibration_poses.csv")
    dst = sys.argv[2] if len(sys.argv) > 2 else os.path.join(root, "docs", "images", "calibration_poses.png")
    try:
        with open(src, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        fail(f"cannot read {src}: {e}")
    if not rows:
        fail(f"{src}: no rows")
    missing = [c for c in COLUMNS if c not in rows[0]]
    if missing:
        fail(f"{src}: missing columns {', '.join(missing)}")

    series = {}
    for r in rows:
        series.setdefault((r["start_model"], r["flaw_seed"]), []).append(r)
    seeds = sorted({r["flaw_seed"] for r in rows})

    fig, axs = plt.subplots(1, 2, figsize=(13, 4.6), dpi=110)
    for (model, seed), rs in sorted(series.items()):
        rs.sort(key=lambda r: int(r["poses_measured"]))
        n = [int(r["poses_measured"]) for r in rs]
        again = [r for r in rs if int(r["poses_measured"]) > int(r["poses"])]
        for ax, col in ((axs[0], "first_move_max_um"), (axs[1], "stage_time_s")):
            ax.plot([int(r["poses_measured"]) for r in again], [float(r[col]) for r in again], ls="none",
                    marker="o", ms=13, mfc="none", mec="0.6", zorder=1)
        c = COLOURS.get(model, "tab:gray")
        m = MARKERS[seeds.index(seed) % len(MARKERS)]
        axs[0].plot(n, [float(r["first_move_max_um"]) for r in rs], color=c, marker=m, ls="-",
                    label=f"from {model}, seed {seed}: worst")
        axs[0].plot(n, [float(r["first_move_median_um"]) for r in rs], color=c, marker=m, ls="--",
                    mfc="none", label=f"from {model}, seed {seed}: median")
        axs[1].plot(n, [float(r["stage_time_s"]) for r in rs], color=c, marker=m, ls="-",
                    label=f"from {model}, seed {seed}")
    axs[0].axhline(10.0, color="tab:red", lw=0.8, ls=":")
    axs[0].text(axs[0].get_xlim()[0], 10.0, " 10 um", color="tab:red", va="bottom", fontsize=8)
    axs[0].set_yscale("log")
    axs[0].set_ylim(0.02, 20.0)  # room for the legend below the curves
    axs[0].set_xlabel("poses measured (design, and second round when the play needs it: grey ring)")
    axs[0].set_ylabel("first move to the 24 paper points (um)")
    axs[0].set_title("first-move error with the identified model")
    axs[0].grid(alpha=0.3, which="both")
    axs[0].legend(fontsize=7, ncol=2, loc="lower center")
    axs[1].set_xlabel("poses measured")
    axs[1].set_ylabel("stage time (s)")
    axs[1].set_title("identification time on the stage's clock (moves, settling, 10 frames a pose)")
    axs[1].title.set_fontsize(10)
    axs[1].grid(alpha=0.3)
    axs[1].legend(fontsize=7)
    fig.tight_layout()
    tmp = dst + ".partial.png"
    os.makedirs(os.path.dirname(os.path.abspath(dst)), exist_ok=True)
    fig.savefig(tmp, format="png")
    plt.close(fig)
    os.replace(tmp, dst)
    print(f"wrote {dst}")


if __name__ == "__main__":
    main()
