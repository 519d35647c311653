#!/bin/bash
# The folds with either hand leading: the near arms drawn around both sides' clip arms, the
# mirrored clip frames trained on, the uniform arms fewer by as many (same n as the base folds).
cd /work/main
T=/work/exp22/folds
while [ ! -f $T/DONE ]; do sleep 10; done
i=0
for u in 22116 22028 22142; do
  i=$((i+1))
  C="$T/clips$i/*.bvh:4"
  [ -f $T/S$i.blob ] || build/exp/offline/mocap-train --protocol B --out $T/S$i.blob --quiet --poses "upper-body-elbow:$u:1:$C+upper-body-elbow-near:8250:2:30:$C+bvh-upper-body:$C+bvh-upper-body-mirrored:$C" > $T/S$i.log 2>&1
done
echo done > $T/SDONE
