// A training set rendered by the simulator and preprocessed by the firmware core (DESIGN §4.1):
// packed images and pose vectors, one per pose of a pose set.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mocap/blob.h"
#include "mocap/offline/align.h"
#include "mocap/offline/pose_features.h"
#include "mocap/offline/silhouette_noise.h"
#include "mocap/preprocess.h"
#include "mocap/root.h"
#include "mocap/sim/body.h"
#include "mocap/sim/noise.h"
#include "mocap/sim/placement.h"
#include "mocap/sim/pose_set.h"
#include "mocap/sim/rig.h"

namespace mocap::offline {

/// A limb that part-knn estimates on its own (BlobPart): a run of active joints, the body parts
/// they move, and the tile bits the limb shows in.
struct TrainingPart {
  int32_t first_joint = 0;           ///< index into TrainingSet::active_joints
  int32_t joint_count = 0;
  std::vector<uint8_t> body_parts;   ///< sim::Body part ids of the joints and everything below them
  std::vector<uint64_t> mask;        ///< words_per_image; empty until part_masks_from_coverage
};

struct TrainingSet {
  int32_t n = 0;
  int32_t cameras = 0;
  int32_t words_per_image = 0;
  std::vector<uint64_t> images;       ///< n × words_per_image
  Eigen::MatrixXd poses;              ///< n × 6·J: each active joint's local rotation, 6-D form
  std::vector<int32_t> active_joints; ///< skeleton indices, in pose-vector order
  Eigen::MatrixXd pose_features;      ///< n × 3·J: segment_end_features of the poses (the pose graph's space)
  double render_s = 0;                ///< wall time of rendering + preprocessing
  std::vector<PixelBox> crops;        ///< per camera, the fixed crop the tiles were cut with; empty = silhouette box
  std::vector<TrainingPart> parts;    ///< part-knn's parts (empty: none)
  /// With RenderSetOptions::coverage_parts: per part, per tile bit (packed order), the frames in
  /// which a pixel of the part's body parts falls in the bit's cell. parts.size() × m·S·S.
  std::vector<uint32_t> part_coverage;
  std::vector<uint16_t> bit_order;    ///< the packing's bit order (ModelView::bit_order); empty = tile order
  std::vector<sim::PlacementTruth> root_truth;  ///< per sample: where its pose puts the pelvis, and its yaw
  /// With RenderSetOptions::root: per sample, the firmware's geometric root stage (measure_root)
  /// on its masks, and its status (a failed one leaves the measurement unspecified).
  std::vector<RootMeasurement> root_measurements;
  std::vector<Status> root_status;
  std::optional<BlobRoot> root;       ///< the root record they were measured with (RenderSetOptions::root)
  uint32_t mask_cleanup = 0;          ///< the masks' clean-up (RenderSetOptions::mask_cleanup)
};

/// How a set's masks become tiles, and what else rendering records. Train and test sets of one
/// model must share `crops` (the blob stores them).
struct RenderSetOptions {
  std::vector<PixelBox> crops;               ///< per camera fixed crop (inclusive); empty = silhouette box
  std::vector<TrainingPart> coverage_parts;  ///< count these parts' coverage (needs crops; renders part ids)
  std::vector<uint16_t> bit_order;           ///< pack with this bit order (ModelView::bit_order); empty = tile order
  /// Also measure each sample's root (measure_root) with this band and these cameras (the
  /// calibration the estimator believes; m of them), as the firmware does at run time.
  std::optional<BlobRoot> root;
  std::vector<BlobCamera> root_cameras;
  /// The preprocessing's MaskCleanup (preprocess.h), after the noise.
  uint32_t mask_cleanup = 0;
  /// Per sample, the noise of its masks (training_noise), in place of render_training_set's
  /// `noise`; empty = that one for every sample.
  std::vector<sim::NoiseSpec> sample_noise;
};

/// Renders every pose of `pose_set` in every camera of `rig` (all cores, progress on stderr) and
/// preprocesses the masks with the firmware's preprocess_frames. Throws mocap::sim::Error naming
/// the pose and camera when a silhouette is empty or fills the frame. With `noise`, each mask
/// (or each tile, by `flips_on`) is corrupted as silhouette_noise.h describes, seeded per
/// (noise.seed, pose, camera).
TrainingSet render_training_set(const sim::Rig& rig, const sim::Body& body, const sim::PoseSet& pose_set,
                                int32_t threads, bool progress, const sim::NoiseSpec* noise = nullptr,
                                NoiseTarget flips_on = NoiseTarget::kSilhouetteBox,
                                const RenderSetOptions& options = {});

/// The LLE problem over a training set's images and poses, with LleProblem's defaults for the
/// rest. It points into `set`, which must outlive it.
LleProblem lle_problem(const TrainingSet& set);

}  // namespace mocap::offline
