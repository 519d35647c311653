// The estimator (DESIGN §4): m silhouettes → pose, with a status and a confidence. It owns
// all of its working memory (members sized by the capacities in capacity.h) and allocates nothing;
// the model (a BlobView or ModelView) is read in place and must outlive the Estimator.
//
// Size: sizeof(Estimator) is about 63 MB with the default capacities (kMaxN 80 000; the blob is not copied).
// The largest members are part-knn's pooled copies of the parts' bits (Pooled2Parts, 8·kMaxN·
// kMaxPool2Words bytes, and Pooled4Parts, 8·kMaxN·kMaxPool4Words bytes); then one popcount per
// training image, 4·kMaxN bytes, one per part and image, 2·kMaxParts·kMaxN bytes, for the exact
// pruning of the scans, and the 4×4 scan's distances, 2·kMaxN bytes. Keep it static or allocate it
// once at start-up; never put it on the stack. An Estimate is a few kilobytes.
//
// The class is spread over files by concern: estimator.cpp (init, estimate, the dispatch by
// method), estimator_neighbours.cpp (the scans), estimator_part_knn.cpp (part-knn's blend and
// limbs), estimator_confidence.cpp (the confidence and its calibration), estimator_residual.cpp
// (the per-camera residual).
//
// One Estimator is not thread-safe; use one per thread (they may share a model).
#pragma once

#include <array>
#include <cstdint>

#include "mocap/blob.h"
#include "mocap/capacity.h"
#include "mocap/pooled.h"
#include "mocap/kalman.h"
#include "mocap/knn.h"
#include "mocap/method.h"
#include "mocap/pose.h"
#include "mocap/preprocess.h"
#include "mocap/root.h"
#include "mocap/status.h"

