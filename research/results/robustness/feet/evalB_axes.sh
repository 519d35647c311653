E=/work/main/build/release/offline/mocap-eval
C="/work/main/data/bvh/train/*.bvh:4"
for a in none roll pan tilt; do
  r=""; [ $a != none ] && r="--rig rigs/B_$a.toml"
  $E --blob /work/exp19/Bs.blob --test "upper-body-elbow:200:51:$C" $r --threads 1 --quiet > B_$a.txt 2>&1
done
