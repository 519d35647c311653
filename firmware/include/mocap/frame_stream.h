// The binary frame stream from `mocap-sim --stream` (or any producer) to `mocapd --camera stdin`.
// Defined once here; the simulator writes it, the runtime reads it. Little-endian, no padding.
//
//   stream header (32 bytes), once:
//     char     magic[8]       "MOCAPSTR"
//     uint32   version        kFrameStreamVersion
//     uint32   camera_count   m (1..kMaxCameras)
//     uint16   width[4]       per camera, unused entries 0
//     uint16   height[4]      per camera, unused entries 0
//   then one record per trigger:
//     char     magic[4]       "FSET"
//     uint32   pose_floats    q, length of the ground-truth pose that follows (0 if none)
//     uint64   sequence       trigger sequence number
//     uint64   timestamp_ns   CLOCK_MONOTONIC (simulated time for the simulator)
//     float32  pose[q]        ground truth, for evaluation only (the runtime never uses it)
//     uint8    mask[m][h][w]  one byte per pixel, 0 = background, nonzero = person, row-major
#pragma once
#include <cstdint>
#include <cstring>

#include "mocap/capacity.h"

namespace mocap {

inline constexpr char kFrameStreamMagic[8] = {'M', 'O', 'C', 'A', 'P', 'S', 'T', 'R'};
inline constexpr char kFrameSetMagic[4] = {'F', 'S', 'E', 'T'};
inline constexpr uint32_t kFrameStreamVersion = 1;
inline constexpr uint32_t kFrameStreamMaxPoseFloats = 256;

struct FrameStreamHeader {
  char magic[8];
  uint32_t version;
  uint32_t camera_count;
  uint16_t width[4];
  uint16_t height[4];
};
static_assert(sizeof(FrameStreamHeader) == 32, "frame stream header is 32 bytes on the wire");

struct FrameSetRecordHeader {
  char magic[4];
  uint32_t pose_floats;
  uint64_t sequence;
  uint64_t timestamp_ns;
};
static_assert(sizeof(FrameSetRecordHeader) == 24, "frame set record header is 24 bytes on the wire");

}  // namespace mocap