namespace mocap {


struct EstimatorConfig {
  EstimateMethod method = EstimateMethod::kOutOfSample;
  uint8_t threshold = 1;   ///< mask pixel >= threshold is person (masks are 0 / nonzero)
  int32_t k = 0;           ///< image neighbours; 0 = the model's k
  int32_t k_out = 0;       ///< manifold neighbours; 0 = the model's k_out
  /// Regulariser of the image neighbours' reconstruction weights (image-knn, part-knn, the
  /// projection), times their Gram's trace; 0 = the model's reg (which the manifold weights keep).
  float image_reg = 0;
  bool filter = true;      ///< run the Kalman filter in estimate() (never in estimate_from_packed)
  /// part-knn: each part's scan first keeps this many candidates on the 2×2-pooled bits
  /// (Pooled2Parts), then measures only those at full resolution; 0 = one exact full-resolution
  /// scan. At least k, at most kMaxPool2Candidates.
  int32_t pool2_candidates = 64;
  /// part-knn with pool2_candidates > 0: before the 2×2 scan, a scan of the 4×4-pooled bits
  /// (Pooled4Parts) keeps this many candidates, and the 2×2 level measures only those; 0 = the
  /// 2×2 level scans every image. At least pool2_candidates, at most kMaxPool4Candidates.
  int32_t pool4_candidates = 512;
  /// part-knn with pool2_candidates > 0: the continuity prior. Each part's k neighbours are the
  /// candidates of its pooled scan of least Hamming distance + continuity_bits × the squared
  /// distance (pose units) of the candidate's part joints from the previous frame's pose: of
  /// silhouettes that match about alike, the pose nearer the last one wins. 0 = the nearest
  /// images, no prior. estimate() keeps the previous frame's unfiltered pose while the track runs
  /// on (the filter's rule: the next sequence number, a time step in (0, kalman.max_gap_ns]).
  /// Chosen on protocol B's left-out train clips (docs/protocol_b.md).
  float continuity_bits = 50;
  /// part-knn with pool2_candidates > 0: each candidate's exact masked distance is ranked with
  /// this many bits per bit of its 2×2-pooled distance added. Thin limbs stop overlapping within a
  /// pixel or two, where the exact distance saturates; the pooled one still grows a cell later.
  /// 0 = the exact distance alone. Chosen on protocol B's left-out train clips (docs/protocol_b.md).
  float pooled_distance_weight = 1;
  /// part-knn on a limb part: how much of the upper bone's twist comes from the blended forearm
  /// direction (align_limb_twist) rather than the neighbours' blended twist: the inverse-variance
  /// share of the two (fused_twist_share), the forearm's variance scaled by this. Smaller trusts
  /// the forearm more: 0 takes all of its twist wherever the limb is bent. Chosen on protocol B's
  /// left-out train clips (docs/protocol_b.md).
  float twist_fusion = 0.5f;
  KalmanConfig kalman;
};

struct Estimate {
  Status status;                      ///< everything below is valid only when status.ok()
  uint64_t sequence = 0;
  uint64_t timestamp_ns = 0;
  EstimateMethod method = EstimateMethod::kOutOfSample;
  int32_t pose_dim = 0;
  float pose[kMaxPoseDim] = {};       ///< filtered (if enabled), projected onto valid rotations
  float unfiltered_pose[kMaxPoseDim] = {};  ///< before the filter, projected
  int32_t joint_count = 0;            ///< active joints (pose_dim / floats per joint)
  float joint_rotations[kMaxActiveJoints][4] = {};   ///< quaternions (w, x, y, z); rot6d only
  float joint_directions[kMaxActiveJoints][3] = {};  ///< unit bone directions: R·rest_bone_direction
                                                     ///< (rot6d, when rest directions are known)
                                                     ///< or the pose itself (unit-direction)
  int32_t d = 0;
  float manifold_coords[kMaxDim] = {};  ///< y (out-of-sample only)
  /// The whole-image scan: out-of-sample and image-knn always; part-knn only when a joint lies
  /// outside every part (k is 0 and these fields are zero otherwise).
  int32_t k = 0;                              ///< image neighbours found
  int32_t neighbours[kMaxK] = {};             ///< training indices, nearest first
  uint32_t neighbour_hamming[kMaxK] = {};     ///< H(x, a_j), bits
  float neighbour_weights[kMaxK] = {};        ///< reconstruction weights w_j(x), sum 1
  float image_residual_bits = 0;  ///< |x − Σ w_j a_j|² = wᵀGw (unregularised G), bits
  int32_t k_out = 0;                          ///< manifold neighbours; 0 but for out-of-sample
  int32_t manifold_neighbours[kMaxKOut] = {}; ///< training indices, nearest to y first
  float manifold_weights[kMaxKOut] = {};
  float manifold_distance = 0;    ///< |y − nearest Y^tr_j|, embedding units (out-of-sample only)
  /// part-knn: each part's own scan, H_M counting only the bits of the part's mask (BlobPart);
  /// part p's joints are the blend of its neighbours' poses. 0 parts for the other methods.
  int32_t part_count = 0;                                 ///< parts estimated (the model's)
  int32_t part_k = 0;                                     ///< neighbours per part
  int32_t part_neighbours[kMaxParts][kMaxK] = {};         ///< training indices, nearest first
  uint32_t part_neighbour_hamming[kMaxParts][kMaxK] = {}; ///< H_M(x, a_j), bits
  float part_neighbour_weights[kMaxParts][kMaxK] = {};    ///< reconstruction weights, sum 1 per part
  float part_residual_bits[kMaxParts] = {};               ///< |x − Σ w_j a_j|² inside the mask, bits
  /// How far this frame lies from the training manifold, in units of what held-out training
  /// frames show: the mean of its distances, each divided by its median over the calibration
  /// frames (ConfidenceCalibration). The distances: image_residual_bits, neighbour_hamming[0] and,
  /// for out-of-sample, manifold_distance; for part-knn the sums over the parts of
  /// part_residual_bits and of part_neighbour_hamming[p][0]. About 1 for a typical frame, larger
  /// the further away.
  float distance_score = 0;
  /// 1 / (1 + r⁴) with r = distance_score / (2 · score_p95 of the method, ConfidenceCalibration),
  /// in (0, 1]: 1 on a training image, above 0.94 up to the distance score that 95 % of held-out
  /// training frames stay below, 0.5 at twice that, 0.06 at four times. It falls as the frame moves
  /// away from the manifold (segmentation errors, a moved camera, a pose unlike any trained).
  float confidence = 0;
  /// The actor's root (DESIGN §4.10): the pelvis position in the rig's world (metres) and the yaw
  /// about the up axis (+Y; 0 = facing +Z, positive turns +Z towards +X), filtered like the joints
  /// when the filter is on. False when the model or the frames give no root estimate.
  bool root_valid = false;
  float root_position_m[3] = {};
  float root_yaw_rad = 0;
  float unfiltered_root_position_m[3] = {};
  float unfiltered_root_yaw_rad = 0;
  /// Per camera (rig order, `camera_count` of them): how far the camera's silhouette lies from what
  /// the estimate's neighbours show in that view, divided by the typical value of held-out training
  /// frames in that camera (ConfidenceCalibration): about 1 for a camera that agrees with the rest,
  /// well above 1 for one that has moved or whose segmentation fails.
  int32_t camera_count = 0;
  float camera_residual[kMaxCameras] = {};
  bool filter_reset = false;      ///< the filter (re)started at this estimate
  /// The filter's fixed-lag smoothing (KalmanConfig::smoothing_lag = L > 0, estimate() with the
  /// filter on): the pose of the trigger L before this one (smoothed_sequence, its timestamp),
  /// smoothed with the frames since, projected, and its joints as above. False until the track has
  /// L + 1 frames, so the first L frames of a track have only the causal pose.
  bool smoothed_valid = false;
  uint64_t smoothed_sequence = 0;
  uint64_t smoothed_timestamp_ns = 0;
  float smoothed_pose[kMaxPoseDim] = {};
  float smoothed_joint_rotations[kMaxActiveJoints][4] = {};
  float smoothed_joint_directions[kMaxActiveJoints][3] = {};
  float smoothed_root_position_m[3] = {};  ///< with root_valid: the smoothed pose's root
  float smoothed_root_yaw_rad = 0;
};

/// Frames of the model scored at Estimator::init to normalise the confidence: a fixed subsample
/// of the training images, each estimated leave-one-out (it is not its own neighbour), so their
/// distances are those of a new frame from the training distribution.
inline constexpr int32_t kConfidenceCalibrationFrames = 64;

/// kMaxCameras copies of `value`.
constexpr std::array<float, kMaxCameras> per_camera(float value) {
  std::array<float, kMaxCameras> a{};
  for (int32_t c = 0; c < kMaxCameras; ++c) a[c] = value;
  return a;
}

/// The typical distances of held-out training frames (medians over the calibration frames; the
/// two in bits at least 1 bit, so that a model of repeated images cannot divide by zero) and the
/// 95th percentile of their distance_score, per method (image-knn has no manifold distance).
/// Computed by Estimator::init; deterministic for a model. With no calibration frame (a model
/// whose n is not above k) everything stays 1.
struct ConfidenceCalibration {
  int32_t frames = 0;                  ///< calibration frames that gave an estimate
  float typical_residual_bits = 1;     ///< median image_residual_bits
  float typical_hamming_bits = 1;      ///< median neighbour_hamming[0]
  float typical_manifold_distance = 1; ///< median manifold_distance (embedding units)
  float score_p95_out_of_sample = 1;   ///< 95th percentile of distance_score, out-of-sample
  float score_p95_image_knn = 1;       ///< the same without the manifold distance
  float typical_part_residual_bits = 1;  ///< part-knn: median of Σ_p part_residual_bits[p]
  float typical_part_hamming_bits = 1;   ///< part-knn: median of Σ_p part_neighbour_hamming[p][0]
  float score_p95_part_knn = 1;          ///< part-knn's distance_score p95
  /// Per camera, the median of its residual in bits (Estimator::camera_residual_bits, at least 1):
  /// the whole-image methods' and part-knn's. Estimate::camera_residual is the bits over these.
  std::array<float, kMaxCameras> typical_camera_residual_bits = per_camera(1.0f);
  std::array<float, kMaxCameras> typical_part_camera_residual_bits = per_camera(1.0f);
};

class Estimator {
 public:
  /// Binds a validated blob (open_blob) and a configuration. Checks the configuration against the
  /// model (k <= model k capacity and <= n, ...). On failure the Estimator is left uninitialised.
  [[nodiscard]] Status init(const BlobView& blob, const EstimatorConfig& config);
  /// The same from plain pointers (the trainer's matrices). `rest_bone_directions` (optional,
  /// joint_count × 3) enables Estimate::joint_directions for rot6d. Without the blob's skeleton
  /// no part is known to be a limb, so part-knn does not align limb twists (see limb_parts).
  [[nodiscard]] Status init(const ModelView& model, const EstimatorConfig& config,
                            const float* rest_bone_directions = nullptr);

