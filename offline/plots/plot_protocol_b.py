"""Protocol B figures (docs/protocol_b.md) from the files mocap-eval writes.

  plot_protocol_b.py frames PER_POSE_CSV OUT.png TITLE
      error per frame over a clip, one line per joint, one panel per method
      (PER_POSE_CSV from mocap-eval --per-pose-csv).
  plot_protocol_b.py bars OUT.png LABEL=JSON[,JSON...] [LABEL=JSON[,JSON...] ...]
      per-joint mean geodesic error, one bar group per joint, one bar per LABEL and method
      (JSON from mocap-eval --json; its geodesic_error_deg.per_joint_mean and joints); several JSON files
      under one label (e.g. all held-out clips) are averaged weighted by their test frames.
  plot_protocol_b.py split OUT.png METHOD LABEL=JSON[,JSON...] [...]
      per joint, METHOD's mean geodesic error beside its two parts: the bone direction error and
      the twist about the bone (mocap-eval's bone_direction_error_deg / twist_error_deg, per_joint_mean).
  plot_protocol_b.py k_n OUT.png N:K=JSON [N:K=JSON ...]
      part-knn's mean geodesic error and MPJPE against k (the image neighbours), one line per
      training-set size N (JSON from mocap-eval --json --k K on one test set).
  plot_protocol_b.py bend OUT.png METHOD LABEL=CSV[,CSV...] [...]
      per side, METHOD's upper-arm twist and direction errors against the true elbow bend (the
      per-pose CSV's *_truth_bend_deg), binned: whether the twist error is where a straight elbow
      hides the twist. Prints the bins as a markdown table as well.
  plot_protocol_b.py bound OUT.png METHOD LABEL=JSON[,JSON...] [...]
      per joint, METHOD's mean geodesic error beside the nearest training pose per part (the
      JSON's nearest_training_part_pose_geodesic_error_deg.per_joint_mean): below it, the blend places poses between the
      samples; above it, the images led the search away from poses the training set has.
  plot_protocol_b.py breakdown OUT.png LABEL=CSV[,CSV...] [LABEL=CSV[,CSV...] ...]
      where part-knn's error comes from (CSV from mocap-eval --breakdown; several under one label
      pool their rows): per set and limb, the
      share of the error above the bound that each cause carries (bound, blend, search, image),
      and the mean error against the number of views that show the limb's end.
  plot_protocol_b.py coverage OUT.png CSV
      where the training poses are sparse (CSV from mocap-coverage --csv): per limb, the median
      distance to the nearest training pose over the upper arm's direction (azimuth, elevation),
      and its p50 / p95 against the elbow's bend and the upper arm's twist.
  plot_protocol_b.py clips LABEL=JSON [LABEL=JSON ...]
      prints one markdown row per file: geodesic, MPJPE, frames over 15 deg, the nearest training
      pose per part, and per arm the median of error / nearest (JSON from mocap-eval --json
      --breakdown).
  plot_protocol_b.py table LABEL=JSON[,JSON...] [...]
      prints the docs/protocol_b.md table rows (markdown); several files under one label are
      pooled the same way (means weighted by frames).
"""
import csv
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def frames(csv_path, out_path, title):
    rows = list(csv.DictReader(open(csv_path)))
    methods = sorted({r["method"] for r in rows}, key=lambda m: [r["method"] for r in rows].index(m))
    joints = [c[: -len("_deg")] for c in rows[0] if c.endswith("_deg") and c != "mean_geodesic_deg"
              and not c.endswith(("_direction_deg", "_twist_deg", "_truth_bend_deg", "_nearest_part_deg"))]
    fig, axes = plt.subplots(len(methods), 1, figsize=(10, 3.2 * len(methods)), sharex=True, squeeze=False)
    for ax, method in zip(axes[:, 0], methods):
        mine = [r for r in rows if r["method"] == method]
        index = [int(r["index"]) for r in mine]
        for joint in joints:
            ax.plot(index, [float(r[joint + "_deg"]) for r in mine], lw=0.8, label=joint)
        ax.axhline(15.0, color="k", ls="--", lw=0.7, label="15 deg")
        ax.set_ylabel(f"{method}: geodesic error (deg)")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(ncol=5, fontsize=8, loc="upper right")
    axes[-1, 0].set_xlabel("test frame (after the clip stride)")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(out_path, dpi=110)


