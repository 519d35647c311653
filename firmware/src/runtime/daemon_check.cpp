#include <cinttypes>
#include <cstdio>

#include "mocap/blob.h"
#include "mocap/preprocess.h"
#include "mocap/estimator.h"
#include "mocap/method.h"
#include "mocap/pose.h"
#include "mocap/runtime/daemon.h"

namespace mocap {

namespace {

const char* pose_encoding_name(uint32_t encoding) {
  switch (encoding) {
    case kPoseEncodingRot6d: return "rot6d";
    case kPoseEncodingUnitDirection: return "unit-direction";
    default: return "unknown";
  }
}

/// The name of the active joint with pose-vector index `active_index`; "?" when there is none.
const char* active_joint_name(const BlobView& blob, uint32_t active_index) {
  uint32_t seen = 0;
  for (int32_t j = 0; j < blob.joint_count; ++j) {
    if (blob.joints[j].active == 0) continue;
    if (seen++ == active_index) return blob.joints[j].name;
  }
  return "?";
}

}  // namespace

int check_blob(const char* path, std::FILE* out, std::FILE* err) {
  MappedFile file;
  char reason[320];
  Status status = file.open(path);
  if (!status.ok()) {  // the message names the path already
    std::fprintf(err, "mocapd: %s\n", status.format(reason, sizeof reason));
    return 1;
  }
  BlobView blob;
  status = open_blob(file.data(), file.size(), blob);
  if (!status.ok()) {
    std::fprintf(err, "mocapd: %s: invalid blob: %s\n", path, status.format(reason, sizeof reason));
    return 1;
  }
  const BlobHeader& h = *blob.header;
  std::fprintf(out, "blob: %s: valid\n", path);
  std::fprintf(out, "format_version: %" PRIu32 "\n", h.format_version);
  std::fprintf(out, "total_size: %" PRIu64 " bytes\n", h.total_size);
  std::fprintf(out, "n: %" PRIu32 "\n", h.n);
  std::fprintf(out, "m: %" PRIu32 "\n", h.m);
  std::fprintf(out, "S: %" PRIu32 "\n", h.tile_side);
  std::fprintf(out, "words_per_image: %" PRIu32 "\n", h.words_per_image);
  std::fprintf(out, "d: %" PRIu32 "\n", h.d);
  std::fprintf(out, "manifold: %s\n", h.without_manifold ? "none (trained without it: no oos)" : "aligned");
  std::fprintf(out, "P: %" PRIu32 "\n", h.pose_dim);
  std::fprintf(out, "k: %" PRIu32 "\n", h.k);
  std::fprintf(out, "k_out: %" PRIu32 "\n", h.k_out);
  std::fprintf(out, "reg: %g\n", h.reg);
  std::fprintf(out, "pose_encoding: %s\n", pose_encoding_name(h.pose_encoding));
  std::fprintf(out, "protocol: %s\n", blob.metadata->protocol);
  std::fprintf(out, "tool_version: %s\n", blob.metadata->tool_version);
  std::fprintf(out, "seed: %" PRIu64 "\n", blob.metadata->seed);
  std::fprintf(out, "mu: %g\n", blob.metadata->mu);
  std::fprintf(out, "body_shape:");
  for (int32_t i = 0; i < kBlobBodyShapeFactors; ++i) {
    const float factor = blob.metadata->body_shape[i];
    std::fprintf(out, " %s=%g", kBlobBodyShapeNames[i], factor == 0.0f ? 1.0 : static_cast<double>(factor));
  }
  std::fprintf(out, "\n");
  std::fprintf(out, "cameras:");
  for (int32_t c = 0; c < blob.model.m; ++c)
    std::fprintf(out, " %s %" PRIu32 "x%" PRIu32 "%s", blob.cameras[c].name,
                 blob.cameras[c].width_px, blob.cameras[c].height_px,
                 c + 1 < blob.model.m ? "," : "");
  std::fprintf(out, "\n");
  int32_t active = 0;
  for (int32_t j = 0; j < blob.joint_count; ++j) active += blob.joints[j].active != 0;
  std::fprintf(out, "joints: %d active of %d:", active, blob.joint_count);
  int32_t printed = 0;
  for (int32_t j = 0; j < blob.joint_count; ++j) {
    if (blob.joints[j].active == 0) continue;
    std::fprintf(out, " %s%s", blob.joints[j].name, ++printed < active ? "," : "");
  }
  std::fprintf(out, "\n");
  std::fprintf(out, "default_method: %s\n", estimate_method_name(Estimator::default_method(blob)));
  if (blob.model.part_count == 0) std::fprintf(out, "parts: none\n");
  else std::fprintf(out, "parts: %d\n", blob.model.part_count);
  for (int32_t p = 0; p < blob.model.part_count; ++p) {
    const BlobPart& part = blob.model.parts[p];
    std::fprintf(out, "part %d: %" PRIu32 " joint%s:", p, part.joint_count, part.joint_count == 1 ? "" : "s");
    for (uint32_t j = 0; j < part.joint_count; ++j)
      std::fprintf(out, " %s%s", active_joint_name(blob, part.first_joint + j), j + 1 < part.joint_count ? "," : "");
    std::fprintf(out, "\n");
  }
  std::fprintf(out, "mask_cleanup: %s\n", mask_cleanup_name(blob.model.mask_cleanup));
  std::fprintf(out, "outline_px: %+" PRId32 "%s\n", blob.metadata->outline_px,
               blob.metadata->outline_px < 0   ? " (trained for masks inside the body's outline)"
               : blob.metadata->outline_px > 0 ? " (trained for masks past the body's outline)"
                                               : "");
  if (const BlobRoot* root = blob.model.root; root == nullptr) {
    std::fprintf(out, "root: none\n");
  } else {
    std::fprintf(out, "root: trained area +-%.3f x +-%.3f m, yaw +-%.1f deg; crops %s\n", root->area_half_m[0],
                 root->area_half_m[1], root->yaw_half_rad * kDegreesPerRadian,
                 root->crops_follow_root == 2   ? "follow the root and the feet"
                 : root->crops_follow_root == 1 ? "follow the root"
                                                : "do not follow it");
  }
  std::fprintf(out, "sections:");
  for (uint32_t s = 0; s < h.section_count; ++s)
    std::fprintf(out, " %s %" PRIu64 " bytes at %" PRIu64 "%s",
                 blob_section_name(h.sections[s].id), h.sections[s].size, h.sections[s].offset,
                 s + 1 < h.section_count ? "," : "");
  std::fprintf(out, "\n");
  return 0;
}

}  // namespace mocap