  /// The run-time path: preprocess m frames (camera order as in the rig), estimate with the
  /// configured method, filter. Returns out.status. On failure (e.g. kEmptySilhouette) the filter
  /// keeps its state; the next success after a sequence gap restarts it. Never allocates.
  [[nodiscard]] Status estimate(const FrameView* frames, int32_t m, uint64_t sequence,
                                uint64_t timestamp_ns, Estimate& out);

  /// The method a model asks for (BlobMetadata::default_method; kOutOfSample without a blob).
  static EstimateMethod default_method(const BlobView& blob);

  /// From an already packed image (words = model words_per_image), without filtering and without
  /// touching the filter state, for the trainer and evaluator. `exclude_index` >= 0 leaves that
  /// training sample out of the image k-NN and the manifold k-NN (leave-one-out validation).
  /// `previous_pose` (pose_dim floats, or nullptr): the previous frame's unfiltered pose for the
  /// continuity prior (config.continuity_bits), which the caller keeps. Returns out.status.
  [[nodiscard]] Status estimate_from_packed(const uint64_t* packed, int32_t words,
                                            EstimateMethod method, int32_t exclude_index,
                                            Estimate& out, const float* previous_pose = nullptr);

  /// Takes the actor's turn beyond the images' yaw (root.yaw_rad past ±BlobRoot::yaw_half_rad, at
  /// most the margin in an accepted estimate) out of `pose` (pose_dim floats, projected), as
  /// estimate() does: the joints whose ancestors are all inactive turn back by it about +Y, the
  /// others keep their rotation. A model without a root or a skeleton (init from a ModelView)
  /// leaves the pose as it is.
  void take_out_turn(const RootEstimate& root, float* pose) const;

