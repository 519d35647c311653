#!/usr/bin/env bash
# The main job on the shipped defaults (paper rig, MakeHuman body, protocol A):
#  1. render the two-camera silhouettes of a CMU clip (EXR + a PNG);
#  2. train protocol A (the paper's left-arm experiment) into a blob;
#  3. evaluate it on 200 test arm directions, a seed no training or choice used (oos and the
#     image-knn baseline);
#  4. simulate a fresh 10 s arm motion, run mocapd on it through the soft trigger at 30 Hz, and
#     score its poses against the ground truth: accuracy and latency, the live poses and the
#     smoothed ones (one frame later).
# Usage: scripts/run.sh [--view] [OUT_DIR]   (default out/run)
#   --view: watch step 4 live in the browser: mocap-view serves the page (its URL is printed) and
#   mocapd, once a page is open (or after 60 s), sends its lines there over UDP (mocap-view saves
#   them for the score); mocap-view keeps serving after the run until Ctrl-C.
set -euo pipefail
cd "$(dirname "$0")/.."
view=0
if [ "${1:-}" = "--view" ]; then
  view=1
  shift
fi
out=${1:-out/run}
# 4000 training poses: chosen for the oos maximum against the paper's 13.87° on validation sets
# (seeds other than the test set's; research/protocol_a/validation.md), well inside 2 min.
n_train=${MOCAP_RUN_N_TRAIN:-4000}

bash scripts/setup-debian.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)" --target mocap-sim mocap-train mocap-eval mocapd
bin=build/release
mkdir -p "${out}"

clip=data/bvh/train/cmu_02_01_from_amc.bvh
echo "== 1. silhouettes of ${clip} (every 20th frame), paper rig (two cameras at ±45°)"
rm -rf "${out}/silhouettes"
"${bin}/sim/mocap-sim" --rig data/rigs/paper_2cam.toml --poses "bvh:${clip}:20" \
  --out "${out}/silhouettes" --png "${out}/silhouettes.png"

echo "== 2. train protocol A: left-arm:${n_train}:1"
"${bin}/offline/mocap-train" --protocol A --poses "left-arm:${n_train}:1" --out "${out}/protocol_a.blob"
"${bin}/firmware/mocapd" --blob "${out}/protocol_a.blob" --check

echo "== 3. accuracy on 200 test directions (seed disjoint from training)"
"${bin}/offline/mocap-eval" --blob "${out}/protocol_a.blob" --test left-arm:200:99 \
  --method oos --method image-knn --json "${out}/protocol_a_eval.json"

echo "== 4. mocapd on a fresh simulated motion (300 frames, soft trigger at 30 Hz)"
"${bin}/sim/mocap-sim" --rig data/rigs/paper_2cam.toml --poses left-arm-motion:300:7 \
  --stream "${out}/motion.stream" --quiet
if [ "${view}" = 1 ]; then
  : > "${out}/mocap_view.log"  # emptied before the background start, so no earlier run's URL is read
  node view/bin/mocap-view --blob "${out}/protocol_a.blob" --udp 127.0.0.1:9870 \
    --save "${out}/motion_poses.jsonl" > "${out}/mocap_view.log" &
  view_pid=$!
  trap 'kill "${view_pid}" 2>/dev/null || true' EXIT
  until grep -q '^mocap-view: http' "${out}/mocap_view.log"; do
    kill -0 "${view_pid}" 2>/dev/null || exit 1  # it said why on stderr
    sleep 0.2
  done
  echo "watch live: $(sed -n 's/^mocap-view: \(http[^ ]*\).*/\1/p' "${out}/mocap_view.log")" \
    "(mocapd starts when a page is open, or in 60 s)"
  for _ in $(seq 300); do
    grep -q '^mocap-view: a page is ready' "${out}/mocap_view.log" && break
    sleep 0.2
  done
  "${bin}/firmware/mocapd" --blob "${out}/protocol_a.blob" --trigger soft:30 --camera stdin \
    --output udp:127.0.0.1:9870 < "${out}/motion.stream" 2> "${out}/mocapd_counters.json"
  sleep 0.5  # the last datagrams reach mocap-view's file
else
  "${bin}/firmware/mocapd" --blob "${out}/protocol_a.blob" --trigger soft:30 --camera stdin \
    < "${out}/motion.stream" > "${out}/motion_poses.jsonl" 2> "${out}/mocapd_counters.json"
fi
cat "${out}/mocapd_counters.json"
/usr/bin/python3 offline/tools/score_live.py "${out}/motion.stream" "${out}/motion_poses.jsonl" \
  data/mesh/makehuman_body_default_rig_joints.json --json "${out}/motion_score.json"

echo "results in ${out}/: silhouettes/ (EXR per frame and camera), silhouettes.png, protocol_a.blob,"
echo "  protocol_a_eval.json, motion.stream, motion_poses.jsonl (mocapd's output), motion_score.json"
if [ "${view}" = 1 ]; then
  echo "mocap-view keeps serving the last pose (Ctrl-C stops it); replay the run with"
  echo "  node view/bin/mocap-view --blob ${out}/protocol_a.blob --replay ${out}/motion_poses.jsonl"
  wait "${view_pid}"
fi
