// A training set rendered by the simulator and preprocessed by the firmware core (DESIGN §4.1):
// packed images and pose vectors, one per pose of a pose set.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mocap/offline/align.h"
#include "mocap/preprocess.h"
#include "mocap/sim/body.h"
#include "mocap/sim/noise.h"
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
};

/// How a set's masks become tiles, and what else rendering records. Train and test sets of one
/// model must share `crops` (the blob stores them).
struct RenderSetOptions {
  std::vector<PixelBox> crops;               ///< per camera fixed crop (inclusive); empty = silhouette box
  std::vector<TrainingPart> coverage_parts;  ///< count these parts' coverage (needs crops; renders part ids)
  std::vector<uint16_t> bit_order;           ///< pack with this bit order (ModelView::bit_order); empty = tile order
};

/// The crop rule of `--crop upper-body`: per camera, the union over `pose_set` of the projected
/// box of every vertex that is not on a leg (thigh, shin, foot), grown by 5 % of its size on each
/// side and clamped to the image. The legs of an upper-body model never move, so cutting them off
/// doubles the tile's resolution on the arms; and a fixed crop keeps a tile pixel on one ray, so
/// raising one arm no longer rescales the other arm's pixels (the silhouette box does).
std::vector<PixelBox> upper_body_crops(const sim::Rig& rig, const sim::Body& body, const sim::PoseSet& pose_set,
                                       int32_t threads);

/// The parts of `--parts sides`: the active joints grouped by their name's side (".L", ".R"),
/// each group a run of consecutive active joints, its body parts those of the joints and of every
/// joint below them. Empty when fewer than two sides have active joints. Throws sim::Error when a
/// side's joints are not consecutive in the pose vector.
std::vector<TrainingPart> side_parts(const sim::Body& body, const std::vector<int32_t>& active_joints);

/// Each part's mask from set.part_coverage: the tile bits that the part covers in at least
/// `min_share` of the frames and more often than any other part (a tie to the first part): a bit
/// both arms reach belongs to the one that is there more often (measured on protocol B's
/// development clip this beats giving it to both: 18.9 against 20.3 deg), and each bit belongs to
/// one part, so order_bits_by_part makes every mask one run. Throws when a mask comes out empty.
void part_masks_from_coverage(TrainingSet& set, double min_share = 0.002);

/// Reorders the bits of every image and mask so that each part's mask is one run of bits (part 0's
/// bits first, then part 1's, ..., then the rest, each in tile order) and records the order in
/// set.bit_order. Hamming distances between images do not change; part-knn then reads a part's
/// few dozen words instead of the whole image (measured: 2.3 -> ... ms per query, protocol B).
void order_bits_by_part(TrainingSet& set);

/// The 6-D form of each active joint's local rotation (r00 r10 r20 r01 r11 r21, pose.h).
Eigen::VectorXd pose_vector(const sim::Pose& pose, const std::vector<int32_t>& active_joints);

/// Where each active joint's segment ends in the joint's own frame: down its first-child chain, the
/// head of the first joint that is active or starts a new segment (a name stem other than the
/// joint's: MakeHuman splits a limb into twist bones, upperarm01 → upperarm02 → lowerarm01, so an
/// upper arm ends at the elbow, lowerarm01's head, and a forearm at the wrist), or the chain's last
/// rest tail. Metres, from the rest pose.
std::vector<Eigen::Vector3d> segment_ends_in_joint(const sim::Body& body, const std::vector<int32_t>& active_joints);

/// The pose features of the pose graph and M^p: for every pose (a row of 6-D rotations of
/// `active_joints`, every other joint at rest, root fixed) the world positions of the active joints'
/// segment ends (elbows, wrists), metres. Unlike the 6-D rotations these are smooth where the
/// shoulder swings far from rest and weigh a joint by the length of what it moves, so neighbours
/// in this space are neighbours in what the cameras see (and in MPJPE).
Eigen::MatrixXd segment_end_features(const sim::Body& body, const std::vector<int32_t>& active_joints,
                                     const Eigen::MatrixXd& poses);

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
                                NoiseTarget flips_on = NoiseTarget::kSilhouetteBox,
                                const RenderSetOptions& options = {});

/// A training set from frames rendered elsewhere: the EXR files DIR/frame_NNNNNN_camC.exr
/// (sim/exr.h; C = 0..m−1 for every frame N = 0..n−1, no gaps), each a 0/1 person mask with its
/// camera in the header. The rig is the cameras of frame 0 (`rig_out`); every later file must hold
/// the same camera. The poses are `poses` (frame i of the set = frame N = i; its size must be n)
/// or, when null, the `pose` / `pose_joints` header attributes that mocap-sim writes. Reads and
/// preprocesses on `threads` threads. Throws mocap::sim::Error naming the file and field for a
/// missing or foreign file, a camera that differs from frame 0's, or a pose count that differs.
TrainingSet load_training_set(const std::string& dir, const sim::Body& body, const sim::PoseSet* poses,
                              int32_t threads, bool progress, sim::Rig& rig_out);

/// Whether a pose spec (every kind that reads a clip, in every '+' part) or a clip path names a
/// held-out clip: one in the shipped data/bvh/heldout (by the canonical path of its directory, so
/// "../" or a symlink does not hide it) or in any directory named heldout. Held-out clips are for
/// evaluation only (data/bvh/heldout/README.md); the trainer and the filter tuner refuse them.
bool names_heldout_clip(const std::string& spec);

/// The LLE problem over a training set's images and poses, with LleProblem's defaults for the
/// rest. It points into `set`, which must outlive it.
LleProblem lle_problem(const TrainingSet& set);

/// Flips each of the `bits` bits of one packed image with probability `fraction`.
void flip_tile_bits(uint64_t* packed, int32_t bits, double fraction, std::mt19937_64& rng);

/// The silhouette-local noise described above, on one 0/255 mask of width × height.
void apply_silhouette_noise(const sim::NoiseSpec& noise, std::vector<uint8_t>& mask, int32_t width, int32_t height,
                            std::mt19937_64& rng);

}  // namespace mocap::offline
