#!/bin/bash
E=/work/main/build/release/offline/mocap-eval
C="/work/main/data/bvh/train/*.bvh:4"
cd /work/exp19; mkdir -p B
for p in none x=0.05 yaw=5 x=0.05,z=-0.05,yaw=5 x=0.2; do
  $E --blob Bs.blob --test "upper-body-elbow:200:99:$C" --placement $p --threads 2 --quiet --json B/place_${p//[=,]/_}.json > B/place_${p//[=,]/_}.txt 2>&1
done
for j in 0.25,2.5 0.5,5 1,10 2,20; do for s in 51 52; do
  d=${j%,*}; t=${j#*,}
  $E --blob Bs.blob --test "upper-body-elbow:200:$s:$C" --noise jitter_deg=$d,jitter_mm=$t,seed=$s --threads 2 --quiet --json B/cal_${d}_$s.json > B/cal_${d}_$s.txt 2>&1
done; done
for s in 51 52; do $E --blob Bs.blob --test "upper-body-elbow:200:$s:$C" --threads 2 --quiet --json B/cal_0_$s.json > B/cal_0_$s.txt 2>&1; done
echo done > B/DONE