# The quantities pooled over files: a short name and its path in a mocap-eval JSON entry.
POOLED = {"geodesic": ("geodesic_error_deg", "mean"), "direction": ("bone_direction_error_deg", "mean"),
          "mpjpe_mm": ("segment_end_error_mm", "mean"), "frac_over_15deg": ("geodesic_error_deg", "frac_poses_over_15deg"),
          "nearest_pose": ("nearest_training_pose_geodesic_error_deg", "mean")}
PER_JOINT = {"joint_geodesic": ("geodesic_error_deg", "per_joint_mean"),
             "joint_direction": ("bone_direction_error_deg", "per_joint_mean"),
             "joint_twist": ("twist_error_deg", "per_joint_mean")}
NEAREST_PART = ("nearest_training_part_pose_geodesic_error_deg", "per_joint_mean")


def get(entry, path):
    """The value at `path` (keys) in a mocap-eval JSON entry."""
    for key in path:
        if key not in entry:
            sys.exit(f"a '{entry.get('method', '?')}' entry has no {'.'.join(path)} (mocap-eval on a multi-joint set)")
        entry = entry[key]
    return entry


def pooled(paths):
    """Per method: the frame-weighted means of several mocap-eval JSON files."""
    entries = [e for path in paths.split(",") for e in json.load(open(path))]
    methods = {}
    for e in entries:
        methods.setdefault(e["method"], []).append(e)
    return [pooled_entries(v) for v in methods.values()]


def pooled_entries(entries):
    """The frame-weighted means of mocap-eval JSON entries of one method."""
    first = entries[0]
    m = {"method": first["method"], "joints": first["joints"], "n_test": 0,
         **{k: [0.0] * len(first["joints"]) for k in PER_JOINT}, **{k: 0.0 for k in POOLED}}
    for e in entries:
        n = e["n_test"]
        m["n_test"] += n
        for k, path in POOLED.items():
            m[k] += n * get(e, path)
        for k, path in PER_JOINT.items():
            m[k] = [a + n * b for a, b in zip(m[k], get(e, path))]
    for k in POOLED:
        m[k] /= m["n_test"]
    for k in PER_JOINT:
        m[k] = [a / m["n_test"] for a in m[k]]
    return m


def finish_joint_bars(fig, ax, joints, width, ylabel, out_path):
    """Labels a bar chart of one bar group per joint, marks the 4 deg goal and writes the PNG."""
    ax.set_xticks([j + 0.4 - width / 2 for j in range(len(joints))])
    ax.set_xticklabels(joints)
    ax.set_ylabel(ylabel)
    ax.axhline(4.0, color="k", ls="--", lw=0.7, label="goal: 4 deg mean")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out_path, dpi=110)


def bars(out_path, pairs):
    series = []
    joints = None
    for pair in pairs:
        label, paths = pair.split("=", 1)
        for entry in pooled(paths):
            joints = joints or entry["joints"]
            series.append((f"{label}, {entry['method']}", entry["joint_geodesic"]))
    width = 0.8 / len(series)
    fig, ax = plt.subplots(figsize=(10, 4))
    for i, (label, values) in enumerate(series):
        ax.bar([j + i * width for j in range(len(joints))], values, width, label=label)
    finish_joint_bars(fig, ax, joints, width, "mean geodesic error (deg)", out_path)


def split(out_path, method, pairs):
    groups = []
    joints = None
    for pair in pairs:
        label, paths = pair.split("=", 1)
        for entry in pooled(paths):
            if entry["method"] == method:
                joints = joints or entry["joints"]
                groups.append((label, entry))
    if not groups:
        sys.exit(f"split: no '{method}' entries in the files given")
    parts = [("joint_geodesic", "geodesic"), ("joint_direction", "bone direction"),
             ("joint_twist", "twist about the bone")]
    width = 0.8 / (len(groups) * len(parts))
    fig, ax = plt.subplots(figsize=(10, 4))
    for g, (label, entry) in enumerate(groups):
        for p, (key, name) in enumerate(parts):
            i = g * len(parts) + p
            ax.bar([j + i * width for j in range(len(joints))], entry[key], width, label=f"{label}: {name}",
                   color=f"C{p}", alpha=1.0 - 0.45 * g)
    finish_joint_bars(fig, ax, joints, width, f"{method}: mean error (deg)", out_path)


