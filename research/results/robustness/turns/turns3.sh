#!/bin/bash
NEW=/work/main/build/release
cd /work/main
C="data/bvh/train/*.bvh:4"
BP="upper-body-elbow:13700:1:$C+upper-body-elbow-near:4560:2:30:$C+bvh-upper-body:$C"
T=/work/exp21/turns3; mkdir -p $T
$NEW/offline/mocap-train --protocol A --poses left-arm:4000:1 --out $T/A_def.blob --quiet > $T/A_def.log 2>&1
$NEW/offline/mocap-train --protocol B --poses "$BP" --out $T/Bs_def.blob --quiet > $T/Bs_def.log 2>&1
$NEW/offline/mocap-train --protocol B --poses "$BP" --placement area=0,yaw=30,seed=11 --out $T/Bs_yaw30.blob --quiet > $T/Bs_yaw30.log 2>&1
for pl in none yaw=3 x=0.05 x=0.05,z=-0.05,yaw=3 yaw=5 yaw=15; do
  echo "== A A_def $pl"; $NEW/offline/mocap-eval --blob $T/A_def.blob --test left-arm:200:99 --method oos --placement $pl --quiet 2>&1 | grep -E "^  oos " | cut -c1-170
  echo "== B Bs_def $pl"; $NEW/offline/mocap-eval --blob $T/Bs_def.blob --test "upper-body-elbow:200:99:$C" --method part-knn --placement $pl --quiet 2>&1 | grep -E "^  part-knn " | head -3 | cut -c1-170
done
for pl in none yaw=5 yaw=15 yaw=30 yaw=-20; do
  echo "== B Bs_yaw30 $pl"; $NEW/offline/mocap-eval --blob $T/Bs_yaw30.blob --test "upper-body-elbow:200:99:$C" --method part-knn --placement $pl --quiet 2>&1 | grep -E "^  part-knn " | head -3 | cut -c1-170
done
echo done
