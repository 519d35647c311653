#!/bin/bash
NEW=/work/main/build/release
cd /work/main
C="data/bvh/train/*.bvh:4"
BP="upper-body-elbow:13700:1:$C+upper-body-elbow-near:4560:2:30:$C+bvh-upper-body:$C"
T=/work/exp21/seg
for t in erode dilate; do
  $NEW/sim/mocap-sim --rig data/rigs/ring_4cam.toml --poses reference:30:2101 --noise "$t=2,seed=3" --stream $T/ring_ref2_$t.stream --quiet > /dev/null
  $NEW/offline/mocap-fit-actor --rig data/rigs/ring_4cam.toml --stream $T/ring_ref2_$t.stream --out $T/ring_shape2px_$t.json --quiet > $T/ring_fit2_$t.log 2>&1
  grep -E "outline|body shape" $T/ring_fit2_$t.log
  o=$(sed -n 's/.*--outline-px \(-*[0-9]\).*/\1/p' $T/ring_fit2_$t.log)
  $NEW/offline/mocap-train --protocol B --poses "$BP" --body-shape $T/ring_shape2px_$t.json --outline-px $o --out $T/Bs_fit2_$t.blob --quiet > /dev/null 2>&1
  echo "== B fitted 2px $t (outline $o)"; $NEW/offline/mocap-eval --blob $T/Bs_fit2_$t.blob --test "upper-body-elbow:200:99:$C" --method part-knn --noise "$t=2,seed=7" --quiet 2>&1 | grep -E "^  part-knn " | sed -n '1p;3p' | cut -c1-50
done
echo done
