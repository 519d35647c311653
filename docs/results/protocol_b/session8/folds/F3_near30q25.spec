upper-body-elbow:12375:1:/tmp/s8/clips/F3/*.bvh:4+upper-body-elbow-near:4125:2:30:/tmp/s8/clips/F3/*.bvh:4+bvh-upper-body:/tmp/s8/clips/F3/*.bvh:4