  /// Forgets the track: the filter's and the continuity prior's previous pose.
  void reset_filter() {
    filter_.reset();
    root_filter_.reset();
    has_previous_ = false;
  }

  /// Parts that are limbs: two joints, the second hanging off the first with only inactive joints
  /// between them in the blob's skeleton (an arm's shoulder and elbow). part-knn blends a limb's
  /// neighbours' segment directions as well as their rotations and twists the upper joint so the
  /// two agree (align_limb_twist): blended rotations keep the directions a silhouette shows but
  /// not the twist that joins them. One flag per part, set by init from a BlobView.
  const bool* limb_parts() const { return part_is_limb_; }

  bool initialised() const { return initialised_; }
  const ModelView& model() const { return model_; }
  const EstimatorConfig& config() const { return config_; }
  /// The packed image of the last estimate() that got past preprocessing.
  const uint64_t* packed() const { return packed_; }
  /// part-knn's pooled part images (empty unless part-knn scans coarse to fine).
  const Pooled2Parts& pool2_parts() const { return pool2_parts_; }
  /// part-knn's 4×4-pooled part images (empty unless its scan starts there).
  const Pooled4Parts& pool4_parts() const { return pool4_parts_; }
  /// The normalisation of Estimate::confidence found by init.
  const ConfidenceCalibration& confidence_calibration() const { return calibration_; }

 private:
  [[nodiscard]] Status init_model(const ModelView& model, const EstimatorConfig& config,
                                  const float* rest_bone_directions, const bool* part_is_limb,
                                  const bool* turns_with_root);

  /// part-knn on a limb part: aligns the blended pose's upper joint (align_limb_twist) with the
  /// weighted mean of the neighbours' segment directions.
  void align_limb(int32_t part, const int32_t* index, const float* weights, float* pose) const;
  [[nodiscard]] Status run(const uint64_t* packed, EstimateMethod method, int32_t exclude_index,
                           Estimate& out, const float* previous_pose);
  /// The k_ nearest training images to `packed` (inside part `part`'s mask; -1 = whole image),
  /// their reconstruction weights and residual. With `previous_pose` (a part, pooled scan and
  /// config.continuity_bits > 0) the continuity prior chooses the k_ among the pooled candidates.
  [[nodiscard]] Status neighbours_and_weights(const uint64_t* packed, int32_t part, int32_t exclude_index,
                                              int32_t* index, uint32_t* distance, float* weights,
                                              float& residual_bits, const float* previous_pose = nullptr) const;
  /// Of `count` pooled candidates of part `part` (their .distance the 2×2-pooled one), the k_ of
  /// least exact masked distance + config.pooled_distance_weight × the pooled distance, + with
  /// previous_pose, config.continuity_bits × the squared pose distance of the part's joints from it
  /// (the continuity prior); nearest (exact) first. Returns how many (min(k_, count)).
  int32_t scored_neighbours(const uint64_t* packed, int32_t part, const HammingNeighbour* candidates, int32_t count,
                            const float* previous_pose, HammingNeighbour* out) const;
  /// kPartKnn's per-part step: each part's joints of out.unfiltered_pose from its masked
  /// neighbours, which go to out's part fields.
  [[nodiscard]] Status estimate_parts(const uint64_t* packed, int32_t exclude_index, Estimate& out,
                                      const float* previous_pose) const;
  /// Each joint's quaternion and bone direction from `pose` (projected).
  void fill_joints(const float* pose, float (*rotations)[4], float (*directions)[3]) const;
  /// out's root fields from this trigger's root estimate, through root_filter_ when the filter is on.
  void fill_root(const RootEstimate& root, uint64_t sequence, uint64_t timestamp_ns, Estimate& out);
  /// out.distance_score and out.confidence from out's distances and calibration_.
  void score_confidence(Estimate& out) const;
  /// calibration_ from leave-one-out estimates of kConfidenceCalibrationFrames training images.
  void calibrate_confidence();
  /// camera_masks_ and part_camera_masks_ (with their word spans) from model_ (init).
  void build_camera_masks();
  /// Per camera c (model m of them), in bits: the weighted mean over the estimate's neighbours of
  /// the Hamming distance on camera c's bits (the whole-image neighbours when e.k > 0, else summed
  /// over part-knn's parts, each on its mask's bits in camera c).
  void camera_residual_bits(const uint64_t* packed, const Estimate& e, float* bits) const;
  /// out.camera_count and out.camera_residual: camera_residual_bits over calibration_'s medians.
  void score_camera_residuals(const uint64_t* packed, Estimate& out) const;

