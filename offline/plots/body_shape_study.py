#!/usr/bin/python3
"""The body-shape study on protocol A: the pose error on test actors of other builds, with the
default body's model, a model trained for the body mocap-fit-actor fitted, and a model trained for
the true body. Run with Debian's /usr/bin/python3 (python3-matplotlib).

  body_shape_study.py BUILD_DIR OUT_DIR [--plot-only] [--train-for FACTOR=VALUE,...]

For each factor (height, arms, legs, shoulders, girth) at 0.85 and 1.15 (and the shipped body):
mocap-sim renders 30 frames of the reference pose of that actor in the paper's rig, mocap-fit-actor
fits the shape, mocap-train trains protocol A for the fitted and for the true body, and mocap-eval
measures each model on left-arm:500:2101 rendered with the true body (with --train-for, only those
actors get the two trained models; the others the default body's model only). Writes OUT_DIR/study.json
(one record per actor) and OUT_DIR/body_shape_error.png (mean bone-direction error against each
factor, the three models).
"""
import json
import os
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

FACTORS = ["height", "arms", "legs", "shoulders", "girth"]
VALUES = [0.85, 1.15]
RIG_FILE = "rigs/paper_2cam.toml"
TEST = "left-arm:500:2101"


def run(args, log):
    with open(log, "w") as f:
        subprocess.run(args, check=True, stdout=f, stderr=subprocess.STDOUT)


def mean_error(build, blob, shape, out_dir, tag):
    json_path = os.path.join(out_dir, tag + "_eval.json")
    args = [os.path.join(build, "offline/mocap-eval"), "--blob", blob, "--test", TEST, "--threads", "2", "--quiet",
            "--json", json_path]
    if shape:
        args += ["--body-shape", shape]
    if not os.path.exists(json_path):
        run(args, os.path.join(out_dir, tag + "_eval.log"))
    with open(json_path) as f:
        summary = json.load(f)
    results = summary["results"] if "results" in summary else summary
    first = results[0] if isinstance(results, list) else results
    return first["bone_direction_error_deg"]["mean"]


def train(build, shape, out_dir, tag):
    blob = os.path.join(out_dir, tag + ".blob")
    if os.path.exists(blob):  # a study resumed in the same OUT_DIR
        return blob
    args = [os.path.join(build, "offline/mocap-train"), "--protocol", "A", "--threads", "2", "--quiet", "--out", blob]
    if shape:
        args += ["--body-shape", shape]
    run(args, os.path.join(out_dir, tag + "_train.log"))
    return blob


def study(build, data, out_dir, train_for):
    rig = os.path.join(data, RIG_FILE)
    default_blob = train(build, "", out_dir, "default")
    records = [{"factor": "shipped", "value": 1.0, "default_model_deg": mean_error(build, default_blob, "", out_dir, "shipped")}]
    records[0]["true_model_deg"] = records[0]["fitted_model_deg"] = records[0]["default_model_deg"]
    for factor in FACTORS:
        for value in VALUES:
            tag = "%s_%g" % (factor, value)
            truth = "%s=%g" % (factor, value)
            record = {"factor": factor, "value": value,
                      "default_model_deg": mean_error(build, default_blob, truth, out_dir, tag + "_default")}
            print(json.dumps(record), flush=True)
            records.append(record)
            if train_for is not None and truth not in train_for:
                continue
            stream = os.path.join(out_dir, tag + "_reference.stream")
            run([os.path.join(build, "sim/mocap-sim"), "--rig", rig, "--poses", "reference:30:2101", "--body-shape", truth,
                 "--quiet", "--stream", stream], os.path.join(out_dir, tag + "_sim.log"))
            fitted = os.path.join(out_dir, tag + "_fitted.json")
            if not os.path.exists(fitted):
                run([os.path.join(build, "offline/mocap-fit-actor"), "--rig", rig, "--stream", stream, "--out", fitted,
                     "--threads", "2", "--quiet"], os.path.join(out_dir, tag + "_fit.log"))
            with open(fitted) as f:
                fitted_shape = json.load(f)
            record["fitted_shape"] = fitted_shape
            record["true_model_deg"] = mean_error(build, train(build, truth, out_dir, tag + "_true"), truth, out_dir, tag + "_true")
            record["fitted_model_deg"] = mean_error(build, train(build, fitted, out_dir, tag + "_fitted"), truth, out_dir,
                                                    tag + "_fitted")
            print(json.dumps(record), flush=True)
            os.remove(stream)
    with open(os.path.join(out_dir, "study.json"), "w") as f:
        json.dump(records, f, indent=1)
    return records


def plot(records, out_dir):
    shipped = records[0]
    fig, axes = plt.subplots(1, len(FACTORS), figsize=(3.2 * len(FACTORS), 3.4), sharey=True)
    for ax, factor in zip(axes, FACTORS):
        rows = sorted([r for r in records if r["factor"] == factor] + [dict(shipped, value=1.0)], key=lambda r: r["value"])
        for key, label, style in [("default_model_deg", "default body's model", "o-"),
                                  ("fitted_model_deg", "model for the fitted body", "s"),
                                  ("true_model_deg", "model for the true body", "^")]:
            points = [(r["value"], r[key]) for r in rows if key in r]
            ax.plot([p[0] for p in points], [p[1] for p in points], style, label=label)
        ax.set_title(factor)
        ax.set_xlabel("factor")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("mean bone-direction error (deg)")
    axes[0].legend(fontsize=7)
    fig.suptitle("Protocol A on test actors of other builds (%s)" % TEST)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "body_shape_error.png"), dpi=120)


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    build, out_dir = sys.argv[1], sys.argv[2]
    os.makedirs(out_dir, exist_ok=True)
    if "--plot-only" in sys.argv:
        with open(os.path.join(out_dir, "study.json")) as f:
            records = json.load(f)
    else:
        data = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "data")
        train_for = None
        if "--train-for" in sys.argv:
            train_for = sys.argv[sys.argv.index("--train-for") + 1].split(",")
        records = study(build, data, out_dir, train_for)
    plot(records, out_dir)


if __name__ == "__main__":
    main()
