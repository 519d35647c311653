#!/usr/bin/python3
"""Joint error against a calibration error on the test cameras, before and after a change, from
`mocap-eval --json` summaries of runs with `--noise jitter_deg=A,jitter_mm=T,seed=S` (and clean
runs without --noise). Run with Debian's /usr/bin/python3 (python3-matplotlib).

  plot_calibration.py collect OUT.csv PROTOCOL:MODEL=GLOB [PROTOCOL:MODEL=GLOB ...]
      reads every JSON file matching GLOB (quote it), groups its methods' results by calibration
      level (jitter_deg, jitter_mm from the "noise" field; clean = 0, 0) and writes one row per
      protocol, model, method and level: the runs' means of mean / p95, their largest max, the
      mean segment-end error (mm, multi-joint sets) and the ratio of the mean to the clean mean
      of the same protocol, model and method. The error is the bone-direction angle on protocol A
      (one joint) and the mean geodesic angle over the joints otherwise.
  plot_calibration.py plot CSV OUT.png [METHOD ...]
      one panel per protocol: mean error (p95 dotted) against the rotation error, one line per
      model and method (only the METHODs named, if any), with 1.5x each model's clean mean as a
      dashed line.
"""
import csv
import glob
import json
import re
import sys
from collections import defaultdict

FIELDS = ["protocol", "model", "method", "jitter_deg", "jitter_mm", "runs", "error_mean_deg", "error_p95_deg",
          "error_max_deg", "segment_end_mm", "ratio_to_clean"]


def level_of(noise):
    """(deg, mm) of a summary's noise text; (0, 0) when it has no calibration error."""
    deg = re.search(r"jitter_deg=([0-9.]+)", noise)
    mm = re.search(r"jitter_mm=([0-9.]+)", noise)
    if re.sub(r"(jitter_deg|jitter_mm|seed)=[0-9.]+,?", "", noise.replace(" on box", "").replace(" on tile", "")).strip(", "):
        sys.exit(f"noise '{noise}': not a calibration error alone")
    return (float(deg.group(1)) if deg else 0.0, float(mm.group(1)) if mm else 0.0)


def collect(out_path, specs):
    runs = defaultdict(list)  # (protocol, model, method, level) -> [(mean, p95, max, mm)]
    for spec in specs:
        label, _, pattern = spec.partition("=")
        protocol, _, model = label.partition(":")
        files = sorted(glob.glob(pattern))
        if not protocol or not model or not files:
            sys.exit(f"'{spec}': expected PROTOCOL:MODEL=GLOB matching JSON files")
        for path in files:
            with open(path) as f:
                for r in json.load(f):
                    e = r["bone_direction_error_deg"] if protocol == "A" else r["geodesic_error_deg"]
                    mm = r.get("segment_end_error_mm", {}).get("mean", float("nan"))
                    runs[(protocol, model, r["method"], level_of(r["noise"]))].append((e["mean"], e["p95"], e["max"], mm))
    rows = []
    for (protocol, model, method, level), v in sorted(runs.items()):
        clean = runs.get((protocol, model, method, (0.0, 0.0)))
        if not clean:
            sys.exit(f"{protocol}:{model} {method}: no clean run")
        clean_mean = sum(x[0] for x in clean) / len(clean)
        mean = sum(x[0] for x in v) / len(v)
        rows.append({"protocol": protocol, "model": model, "method": method, "jitter_deg": level[0], "jitter_mm": level[1],
                     "runs": len(v), "error_mean_deg": f"{mean:.4f}", "error_p95_deg": f"{sum(x[1] for x in v) / len(v):.4f}",
                     "error_max_deg": f"{max(x[2] for x in v):.4f}", "segment_end_mm": f"{sum(x[3] for x in v) / len(v):.3f}",
                     "ratio_to_clean": f"{mean / clean_mean:.3f}"})
    with open(out_path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=FIELDS)
        writer.writeheader()
        writer.writerows(rows)


def plot(csv_path, out_path, methods):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with open(csv_path, newline="") as f:
        rows = [r for r in csv.DictReader(f) if not methods or r["method"] in methods]
    protocols = sorted({r["protocol"] for r in rows})
    fig, axes = plt.subplots(1, len(protocols), figsize=(6 * len(protocols), 4.5), squeeze=False)
    for ax, protocol in zip(axes[0], protocols):
        lines = sorted({(r["model"], r["method"]) for r in rows if r["protocol"] == protocol})
        for i, (model, method) in enumerate(lines):
            pts = sorted((float(r["jitter_deg"]), float(r["error_mean_deg"]), float(r["error_p95_deg"]))
                         for r in rows if (r["protocol"], r["model"], r["method"]) == (protocol, model, method))
            x = [p[0] for p in pts]
            colour = f"C{i}"
            ax.plot(x, [p[1] for p in pts], "o-", color=colour, label=f"{model}, {method}: mean")
            ax.plot(x, [p[2] for p in pts], ":", color=colour, label=f"{model}, {method}: p95")
            clean = [p[1] for p in pts if p[0] == 0]
            if clean:
                ax.axhline(1.5 * clean[0], color=colour, linestyle="--", linewidth=0.8, label=f"1.5x {model} clean")
        ax.axvline(0.5, color="grey", linewidth=0.6)
        ax.set_xlabel("calibration error of every camera (deg, and 10 mm per deg)")
        ax.set_ylabel("bone-direction error (deg)" if protocol == "A" else "mean geodesic error over the joints (deg)")
        ax.set_title(f"protocol {protocol}")
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out_path, dpi=120)


def main(argv):
    if len(argv) >= 4 and argv[1] == "collect":
        collect(argv[2], argv[3:])
    elif len(argv) >= 4 and argv[1] == "plot":
        plot(argv[2], argv[3], argv[4:])
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main(sys.argv)
