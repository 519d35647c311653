#!/usr/bin/env bash
# The main job on the shipped defaults: render the paper's two-camera rig's silhouettes of a CMU
# clip with the simulator and say where the files are.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/run}

bash scripts/setup-debian.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)" --target mocap-sim

clip=data/bvh/train/cmu_02_01_from_amc.bvh
rm -rf "${out}/silhouettes"
./build/release/sim/mocap-sim --rig data/rigs/paper_2cam.toml --poses "bvh:${clip}:20" \
  --out "${out}/silhouettes" --png
echo "silhouettes of ${clip} (every 20th frame, two cameras at ±45°): ${out}/silhouettes"
