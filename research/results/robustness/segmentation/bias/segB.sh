#!/bin/bash
NEW=/work/main/build/release
cd /work/main
C="data/bvh/train/*.bvh:4"
BP="upper-body-elbow:13700:1:$C+upper-body-elbow-near:4560:2:30:$C+bvh-upper-body:$C"
T=/work/exp21/seg
$NEW/offline/mocap-train --protocol B --poses "$BP" --train-noise erode=1,seed=5 --train-noise-fraction 1 --out $T/Bs_erode1.blob --quiet > $T/Bs_erode1.log 2>&1
for m in /work/exp21/turns3/Bs_def $T/Bs_erode1; do for t in "" "erode=1,seed=7" "erode=2,seed=7"; do
  echo "== $m '$t'"; $NEW/offline/mocap-eval --blob $m.blob --test "upper-body-elbow:200:99:$C" --method part-knn --noise "$t" --quiet 2>&1 | grep -E "^  part-knn " | head -3 | cut -c1-100
done; done
for t in "erode=2,seed=7"; do echo "== A_erode1 '$t'"; $NEW/offline/mocap-eval --blob $T/A_erode1.blob --test left-arm:200:99 --method oos --noise "$t" --quiet 2>&1 | grep -E "^  oos " | head -1 | cut -c1-80; done
echo done
