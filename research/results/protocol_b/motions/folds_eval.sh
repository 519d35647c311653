#!/bin/bash
# usage: folds_eval.sh PREFIX OUT [options]: each fold model PREFIX1..3 on its left-out clip, that clip mirrored, sweeps 1 and 3
P=$1; O=$2; shift 2
cd /work/main
T=/work/exp22/folds
mkdir -p $O
for i in 1 2 3; do
  left=$(cat $T/F$i.left)
  C="$T/clips$i/*.bvh:4"
  B=$T/$P$i.blob
  build/exp/offline/mocap-eval --blob $B --test "bvh-upper-body:data/bvh/train/$left.bvh:4" --method part-knn --breakdown $O/${P}${i}_clip.csv --json $O/${P}${i}_clip.json --quiet "$@" > $O/${P}${i}_clip.txt 2>&1
  build/exp/offline/mocap-eval --blob $B --test "bvh-upper-body-mirrored:data/bvh/train/$left.bvh:4" --method part-knn --breakdown $O/${P}${i}_mirror.csv --json $O/${P}${i}_mirror.json --quiet "$@" > $O/${P}${i}_mirror.txt 2>&1
  for s in 1 3; do
    build/exp/offline/mocap-eval --blob $B --test "upper-body-sweep:900:$s:$C" --method part-knn --breakdown $O/${P}${i}_sweep$s.csv --json $O/${P}${i}_sweep$s.json --quiet "$@" > $O/${P}${i}_sweep$s.txt 2>&1
  done
done
echo done > $O/DONE_$P
