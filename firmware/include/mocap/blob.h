// The model blob (DESIGN §5): the only thing that crosses from offline/ to firmware/. Defined once
// here; offline/ writes it with firmware/host/blob_writer.h, the runtime reads it in place.
//
// Layout, little-endian, every section 64-byte aligned, no byte unchecked:
//   [0, header_size)         BlobHeader (fixed size, CRC-32 over it with header_crc32 zeroed)
//   [header_size, total)     sections in the order of the section table, each starting at a
//                            multiple of 64; the gaps between them (and after the last, up to
//                            total_size, itself a multiple of 64) are zero bytes.
//   payload_crc32 covers [header_size, total_size); each section's crc32 covers its own bytes.
//
// Sections (all required, each id once):
//   packed_images      uint64[n][words_per_image]  preprocessed training images (preprocess.h);
//                                                  bits past m·S·S in the last word are zero
//   kernel_weights     float32[n][d]               rows K_j of the out-of-sample projection
//   training_embedding float32[n][d]               the aligned manifold coordinates Y^tr
//   training_poses     float32[n][pose_dim]        pose vectors in the header's pose encoding
//   rig                BlobCamera[m]               the cameras it was trained for, in tile order
//   skeleton           BlobJoint[j]                joints (parents first); `active` ones, in order,
//                                                  make up the pose vector
//   eigenvalues        float64[d]                  of the aligned M, ascending, constant one excluded
//   metadata           BlobMetadata                protocol, seed, tool version, mu, chosen k_out,
//                                                  default method
//   parts              BlobPart[part_count], then  (version 2) limbs estimated on their own by
//                      uint64[part_count][words],  part-knn: the active joints each moves and the
//                      then uint16[m·S·S]          image bits it shows in, then the bit order of the
//                                                  packed images (empty when part_count 0)
//   root               BlobRoot, or empty          (version 4) the actor's root estimate (root.h):
//                                                  the shin band, the learned yaw and pelvis offset,
//                                                  the trained placements' area; empty = no root
//
// Versioning: fields are only appended, or carved out of bytes that an older version required to
// be zero (so zero keeps the old meaning). A reader rejects a format_version above its own and
// reads every older one. Version 2 added the parts section, header part_count, the per-camera
// fixed crop (BlobCamera::crop) and BlobMetadata::default_method; a version-1 blob has 8 sections
// and zeros there (no parts, the silhouette's own box, out-of-sample). Version 3 added header
// without_manifold: a model trained without the aligned manifold (d = 0, so kernel_weights,
// training_embedding and eigenvalues are empty), which serves the image methods only. Version 4
// added the root section (empty in a blob trained without it). Version 5 added BlobMetadata's
// body_shape and mask_cleanup (the preprocessing's mask clean-up, preprocess.h), and crops that
// also follow the feet's row (BlobRoot::crops_follow_root 2, BlobRoot::foot_height_m). Version 6
// added BlobMetadata::outline_px (the segmenter outline the model was trained for).
#pragma once

#include <cstddef>
#include <cstdint>

#include "mocap/capacity.h"
#include "mocap/preprocess.h"
#include "mocap/status.h"

