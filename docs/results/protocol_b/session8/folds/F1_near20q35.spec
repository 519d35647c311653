upper-body-elbow:10725:1:/tmp/s8/clips/F1/*.bvh:4+upper-body-elbow-near:5775:2:20:/tmp/s8/clips/F1/*.bvh:4+bvh-upper-body:/tmp/s8/clips/F1/*.bvh:4
