// The host-side blob writer (DESIGN §5), beside the format in mocap/blob.h. Host-only: it
// allocates and throws BlobWriteError (a one-line message naming the field). The trainer writes
// its model with it; the tests build blobs from synthetic data with it.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "mocap/blob.h"

namespace mocap {

class BlobWriteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Everything a blob holds, as plain host containers, row-major.
struct BlobContents {
  int32_t n = 0;
  int32_t m = 0;
  int32_t d = 0;                           ///< 0: without the aligned manifold (header without_manifold)
  int32_t pose_dim = 0;
  int32_t k = 12;
  int32_t k_out = 8;
  double reg = 1e-3;
  uint32_t pose_encoding = kPoseEncodingRot6d;
  std::vector<uint64_t> packed_images;     ///< n × words_per_image(m)
  std::vector<float> kernel_weights;       ///< n × d
  std::vector<float> training_embedding;   ///< n × d (Y^tr)
  std::vector<float> training_poses;       ///< n × pose_dim
  std::vector<BlobCamera> cameras;         ///< m
  std::vector<BlobJoint> joints;           ///< parents first; active ones form the pose vector
  std::vector<double> eigenvalues;         ///< d
  BlobMetadata metadata{};                 ///< k_out_chosen is set from k_out by write_blob
  std::vector<BlobPart> parts;             ///< part-knn's parts (may be empty)
  std::vector<uint64_t> part_masks;        ///< parts.size() × words_per_image(m)
  std::vector<uint16_t> bit_order;         ///< m·S·S with parts (ModelView::bit_order); empty = tile order
  std::optional<BlobRoot> root;            ///< the root estimate's model (version 4); none = no root
};

/// A camera record; throws when the name does not fit (31 bytes).
BlobCamera make_blob_camera(const std::string& name, uint32_t width_px, uint32_t height_px,
                            const double (&matrix)[9], const double (&distortions)[5],
                            const double (&camera_from_world)[12]);
/// A joint record; throws when the name does not fit (47 bytes).
BlobJoint make_blob_joint(const std::string& name, int32_t parent, bool active,
                          const float (&offset_from_parent_m)[3], const float (&rest_bone_direction)[3]);
/// A metadata record; throws when a string does not fit (31 bytes).
BlobMetadata make_blob_metadata(const std::string& protocol, const std::string& tool_version,
                                uint64_t seed, double mu);

/// Serialises `contents` (checking every size against n, m, d, pose_dim) and validates the result
/// with open_blob, so it never returns a blob the firmware would reject. Throws BlobWriteError.
std::vector<uint8_t> write_blob(const BlobContents& contents);

/// write_blob to `path` through a temporary file in the same directory and rename(2), so a reader
/// never sees a half-written blob. Throws BlobWriteError naming the path.
void save_blob(const std::string& path, const BlobContents& contents);

/// Recomputes every section CRC, the payload CRC and the header CRC of a blob in place (for tests
/// that corrupt a field and want the field's own check, not a checksum, to catch it). Assumes the
/// header and section table are in bounds; throws BlobWriteError otherwise.
void reseal_blob(std::vector<uint8_t>& blob);

/// CRC-32 of a 640-byte header with its header_crc32 field taken as zero.
uint32_t blob_header_crc32(const uint8_t* header);

}  // namespace mocap
