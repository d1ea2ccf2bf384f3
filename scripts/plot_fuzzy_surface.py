#!/usr/bin/python3
"""Draws the fuzzy control surface of dKp or dKi over (e, ec) in the domain [-4, 4] (the paper's
Figs. 10 and 11) from the CSV `rrr fuzzy --out` writes (e,ec,value): a 3-D surface beside a
top view with the rule table's cells marked."""
import argparse
import csv

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--csv", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--table", default="kp")
    a = ap.parse_args()
    e, ec, v = [], [], []
    with open(a.csv, newline="") as f:
        for row in csv.DictReader(f):
            e.append(float(row["e"]))
            ec.append(float(row["ec"]))
            v.append(float(row["value"]))
    e, ec, v = np.array(e), np.array(ec), np.array(v)
    ue, uec = np.unique(e), np.unique(ec)
    name = "\u0394K_p" if a.table == "kp" else "\u0394K_i"
    fig = plt.figure(figsize=(13, 5.8))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)
    if len(ue) * len(uec) == len(v):
        Z = np.full((len(uec), len(ue)), np.nan)
        Z[np.searchsorted(uec, ec), np.searchsorted(ue, e)] = v
        E, EC = np.meshgrid(ue, uec)
        ax.plot_surface(E, EC, Z, cmap="coolwarm", vmin=-4, vmax=4, rcount=81, ccount=81,
                        linewidth=0, antialiased=True, shade=True)
        im = ax2.imshow(Z, origin="lower", extent=(ue[0], ue[-1], uec[0], uec[-1]),
                        cmap="coolwarm", vmin=-4, vmax=4, interpolation="nearest")
    else:
        ax.scatter(e, ec, v, c=v, cmap="coolwarm", vmin=-4, vmax=4, s=4)
        im = ax2.scatter(e, ec, c=v, cmap="coolwarm", vmin=-4, vmax=4, s=6)
    ax.set_xlabel("e (domain)")
    ax.set_ylabel("ec (domain)")
    ax.set_zlabel(name)
    ax.set_xlim(-4, 4)
    ax.set_ylim(-4, 4)
    ax.set_zlim(-4, 4)
    ax.view_init(elev=30, azim=-60)
    labels = ["NB", "NS", "Z", "PS", "PB"]
    ax2.set_xticks([-4, -2, 0, 2, 4], [f"{t}\n{l}" for t, l in zip([-4, -2, 0, 2, 4], labels)])
    ax2.set_yticks([-4, -2, 0, 2, 4], [f"{l} {t}" for t, l in zip([-4, -2, 0, 2, 4], labels)])
    ax2.set_xlabel("e (domain)")
    ax2.set_ylabel("ec (domain)")
    ax2.set_title("top view (output in domain units)")
    fig.colorbar(im, ax=ax2, shrink=0.85, label=name + " (domain; times the output factor / 4)")
    fig.suptitle("Fuzzy control surface of %s (Table %s): min inference, max aggregation, "
                 "maximum-membership defuzzifier" % (name, "1" if a.table == "kp" else "2"))
    fig.tight_layout()
    fig.savefig(a.out, dpi=100)


if __name__ == "__main__":
    main()