def bound(out_path, method, pairs):
    groups = []
    for pair in pairs:
        label, paths = pair.split("=", 1)
        entries, nearest, n = [], None, 0
        for path in paths.split(","):
            for e in json.load(open(path)):
                if e["method"] != method:
                    continue
                k = e["n_test"]
                nearest = [a + k * b for a, b in zip(nearest or [0.0] * len(e["joints"]), get(e, NEAREST_PART))]
                n += k
                entries.append(e)
        if not entries:
            sys.exit(f"bound: no '{method}' entries under {label}")
        entry = pooled_entries(entries)
        groups.append((label, entry, [a / n for a in nearest]))
    joints = groups[0][1]["joints"]
    width = 0.8 / (2 * len(groups))
    fig, ax = plt.subplots(figsize=(10, 4))
    for g, (label, entry, nearest) in enumerate(groups):
        ax.bar([j + (2 * g) * width for j in range(len(joints))], entry["joint_geodesic"], width,
               label=f"{label}: {method}", color=f"C{g}")
        ax.bar([j + (2 * g + 1) * width for j in range(len(joints))], nearest, width,
               label=f"{label}: nearest training pose per part", color=f"C{g}", alpha=0.4, hatch="//")
    finish_joint_bars(fig, ax, joints, width, "mean geodesic error (deg)", out_path)


def k_n(out_path, pairs):
    lines = {}
    for pair in pairs:
        key, path = pair.split("=", 1)
        n, k = (int(v) for v in key.split(":"))
        r = [r for r in json.load(open(path)) if r["method"] == "part-knn"][0]
        lines.setdefault(n, []).append((k, get(r, POOLED["geodesic"]), get(r, POOLED["mpjpe_mm"])))
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    for n in sorted(lines):
        pts = sorted(lines[n])
        a.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label=f"n = {n}")
        b.plot([p[0] for p in pts], [p[2] for p in pts], "o-", label=f"n = {n}")
    a.set_xlabel("k (image neighbours)")
    a.set_ylabel("part-knn mean geodesic error (deg)")
    b.set_xlabel("k (image neighbours)")
    b.set_ylabel("part-knn MPJPE (mm)")
    for ax in (a, b):
        ax.grid(alpha=0.3)
        ax.legend()
    fig.suptitle("development clip (cmu_13_29, left out of training): error against k and n")
    fig.tight_layout()
    fig.savefig(out_path, dpi=110)


def markdown_header(*columns):
    print("| " + " | ".join(columns) + " |")
    print("|" + "---|" * len(columns))


def table(pairs):
    markdown_header("set", "method", "n_test", "geodesic mean (deg)", "bone direction mean (deg)", "MPJPE (mm)",
                    "frames any joint > 15 deg", "per joint (deg)", "nearest training pose (deg)")
    for pair in pairs:
        label, paths = pair.split("=", 1)
        for e in pooled(paths):
            joints = " / ".join(f"{v:.1f}" for v in e["joint_geodesic"])
            print(f"| {label} | {e['method']} | {e['n_test']} | {e['geodesic']:.2f} | {e['direction']:.2f} | "
                  f"{e['mpjpe_mm']:.1f} | {100 * e['frac_over_15deg']:.1f} % | {joints} | "
                  f"{e['nearest_pose']:.2f} |")


def clips(pairs):
    markdown_header("set", "frames", "geodesic (deg)", "MPJPE (mm)", "frames with a joint > 15 deg",
                    "nearest training pose per part (deg)", "error / nearest, median (L / R)")
    for pair in pairs:
        label, path = pair.split("=", 1)
        for e in json.load(open(path)):
            if e["method"] != "part-knn":
                continue
            ratios = " / ".join(f"{p['median_ratio']:.2f}" for p in e.get("error_breakdown", {}).get("parts", []))
            print(f"| {label} | {e['n_test']} | {e['geodesic_error_deg']['mean']:.2f} | "
                  f"{e['segment_end_error_mm']['mean']:.1f} | {100 * e['geodesic_error_deg']['frac_poses_over_15deg']:.1f} % | "
                  f"{e['nearest_training_part_pose_geodesic_error_deg']['mean']:.2f} | {ratios or '-'} |")


BEND_BINS = [0, 10, 25, 45, 90, 180]


CAUSES = ("bound", "blend", "search", "image")


