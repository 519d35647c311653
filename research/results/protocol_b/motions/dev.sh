#!/bin/bash
# usage: dev.sh BLOB OUTDIR [extra mocap-eval options]; the development sets of #20
B=$1; O=$2; shift 2
mkdir -p $O
cd /work/main
C="data/bvh/train/*.bvh:4"
for s in 1 2 3; do
  build/release/offline/mocap-eval --blob $B --test "upper-body-sweep:900:$s:$C" --method part-knn --breakdown $O/sweep$s.csv --json $O/sweep$s.json --quiet "$@" > $O/sweep$s.txt 2>&1
done
for c in data/bvh/train/*.bvh; do
  b=$(basename $c .bvh)
  build/release/offline/mocap-eval --blob $B --test "bvh-upper-body-mirrored:$c:4" --method part-knn --breakdown $O/mirror_$b.csv --json $O/mirror_$b.json --quiet "$@" > $O/mirror_$b.txt 2>&1
done
echo done > $O/DONE
