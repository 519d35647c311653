#!/usr/bin/python3
# usage: table.py BLOB TEST METHOD LABEL [extra mocap-eval args...]
import json, subprocess, sys
blob, test, method, label = sys.argv[1:5]
extra = sys.argv[5:]
S = "seed=41"
conds = [("clean", ""), ("erode 1", "erode=1"), ("erode 2", "erode=2"), ("dilate 1", "dilate=1"),
         ("dilate 2", "dilate=2"), ("holes 3", "holes=3"), ("holes 10", "holes=10"), ("speckle 3", "speckle=3"),
         ("speckle 20", "speckle=20"), ("outline flips 5%", "outline_flips=0.05"),
         ("all, strict", "erode=1,holes=3,speckle=3,outline_flips=0.05"),
         ("all, loose", "dilate=1,holes=3,speckle=3,outline_flips=0.05"),
         ("all, 2 px strict", "erode=2,holes=10,speckle=20,outline_flips=0.05")]
EVAL = "/work/wt/h2/build/release/offline/mocap-eval"
rows = []
clean = None
for name, spec in conds:
    args = [EVAL, "--blob", blob, "--test", test, "--method", method, "--quiet", "--json", "/tmp/h2/_t.json"] + extra
    if spec: args += ["--noise", spec + "," + S]
    r = subprocess.run(args, capture_output=True, text=True)
    if r.returncode != 0:
        rows.append((name, None, None, r.stderr.strip()[:120])); continue
    j = json.load(open("/tmp/h2/_t.json"))[0]
    e = j["bone_direction_error_deg"]
    if clean is None: clean = e["mean"]
    rows.append((name, e, e["mean"] / clean, "drops %d" % j.get("root_drops", 0)))
print("| %s | mean / p95 / max (deg) | ratio |" % label)
print("|---|---|---|")
for name, e, ratio, note in rows:
    if e is None: print("| %s | failed: %s | |" % (name, note)); continue
    print("| %s | %.2f / %.1f / %.1f | %.2f |%s" % (name, e["mean"], e["p95"], e["max"], ratio, "" if note == "drops 0" else " " + note))
