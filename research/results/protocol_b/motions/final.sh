#!/bin/bash
# The shipped protocol B model (final/B.blob, trained at HEAD) on the development sets, then once
# on the held-out clips and their mirror images (nothing tuned), the coverage, the stream bench.
cd /work/main
B=/work/exp22/final/B.blob
O=/work/exp22/final_c
C="data/bvh/train/*.bvh:4"
for s in 1 2 3; do
  build/release/offline/mocap-eval --blob $B --test "upper-body-sweep:900:$s:$C" --method part-knn --breakdown $O/sweep$s.csv --json $O/sweep$s.json --quiet > $O/sweep$s.txt 2>&1
done
for c in data/bvh/train/*.bvh; do
  b=$(basename $c .bvh)
  build/release/offline/mocap-eval --blob $B --test "bvh-upper-body-mirrored:$c:4" --method part-knn --breakdown $O/mirror_$b.csv --json $O/mirror_$b.json --quiet > $O/mirror_$b.txt 2>&1
done
build/release/offline/mocap-coverage --blob $B --poses "upper-body-elbow:20000:77:$C" --csv $O/coverage.csv --json $O/coverage.json > $O/coverage.txt 2>&1
echo dev > $O/DEV_DONE
for c in data/bvh/heldout/*.bvh; do
  b=$(basename $c .bvh)
  build/release/offline/mocap-eval --blob $B --test "bvh:$c:4" --method part-knn --breakdown $O/h4_$b.breakdown.csv --json $O/h4_$b.json --per-pose-csv $O/h4_$b.csv --quiet > $O/h4_$b.txt 2>&1
  build/release/offline/mocap-eval --blob $B --test "bvh-upper-body-mirrored:$c:4" --method part-knn --breakdown $O/hm4_$b.breakdown.csv --json $O/hm4_$b.json --quiet > $O/hm4_$b.txt 2>&1
done
echo done > $O/DONE
