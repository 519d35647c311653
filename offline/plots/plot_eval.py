#!/usr/bin/python3
"""Figures like the paper's (Tangkuampien & Chin, Figures 5, 7, 8, 9, 10) from the CSV files that
`mocap-eval --plots DIR` writes into DIR. Run with Debian's /usr/bin/python3 (python3-matplotlib).

  manifold_before.csv  y0,y1,y2,dx,dy,dz   image-only LLE (mu = 0) of the training set  -> fig5
  manifold_after.csv   y0,y1,y2,dx,dy,dz   the blob's aligned embedding                 -> fig7
  neighbours.csv       kind,dx,dy,dz       one training point, its 150 nearest on the
                                           aligned manifold and in image space          -> fig8, fig9
  test_errors.csv      index,dx,dy,dz,<method>_deg...  error per test pose              -> fig10
(dx,dy,dz: the upper arm's unit direction, in the joint's parent frame.)
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"{path}: no rows")
    return rows


def column(rows, name):
    return np.array([float(r[name]) for r in rows])


def direction_colour(rows):
    # Arm direction mapped to RGB: nearby poses get similar colours, so a manifold that keeps
    # poses together shows smooth colour, a folded one shows mixed colour.
    d = np.stack([column(rows, "dx"), column(rows, "dy"), column(rows, "dz")], axis=1)
    return np.clip(0.5 + 0.5 * d, 0, 1)


def manifold_figure(path, out, title):
    rows = read(path)
    fig = plt.figure(figsize=(6, 5.5))
    ax = fig.add_subplot(projection="3d")
    ax.scatter(column(rows, "y0"), column(rows, "y1"), column(rows, "y2"), c=direction_colour(rows), s=4,
               depthshade=False)
    ax.set_xlabel("y1")
    ax.set_ylabel("y2")
    ax.set_zlabel("y3")
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def sphere(ax):
    u, v = np.mgrid[0 : 2 * np.pi : 40j, 0 : np.pi : 20j]
    ax.plot_wireframe(np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v), color="0.85", linewidth=0.4)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x (left)")
    ax.set_ylabel("y (up)")
    ax.set_zlabel("z (front)")


def neighbour_figure(path, kind, out, title):
    rows = read(path)
    q = [r for r in rows if r["kind"] == "query"]
    nb = [r for r in rows if r["kind"] == kind]
    fig = plt.figure(figsize=(6, 5.5))
    ax = fig.add_subplot(projection="3d")
    sphere(ax)
    ax.scatter(column(nb, "dx"), column(nb, "dy"), column(nb, "dz"), c="tab:blue", s=8, depthshade=False,
               label=f"{len(nb)} nearest ({kind})")
    ax.scatter(column(q, "dx"), column(q, "dy"), column(q, "dz"), c="tab:red", s=60, marker="*", depthshade=False,
               label="query pose")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def error_figure(path, out, title):
    rows = read(path)
    methods = [c[: -len("_deg")] for c in rows[0].keys() if c.endswith("_deg")]
    fig, ax = plt.subplots(figsize=(8, 3.8))
    x = column(rows, "index")
    for m in methods:
        e = column(rows, m + "_deg")
        ax.plot(x, e, marker=".", linewidth=0.8, label=f"{m}: mean {e.mean():.2f}, max {e.max():.1f} deg")
    ax.set_xlabel("test pose")
    ax.set_ylabel("arm direction error (deg)")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: plot_eval.py DIR")
    d = sys.argv[1]
    label = open(os.path.join(d, "label.txt")).read().strip() if os.path.exists(os.path.join(d, "label.txt")) else ""
    manifold_figure(os.path.join(d, "manifold_before.csv"), os.path.join(d, "fig5_manifold_image_only.png"),
                    f"Image-only LLE (mu = 0) in R^3, coloured by arm direction\n{label}")
    manifold_figure(os.path.join(d, "manifold_after.csv"), os.path.join(d, "fig7_manifold_aligned.png"),
                    f"Aligned manifold in R^3, coloured by arm direction\n{label}")
    neighbour_figure(os.path.join(d, "neighbours.csv"), "manifold", os.path.join(d, "fig8_neighbours_manifold.png"),
                     f"150 nearest on the aligned manifold, as arm directions\n{label}")
    neighbour_figure(os.path.join(d, "neighbours.csv"), "image", os.path.join(d, "fig9_neighbours_image.png"),
                     f"150 nearest in image space (Hamming), as arm directions\n{label}")
    error_figure(os.path.join(d, "test_errors.csv"), os.path.join(d, "fig10_error_per_test_pose.png"),
                 f"Error per test pose\n{label}")


if __name__ == "__main__":
    main()
