#!/usr/bin/python3
"""Pictures of `rrr experiment` (the paper's Figs. 17-20) from DIR/results.csv and the
trajectory files beside it, each only when the run has its rows:
  fig17_theoretical.png        adjustments per test point, theoretical control model
  fig18_modified.png           adjustments per point, the paper's modified models, both controllers
  fig19_fuzzy_pi_trajectory.png / fig20_pi_trajectory.png
                               the trajectory to (30, 60) with control model 1: whole, local,
                               terminal (simulator's truth).
  fig_adjustments_NAME.png     adjustments per point for a model the paper does not have (a
                               model file: NAME is its file name without the extension), titled
                               with the model as the run names it; no paper figure beside it.

Atomic: every figure is drawn to NAME.partial.png beside its final name, and only when all of
them are drawn are they renamed into place, so a failure or a kill part-way leaves the previous
figures as they were. If DIR/PARTIAL exists (a later `rrr experiment` did not finish) the
figures still come from DIR/results.csv, the last complete run, and the script says so;
--partial draws the unfinished run's rows (DIR/results.csv.partial) instead, into
partial_fig17_theoretical.png and partial_fig18_modified.png, stamped PARTIAL."""
import argparse
import csv
import glob
import os
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402


COLUMNS = ["controller", "model", "point", "x_mm", "y_mm", "first_move_error_um", "adjustments",
           "final_error_x_um", "final_error_y_um", "final_error_phi_urad", "measured_error_x_um",
           "measured_error_y_um", "converged", "sim_time_s"]

# Figures drawn so far, as (temporary, final) paths: renamed together by commit().
PENDING = []


def save(fig, path):
    tmp = path + ".partial.png"
    PENDING.append((tmp, path))
    fig.savefig(tmp, format="png")
    plt.close(fig)


def commit():
    for tmp, path in PENDING:
        os.replace(tmp, path)
    PENDING.clear()


def discard():
    for tmp, _ in PENDING:
        try:
            os.remove(tmp)
        except FileNotFoundError:
            pass
    PENDING.clear()


def fail(msg):
    sys.exit(f"plot_experiment: {msg}")


def load_results(path):
    """Every row of a results CSV, checked whole before anything is drawn: a truncated or
    foreign file stops the script with the line that is wrong."""
    try:
        with open(path, newline="") as f:
            text = f.read()
    except OSError as e:
        fail(f"cannot read {path}: {e.strerror}")
    if text and not text.endswith("\n"):
        fail(f"{path}: the last line is incomplete (no line end): not a finished file")
    reader = csv.reader(text.splitlines())
    header = next(reader, None)
    if header != COLUMNS:
        fail(f"{path}: header is not the results header ({','.join(COLUMNS)})")
    rows = []
    for n, fields in enumerate(reader, start=2):
        try:
            if len(fields) != len(COLUMNS):
                raise ValueError(f"{len(fields)} fields, expected {len(COLUMNS)}")
            int(fields[2]), int(fields[6]), int(fields[12])
            for k in (3, 4, 5, 7, 8, 9, 10, 11, 13):
                float(fields[k])
        except ValueError as e:
            fail(f"{path}: line {n} is not a complete row ({e})")
        rows.append(dict(zip(COLUMNS, fields)))
    return rows


def read_marker(d):
    """DIR/PARTIAL as a dict (key,value lines), or None when there is none."""
    path = os.path.join(d, "PARTIAL")
    if not os.path.exists(path):
        return None
    out = {}
    with open(path) as f:
        for line in f:
            if line.startswith("#") or "," not in line:
                continue
            k, v = line.rstrip("\n").split(",", 1)
            out[k] = v
    return out


# The paper's control models: theoretical (Fig. 17) and the four modified ones (Fig. 18, Table 5).
PAPER_MODIFIED = ("modified-1", "modified-2", "modified-3", "modified-4")


def file_stem(model):
    """A model as the run names it (an id or a file path) as a file name part."""
    stem = os.path.splitext(os.path.basename(model))[0] or "model"
    return "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in stem)


