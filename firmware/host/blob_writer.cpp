#include "blob_writer.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdio>
#include <cstring>

#include "mocap/crc32.h"
#include "mocap/preprocess.h"

namespace mocap {
namespace {

template <size_t N>
void copy_name(char (&dst)[N], const std::string& src, const char* field) {
  if (src.size() >= N)
    throw BlobWriteError(std::string("blob field ") + field + ": \"" + src + "\" is " +
                         std::to_string(src.size()) + " bytes, the limit is " + std::to_string(N - 1));
  std::memset(dst, 0, N);
  std::memcpy(dst, src.data(), src.size());
}

void check_count(size_t actual, size_t expected, const char* field) {
  if (actual != expected)
    throw BlobWriteError(std::string("blob field ") + field + ": " + std::to_string(actual) +
                         " elements, expected " + std::to_string(expected));
}

uint64_t align_up(uint64_t v) { return (v + kBlobAlignment - 1) / kBlobAlignment * kBlobAlignment; }

}  // namespace

BlobCamera make_blob_camera(const std::string& name, uint32_t width_px, uint32_t height_px,
                            const double (&matrix)[9], const double (&distortions)[5],
                            const double (&camera_from_world)[12]) {
  BlobCamera cam{};
  copy_name(cam.name, name, "rig.name");
  cam.width_px = width_px;
  cam.height_px = height_px;
  std::memcpy(cam.matrix, matrix, sizeof(cam.matrix));
  std::memcpy(cam.distortions, distortions, sizeof(cam.distortions));
  std::memcpy(cam.camera_from_world, camera_from_world, sizeof(cam.camera_from_world));
  return cam;
}

BlobJoint make_blob_joint(const std::string& name, int32_t parent, bool active,
                          const float (&offset_from_parent_m)[3], const float (&rest_bone_direction)[3]) {
  BlobJoint joint{};
  copy_name(joint.name, name, "skeleton.name");
  joint.parent = parent;
  joint.active = active ? 1u : 0u;
  std::memcpy(joint.offset_from_parent_m, offset_from_parent_m, sizeof(joint.offset_from_parent_m));
  std::memcpy(joint.rest_bone_direction, rest_bone_direction, sizeof(joint.rest_bone_direction));
  return joint;
}

BlobMetadata make_blob_metadata(const std::string& protocol, const std::string& tool_version,
                                uint64_t seed, double mu) {
  BlobMetadata meta{};
  copy_name(meta.protocol, protocol, "metadata.protocol");
  copy_name(meta.tool_version, tool_version, "metadata.tool_version");
  meta.seed = seed;
  meta.mu = mu;
  return meta;
}

uint32_t blob_header_crc32(const uint8_t* header) {
  const size_t at = offsetof(BlobHeader, header_crc32);
  const uint8_t zeros[4] = {0, 0, 0, 0};
  uint32_t crc = crc32(header, at);
  crc = crc32(zeros, 4, crc);
  return crc32(header + at + 4, sizeof(BlobHeader) - at - 4, crc);
}

std::vector<uint8_t> write_blob(const BlobContents& c) {
  if (c.n < 1 || c.m < 1 || c.d < 0 || c.pose_dim < 1)
    throw BlobWriteError("blob fields n, m, pose_dim must be >= 1 and d >= 0 (got n = " + std::to_string(c.n) +
                         ", m = " + std::to_string(c.m) + ", d = " + std::to_string(c.d) +
                         ", pose_dim = " + std::to_string(c.pose_dim) + ")");
  const size_t n = static_cast<size_t>(c.n);
  const size_t words = static_cast<size_t>(words_per_image(c.m));
  check_count(c.packed_images.size(), n * words, "packed_images");
  check_count(c.kernel_weights.size(), n * static_cast<size_t>(c.d), "kernel_weights");
  check_count(c.training_embedding.size(), n * static_cast<size_t>(c.d), "training_embedding");
  check_count(c.training_poses.size(), n * static_cast<size_t>(c.pose_dim), "training_poses");
  check_count(c.cameras.size(), static_cast<size_t>(c.m), "rig");
  check_count(c.eigenvalues.size(), static_cast<size_t>(c.d), "eigenvalues");
  if (c.joints.empty()) throw BlobWriteError("blob field skeleton: no joints");
  check_count(c.part_masks.size(), c.parts.size() * words, "parts (masks)");
  if (c.parts.size() > static_cast<size_t>(kMaxParts))
    throw BlobWriteError("blob field parts: " + std::to_string(c.parts.size()) + " parts, the limit is " +
                         std::to_string(kMaxParts));
  // The parts section: the records, then the masks, one contiguous piece.
  const size_t bits = static_cast<size_t>(c.m) * kTileBits;
  std::vector<uint16_t> bit_order = c.bit_order;
  if (!c.parts.empty() && bit_order.empty())
    for (size_t b = 0; b < bits; ++b) bit_order.push_back(static_cast<uint16_t>(b));
  if (!c.parts.empty()) check_count(bit_order.size(), bits, "parts (bit order)");
  if (c.parts.empty() && !bit_order.empty()) throw BlobWriteError("blob field parts: a bit order without parts");
  std::vector<uint8_t> parts(c.parts.size() * sizeof(BlobPart) + c.part_masks.size() * sizeof(uint64_t) +
                             bit_order.size() * sizeof(uint16_t));
  if (!c.parts.empty()) {
    uint8_t* at = parts.data();
    std::memcpy(at, c.parts.data(), c.parts.size() * sizeof(BlobPart));
    at += c.parts.size() * sizeof(BlobPart);
    std::memcpy(at, c.part_masks.data(), c.part_masks.size() * sizeof(uint64_t));
    at += c.part_masks.size() * sizeof(uint64_t);
    std::memcpy(at, bit_order.data(), bit_order.size() * sizeof(uint16_t));
  }

  BlobMetadata meta = c.metadata;
  meta.k_out_chosen = static_cast<uint32_t>(c.k_out);

  struct Piece {
    BlobSectionId id;
    const void* data;
    size_t size;
  };
  const Piece pieces[kBlobSectionCount] = {
      {BlobSectionId::kPackedImages, c.packed_images.data(), c.packed_images.size() * sizeof(uint64_t)},
      {BlobSectionId::kKernelWeights, c.kernel_weights.data(), c.kernel_weights.size() * sizeof(float)},
      {BlobSectionId::kTrainingEmbedding, c.training_embedding.data(), c.training_embedding.size() * sizeof(float)},
      {BlobSectionId::kTrainingPoses, c.training_poses.data(), c.training_poses.size() * sizeof(float)},
      {BlobSectionId::kRig, c.cameras.data(), c.cameras.size() * sizeof(BlobCamera)},
      {BlobSectionId::kSkeleton, c.joints.data(), c.joints.size() * sizeof(BlobJoint)},
      {BlobSectionId::kEigenvalues, c.eigenvalues.data(), c.eigenvalues.size() * sizeof(double)},
      {BlobSectionId::kMetadata, &meta, sizeof(meta)},
      {BlobSectionId::kParts, parts.data(), parts.size()},
      {BlobSectionId::kRoot, c.root ? &*c.root : nullptr, c.root ? sizeof(BlobRoot) : 0},
  };

  BlobHeader h{};
  std::memcpy(h.magic, kBlobMagic, sizeof(h.magic));
  h.format_version = kBlobFormatVersion;
  h.header_size = sizeof(BlobHeader);
  h.n = static_cast<uint32_t>(c.n);
  h.m = static_cast<uint32_t>(c.m);
  h.tile_side = static_cast<uint32_t>(kTileSide);
  h.words_per_image = static_cast<uint32_t>(words);
  h.d = static_cast<uint32_t>(c.d);
  h.pose_dim = static_cast<uint32_t>(c.pose_dim);
  h.k = static_cast<uint32_t>(c.k);
  h.k_out = static_cast<uint32_t>(c.k_out);
  h.reg = c.reg;
  h.pose_encoding = c.pose_encoding;
  h.section_count = kBlobSectionCount;
  h.part_count = static_cast<uint32_t>(c.parts.size());
  h.without_manifold = c.d == 0 ? 1 : 0;
  uint64_t offset = sizeof(BlobHeader);
  for (int32_t i = 0; i < kBlobSectionCount; ++i) {
    offset = align_up(offset);
    h.sections[i].id = static_cast<uint32_t>(pieces[i].id);
    h.sections[i].offset = offset;
    h.sections[i].size = pieces[i].size;
    h.sections[i].crc32 = crc32(static_cast<const uint8_t*>(pieces[i].data), pieces[i].size);
    offset += pieces[i].size;
  }
  h.total_size = align_up(offset);

  std::vector<uint8_t> blob(h.total_size, 0);
  for (int32_t i = 0; i < kBlobSectionCount; ++i)
    if (pieces[i].size > 0) std::memcpy(blob.data() + h.sections[i].offset, pieces[i].data, pieces[i].size);
  h.payload_crc32 = crc32(blob.data() + sizeof(BlobHeader), blob.size() - sizeof(BlobHeader));
  std::memcpy(blob.data(), &h, sizeof(h));
  h.header_crc32 = blob_header_crc32(blob.data());
  std::memcpy(blob.data(), &h, sizeof(h));

  BlobView view;
  const Status st = open_blob(blob.data(), blob.size(), view);
  if (!st.ok()) {
    char msg[256];
    throw BlobWriteError(std::string("refusing to write an invalid blob: ") + st.format(msg, sizeof(msg)));
  }
  return blob;
}

void reseal_blob(std::vector<uint8_t>& blob) {
  if (blob.size() < sizeof(BlobHeader)) throw BlobWriteError("reseal_blob: shorter than the header");
  BlobHeader h;
  std::memcpy(&h, blob.data(), sizeof(h));
  for (uint32_t i = 0; i < h.section_count && i < static_cast<uint32_t>(kBlobMaxSections); ++i) {
    BlobSectionEntry& e = h.sections[i];
    if (e.offset > blob.size() || e.size > blob.size() - e.offset)
      throw BlobWriteError("reseal_blob: section " + std::to_string(i) + " out of bounds");
    e.crc32 = crc32(blob.data() + e.offset, e.size);
  }
  h.payload_crc32 = crc32(blob.data() + sizeof(BlobHeader), blob.size() - sizeof(BlobHeader));
  std::memcpy(blob.data(), &h, sizeof(h));
  h.header_crc32 = blob_header_crc32(blob.data());
  std::memcpy(blob.data(), &h, sizeof(h));
}

void save_blob(const std::string& path, const BlobContents& contents) {
  const std::vector<uint8_t> blob = write_blob(contents);
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw BlobWriteError(path + ": cannot create temporary file: " + std::strerror(errno));
  size_t done = 0;
  while (done < blob.size()) {
    const ssize_t w = ::write(fd, blob.data() + done, blob.size() - done);
    if (w < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      throw BlobWriteError(path + ": write failed: " + std::strerror(err));
    }
    done += static_cast<size_t>(w);
  }
  const bool synced = ::fsync(fd) == 0;
  const int sync_err = errno;
  const bool closed = ::close(fd) == 0;
  if (!synced || !closed) {
    const int err = synced ? errno : sync_err;
    ::unlink(tmp.c_str());
    throw BlobWriteError(path + ": fsync/close failed: " + std::strerror(err));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw BlobWriteError(path + ": rename failed: " + std::strerror(err));
  }
}

}  // namespace mocap
