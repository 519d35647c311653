"""Train and evaluate protocol A models with fixed binaries; shared by validate.py and seeds.py.

Each training runs under /usr/bin/time -v (wall clock, user and system CPU seconds); blobs, logs (mocap-train's
progress lines) and timings go to a work directory, so a rerun reuses a model already trained with the same arguments.
"""
import json
import os
import re
import subprocess
import sys

BIN = os.environ.get("MOCAP_BIN", "build/release")


def tool(name):
    """The path of a tool: MOCAP_BIN/NAME if it is there, else the build tree's layout."""
    flat = os.path.join(BIN, name)
    if os.path.exists(flat):
        return flat
    sub = {"mocap-train": "offline", "mocap-eval": "offline", "mocap-sim": "sim", "mocapd": "firmware"}[name]
    return os.path.join(BIN, sub, name)


def run_name(args):
    return re.sub(r"[^A-Za-z0-9.]+", "_", " ".join(args)).strip("_")


def parse_time(text):
    """Wall, user and system seconds from /usr/bin/time -v."""
    def field(label):
        return re.search(re.escape(label) + r"\s*:\s*(\S+)", text).group(1)
    wall = 0.0
    for part in field("Elapsed (wall clock) time (h:mm:ss or m:ss)").split(":"):
        wall = wall * 60 + float(part)
    return {"wall_s": wall, "user_s": float(field("User time (seconds)")), "sys_s": float(field("System time (seconds)"))}


def train(work, args):
    """Trains protocol A with extra mocap-train ARGS; returns the blob's path and the timing."""
    os.makedirs(work, exist_ok=True)
    stem = os.path.join(work, run_name(args))
    blob, timing_path = stem + ".blob", stem + ".timing.json"
    if os.path.exists(blob) and os.path.exists(timing_path):
        with open(timing_path) as f:
            return blob, json.load(f)
    cmd = ["/usr/bin/time", "-v", "nice", "-n", "5", tool("mocap-train"), "--protocol", "A", *args, "--out", blob]
    done = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    with open(stem + ".log", "w") as f:
        f.write(done.stdout)
    if done.returncode != 0:
        sys.exit(f"mocap-train failed ({' '.join(cmd)}):\n{done.stderr}")
    timing = parse_time(done.stderr)
    with open(timing_path, "w") as f:
        json.dump(timing, f)
    return blob, timing


def evaluate(blob, test, methods, extra=()):
    """mocap-eval's JSON summary of BLOB on the TEST set: {method: {mean_deg, p95_deg, max_deg, ...}}."""
    out = blob + "." + run_name([test, *methods, *extra]) + ".eval.json"
    if not os.path.exists(out):
        cmd = ["nice", "-n", "5", tool("mocap-eval"), "--blob", blob, "--test", test, "--json", out, "--quiet", *extra]
        for m in methods:
            cmd += ["--method", m]
        done = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if done.returncode != 0:
            sys.exit(f"mocap-eval failed ({' '.join(cmd)}):\n{done.stderr}")
    with open(out) as f:
        rows = json.load(f)
    # The arm-direction error under the names the studies use (mocap-eval's JSON nests it).
    for row in rows:
        e = row["bone_direction_error_deg"]
        row.update(mean_deg=e["mean"], p95_deg=e["p95"], max_deg=e["max"])
    return {row["method"]: row for row in rows}
