#!/bin/bash
# Side by side, idle: the run-time path before (30f0d90) and after leaving out the 4x4 level's rare bits, two rounds.
O=/work/exp22/bench_final; mkdir -p $O
for r in 1 2; do
  /work/fresh10/build/release/tests/bench/bench_estimator --blob /work/exp22/final/B.blob --stream /work/exp22/sweep.stream --frames 2000 --peer-candidates 1024 128 > $O/stream_before_$r.json
  /work/main/build/release/tests/bench/bench_estimator --blob /work/exp22/final/B.blob --stream /work/exp22/sweep.stream --frames 2000 --peer-candidates 1024 128 > $O/stream_after_$r.json
done
/work/main/build/release/tests/bench/bench_estimator --blob /work/exp22/final/B.blob --frames 2000 > $O/blob_after.json
echo done > $O/DONE
