// A training set from EXR frames rendered elsewhere (mocap-sim --out; sim/exr.h).
#pragma once

#include <cstdint>
#include <string>
#include <utility>

#include "mocap/offline/training_set.h"
#include "mocap/sim/body.h"
#include "mocap/sim/pose_set.h"
#include "mocap/sim/rig.h"

namespace mocap::offline {

/// The frame count n and camera count m of a directory of EXR frames (DIR/frame_NNNNNN_camC.exr),
/// checked to be a full n × m grid without gaps. Throws mocap::sim::Error naming the directory or
/// the first missing file.
std::pair<int32_t, int32_t> exr_frame_grid(const std::string& dir);

/// A training set from frames rendered elsewhere: the EXR files DIR/frame_NNNNNN_camC.exr
/// (sim/exr.h; C = 0..m−1 for every frame N = 0..n−1, no gaps), each a 0/1 person mask with its
/// camera in the header. The rig is the cameras of frame 0 (`rig_out`); every later file must hold
/// the same camera. The poses are `poses` (frame i of the set = frame N = i; its size must be n)
/// or, when null, the `pose` / `pose_joints` header attributes that mocap-sim writes. Reads and
/// preprocesses on `threads` threads, with the masks' clean-up `mask_cleanup` (MaskCleanup). Throws mocap::sim::Error naming the file and field for a
/// missing or foreign file, a camera that differs from frame 0's, or a pose count that differs.
TrainingSet load_training_set(const std::string& dir, const sim::Body& body, const sim::PoseSet* poses,
                              int32_t threads, bool progress, sim::Rig& rig_out, uint32_t mask_cleanup);

}  // namespace mocap::offline
