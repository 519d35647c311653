#!/bin/bash
# The three leave-one-clip-out fold models of docs/protocol_b.md (n ~ 35 600), then their left-out clips.
cd /work/main
T=/work/exp22/folds
i=0
for left in cmu_02_10_from_amc cmu_13_29_cgspeed_60fps cmu_01_01_cgspeed; do
  i=$((i+1))
  mkdir -p $T/clips$i
  for c in data/bvh/train/*.bvh; do b=$(basename $c .bvh); [ $b = $left ] || ln -sf /work/main/$c $T/clips$i/; done
  C="$T/clips$i/*.bvh:4"
  [ -f $T/F$i.blob ] || build/release/offline/mocap-train --protocol B --out $T/F$i.blob --quiet --poses "upper-body-elbow:24750:1:$C+upper-body-elbow-near:8250:2:30:$C+bvh-upper-body:$C" > $T/F$i.log 2>&1
  echo "$left" > $T/F$i.left
done
echo done > $T/DONE