  ModelView model_;
  EstimatorConfig config_;
  bool initialised_ = false;
  int32_t k_ = 0;
  int32_t k_out_ = 0;
  float image_reg_ = 0;  ///< config.image_reg or the model's reg (init)
  /// estimate()'s track for the continuity prior: the last unfiltered pose and its trigger.
  bool has_previous_ = false;
  uint64_t previous_sequence_ = 0;
  uint64_t previous_timestamp_ns_ = 0;
  float previous_pose_[kMaxPoseDim] = {};
  int32_t joint_count_ = 0;
  bool has_rest_directions_ = false;
  bool parts_cover_all_ = false;  ///< every active joint is in a part: part-knn needs no whole-image scan
  bool part_is_limb_[kMaxParts] = {};
  /// Per active joint: its ancestors are all inactive (the rest pose), so its parent's frame is
  /// the root's and a turn of the actor turns it (from the blob's skeleton; none without one).
  bool turns_with_root_[kMaxActiveJoints] = {};
  float rest_bone_directions_[kMaxActiveJoints][3] = {};
  TemporalFilter filter_;
  /// The root's filter: pelvis x, y, z (m) and yaw (rad) as one vector, with the pose's settings.
  static constexpr int32_t kRootFilterDim = 4;
  TemporalFilter root_filter_;
  RootMeasurement root_measurement_;  ///< estimate()'s scratch
  ConfidenceCalibration calibration_;
  Estimate calibration_estimate_;  ///< calibrate_confidence's scratch: kilobytes, kept off the stack
  alignas(64) uint64_t packed_[kMaxWordsPerImage] = {};
  uint32_t image_popcounts_[kMaxN] = {};  ///< set bits of each training image, computed by init
  /// Per part, the set bits of each training image inside the part's mask (init): the pruning of
  /// part-knn's scans. uint16 holds them (a mask has at most kMaxCameras·S·S = 28800 bits).
  uint16_t part_popcounts_[kMaxParts][kMaxN] = {};
  static_assert(kMaxCameras * kTileBits <= 65535, "part popcounts fit in uint16");
  int32_t part_span_[kMaxParts][2] = {};  ///< per part, the words [first, end) its mask has bits in (init)
  bool pool2_ = false;     ///< part-knn scans pool2_parts_ first (config.pool2_candidates > 0)
  bool pool4_ = false;    ///< and pool4_parts_ before that (config.pool4_candidates > 0)
  Pooled2Parts pool2_parts_;
  Pooled4Parts pool4_parts_;
  /// select_hamming's scratch for the 4×4 scan: written and read within one part's search, so the
  /// const estimate path may use it (one Estimator is one thread's).
  mutable uint16_t pool4_distances_[kMaxN] = {};
  alignas(64) uint8_t tiles_[kMaxCameras][kTileBits] = {};
  /// Per camera, the packed image's bits that hold its tile (the model's bit order), and per part
  /// those inside the part's mask; each with the words [first, end) it has bits in (init).
  uint64_t camera_masks_[kMaxCameras][kMaxWordsPerImage] = {};
  int32_t camera_span_[kMaxCameras][2] = {};
  uint64_t part_camera_masks_[kMaxParts][kMaxCameras][kMaxWordsPerImage] = {};
  int32_t part_camera_span_[kMaxParts][kMaxCameras][2] = {};
};

}  // namespace mocap
