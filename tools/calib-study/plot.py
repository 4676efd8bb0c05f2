#!/usr/bin/python3
"""Figures 3.1-3.5 of the thesis from vgfc-calib-study's study.csv: the mean absolute error of
every parameter against the pixel noise sigma, before (dashed, steps 1-2) and after (solid,
step 3) the final optimisation.

usage: /usr/bin/python3 tools/calib-study/plot.py STUDY.csv OUTDIR
"""
import csv
import os
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load(path):
    before, after = defaultdict(lambda: defaultdict(list)), defaultdict(lambda: defaultdict(list))
    with open(path) as f:
        for row in csv.DictReader(f):
            s, p = float(row["sigma_px"]), row["parameter"]
            before[p][s].append(float(row["error_before"]))
            after[p][s].append(float(row["error_after"]))
    return before, after


def curve(table, p):
    xs = sorted(table[p])
    return xs, [sum(table[p][x]) / len(table[p][x]) for x in xs]


def panel(ax, before, after, params, labels, ylabel, scale=1.0):
    for p, lab, col in zip(params, labels, ["C0", "C1", "C2", "C3", "C4"]):
        x, y = curve(before, p)
        ax.plot(x, [v * scale for v in y], "--", color=col)
        x, y = curve(after, p)
        ax.plot(x, [v * scale for v in y], "-", color=col, label=lab)
    ax.set_xlabel("sigma / px")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    before, after = load(sys.argv[1])
    out = sys.argv[2]
    os.makedirs(out, exist_ok=True)
    for k in (1, 2):
        fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
        panel(axes[0], before, after, [f"alpha{k}", f"beta{k}"], ["alpha", "beta"], "mean |error| / px")
        panel(axes[1], before, after, [f"gamma{k}"], ["gamma"], "mean |error| / px")
        panel(axes[2], before, after, [f"u0{k}", f"v0{k}"], ["u0", "v0"], "mean |error| / px")
        fig.suptitle(f"Figure 3.{k}: intrinsic parameters, camera {k}, before (dashed) and after (solid) step 3")
        fig.tight_layout()
        fig.savefig(os.path.join(out, f"calib_fig3_{k}.png"), dpi=110)
        plt.close(fig)
    for n, pose, title in ((3, "T_c1_c2", "T_c1_c2 (thesis T_c2^c1)"), (4, "T_c1_b", "T_c1_b (thesis T_b^c1)"),
                           (5, "T_t_g", "T_t_g (thesis T_g^t)")):
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
        panel(axes[0], before, after, [f"{pose}.tx", f"{pose}.ty", f"{pose}.tz"], ["t_x", "t_y", "t_z"],
              "mean |error| / mm", 1e3)
        panel(axes[1], before, after, [f"{pose}.ex", f"{pose}.ey", f"{pose}.ez"],
              ["theta_x", "theta_y", "theta_z"], "mean |error| / deg")
        fig.suptitle(f"Figure 3.{n}: {title}, translation and Euler angles, before (dashed) and after (solid) step 3")
        fig.tight_layout()
        fig.savefig(os.path.join(out, f"calib_fig3_{n}.png"), dpi=110)
        plt.close(fig)


if __name__ == "__main__":
    main()
