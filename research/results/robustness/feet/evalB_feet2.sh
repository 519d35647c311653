E=/work/main/build/release/offline/mocap-eval
C="/work/main/data/bvh/train/*.bvh:4"
mkdir -p Bf2
for p in x=0.05 yaw=5 x=0.05,z=-0.05,yaw=5; do
  $E --blob Bs_feet.blob --test "upper-body-elbow:200:99:$C" --placement $p --threads 1 --quiet --json Bf2/place_${p//[=,]/_}.json > Bf2/place_${p//[=,]/_}.txt 2>&1
done
for j in 0.25,2.5 0.5,5 1,10; do for s in 51 52; do
  d=${j%,*}; t=${j#*,}
  $E --blob Bs_feet.blob --test "upper-body-elbow:200:$s:$C" --noise jitter_deg=$d,jitter_mm=$t,seed=$s --threads 1 --quiet --json Bf2/cal_${d}_$s.json > Bf2/cal_${d}_$s.txt 2>&1
done; done
$E --blob Bs_feet.blob --test "upper-body-elbow:200:51:$C" --rig rigs/B_tilt.toml --threads 1 --quiet > Bf2/axis_tilt.txt 2>&1
echo done > Bf2/DONE
