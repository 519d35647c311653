#!/bin/bash
# The turn study: models and evaluations (new = /work/main build, old = 99b7e1a build).
set -u
NEW=/work/main/build/release
OLD=/work/wt/old/build
cd /work/main
C="data/bvh/train/*.bvh:4"
BP="upper-body-elbow:13700:1:$C+upper-body-elbow-near:4560:2:30:$C+bvh-upper-body:$C"
T=/work/exp21/turns; mkdir -p $T
$NEW/offline/mocap-train --protocol A --poses left-arm:4000:1 --out $T/A_def.blob --quiet > $T/A_def.log 2>&1
$NEW/offline/mocap-train --protocol A --poses left-arm:4000:1 --turn-range 30 --out $T/A_t30.blob --quiet > $T/A_t30.log 2>&1
$OLD/offline/mocap-train --protocol A --poses left-arm:4000:1 --out $T/A_old.blob --quiet > $T/A_old.log 2>&1
$OLD/offline/mocap-train --protocol A --poses left-arm:20000:1 --placement area=0,yaw=30,seed=11 --out $T/A_old_yaw30_20000.blob --quiet > $T/A_old_yaw30.log 2>&1
$NEW/offline/mocap-train --protocol B --poses "$BP" --out $T/Bs_def.blob --quiet > $T/Bs_def.log 2>&1
$NEW/offline/mocap-train --protocol B --poses "$BP" --turn-range 30 --out $T/Bs_t30.blob --quiet > $T/Bs_t30.log 2>&1
PL="none yaw=5 yaw=15 yaw=30 yaw=-20 x=0.05,z=-0.05,yaw=5 area=1,yaw=30,seed=21"
for pl in $PL; do
  for m in old:A_old new:A_def new:A_t30 new:/work/exp21/A_yaw30_20000 old:A_old_yaw30_20000; do
    bin=${m%%:*}; b=${m#*:}; [ "${b:0:1}" = / ] || b=$T/$b; B=$NEW; [ $bin = old ] && B=$OLD
    echo "== A $b $pl"; $B/offline/mocap-eval --blob $b.blob --test left-arm:200:99 --method oos --method image-knn --placement $pl --quiet 2>&1 | grep -E "^  (oos|image-knn) " | cut -c1-170
  done
  for m in old:/work/exp20/Bs_feet new:Bs_def new:Bs_t30 new:/work/exp21/Bs_yaw30; do
    bin=${m%%:*}; b=${m#*:}; [ "${b:0:1}" = / ] || b=$T/$b; B=$NEW; [ $bin = old ] && B=$OLD
    echo "== B $b $pl"; $B/offline/mocap-eval --blob $b.blob --test "upper-body-elbow:200:99:$C" --method part-knn --placement $pl --quiet 2>&1 | grep -E "^  part-knn " | head -3 | cut -c1-170
  done
done
echo done
