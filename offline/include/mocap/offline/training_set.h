// A training set rendered by the simulator and preprocessed by the firmware core (DESIGN §4.1):
// packed images and pose vectors, one per pose of a pose set.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mocap/offline/align.h"
#include "mocap/sim/body.h"
#include "mocap/sim/noise.h"
#include "mocap/sim/pose_set.h"
#include "mocap/sim/rig.h"

namespace mocap::offline {

struct TrainingSet {
  int32_t n = 0;
  int32_t cameras = 0;
  int32_t words_per_image = 0;
  std::vector<uint64_t> images;       ///< n × words_per_image
  Eigen::MatrixXd poses;              ///< n × 6·J: each active joint's local rotation, 6-D form
  std::vector<int32_t> active_joints; ///< skeleton indices, in pose-vector order
  double render_s = 0;                ///< wall time of rendering + preprocessing
};

/// The 6-D form of each active joint's local rotation (r00 r10 r20 r01 r11 r21, pose.h).
Eigen::VectorXd pose_vector(const sim::Pose& pose, const std::vector<int32_t>& active_joints);

/// Renders every pose of `pose_set` in every camera of `rig` (all cores, progress on stderr) and
/// preprocesses the masks with the firmware's preprocess_frames. Throws mocap::sim::Error naming
/// the pose and camera when a silhouette is empty or fills the frame.
///
/// With `noise` (image models only; cameras are jittered by the caller), each mask is corrupted
/// before preprocessing, seeded per (noise.seed, pose, camera). Where: i.i.d. flips over the whole
/// 640×480 frame would put foreground pixels everywhere and make the preprocessing's bounding box
/// the whole frame, which no segmenter does; so the noise is applied inside the person's bounding
/// box only: blobs, erosion and dilation on the box grown by dilate_px (so a dilation is not
/// clipped), flips inside the clean box itself (so they can neither grow nor move the box, and the
/// tile's scale stays that of the clean silhouette). A segmenter's misclassifications lie near the
/// person. Measured (docs/protocol_a.md): 5 % flips in the box are almost entirely absorbed by the
/// 5–6× area-average downsampling to the 60×60 tile (each tile pixel averages ~30 frame pixels
/// before the 0.5 threshold), so `NoiseTarget::kTile` instead flips each bit of the preprocessed
/// tiles with probability flip_fraction: the prototype's "5 % i.i.d. flips on the test tiles".
enum class NoiseTarget { kSilhouetteBox, kTile };

TrainingSet render_training_set(const sim::Rig& rig, const sim::Body& body, const sim::PoseSet& pose_set,
                                int32_t threads, bool progress, const sim::NoiseSpec* noise = nullptr,
                                NoiseTarget flips_on = NoiseTarget::kSilhouetteBox);

/// The LLE problem over a training set's images and poses, with LleProblem's defaults for the
/// rest. It points into `set`, which must outlive it.
LleProblem lle_problem(const TrainingSet& set);

/// Flips each of the `bits` bits of one packed image with probability `fraction`.
void flip_tile_bits(uint64_t* packed, int32_t bits, double fraction, std::mt19937_64& rng);

/// The silhouette-local noise described above, on one 0/255 mask of width × height.
void apply_silhouette_noise(const sim::NoiseSpec& noise, std::vector<uint8_t>& mask, int32_t width, int32_t height,
                            std::mt19937_64& rng);

}  // namespace mocap::offline
