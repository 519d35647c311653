#!/bin/bash
# Bs_feet.blob (crops follow the feet) against Bs.blob (root only): pure tilt/roll/pan 0.5° and random-axis calibration errors.
E=/work/main/build/release/offline/mocap-eval
C="/work/main/data/bvh/train/*.bvh:4"
mkdir -p Bf
for a in roll pan tilt; do
  $E --blob Bs_feet.blob --test "upper-body-elbow:200:51:$C" --rig rigs/B_$a.toml --threads 2 --quiet --json Bf/axis_$a.json > Bf/axis_$a.txt 2>&1
done
for j in 0,0 0.25,2.5 0.5,5 1,10 2,20; do for s in 51 52; do
  d=${j%,*}; t=${j#*,}
  $E --blob Bs_feet.blob --test "upper-body-elbow:200:$s:$C" --noise jitter_deg=$d,jitter_mm=$t,seed=$s --threads 2 --quiet --json Bf/cal_${d}_$s.json > Bf/cal_${d}_$s.txt 2>&1
done; done
for p in none x=0.05 yaw=5 x=0.05,z=-0.05,yaw=5 x=0.2; do
  $E --blob Bs_feet.blob --test "upper-body-elbow:200:99:$C" --placement $p --threads 2 --quiet --json Bf/place_${p//[=,]/_}.json > Bf/place_${p//[=,]/_}.txt 2>&1
done
echo done > Bf/DONE