def breakdown(out_path, pairs):
    sets = [(p.split("=", 1)[0], [r for f in p.split("=", 1)[1].split(",") for r in csv.DictReader(open(f))]) for p in pairs]
    fig, (ax_cause, ax_views) = plt.subplots(1, 2, figsize=(12, 4.2))
    labels, bars_at = [], []
    markdown_header("set", "arm", "limbs", "error (deg)", "nearest (deg)", "error / nearest, median", "within the bound",
                    "excess: blend / search / image")
    for label, rows in sets:
        for part in sorted({r["part"] for r in rows}):
            mine = [r for r in rows if r["part"] == part]
            excess = {c: 0.0 for c in CAUSES}
            for r in mine:
                bound = max(1.5 * float(r["nearest_deg"]), 2.0)
                excess[r["cause"]] += max(0.0, float(r["error_deg"]) - bound) / len(mine)
            labels.append(f"{label}\n{part}")
            bars_at.append(excess)
            ratios = sorted(float(r["error_deg"]) / max(float(r["nearest_deg"]), 2.0 / 1.5) for r in mine)
            total = sum(excess.values())
            shares = " / ".join(f"{100 * excess[c] / total:.0f} %" if total > 0 else "-" for c in CAUSES[1:])
            print(f"| {label} | {part} | {len(mine)} | {sum(float(r['error_deg']) for r in mine) / len(mine):.2f} | "
                  f"{sum(float(r['nearest_deg']) for r in mine) / len(mine):.2f} | {ratios[len(ratios) // 2]:.2f} | "
                  f"{100 * sum(r['cause'] == 'bound' for r in mine) / len(mine):.0f} % | {shares} |")
    x = range(len(labels))
    bottoms = [0.0] * len(labels)  # stacked: the bound carries no excess
    for cause in CAUSES[1:]:
        heights = [b[cause] for b in bars_at]
        ax_cause.bar(x, heights, bottom=bottoms, label=cause)
        bottoms = [a + h for a, h in zip(bottoms, heights)]
    ax_cause.set_xticks(list(x))
    ax_cause.set_xticklabels(labels, fontsize=7, rotation=30, ha="right")
    ax_cause.set_ylabel("mean error above the bound per limb (deg)")
    ax_cause.set_title("what carries the error above max(1.5 x nearest, 2 deg)", fontsize=9)
    ax_cause.legend(fontsize=8)
    ax_cause.grid(alpha=0.3, axis="y")
    for label, rows in sets:
        views = sorted({int(r["views_out"]) for r in rows})
        ax_views.plot(views, [sum(float(r["error_deg"]) for r in rows if int(r["views_out"]) == v) /
                              max(1, sum(1 for r in rows if int(r["views_out"]) == v)) for v in views], "o-", label=label)
    ax_views.set_xticks(range(0, 1 + max(int(r["views_out"]) for _, rows in sets for r in rows)))
    label_axes(ax_views, "views in which the forearm and hand stand out of the rest of the silhouette",
               "mean limb error (deg)", 8)
    fig.tight_layout()
    fig.savefig(out_path, dpi=110)


def label_axes(ax, xlabel, ylabel, legend_size):
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=legend_size)


def coverage(out_path, csv_path):
    import numpy as np

    rows = list(csv.DictReader(open(csv_path)))
    parts = sorted({r["part"] for r in rows})
    fig, axes = plt.subplots(2, len(parts), figsize=(6.5 * len(parts), 8), squeeze=False)
    for col, part in enumerate(parts):
        mine = [r for r in rows if r["part"] == part]
        az = np.array([float(r["azimuth_deg"]) for r in mine])
        el = np.array([float(r["elevation_deg"]) for r in mine])
        near = np.array([float(r["nearest_deg"]) for r in mine])
        az_edges, el_edges = np.linspace(-180, 180, 37), np.linspace(-90, 90, 19)
        grid = np.full((len(el_edges) - 1, len(az_edges) - 1), np.nan)
        ia, ie = np.digitize(az, az_edges) - 1, np.digitize(el, el_edges) - 1
        for a in range(grid.shape[1]):
            for e in range(grid.shape[0]):
                cell = near[(ia == a) & (ie == e)]
                if len(cell) >= 3:
                    grid[e, a] = np.median(cell)
        ax = axes[0, col]
        im = ax.pcolormesh(az_edges, el_edges, grid, cmap="magma_r", vmin=0, vmax=max(6.0, np.nanmax(grid)))
        fig.colorbar(im, ax=ax, label="median distance to the nearest training pose (deg)")
        ax.set_xlabel("upper arm azimuth (deg; 0 = forward, +90 = the body's left)")
        ax.set_ylabel("upper arm elevation (deg)")
        p50, p95 = np.percentile(near, 50), np.percentile(near, 95)
        ax.set_title(f"{part}: p50 {p50:.2f}, p95 {p95:.2f}, max {near.max():.2f} deg ({len(mine)} poses)", fontsize=9)
        ax = axes[1, col]
        for key, name in (("bend_deg", "elbow bend"), ("twist_deg", "upper-arm twist")):
            v = np.array([float(r[key]) for r in mine])
            edges = np.linspace(v.min(), v.max(), 16)
            centres = 0.5 * (edges[1:] + edges[:-1])
            idx = np.clip(np.digitize(v, edges) - 1, 0, len(centres) - 1)
            for q, style in ((50, "-"), (95, "--")):
                ax.plot(centres, [np.percentile(near[idx == i], q) if np.any(idx == i) else np.nan
                                  for i in range(len(centres))], style, label=f"{name} p{q}")
        ax.axhline(5.0, color="k", lw=0.7, ls=":", label="5 deg")
        label_axes(ax, "elbow bend / upper-arm twist (deg)", "distance to the nearest training pose (deg)", 7)
    fig.tight_layout()
    fig.savefig(out_path, dpi=100)


