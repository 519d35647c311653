#!/bin/bash
# Protocol A's main-job model with both cameras turned about one axis only (pan, tilt, roll).
E=/work/main/build/release/offline/mocap-eval
mkdir -p A_axes
$E --blob /work/exp19/A.blob --test left-arm:200:11 --threads 1 --quiet > A_axes/clean.txt 2>&1
for spec in pan:0.05 pan:0.1 pan:0.25 pan:0.5 tilt:0.25 tilt:0.5 roll:0.1 roll:0.25 roll:0.5; do
  a=${spec%:*}; d=${spec#*:}
  /usr/bin/python3 mkrig.py /work/main/data/rigs/paper_2cam.toml rigs/A_${a}_$d.toml $a $d
  $E --blob /work/exp19/A.blob --test left-arm:200:11 --rig rigs/A_${a}_$d.toml --threads 1 --quiet > A_axes/${a}_$d.txt 2>&1
done
