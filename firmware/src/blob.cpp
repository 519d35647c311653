#include "mocap/blob.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>

#include "mocap/crc32.h"
#include "mocap/pose.h"
#include "mocap/preprocess.h"

namespace mocap {
namespace {

// Field names per section, as string literals so a Status can point at them.
struct SectionNames {
  const char* name;
  const char* offset;
  const char* size;
  const char* crc32;
  const char* content;
};
constexpr SectionNames kSectionNames[kBlobSectionCount + 1] = {
    {"unknown", "section.offset", "section.size", "section.crc32", "section"},
    {"packed_images", "packed_images.offset", "packed_images.size", "packed_images.crc32", "packed_images"},
    {"kernel_weights", "kernel_weights.offset", "kernel_weights.size", "kernel_weights.crc32", "kernel_weights"},
    {"training_embedding", "training_embedding.offset", "training_embedding.size",
     "training_embedding.crc32", "training_embedding"},
    {"training_poses", "training_poses.offset", "training_poses.size", "training_poses.crc32", "training_poses"},
    {"rig", "rig.offset", "rig.size", "rig.crc32", "rig"},
    {"skeleton", "skeleton.offset", "skeleton.size", "skeleton.crc32", "skeleton"},
    {"eigenvalues", "eigenvalues.offset", "eigenvalues.size", "eigenvalues.crc32", "eigenvalues"},
    {"metadata", "metadata.offset", "metadata.size", "metadata.crc32", "metadata"},
    {"parts", "parts.offset", "parts.size", "parts.crc32", "parts"},
    {"root", "root.offset", "root.size", "root.crc32", "root"},
};

constexpr uint64_t align_up(uint64_t v) { return (v + kBlobAlignment - 1) / kBlobAlignment * kBlobAlignment; }

// First nonzero byte in [begin, end) of the blob, or -1.
int64_t first_nonzero(const uint8_t* data, uint64_t begin, uint64_t end) {
  for (uint64_t i = begin; i < end; ++i)
    if (data[i] != 0) return static_cast<int64_t>(i);
  return -1;
}

// Index of the first non-finite value, or -1.
template <typename T>
int64_t first_non_finite(const T* v, int64_t count) {
  for (int64_t i = 0; i < count; ++i)
    if (!std::isfinite(v[i])) return i;
  return -1;
}

// A fixed-size name: NUL-terminated within the field and zero after the NUL.
bool valid_name(const char* name, size_t size) {
  const void* nul = std::memchr(name, 0, size);
  if (nul == nullptr) return false;
  const size_t len = static_cast<size_t>(static_cast<const char*>(nul) - name);
  for (size_t i = len; i < size; ++i)
    if (name[i] != 0) return false;
  return true;
}

template <size_t N>
bool all_zero(const uint8_t (&bytes)[N]) {
  for (size_t i = 0; i < N; ++i)
    if (bytes[i] != 0) return false;
  return true;
}

uint64_t expected_section_size(uint32_t id, const BlobHeader& h, uint64_t actual) {
  const uint64_t n = h.n, d = h.d;
  switch (static_cast<BlobSectionId>(id)) {
    case BlobSectionId::kPackedImages: return n * h.words_per_image * sizeof(uint64_t);
    case BlobSectionId::kKernelWeights: return n * d * sizeof(float);
    case BlobSectionId::kTrainingEmbedding: return n * d * sizeof(float);
    case BlobSectionId::kTrainingPoses: return n * h.pose_dim * sizeof(float);
    case BlobSectionId::kRig: return uint64_t(h.m) * sizeof(BlobCamera);
    case BlobSectionId::kSkeleton: {
      // Any whole number of joints, 1 .. kBlobMaxSkeletonJoints (checked later, by count).
      const uint64_t count = actual / sizeof(BlobJoint);
      return (count == 0 ? 1 : count) * sizeof(BlobJoint);
    }
    case BlobSectionId::kEigenvalues: return d * sizeof(double);
    case BlobSectionId::kMetadata: return sizeof(BlobMetadata);
    case BlobSectionId::kParts:
      return h.part_count == 0 ? 0
                               : uint64_t(h.part_count) * (sizeof(BlobPart) + h.words_per_image * sizeof(uint64_t)) +
                                     uint64_t(h.m) * kTileBits * sizeof(uint16_t);
    case BlobSectionId::kRoot:
      // Empty (no root) or one record.
      return actual == 0 ? 0 : sizeof(BlobRoot);
  }
  return 0;
}

Status check_header_fields(const BlobHeader& h) {
  if (!all_zero(h.reserved))
    return make_status(StatusCode::kNonzeroReserved, "reserved",
                       static_cast<int64_t>(offsetof(BlobHeader, reserved)));
  if (h.tile_side != static_cast<uint32_t>(kTileSide))
    return make_status(StatusCode::kBadValue, "tile_side", h.tile_side, kTileSide);
  // Compare as unsigned against the capacities before any narrowing to int32.
  if (h.n < 1) return make_status(StatusCode::kBelowMinimum, "n", h.n, 1);
  if (h.n > static_cast<uint32_t>(kMaxN)) return make_status(StatusCode::kAboveCapacity, "n", h.n, kMaxN);
  if (h.m < 1) return make_status(StatusCode::kBelowMinimum, "m", h.m, 1);
  if (h.m > static_cast<uint32_t>(kMaxCameras))
    return make_status(StatusCode::kAboveCapacity, "m", h.m, kMaxCameras);
  const int32_t words = words_per_image(static_cast<int32_t>(h.m));
  if (h.words_per_image != static_cast<uint32_t>(words))
    return make_status(StatusCode::kBadValue, "words_per_image", h.words_per_image, words);
  if (h.without_manifold > 1) return make_status(StatusCode::kBadValue, "without_manifold", h.without_manifold, 1);
  if (h.format_version < 3 && h.without_manifold != 0)
    return make_status(StatusCode::kNonzeroReserved, "reserved", static_cast<int64_t>(offsetof(BlobHeader, without_manifold)));
  // d = 0 only when the header says there is no manifold, so a zeroed d is never taken for one.
  if (h.without_manifold != 0 && h.d != 0)
    return make_status(StatusCode::kBadValue, "d (without_manifold)", h.d, 0);
  if (h.without_manifold == 0 && h.d < 1) return make_status(StatusCode::kBelowMinimum, "d", h.d, 1);
  if (h.d > static_cast<uint32_t>(kMaxDim)) return make_status(StatusCode::kAboveCapacity, "d", h.d, kMaxDim);
  if (h.pose_dim < 1) return make_status(StatusCode::kBelowMinimum, "pose_dim", h.pose_dim, 1);
  if (h.pose_dim > static_cast<uint32_t>(kMaxPoseDim))
    return make_status(StatusCode::kAboveCapacity, "pose_dim", h.pose_dim, kMaxPoseDim);
  if (h.k < 1) return make_status(StatusCode::kBelowMinimum, "k", h.k, 1);
  if (h.k > static_cast<uint32_t>(kMaxK)) return make_status(StatusCode::kAboveCapacity, "k", h.k, kMaxK);
  if (h.k > h.n) return make_status(StatusCode::kAboveCapacity, "k", h.k, h.n);
  if (h.k_out < 1) return make_status(StatusCode::kBelowMinimum, "k_out", h.k_out, 1);
  if (h.k_out > static_cast<uint32_t>(kMaxKOut))
    return make_status(StatusCode::kAboveCapacity, "k_out", h.k_out, kMaxKOut);
  if (h.k_out > h.n) return make_status(StatusCode::kAboveCapacity, "k_out", h.k_out, h.n);
  if (!std::isfinite(h.reg) || h.reg < 0.0 || h.reg > 1.0)
    // reg is a double; the message shows it in parts per million.
    return make_status(StatusCode::kBadValue, "reg (ppm)",
                       std::isfinite(h.reg) ? static_cast<int64_t>(h.reg * 1e6) : -1, 1000);
  const int32_t per_joint = pose_encoding_floats_per_joint(h.pose_encoding);
  if (per_joint == 0)
    return make_status(StatusCode::kBadValue, "pose_encoding", h.pose_encoding, kPoseEncodingRot6d);
  if (h.pose_dim % static_cast<uint32_t>(per_joint) != 0)
    return make_status(StatusCode::kBadValue, "pose_dim", h.pose_dim,
                       (h.pose_dim / per_joint + 1) * static_cast<uint32_t>(per_joint));
  const int32_t sections = blob_section_count(h.format_version);
  if (h.section_count != static_cast<uint32_t>(sections))
    return make_status(StatusCode::kBadValue, "section_count", h.section_count, sections);
  if (h.part_count > static_cast<uint32_t>(kMaxParts))
    return make_status(StatusCode::kAboveCapacity, "part_count", h.part_count, kMaxParts);
  if (h.format_version < 2 && h.part_count != 0)
    return make_status(StatusCode::kNonzeroReserved, "reserved", static_cast<int64_t>(offsetof(BlobHeader, part_count)));
  return ok_status();
}

Status check_content(const uint8_t* data, const BlobHeader& h, const uint64_t* offsets,
                     const uint64_t* sizes, BlobView& view) {
  const int64_t n = h.n, d = h.d, p = h.pose_dim, words = h.words_per_image;
  const auto* images = reinterpret_cast<const uint64_t*>(data + offsets[1]);
  // Bits past m·S·S must be zero, or every Hamming distance would count garbage.
  const int64_t used_bits = int64_t(h.m) * kTileBits;
  const int64_t spare = words * 64 - used_bits;
  if (spare > 0) {
    const uint64_t pad_mask = ~uint64_t(0) << (64 - spare);
    for (int64_t j = 0; j < n; ++j)
      if ((images[j * words + words - 1] & pad_mask) != 0)
        return make_status(StatusCode::kBadValue, "packed_images pad bits (sample)", j, -1);
  }
  const auto* kernel = reinterpret_cast<const float*>(data + offsets[2]);
  const auto* embedding = reinterpret_cast<const float*>(data + offsets[3]);
  const auto* poses = reinterpret_cast<const float*>(data + offsets[4]);
  int64_t bad = first_non_finite(kernel, n * d);
  if (bad >= 0) return make_status(StatusCode::kNotFinite, "kernel_weights", bad);
  bad = first_non_finite(embedding, n * d);
  if (bad >= 0) return make_status(StatusCode::kNotFinite, "training_embedding", bad);
  bad = first_non_finite(poses, n * p);
  if (bad >= 0) return make_status(StatusCode::kNotFinite, "training_poses", bad);

  const auto* cameras = reinterpret_cast<const BlobCamera*>(data + offsets[5]);
  for (uint32_t c = 0; c < h.m; ++c) {
    const BlobCamera& cam = cameras[c];
    if (!valid_name(cam.name, sizeof(cam.name))) return make_status(StatusCode::kBadValue, "rig.name (camera)", c, -1);
    if (cam.width_px < 1 || cam.width_px > static_cast<uint32_t>(kMaxFrameWidth))
      return make_status(StatusCode::kFrameTooLarge, "rig.width_px", cam.width_px, kMaxFrameWidth);
    if (cam.height_px < 1 || cam.height_px > static_cast<uint32_t>(kMaxFrameHeight))
      return make_status(StatusCode::kFrameTooLarge, "rig.height_px", cam.height_px, kMaxFrameHeight);
    if (first_non_finite(cam.matrix, 9) >= 0 || first_non_finite(cam.distortions, 5) >= 0 ||
        first_non_finite(cam.camera_from_world, 12) >= 0)
      return make_status(StatusCode::kNotFinite, "rig (camera)", c);
    const uint16_t* crop = cam.crop;
    const bool fixed = crop[0] != 0 || crop[1] != 0 || crop[2] != 0 || crop[3] != 0;
    if (fixed && h.format_version < 2)
      return make_status(StatusCode::kNonzeroReserved, "rig.reserved",
                         static_cast<int64_t>(offsets[5] + c * sizeof(BlobCamera) + offsetof(BlobCamera, crop)));
    // Every camera crops the same way: a tile of one and a silhouette box of another would mix
    // two preprocessings in one image.
    if (c > 0 && fixed != view.model.fixed_crop) return make_status(StatusCode::kBadValue, "rig.crop (camera)", c, 0);
    view.model.fixed_crop = fixed;
    if (fixed) {
      if (crop[2] <= crop[0] || crop[2] > cam.width_px)
        return make_status(StatusCode::kBadValue, "rig.crop.x1", crop[2], cam.width_px);
      if (crop[3] <= crop[1] || crop[3] > cam.height_px)
        return make_status(StatusCode::kBadValue, "rig.crop.y1", crop[3], cam.height_px);
      view.model.crop[c] = PixelBox{crop[0], crop[1], crop[2] - 1, crop[3] - 1};
    }
  }

  const int64_t joint_count = static_cast<int64_t>(sizes[6] / sizeof(BlobJoint));
  if (joint_count > kBlobMaxSkeletonJoints)
    return make_status(StatusCode::kAboveCapacity, "skeleton joints", joint_count, kBlobMaxSkeletonJoints);
  const auto* joints = reinterpret_cast<const BlobJoint*>(data + offsets[6]);
  int64_t active = 0;
  for (int64_t j = 0; j < joint_count; ++j) {
    const BlobJoint& joint = joints[j];
    if (!valid_name(joint.name, sizeof(joint.name)))
      return make_status(StatusCode::kBadValue, "skeleton.name (joint)", j, -1);
    if (joint.parent < -1 || joint.parent >= j)  // parents first: a joint's parent precedes it
      return make_status(StatusCode::kBadValue, "skeleton.parent", joint.parent, j - 1);
    if (joint.active > 1) return make_status(StatusCode::kBadValue, "skeleton.active", joint.active, 1);
    if (first_non_finite(joint.offset_from_parent_m, 3) >= 0 || first_non_finite(joint.rest_bone_direction, 3) >= 0)
      return make_status(StatusCode::kNotFinite, "skeleton (joint)", j);
    if (!all_zero(joint.reserved))
      return make_status(StatusCode::kNonzeroReserved, "skeleton.reserved",
                         static_cast<int64_t>(offsets[6] + j * sizeof(BlobJoint) + offsetof(BlobJoint, reserved)));
    active += joint.active;
  }
  const int64_t expected_active = p / pose_encoding_floats_per_joint(h.pose_encoding);
  if (active != expected_active)
    return make_status(StatusCode::kSizeMismatch, "skeleton active joints", active, expected_active);

  const auto* eigenvalues = reinterpret_cast<const double*>(data + offsets[7]);
  bad = first_non_finite(eigenvalues, d);
  if (bad >= 0) return make_status(StatusCode::kNotFinite, "eigenvalues", bad);

  const auto* meta = reinterpret_cast<const BlobMetadata*>(data + offsets[8]);
  if (!valid_name(meta->protocol, sizeof(meta->protocol)))
    return make_status(StatusCode::kBadValue, "metadata.protocol", -1, -1);
  if (!valid_name(meta->tool_version, sizeof(meta->tool_version)))
    return make_status(StatusCode::kBadValue, "metadata.tool_version", -1, -1);
  if (!std::isfinite(meta->mu)) return make_status(StatusCode::kNotFinite, "metadata.mu", 0);
  if (meta->k_out_chosen != h.k_out)
    return make_status(StatusCode::kBadValue, "metadata.k_out_chosen", meta->k_out_chosen, h.k_out);
  if (!all_zero(meta->reserved))
    return make_status(StatusCode::kNonzeroReserved, "metadata.reserved",
                       static_cast<int64_t>(offsets[8] + offsetof(BlobMetadata, reserved)));
  if (h.format_version < 5) {
    const auto* added = reinterpret_cast<const uint8_t*>(meta->body_shape);
    for (size_t i = 0; i < sizeof(meta->body_shape) + sizeof(meta->mask_cleanup); ++i)
      if (added[i] != 0)
        return make_status(StatusCode::kNonzeroReserved, "metadata.reserved",
                           static_cast<int64_t>(offsets[8] + offsetof(BlobMetadata, body_shape) + i));
  }
  if (h.format_version < 6 && meta->outline_px != 0)
    return make_status(StatusCode::kNonzeroReserved, "metadata.reserved",
                       static_cast<int64_t>(offsets[8] + offsetof(BlobMetadata, outline_px)));
  if (meta->outline_px < -kBlobMaxOutlinePx || meta->outline_px > kBlobMaxOutlinePx)
    return make_status(StatusCode::kBadValue, "metadata.outline_px", meta->outline_px, kBlobMaxOutlinePx);
  if (!known_mask_cleanup(meta->mask_cleanup))
    return make_status(StatusCode::kBadValue, "metadata.mask_cleanup", meta->mask_cleanup,
                       static_cast<int64_t>(MaskCleanup::kDenseBox));
  // 0 out-of-sample, 1 image-knn, 2 part-knn (EstimateMethod; estimator.h is above the blob).
  const uint32_t max_method = h.format_version < 2 ? 0 : h.part_count > 0 ? 2 : 1;  // version 1: zero
  if (meta->default_method > max_method)
    return make_status(StatusCode::kBadValue, "metadata.default_method", meta->default_method, max_method);
  if (h.without_manifold != 0 && meta->default_method == 0)
    return make_status(StatusCode::kBadValue, "metadata.default_method (oos without a manifold)", 0, 1);
  // The body shape: a factor is 0 (the shipped body) or in 0.7..1.4 (zero before version 5, above).
  bad = first_non_finite(meta->body_shape, kBlobBodyShapeFactors);
  if (bad >= 0) return make_status(StatusCode::kNotFinite, "metadata.body_shape", bad);
  for (int32_t i = 0; i < kBlobBodyShapeFactors; ++i) {
    const float factor = meta->body_shape[i];
    if (factor != 0.0f && !(factor >= kBlobBodyShapeMin && factor <= kBlobBodyShapeMax))
      return make_status(StatusCode::kBadValue, kBlobBodyShapeFields[i], static_cast<int64_t>(factor * 1e3f),
                         factor < kBlobBodyShapeMin ? 700 : 1400);
  }

  // Parts: records, then masks. Each mask inside the image bits (pad bits zero) and not empty; the
  // records' joint runs (disjoint, in order, within the active joints) are validate_model's.
  const int64_t part_count = h.part_count;
  const auto* parts = reinterpret_cast<const BlobPart*>(data + offsets[9]);
  const auto* part_masks = reinterpret_cast<const uint64_t*>(data + offsets[9] + part_count * sizeof(BlobPart));
  for (int64_t i = 0; i < part_count; ++i) {
    const BlobPart& part = parts[i];
    if (!all_zero(part.reserved))
      return make_status(StatusCode::kNonzeroReserved, "parts.reserved",
                         static_cast<int64_t>(offsets[9] + i * sizeof(BlobPart) + offsetof(BlobPart, reserved)));
    const uint64_t* mask = part_masks + i * words;
    if (spare > 0 && (mask[words - 1] & (~uint64_t(0) << (64 - spare))) != 0)
      return make_status(StatusCode::kBadValue, "parts mask pad bits (part)", i, -1);
    bool any = false;
    for (int64_t w = 0; w < words; ++w) any |= mask[w] != 0;
    if (!any) return make_status(StatusCode::kBadValue, "parts mask (empty, part)", i, -1);
  }
  // The bit order: a permutation of the m·S·S image bits (each target once, none in the pad).
  const uint16_t* bit_order = nullptr;
  if (part_count > 0) {
    bit_order = reinterpret_cast<const uint16_t*>(part_masks + part_count * words);
    uint64_t taken[kMaxWordsPerImage] = {};
    for (int64_t b = 0; b < used_bits; ++b) {
      const uint16_t at = bit_order[b];
      if (at >= used_bits) return make_status(StatusCode::kBadValue, "parts.bit_order (bit)", b, used_bits - 1);
      if ((taken[at >> 6] >> (at & 63)) & 1u) return make_status(StatusCode::kBadValue, "parts.bit_order (twice, bit)", b, -1);
      taken[at >> 6] |= uint64_t{1} << (at & 63);
    }
  }

  // The root: finite, a band of positive height, ranges and margins not negative, the yaw
  // regression sized for m cameras with its unused coefficients zero.
  const BlobRoot* root = nullptr;
  if (h.section_count >= 10 && sizes[10] == sizeof(BlobRoot)) {
    root = reinterpret_cast<const BlobRoot*>(data + offsets[10]);
    const float values[] = {root->band_low_m, root->band_high_m, root->pelvis_height_m, root->offset_body_m[0],
                            root->offset_body_m[1], root->reference_root_m[0], root->reference_root_m[1],
                            root->reference_root_m[2], root->area_half_m[0], root->area_half_m[1], root->yaw_half_rad,
                            root->area_margin_m, root->yaw_margin_rad, root->crop_anchor_m[0], root->crop_anchor_m[1],
                            root->crop_anchor_m[2]};
    bad = first_non_finite(values, static_cast<int64_t>(sizeof values / sizeof values[0]));
    if (bad >= 0) return make_status(StatusCode::kNotFinite, "root (field)", bad);
    bad = first_non_finite(root->yaw_coefficients, kBlobRootMaxYawFeatures);
    if (bad >= 0) return make_status(StatusCode::kNotFinite, "root.yaw_coefficients", bad);
    if (!(root->band_high_m > root->band_low_m))
      return make_status(StatusCode::kBadValue, "root.band_high_m (mm, not above band_low_m)",
                         static_cast<int64_t>(root->band_high_m * 1e3f), static_cast<int64_t>(root->band_low_m * 1e3f));
    const struct {
      float value;
      const char* field;
    } ranges[] = {{root->area_half_m[0], "root.area_half_m[0] (mm)"}, {root->area_half_m[1], "root.area_half_m[1] (mm)"},
                  {root->yaw_half_rad, "root.yaw_half_rad (mrad)"}, {root->area_margin_m, "root.area_margin_m (mm)"},
                  {root->yaw_margin_rad, "root.yaw_margin_rad (mrad)"}};
    for (const auto& r : ranges)
      if (!(r.value >= 0.0f) || r.value > 100.0f)
        return make_status(StatusCode::kBadValue, r.field, static_cast<int64_t>(r.value * 1e3f), 0);
    const uint32_t features = 1 + 3 * h.m;
    if (root->yaw_feature_count != features)
      return make_status(StatusCode::kBadValue, "root.yaw_feature_count", root->yaw_feature_count, features);
    for (uint32_t f = features; f < static_cast<uint32_t>(kBlobRootMaxYawFeatures); ++f)
      if (root->yaw_coefficients[f] != 0.0f)
        return make_status(StatusCode::kNonzeroReserved, "root.yaw_coefficients (unused)", f);
    const uint32_t max_follow = h.format_version < 5 ? 1 : 2;
    if (root->crops_follow_root > max_follow)
      return make_status(StatusCode::kBadValue, "root.crops_follow_root", root->crops_follow_root, max_follow);
    if (root->crops_follow_root != 0 && !view.model.fixed_crop)
      return make_status(StatusCode::kBadValue, "root.crops_follow_root (without fixed crops)", root->crops_follow_root, 0);
    bad = first_non_finite(root->foot_height_m, kBlobRootMaxCameras);
    if (bad >= 0) return make_status(StatusCode::kNotFinite, "root.foot_height_m", bad);
    for (int32_t c = 0; c < kBlobRootMaxCameras; ++c) {
      const bool used = root->crops_follow_root == 2 && c < static_cast<int32_t>(h.m);
      if (!used && root->foot_height_m[c] != 0.0f)
        return make_status(StatusCode::kNonzeroReserved, "root.foot_height_m (unused)", c);
      if (used && !(std::fabs(root->foot_height_m[c]) <= 10.0f))
        return make_status(StatusCode::kBadValue, "root.foot_height_m (mm)", static_cast<int64_t>(root->foot_height_m[c] * 1e3f), 10000);
    }
    if (!all_zero(root->reserved))
      return make_status(StatusCode::kNonzeroReserved, "root.reserved",
                         static_cast<int64_t>(offsets[10] + offsetof(BlobRoot, reserved)));
  }

  view.model.n = static_cast<int32_t>(h.n);
  view.model.m = static_cast<int32_t>(h.m);
  view.model.words_per_image = static_cast<int32_t>(h.words_per_image);
  view.model.d = static_cast<int32_t>(h.d);
  view.model.pose_dim = static_cast<int32_t>(h.pose_dim);
  view.model.k = static_cast<int32_t>(h.k);
  view.model.k_out = static_cast<int32_t>(h.k_out);
  view.model.reg = static_cast<float>(h.reg);
  view.model.pose_encoding = h.pose_encoding;
  view.model.packed_images = images;
  view.model.kernel_weights = d > 0 ? kernel : nullptr;
  view.model.training_embedding = d > 0 ? embedding : nullptr;
  view.model.training_poses = poses;
  view.model.part_count = static_cast<int32_t>(part_count);
  view.model.parts = part_count > 0 ? parts : nullptr;
  view.model.part_masks = part_count > 0 ? part_masks : nullptr;
  view.model.bit_order = bit_order;
  view.model.root = root;
  view.model.cameras = cameras;
  view.model.mask_cleanup = meta->mask_cleanup;
  view.cameras = cameras;
  view.joints = joints;
  view.joint_count = static_cast<int32_t>(joint_count);
  view.eigenvalues = eigenvalues;
  view.metadata = meta;
  return ok_status();
}

}  // namespace

const char* blob_section_name(uint32_t id) {
  return id >= 1 && id <= static_cast<uint32_t>(kBlobSectionCount) ? kSectionNames[id].name : "unknown";
}

Status validate_model(const ModelView& m) {
  if (m.n < 1) return make_status(StatusCode::kBelowMinimum, "n", m.n, 1);
  if (m.n > kMaxN) return make_status(StatusCode::kAboveCapacity, "n", m.n, kMaxN);
  if (m.m < 1) return make_status(StatusCode::kBelowMinimum, "m", m.m, 1);
  if (m.m > kMaxCameras) return make_status(StatusCode::kAboveCapacity, "m", m.m, kMaxCameras);
  if (m.words_per_image != words_per_image(m.m))
    return make_status(StatusCode::kBadValue, "words_per_image", m.words_per_image, words_per_image(m.m));
  if (m.d < 0) return make_status(StatusCode::kBelowMinimum, "d", m.d, 0);
  if (m.d > kMaxDim) return make_status(StatusCode::kAboveCapacity, "d", m.d, kMaxDim);
  if (m.pose_dim < 1) return make_status(StatusCode::kBelowMinimum, "pose_dim", m.pose_dim, 1);
  if (m.pose_dim > kMaxPoseDim) return make_status(StatusCode::kAboveCapacity, "pose_dim", m.pose_dim, kMaxPoseDim);
  if (m.k < 1) return make_status(StatusCode::kBelowMinimum, "k", m.k, 1);
  if (m.k > kMaxK) return make_status(StatusCode::kAboveCapacity, "k", m.k, kMaxK);
  if (m.k > m.n) return make_status(StatusCode::kAboveCapacity, "k", m.k, m.n);
  if (m.k_out < 1) return make_status(StatusCode::kBelowMinimum, "k_out", m.k_out, 1);
  if (m.k_out > kMaxKOut) return make_status(StatusCode::kAboveCapacity, "k_out", m.k_out, kMaxKOut);
  if (m.k_out > m.n) return make_status(StatusCode::kAboveCapacity, "k_out", m.k_out, m.n);
  if (!std::isfinite(m.reg) || m.reg < 0.0f) return make_status(StatusCode::kBadValue, "reg", -1, 0);
  const int32_t per_joint = pose_encoding_floats_per_joint(m.pose_encoding);
  if (per_joint == 0)
    return make_status(StatusCode::kBadValue, "pose_encoding", m.pose_encoding, kPoseEncodingRot6d);
  if (m.pose_dim % per_joint != 0)
    return make_status(StatusCode::kBadValue, "pose_dim", m.pose_dim, (m.pose_dim / per_joint + 1) * per_joint);
  if (!known_mask_cleanup(m.mask_cleanup))
    return make_status(StatusCode::kBadValue, "mask_cleanup", m.mask_cleanup, static_cast<int64_t>(MaskCleanup::kDenseBox));
  if (m.packed_images == nullptr) return make_status(StatusCode::kInvalidArgument, "packed_images");
  if (m.d > 0 && m.kernel_weights == nullptr) return make_status(StatusCode::kInvalidArgument, "kernel_weights");
  if (m.d > 0 && m.training_embedding == nullptr)
    return make_status(StatusCode::kInvalidArgument, "training_embedding");
  if (m.training_poses == nullptr) return make_status(StatusCode::kInvalidArgument, "training_poses");
  if (m.part_count < 0) return make_status(StatusCode::kBelowMinimum, "part_count", m.part_count, 0);
  if (m.part_count > kMaxParts) return make_status(StatusCode::kAboveCapacity, "part_count", m.part_count, kMaxParts);
  if (m.part_count > 0 && (m.parts == nullptr || m.part_masks == nullptr))
    return make_status(StatusCode::kInvalidArgument, "parts");
  const int32_t joints = m.pose_dim / per_joint;
  int32_t next_joint = 0;
  for (int32_t i = 0; i < m.part_count; ++i) {
    const BlobPart& part = m.parts[i];
    if (part.first_joint < static_cast<uint32_t>(next_joint) || part.first_joint >= static_cast<uint32_t>(joints))
      return make_status(StatusCode::kBadValue, "parts.first_joint", part.first_joint, next_joint);
    if (part.joint_count < 1 || part.joint_count > static_cast<uint32_t>(joints) - part.first_joint)
      return make_status(StatusCode::kBadValue, "parts.joint_count", part.joint_count, joints - static_cast<int32_t>(part.first_joint));
    next_joint = static_cast<int32_t>(part.first_joint + part.joint_count);
  }
  return ok_status();
}

Status open_blob(const uint8_t* data, size_t size, BlobView& out) {
  if (data == nullptr) return make_status(StatusCode::kInvalidArgument, "data");
  const auto address = reinterpret_cast<uintptr_t>(data);
  // 8 bytes: every uint64/double in the blob is then naturally aligned (sections are at 64).
  if (address % 8 != 0)
    return make_status(StatusCode::kMisaligned, "data address", static_cast<int64_t>(address % 64), 8);
  if (size < sizeof(kBlobMagic)) return make_status(StatusCode::kTruncated, "magic", static_cast<int64_t>(size), 8);
  const auto& h = *reinterpret_cast<const BlobHeader*>(data);
  if (std::memcmp(data, kBlobMagic, sizeof(kBlobMagic)) != 0) return make_status(StatusCode::kBadMagic, "magic");
  if (size < offsetof(BlobHeader, header_size))
    return make_status(StatusCode::kTruncated, "format_version", static_cast<int64_t>(size),
                       static_cast<int64_t>(offsetof(BlobHeader, header_size)));
  if (h.format_version > kBlobFormatVersion)
    return make_status(StatusCode::kUnsupportedVersion, "format_version", h.format_version, kBlobFormatVersion);
  if (h.format_version < 1) return make_status(StatusCode::kBelowMinimum, "format_version", h.format_version, 1);
  if (size < sizeof(BlobHeader))
    return make_status(StatusCode::kTruncated, "header", static_cast<int64_t>(size),
                       static_cast<int64_t>(sizeof(BlobHeader)));
  if (h.header_size != sizeof(BlobHeader))
    return make_status(StatusCode::kSizeMismatch, "header_size", h.header_size, static_cast<int64_t>(sizeof(BlobHeader)));
  if (h.total_size > size)
    return make_status(StatusCode::kTruncated, "total_size", static_cast<int64_t>(size),
                       static_cast<int64_t>(h.total_size > INT64_MAX ? INT64_MAX : h.total_size));
  if (h.total_size < size)
    return make_status(StatusCode::kSizeMismatch, "total_size", static_cast<int64_t>(h.total_size),
                       static_cast<int64_t>(size));
  if (h.total_size % kBlobAlignment != 0)
    return make_status(StatusCode::kMisaligned, "total_size", static_cast<int64_t>(h.total_size), kBlobAlignment);

  // Header CRC with its own field taken as zero.
  const size_t crc_at = offsetof(BlobHeader, header_crc32);
  const uint8_t zeros[4] = {0, 0, 0, 0};
  uint32_t crc = crc32(data, crc_at);
  crc = crc32(zeros, 4, crc);
  crc = crc32(data + crc_at + 4, sizeof(BlobHeader) - crc_at - 4, crc);
  if (crc != h.header_crc32)
    return make_status(StatusCode::kChecksumMismatch, "header_crc32", h.header_crc32, crc);

  Status st = check_header_fields(h);
  if (!st.ok()) return st;

  // Section table: ids 1..section_count once each, in increasing offset order, aligned, in bounds, exact sizes.
  uint64_t offsets[kBlobSectionCount + 1] = {};
  uint64_t sizes[kBlobSectionCount + 1] = {};
  bool seen[kBlobSectionCount + 1] = {};
  uint64_t previous_end = sizeof(BlobHeader);
  for (uint32_t i = 0; i < h.section_count; ++i) {
    const BlobSectionEntry& e = h.sections[i];
    if (e.reserved != 0 || e.reserved2 != 0)
      return make_status(StatusCode::kNonzeroReserved, "section_table",
                         static_cast<int64_t>(offsetof(BlobHeader, sections) + i * sizeof(BlobSectionEntry)));
    if (e.id < 1 || e.id > h.section_count)
      return make_status(StatusCode::kBadValue, "section_table.id", e.id, i + 1);
    const SectionNames& names = kSectionNames[e.id];
    if (seen[e.id]) return make_status(StatusCode::kDuplicateSection, "section_table", e.id);
    seen[e.id] = true;
    if (e.offset % kBlobAlignment != 0)
      return make_status(StatusCode::kMisaligned, names.offset, static_cast<int64_t>(e.offset), kBlobAlignment);
    if (e.offset < previous_end)
      return make_status(StatusCode::kSectionOrder, names.offset, static_cast<int64_t>(e.offset),
                         static_cast<int64_t>(previous_end));
    if (e.offset > h.total_size || e.size > h.total_size - e.offset)
      return make_status(StatusCode::kTruncated, names.size,
                         static_cast<int64_t>(e.offset > h.total_size ? 0 : h.total_size - e.offset),
                         static_cast<int64_t>(e.size > INT64_MAX ? INT64_MAX : e.size));
    const uint64_t expected = expected_section_size(e.id, h, e.size);
    if (e.size != expected)
      return make_status(StatusCode::kSizeMismatch, names.size, static_cast<int64_t>(e.size),
                         static_cast<int64_t>(expected));
    // The gap before this section is padding: zero.
    const int64_t nonzero = first_nonzero(data, previous_end, e.offset);
    if (nonzero >= 0) return make_status(StatusCode::kNonzeroReserved, "padding", nonzero);
    offsets[e.id] = e.offset;
    sizes[e.id] = e.size;
    previous_end = e.offset + e.size;
  }
  for (uint32_t id = 1; id <= h.section_count; ++id)
    if (!seen[id]) return make_status(StatusCode::kMissingSection, "section_table", id);
  const int64_t unused_table = first_nonzero(
      data, offsetof(BlobHeader, sections) + h.section_count * sizeof(BlobSectionEntry), sizeof(BlobHeader));
  if (unused_table >= 0) return make_status(StatusCode::kNonzeroReserved, "section_table", unused_table);
  if (align_up(previous_end) != h.total_size)
    return make_status(StatusCode::kSizeMismatch, "total_size", static_cast<int64_t>(h.total_size),
                       static_cast<int64_t>(align_up(previous_end)));
  const int64_t tail = first_nonzero(data, previous_end, h.total_size);
  if (tail >= 0) return make_status(StatusCode::kNonzeroReserved, "padding", tail);

  for (uint32_t i = 0; i < h.section_count; ++i) {
    const BlobSectionEntry& e = h.sections[i];
    const uint32_t c = crc32(data + e.offset, e.size);
    if (c != e.crc32) return make_status(StatusCode::kChecksumMismatch, kSectionNames[e.id].crc32, e.crc32, c);
  }
  const uint32_t payload = crc32(data + sizeof(BlobHeader), h.total_size - sizeof(BlobHeader));
  if (payload != h.payload_crc32)
    return make_status(StatusCode::kChecksumMismatch, "payload_crc32", h.payload_crc32, payload);

  BlobView view;
  view.header = &h;
  st = check_content(data, h, offsets, sizes, view);
  if (!st.ok()) return st;
  st = validate_model(view.model);
  if (!st.ok()) return st;
  out = view;
  return ok_status();
}

MappedFile::~MappedFile() { close(); }

MappedFile::MappedFile(MappedFile&& other) noexcept : data_(other.data_), size_(other.size_) {
  other.data_ = nullptr;
  other.size_ = 0;
}

MappedFile& MappedFile::operator=(MappedFile&& other) noexcept {
  if (this != &other) {
    close();
    data_ = other.data_;
    size_ = other.size_;
    other.data_ = nullptr;
    other.size_ = 0;
  }
  return *this;
}

Status MappedFile::open(const char* path) {
  close();
  if (path == nullptr) return make_status(StatusCode::kInvalidArgument, "path");
  const int fd = ::open(path, O_RDONLY | O_CLOEXEC);
  if (fd < 0) return make_status(StatusCode::kIoError, path, errno);
  struct stat info;
  if (::fstat(fd, &info) != 0) {
    const int err = errno;
    ::close(fd);
    return make_status(StatusCode::kIoError, path, err);
  }
  if (info.st_size <= 0) {
    ::close(fd);
    return make_status(StatusCode::kTruncated, path, 0, static_cast<int64_t>(sizeof(BlobHeader)));
  }
  void* mapped = ::mmap(nullptr, static_cast<size_t>(info.st_size), PROT_READ, MAP_PRIVATE, fd, 0);
  const int err = errno;
  ::close(fd);  // the mapping keeps the file alive
  if (mapped == MAP_FAILED) return make_status(StatusCode::kIoError, path, err);
  data_ = static_cast<const uint8_t*>(mapped);
  size_ = static_cast<size_t>(info.st_size);
  return ok_status();
}

void MappedFile::close() {
  if (data_ != nullptr) ::munmap(const_cast<uint8_t*>(data_), size_);
  data_ = nullptr;
  size_ = 0;
}

}  // namespace mocap