def bend(out_path, method, pairs):
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    print("| set | side | elbow bend (°) | share of frames | twist error (°) | direction error (°) |")
    print("|---|---|---|---|---|---|")
    for pair in pairs:
        label, files = pair.split("=", 1)
        rows = []
        for path in files.split(","):
            with open(path, newline="") as f:
                rows += [r for r in csv.DictReader(f) if r["method"] == method]
        for axis, side in zip(axes, ["L", "R"]):
            joint = f"upperarm01.{side}"
            centres, twists, directions = [], [], []
            for lo, hi in zip(BEND_BINS[:-1], BEND_BINS[1:]):
                sel = [r for r in rows if lo <= float(r[joint + "_truth_bend_deg"]) < hi]
                if not sel:
                    continue
                twist = sum(float(r[joint + "_twist_deg"]) for r in sel) / len(sel)
                direction = sum(float(r[joint + "_direction_deg"]) for r in sel) / len(sel)
                centres.append((lo + hi) / 2)
                twists.append(twist)
                directions.append(direction)
                print(f"| {label} | {side} | {lo}–{hi} | {100 * len(sel) / len(rows):.1f} % | {twist:.2f} | {direction:.2f} |")
            line = axis.plot(centres, twists, "o-", label=f"{label}: twist")[0]
            axis.plot(centres, directions, "s--", color=line.get_color(), label=f"{label}: direction")
            axis.set_title(f"{joint} ({method})")
            axis.set_xlabel("true elbow bend (deg, bin centres: " + ", ".join(
                f"{lo}-{hi}" for lo, hi in zip(BEND_BINS[:-1], BEND_BINS[1:])) + ")", fontsize=8)
            axis.grid(alpha=0.3)
    axes[0].set_ylabel("mean error (deg)")
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out_path, dpi=120)


if __name__ == "__main__":
    if len(sys.argv) >= 5 and sys.argv[1] == "frames":
        frames(sys.argv[2], sys.argv[3], sys.argv[4])
    elif len(sys.argv) >= 3 and sys.argv[1] == "table":
        table(sys.argv[2:])
    elif len(sys.argv) >= 5 and sys.argv[1] == "split":
        split(sys.argv[2], sys.argv[3], sys.argv[4:])
    elif len(sys.argv) >= 4 and sys.argv[1] == "k_n":
        k_n(sys.argv[2], sys.argv[3:])
    elif len(sys.argv) >= 5 and sys.argv[1] == "bound":
        bound(sys.argv[2], sys.argv[3], sys.argv[4:])
    elif len(sys.argv) >= 5 and sys.argv[1] == "bend":
        bend(sys.argv[2], sys.argv[3], sys.argv[4:])
    elif len(sys.argv) >= 3 and sys.argv[1] == "clips":
        clips(sys.argv[2:])
    elif len(sys.argv) >= 4 and sys.argv[1] == "breakdown":
        breakdown(sys.argv[2], sys.argv[3:])
    elif len(sys.argv) == 4 and sys.argv[1] == "coverage":
        coverage(sys.argv[2], sys.argv[3])
    elif len(sys.argv) >= 4 and sys.argv[1] == "bars":
        bars(sys.argv[2], sys.argv[3:])
    else:
        sys.exit(__doc__)
