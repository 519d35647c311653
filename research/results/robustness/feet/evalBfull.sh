#!/bin/bash
# Full-size protocol B: the shipped model of the previous commit (crops follow the root) against the
# model whose crops also follow the feet; every camera off by A° and 10·A mm, seeds 51–53.
E=/work/main/build/release/offline/mocap-eval
C="/work/main/data/bvh/train/*.bvh:4"
blob=$1; tag=$2; shift 2
mkdir -p BF
for j in "$@"; do for s in 51 52 53; do
  d=${j%,*}; t=${j#*,}
  [ -s BF/${tag}_${d}_$s.txt ] && continue
  $E --blob $blob --test "upper-body-elbow:300:$s:$C" --noise jitter_deg=$d,jitter_mm=$t,seed=$s --threads 1 --quiet --json BF/${tag}_${d}_$s.json > BF/${tag}_${d}_$s.txt 2>&1
done; done
