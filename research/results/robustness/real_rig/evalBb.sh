#!/bin/bash
E=/work/wt/h4/build/release/offline/mocap-eval
C="/work/main/data/bvh/train/*.bvh:4"
cd /work/exp19; mkdir -p Bb
for j in 0,0 0.25,2.5 0.5,5 1,10 2,20; do for s in 51 52; do
  d=${j%,*}; t=${j#*,}
  $E --blob Bs_before.blob --test "upper-body-elbow:200:$s:$C" --noise jitter_deg=$d,jitter_mm=$t,seed=$s --threads 2 --quiet --json Bb/cal_${d}_$s.json > Bb/cal_${d}_$s.txt 2>&1
done; done
echo done > Bb/DONE
