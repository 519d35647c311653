#!/bin/bash
NEW=/work/main/build/release
cd /work/main
C="data/bvh/train/*.bvh:4"
BP="upper-body-elbow:13700:1:$C+upper-body-elbow-near:4560:2:30:$C+bvh-upper-body:$C"
T=/work/exp21/seg
for t in erode dilate; do
  o=-1; [ $t = dilate ] && o=1
  $NEW/sim/mocap-sim --rig data/rigs/ring_4cam.toml --poses reference:30:2101 --noise "$t=1,seed=3" --stream $T/ring_ref_$t.stream --quiet
  ( time $NEW/offline/mocap-fit-actor --rig data/rigs/ring_4cam.toml --stream $T/ring_ref_$t.stream --out $T/ring_shape_$t.json --quiet ) > $T/ring_fit_$t.log 2>&1
  cat $T/ring_fit_$t.log
  $NEW/offline/mocap-train --protocol B --poses "$BP" --body-shape $T/ring_shape_$t.json --outline-px $o --out $T/Bs_fit_$t.blob --quiet > $T/Bs_fit_$t.log 2>&1
  for n in "" "$t=1,seed=7"; do
    echo "== B fitted $t model, test '$n'"; $NEW/offline/mocap-eval --blob $T/Bs_fit_$t.blob --test "upper-body-elbow:200:99:$C" --method part-knn --noise "$n" --quiet 2>&1 | grep -E "^  part-knn " | head -3 | cut -c1-100
  done
done
echo "== B shipped dilate=1"; $NEW/offline/mocap-eval --blob /work/exp21/turns3/Bs_def.blob --test "upper-body-elbow:200:99:$C" --method part-knn --noise "dilate=1,seed=7" --quiet 2>&1 | grep -E "^  part-knn " | head -3 | cut -c1-100
echo done