namespace mocap {

inline constexpr char kBlobMagic[8] = {'L', 'L', 'E', 'M', 'O', 'C', 'A', 'P'};
inline constexpr uint32_t kBlobFormatVersion = 6;
inline constexpr size_t kBlobAlignment = 64;
inline constexpr int32_t kBlobMaxSections = 16;
inline constexpr int32_t kBlobMaxSkeletonJoints = 256;  ///< the skeleton is read in place: no memory cost
inline constexpr int32_t kMaxParts = 4;                 ///< parts of a part-knn model (the two arms need 2)

/// Pose encodings (header field pose_encoding).
enum class PoseEncoding : uint32_t {
  /// 6 floats per active joint: the first two columns of its rotation relative to its parent,
  /// column-major (r00 r10 r20 r01 r11 r21). Projected back by Gram–Schmidt (pose.h).
  kRot6d = 1,
  /// 3 floats per active joint: a unit bone direction (the prototype's left-arm protocol).
  /// Projected back by normalisation.
  kUnitDirection = 2,
};
inline constexpr uint32_t kPoseEncodingRot6d = static_cast<uint32_t>(PoseEncoding::kRot6d);
inline constexpr uint32_t kPoseEncodingUnitDirection = static_cast<uint32_t>(PoseEncoding::kUnitDirection);
/// Floats per active joint of an encoding, 0 for an unknown id.
constexpr int32_t pose_encoding_floats_per_joint(uint32_t encoding) {
  return encoding == kPoseEncodingRot6d ? 6 : encoding == kPoseEncodingUnitDirection ? 3 : 0;
}

enum class BlobSectionId : uint32_t {
  kPackedImages = 1,
  kKernelWeights = 2,
  kTrainingEmbedding = 3,
  kTrainingPoses = 4,
  kRig = 5,
  kSkeleton = 6,
  kEigenvalues = 7,
  kMetadata = 8,
  kParts = 9,
  kRoot = 10,
};
inline constexpr int32_t kBlobSectionCount = 10;  ///< sections of the current format version, all required
/// Sections of a blob of `format_version` (8 in version 1, 9 in versions 2 and 3, 10 from version
/// 4), 0 for an unknown version.
constexpr int32_t blob_section_count(uint32_t format_version) {
  return format_version == 1                          ? 8
         : format_version == 2 || format_version == 3 ? 9
         : format_version >= 4 && format_version <= 6 ? 10
                                                      : 0;
}
/// "packed_images" etc.; "unknown" for an id outside 1..10.
const char* blob_section_name(uint32_t id);

struct BlobSectionEntry {
  uint32_t id;        ///< BlobSectionId
  uint32_t reserved;  ///< zero
  uint64_t offset;    ///< bytes from the start of the blob, multiple of 64
  uint64_t size;      ///< bytes, exact (no padding included)
  uint32_t crc32;     ///< of the section's `size` bytes
  uint32_t reserved2; ///< zero
};
static_assert(sizeof(BlobSectionEntry) == 32, "section entry is 32 bytes on disk");

struct BlobHeader {
  char magic[8];            ///< "LLEMOCAP"
  uint32_t format_version;  ///< kBlobFormatVersion
  uint32_t header_size;     ///< sizeof(BlobHeader)
  uint64_t total_size;      ///< bytes of the whole blob, multiple of 64
  uint32_t header_crc32;    ///< CRC-32 of the header with this field zeroed
  uint32_t payload_crc32;   ///< CRC-32 of [header_size, total_size)
  uint32_t n;               ///< training samples
  uint32_t m;               ///< cameras
  uint32_t tile_side;       ///< S (kTileSide)
  uint32_t words_per_image; ///< ceil(m·S·S / 64)
  uint32_t d;               ///< embedding dimension; 0 exactly when without_manifold
  uint32_t pose_dim;        ///< P, floats per pose vector
  uint32_t k;               ///< image neighbours
  uint32_t k_out;           ///< manifold neighbours
  double reg;               ///< Gram regulariser (times trace), DESIGN §4.3
  uint32_t pose_encoding;   ///< PoseEncoding
  uint32_t section_count;   ///< blob_section_count(format_version)
  uint32_t part_count;      ///< entries of the parts section, 0..kMaxParts (version 2; 0 in version 1)
  /// 1: trained without the aligned manifold (version 3): d = 0, no out-of-sample, the default
  /// method an image method, mu and k_out unused. 0: with it (all an older version can say).
  uint32_t without_manifold;
  uint8_t reserved[40];     ///< zero
  BlobSectionEntry sections[kBlobMaxSections];  ///< first section_count used, the rest zero
};
static_assert(sizeof(BlobHeader) == 640, "blob header is 640 bytes on disk");
static_assert(sizeof(BlobHeader) % kBlobAlignment == 0, "sections after the header stay aligned");

/// One camera of the rig section (DESIGN §3 conventions: OpenCV pinhole, metres).
struct BlobCamera {
  char name[32];                 ///< NUL-terminated, zero-padded
  uint32_t width_px;
  uint32_t height_px;
  double matrix[9];              ///< K, row-major
  double distortions[5];         ///< k1 k2 p1 p2 k3
  double camera_from_world[12];  ///< [R | t], row-major 3×4, t in metres
  /// The crop preprocessing scales to the tile, pixels x0 <= x < x1, y0 <= y < y1 (version 2).
  /// All zero: each frame's own silhouette box (the paper's crop; version 1). Otherwise fixed,
  /// inside the image: the trainer's capture volume, so a tile pixel always sees the same ray and
  /// one arm's pose does not rescale the other arm's pixels.
  uint16_t crop[4];
};
static_assert(sizeof(BlobCamera) == 256, "camera record is 256 bytes on disk");

/// One joint of the skeleton section.
struct BlobJoint {
  char name[48];                       ///< NUL-terminated, zero-padded
  int32_t parent;                      ///< index of the parent in this section, -1 for a root
  uint32_t active;                     ///< 1 if the joint is in the pose vector, else 0
  float offset_from_parent_m[3];       ///< rest-pose offset in the parent's frame (metres)
  float rest_bone_direction[3];        ///< unit direction of the bone leaving the joint, joint frame
                                       ///< (the arm protocol measures R·rest_bone_direction)
  uint8_t reserved[8];                 ///< zero
};
static_assert(sizeof(BlobJoint) == 88, "joint record is 88 bytes on disk");

/// The metadata section.
inline constexpr int32_t kBlobBodyShapeFactors = 5;
inline constexpr float kBlobBodyShapeMin = 0.7f;
inline constexpr float kBlobBodyShapeMax = 1.4f;
/// BlobMetadata::outline_px is within ±this many pixels.
inline constexpr int32_t kBlobMaxOutlinePx = 3;
/// Names of BlobMetadata::body_shape's factors, in order; the field names of the reader's errors.
inline constexpr const char* kBlobBodyShapeNames[kBlobBodyShapeFactors] = {"height", "arms", "legs", "shoulders", "girth"};
inline constexpr const char* kBlobBodyShapeFields[kBlobBodyShapeFactors] = {
    "metadata.body_shape.height (per mille)", "metadata.body_shape.arms (per mille)", "metadata.body_shape.legs (per mille)",
    "metadata.body_shape.shoulders (per mille)", "metadata.body_shape.girth (per mille)"};

struct BlobMetadata {
  char protocol[32];       ///< e.g. "left-arm", NUL-terminated, zero-padded
  char tool_version[32];   ///< the trainer's version string
  uint64_t seed;           ///< of the training pose sampler
  double mu;               ///< alignment weight chosen by validation
  uint32_t k_out_chosen;   ///< k_out chosen by validation (equals header k_out)
  uint32_t default_method; ///< EstimateMethod the runtime uses unless told otherwise (version 2;
                           ///< 0 = out-of-sample, all a version-1 blob can say)
  /// The body the model was trained for (version 5): height, arms, legs, shoulders, girth, the
  /// scale factors of sim/body_shape.h, each in 0.7..1.4; zero = 1 (the shipped body, all an
  /// older blob can say).
  float body_shape[kBlobBodyShapeFactors];
  /// MaskCleanup preprocessing runs on every mask before the root and the tiles (version 5; 0 =
  /// none, all an older version can say). A value this reader does not know is refused.
  uint32_t mask_cleanup;
  /// The segmenter outline the model was trained for (version 6; mocap-train --outline-px): the
  /// training masks eroded (< 0) or dilated (> 0) by that many pixels, -3..3; 0 = the body's own
  /// outline, all an older version can say.
  int32_t outline_px;
  uint8_t reserved[12];    ///< zero
};
static_assert(sizeof(BlobMetadata) == 128, "metadata record is 128 bytes on disk");

/// One record of the parts section: a limb whose joints part-knn estimates from its own image bits.
struct BlobPart {
  uint32_t first_joint;  ///< first of its active joints, in pose-vector order (active-joint index)
  uint32_t joint_count;  ///< consecutive active joints, >= 1; parts do not overlap
  uint8_t reserved[56];  ///< zero
};
static_assert(sizeof(BlobPart) == 64, "part record is 64 bytes on disk");

inline constexpr int32_t kBlobRootMaxYawFeatures = 16;
inline constexpr int32_t kBlobRootMaxCameras = 5;  ///< 1 + 3·5 yaw features fill kBlobRootMaxYawFeatures

/// The root section (version 4): how the estimator finds the actor's root (root.h). World
/// coordinates are the rig's (the actor frame of DESIGN §3), metres and radians.
struct BlobRoot {
  float band_low_m;              ///< world height of the shin band's lower edge (m)
  float band_high_m;             ///< and of its upper edge, > band_low_m
  float pelvis_height_m;         ///< the pelvis's world height (the training poses keep it)
  float offset_body_m[2];        ///< pelvis − legs' centre in the actor's own frame (x, z), turned by the yaw
  float reference_root_m[3];     ///< the centre of the training placements (the pelvis, world)
  float area_half_m[2];          ///< x and z half-extent of the training placements around it, >= 0
  float yaw_half_rad;            ///< yaw half-range of the training placements, >= 0
  float area_margin_m;           ///< an estimate this far beyond the trained area is still accepted, >= 0
  float yaw_margin_rad;          ///< the same for the yaw, >= 0
  uint32_t yaw_feature_count;    ///< root_yaw_feature_count(m)
  float yaw_coefficients[kBlobRootMaxYawFeatures];  ///< yaw (rad) = Σ coefficient · feature; unused ones zero
  /// 1: each camera's fixed crop follows the root (root_crop): the rig's crop is the one for an
  /// actor whose crop anchor is at crop_anchor_m, and moves and scales with the anchor's
  /// projection. 2 (version 5): and it moves up or down with the feet's lowest row in that camera
  /// (RootMeasurement::foot_row_px) against where foot_height_m puts it, so a camera tilted off its
  /// calibration keeps its tile on the body. Only with fixed crops. 0: the crops stay where the rig
  /// section puts them.
  uint32_t crops_follow_root;
  /// The crop anchor of the training's centre spot: the legs' centre (measure_root) at the
  /// pelvis height, world metres.
  float crop_anchor_m[3];
  /// Per camera (version 5, with crops_follow_root 2): the world height at the crop anchor that
  /// projects onto the feet's lowest row on the training's centre spot (about the floor); unused
  /// entries zero.
  float foot_height_m[kBlobRootMaxCameras];
  uint8_t reserved[36];          ///< zero
};
static_assert(sizeof(BlobRoot) == 192, "root record is 192 bytes on disk");

/// What the estimator needs, as plain pointers: filled by open_blob from a blob, or by the trainer
/// from its own matrices (so it can evaluate without writing a blob). The pointed-to memory is
/// owned by the caller and must outlive every user of the view.
struct ModelView {
  int32_t n = 0;
  int32_t m = 0;
  int32_t words_per_image = 0;
  int32_t d = 0;                               ///< 0: no manifold (out-of-sample refused)
  int32_t pose_dim = 0;
  int32_t k = 0;
  int32_t k_out = 0;
  float reg = 1e-3f;
  uint32_t pose_encoding = kPoseEncodingRot6d;
  const uint64_t* packed_images = nullptr;     ///< n × words_per_image
  const float* kernel_weights = nullptr;       ///< n × d; may be null when d = 0
  const float* training_embedding = nullptr;   ///< n × d; may be null when d = 0
  const float* training_poses = nullptr;       ///< n × pose_dim
  int32_t part_count = 0;                      ///< 0: no part-knn
  const BlobPart* parts = nullptr;             ///< part_count
  const uint64_t* part_masks = nullptr;        ///< part_count × words_per_image: the bits each part shows in
  /// Where pack_tiles puts each tile bit (m·S·S entries, a permutation; null = in tile order).
  /// The trainer orders the bits so that each part's mask is one run, which part-knn then scans
  /// as a few dozen contiguous words instead of the whole image.
  const uint16_t* bit_order = nullptr;
  bool fixed_crop = false;                     ///< crop[] instead of each frame's silhouette box
  PixelBox crop[kMaxCameras] = {};             ///< per camera, inclusive, when fixed_crop
  /// The root estimate's model (null: the model gives no root) and the cameras it measures with
  /// (m, camera order; the blob's rig, or a refined calibration of the same cameras).
  const BlobRoot* root = nullptr;
  const BlobCamera* cameras = nullptr;
  /// MaskCleanup run on every mask before the root and the tiles (BlobMetadata::mask_cleanup).
  uint32_t mask_cleanup = 0;
};

/// Checks a ModelView's dimensions against each other and the compiled capacities (not the data).
[[nodiscard]] Status validate_model(const ModelView& model);

/// A validated blob, read in place. Pointers point into the caller's buffer (or MappedFile), which
/// must outlive the view.
struct BlobView {
  const BlobHeader* header = nullptr;
  ModelView model;
  const BlobCamera* cameras = nullptr;   ///< m
  const BlobJoint* joints = nullptr;     ///< joint_count
  int32_t joint_count = 0;
  const double* eigenvalues = nullptr;   ///< d
  const BlobMetadata* metadata = nullptr;
};

/// Validates `size` bytes at `data` as a blob and fills `out` (left untouched on failure).
/// Checks, in order: alignment of `data` (8 bytes), magic, version, header size, total size vs
/// `size`, header CRC, reserved bytes, dimensions vs capacities, the section table (ids, order,
/// alignment, bounds, exact sizes), payload and section CRCs, zero padding, and the content
/// (finite floats, zero pad bits in images, NUL-terminated names, joint parents, active joints
/// matching pose_dim). Never reads outside [data, data + size), whatever the bytes. Never allocates.
[[nodiscard]] Status open_blob(const uint8_t* data, size_t size, BlobView& out);

/// A read-only, private memory mapping of a whole file (POSIX open/fstat/mmap). No heap; the
/// mapping lives until close() or destruction. Not copyable; movable.
class MappedFile {
 public:
  MappedFile() = default;
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  MappedFile(MappedFile&& other) noexcept;
  MappedFile& operator=(MappedFile&& other) noexcept;

  /// Maps `path` (which must outlive the returned Status, whose field may point to it).
  /// An empty file is kTruncated. Closes any previous mapping first.
  [[nodiscard]] Status open(const char* path);
  void close();
  const uint8_t* data() const { return data_; }
  size_t size() const { return size_; }

 private:
  const uint8_t* data_ = nullptr;
  size_t size_ = 0;
};

}  // namespace mocap
