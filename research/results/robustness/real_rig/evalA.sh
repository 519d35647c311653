#!/bin/bash
E=/work/main/build/release/offline/mocap-eval
cd /work/exp19; mkdir -p A
for p in none x=0.05 yaw=5 x=0.05,z=-0.05,yaw=5 x=0.2 yaw=15 area=1,yaw=30,seed=21; do
  $E --blob A.blob --test left-arm:200:99 --placement $p --threads 1 --quiet --json A/place_${p//[=,]/_}.json > A/place_${p//[=,]/_}.txt 2>&1
done
for j in 0.25,2.5 0.5,5 1,10 2,20; do for s in 11 12 13; do
  d=${j%,*}; t=${j#*,}
  $E --blob A.blob --test left-arm:200:$s --noise jitter_deg=$d,jitter_mm=$t,seed=$s --threads 1 --quiet --json A/cal_${d}_$s.json > A/cal_${d}_$s.txt 2>&1
done; done
for s in 11 12 13; do $E --blob A.blob --test left-arm:200:$s --threads 1 --quiet --json A/cal_0_$s.json > A/cal_0_$s.txt 2>&1; done
echo done > A/DONE
