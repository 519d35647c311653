#!/bin/bash
# The outline-fitted models on two pixels and on everything at once.
NEW=/work/main/build/release
cd /work/main
C="data/bvh/train/*.bvh:4"
BP="upper-body-elbow:13700:1:$C+upper-body-elbow-near:4560:2:30:$C+bvh-upper-body:$C"
T=/work/exp21/seg
STRICT="erode=1,holes=3,speckle=3,outline_flips=0.05,seed=7"
LOOSE="dilate=1,holes=3,speckle=3,outline_flips=0.05,seed=7"
echo "== A shipped strict / loose"; for n in $STRICT $LOOSE "erode=2,seed=7" "dilate=2,seed=7"; do $NEW/offline/mocap-eval --blob /work/exp21/turns3/A_def.blob --test left-arm:200:99 --method oos --noise "$n" --quiet 2>&1 | grep -E "^  oos " | head -1 | cut -c1-40; done
echo "== A fitted erode: strict"; $NEW/offline/mocap-eval --blob $T/A_fit_erode.blob --test left-arm:200:99 --method oos --noise "$STRICT" --quiet 2>&1 | grep -E "^  oos " | head -1 | cut -c1-40
echo "== A fitted dilate: loose"; $NEW/offline/mocap-eval --blob $T/A_fit_dilate.blob --test left-arm:200:99 --method oos --noise "$LOOSE" --quiet 2>&1 | grep -E "^  oos " | head -1 | cut -c1-40
for t in erode dilate; do
  $NEW/sim/mocap-sim --rig data/rigs/paper_2cam.toml --poses reference:30:2101 --noise "$t=2,seed=3" --stream $T/ref2_$t.stream --quiet
  $NEW/offline/mocap-fit-actor --rig data/rigs/paper_2cam.toml --stream $T/ref2_$t.stream --out $T/shape2px_$t.json --quiet | grep -E "outline|body shape"
  o=$(sed -n 's/.*--outline-px \(-*[0-9]\).*/\1/p' <($NEW/offline/mocap-fit-actor --rig data/rigs/paper_2cam.toml --stream $T/ref2_$t.stream --out $T/shape2px_$t.json --quiet))
  echo "outline $o"
  $NEW/offline/mocap-train --protocol A --poses left-arm:4000:1 --body-shape $T/shape2px_$t.json --outline-px $o --out $T/A_fit2_$t.blob --quiet > /dev/null 2>&1
  echo "== A fitted 2px $t"; $NEW/offline/mocap-eval --blob $T/A_fit2_$t.blob --test left-arm:200:99 --method oos --noise "$t=2,seed=7" --quiet 2>&1 | grep -E "^  oos " | head -1 | cut -c1-40
done
echo "== B shipped strict / loose / erode 2 / dilate 2"; for n in $STRICT $LOOSE "erode=2,seed=7" "dilate=2,seed=7"; do $NEW/offline/mocap-eval --blob /work/exp21/turns3/Bs_def.blob --test "upper-body-elbow:200:99:$C" --method part-knn --noise "$n" --quiet 2>&1 | grep -E "^  part-knn " | sed -n '1p;3p' | cut -c1-50; done
echo "== B fitted erode: strict"; $NEW/offline/mocap-eval --blob $T/Bs_fit_erode.blob --test "upper-body-elbow:200:99:$C" --method part-knn --noise "$STRICT" --quiet 2>&1 | grep -E "^  part-knn " | sed -n '1p;3p' | cut -c1-50
echo "== B fitted dilate: loose"; $NEW/offline/mocap-eval --blob $T/Bs_fit_dilate.blob --test "upper-body-elbow:200:99:$C" --method part-knn --noise "$LOOSE" --quiet 2>&1 | grep -E "^  part-knn " | sed -n '1p;3p' | cut -c1-50
echo done
