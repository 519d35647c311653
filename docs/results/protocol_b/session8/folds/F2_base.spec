upper-body-elbow:16500:1:/tmp/s8/clips/F2/*.bvh:4+bvh-upper-body:/tmp/s8/clips/F2/*.bvh:4