def legend(ax, **kw):
    """A legend only where something is labelled (matplotlib warns about an empty one)."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**kw)


def bars(ax, rows, controllers, model, title):
    width = 0.8 / max(1, len(controllers))
    colors = {"fuzzy-pi": "tab:blue", "pi": "tab:orange"}
    most = 0
    for k, c in enumerate(controllers):
        sel = sorted((r for r in rows if r["controller"] == c and r["model"] == model),
                     key=lambda r: int(r["point"]))
        if not sel:
            continue
        pts = np.array([int(r["point"]) for r in sel])
        adj = np.array([int(r["adjustments"]) for r in sel])
        conv = np.array([r["converged"] == "1" for r in sel])
        off = (k - (len(controllers) - 1) / 2) * width
        ax.bar(pts + off, adj, width, color=colors.get(c, "gray"), label=c)
        most = max(most, int(adj.max()))
        for p, a, ok in zip(pts, adj, conv):
            if not ok:
                ax.text(p + off, a, "x", ha="center", va="bottom", color="red")
    ax.set_title(title, fontsize=9)
    ax.set_xticks(range(1, 25))
    ax.tick_params(axis="x", labelsize=7)
    ax.set_ylabel("adjustments")
    ax.yaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    # Adjustments are counts from 0; a run without any keeps the axis at 0..1 and says so.
    ax.set_ylim(0, max(1, most) * 1.1)
    if most == 0:
        ax.text(12.5, 0.5, "no adjustment at any point",
                ha="center", va="center", fontsize=10)
    ax.grid(axis="y", alpha=0.3)


def trajectory(d, controller, point, model, out, label):
    path = os.path.join(d, f"trajectory_{controller}_{model}_point{point}.csv")
    if not os.path.exists(path):
        return False
    t = np.genfromtxt(path, delimiter=",", names=True)
    ev_path = path.replace(".csv", "_evaluations.csv")
    ev = np.genfromtxt(ev_path, delimiter=",", names=True) if os.path.exists(ev_path) else None
    if ev is not None and ev.shape == ():
        ev = ev.reshape(1)
    tx, ty = 30.0, 60.0
    fig, axs = plt.subplots(1, 3, figsize=(14, 4.6), dpi=110)
    # (a) whole movement, mm
    axs[0].plot(t["x_mm"], t["y_mm"], "-", color="tab:blue", lw=1)
    axs[0].plot([0], [0], "ko", ms=4, label="home")
    axs[0].plot([tx], [ty], "r+", ms=12, mew=2, label="target (30, 60)")
    axs[0].set_title("(a) whole movement", fontsize=10)
    axs[0].set_xlabel("x (mm)")
    axs[0].set_ylabel("y (mm)")
    axs[0].set_aspect("equal", adjustable="datalim")
    axs[0].legend(fontsize=8)
    # (b) local, um about the target
    dx = (t["x_mm"] - tx) * 1e3
    dy = (t["y_mm"] - ty) * 1e3
    near = np.hypot(dx, dy) < 3000
    axs[1].plot(dx[near], dy[near], "-", color="tab:blue", lw=1)
    if ev is not None:
        ex, ey = (ev["x_mm"] - tx) * 1e3, (ev["y_mm"] - ty) * 1e3
        axs[1].plot(ex, ey, "o", color="tab:orange", ms=4, label="settled, measured")
        for i, (a, b) in enumerate(zip(ex, ey)):
            axs[1].annotate(str(i), (a, b), fontsize=7, xytext=(3, 3), textcoords="offset points")
    axs[1].plot([0], [0], "r+", ms=12, mew=2)
    axs[1].set_title("(b) local trajectory about the target", fontsize=10)
    axs[1].set_xlabel("x - 30 mm (um)")
    axs[1].set_ylabel("y - 60 mm (um)")
    axs[1].legend(fontsize=8)
    # (c) terminal: error against time, with the 10 um band
    ts = t["t_s"] - t["t_s"][0]
    term = ts >= (ts[np.argmax(np.hypot(dx, dy) < 2000)] if np.any(np.hypot(dx, dy) < 2000) else 0)
    axs[2].plot(ts[term], dx[term], label="e_x", lw=1)
    axs[2].plot(ts[term], dy[term], label="e_y", lw=1)
    axs[2].axhspan(-10, 10, color="green", alpha=0.12, label="+-10 um")
    axs[2].set_ylim(-60, 60)
    axs[2].set_title("(c) terminal trajectory", fontsize=10)
    axs[2].set_xlabel("time since the request (s)")
    axs[2].set_ylabel("error (um, truth)")
    axs[2].legend(fontsize=8)
    fig.suptitle(f"Positioning trajectory to (30, 60), control model {model}, {label}", fontsize=11)
    fig.tight_layout()
    save(fig, out)
    return True


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dir", required=True)
    ap.add_argument("--partial", action="store_true",
                    help="draw the unfinished run's rows (results.csv.partial), marked PARTIAL")
    a = ap.parse_args()
    marker = read_marker(a.dir)
    prefix, stamp = "", ""
    if a.partial:
        if marker is None:
            fail(f"no unfinished run in {a.dir} (no PARTIAL marker): nothing for --partial")
        rows = load_results(os.path.join(a.dir, "results.csv.partial"))
        planned = marker.get("runs_planned", "?")
        prefix, stamp = "partial_", f"PARTIAL: {len(rows)} of {planned} runs (run did not finish) - "
        print(f"plot_experiment: drawing the unfinished run: {len(rows)} of {planned} runs, "
              f"into {prefix}fig*.png, marked PARTIAL", file=sys.stderr)
    else:
        results = os.path.join(a.dir, "results.csv")
        if marker is not None:
            if not os.path.exists(results):
                fail(f"no complete results in {a.dir}: a run did not finish (see {a.dir}/PARTIAL; "
                     "--partial draws its rows, marked PARTIAL)")
            print(f"plot_experiment: {a.dir}/PARTIAL: a later run did not finish "
                  f"({marker.get('runs_done', '?')} of {marker.get('runs_planned', '?')} runs); "
                  f"drawing the last complete run, {results}", file=sys.stderr)
        rows = load_results(results)
    controllers = [c for c in ("fuzzy-pi", "pi") if any(r["controller"] == c for r in rows)]

    models = {r["model"] for r in rows}

    def one_model(m, title, name):
        fig, ax = plt.subplots(figsize=(10, 3.8), dpi=110)
        bars(ax, rows, controllers, m, stamp + title)
        ax.set_xlabel("test point")
        legend(ax)
        fig.tight_layout()
        save(fig, os.path.join(a.dir, prefix + name))

    if "theoretical" in models:
        one_model("theoretical", "Adjustments per test point, theoretical control model", "fig17_theoretical.png")
    for m in sorted(models - set(PAPER_MODIFIED) - {"theoretical"}):
        one_model(m, f"Adjustments per test point, control model {m}", f"fig_adjustments_{file_stem(m)}.png")

    mods = [m for m in PAPER_MODIFIED if m in models]
    if mods:
        fig, axs = plt.subplots(len(mods), 1, figsize=(10, 2.4 * len(mods) + 0.6), dpi=110, sharex=True)
        axs = np.atleast_1d(axs)
        for ax, m in zip(axs, mods):
            note = " (identical to model 3 in Table 5)" if m == "modified-2" else (
                " (identical to model 2 in Table 5)" if m == "modified-3" else "")
            bars(ax, rows, controllers, m, f"{stamp}group {m[-1]}: control model {m}{note}")
        legend(axs[0], fontsize=8, loc="upper left", ncol=2)
        axs[-1].set_xlabel("test point")
        fig.tight_layout()
        save(fig, os.path.join(a.dir, prefix + "fig18_modified.png"))

    if not a.partial:  # an unfinished run has written no trajectory files yet
        trajectory(a.dir, "fuzzy-pi", 4, "modified-1", os.path.join(a.dir, "fig19_fuzzy_pi_trajectory.png"),
                   "fuzzy-adaptive PI")
        trajectory(a.dir, "pi", 4, "modified-1", os.path.join(a.dir, "fig20_pi_trajectory.png"),
                   "conventional PI (Kp = Ki = 1)")
    commit()


if __name__ == "__main__":
    try:
        main()
    finally:
        discard()  # after a failure: the temporaries go, the previous figures stay
