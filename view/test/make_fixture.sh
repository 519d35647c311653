#!/usr/bin/env bash
# The view tests' fixture: a small protocol A model, a 90-frame arm motion rendered for its rig,
# and mocapd's JSON lines for that motion (a real run, as scripts/run.sh makes).
# usage: make_fixture.sh MOCAP_TRAIN MOCAP_SIM MOCAPD DATA_DIR OUT_DIR
set -euo pipefail
train=$1 sim=$2 mocapd=$3 data=$4 out=$5
mkdir -p "${out}"
"${train}" --protocol A --poses left-arm:300:5 --mu 0.1 --k-out 10 --threads 2 --quiet --out "${out}/model.blob"
"${sim}" --rig "${data}/rigs/paper_2cam.toml" --poses left-arm-motion:90:7 --stream "${out}/motion.stream" --quiet
"${mocapd}" --blob "${out}/model.blob" --trigger soft:0 --camera stdin < "${out}/motion.stream" \
  > "${out}/poses.jsonl" 2> "${out}/counters.json"
echo "view fixture: $(wc -l < "${out}/poses.jsonl") lines in ${out}/poses.jsonl"
