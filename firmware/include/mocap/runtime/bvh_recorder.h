// `mocapd --bvh FILE`: the captured motion as a BVH file (Biovision hierarchy; Blender's importer
// reads it), for the blob's skeleton. Firmware must not depend on sim/, so this is its own small
// writer: the HIERARCHY is written at start-up from the blob's skeleton section (joint names,
// parents, rest offsets), then one MOTION line per pose from a fixed buffer, and the frame count,
// written as a fixed-width placeholder, is patched on close.
//
// Conventions: offsets in centimetres (the blob's metres × 100; import in Blender with scale 0.01
// for metres); the root has Xposition Yposition Zposition Zrotation Xrotation Yrotation, every other
// joint Zrotation Xrotation Yrotation in degrees, i.e. the joint's local rotation R = Rz·Rx·Ry. With
// an estimated root (Estimate::root_valid) the first root's position channels are its displacement
// from its OFFSET, so OFFSET + position is Estimate::root_position_m (cm), and its rotation is
// Ry(root_yaw_rad)·R; without one they stay 0 (the root pinned at its rest place, facing +Z). Joints that are not in the
// pose vector (inactive) keep the rest rotation (0 0 0). A leaf joint gets an End Site along its
// rest bone direction, 10 cm long, so that the importer has a bone to draw. Unit-direction
// blobs carry no joint rotations and are refused at start-up.
//
// A recording can wait, so with the filter's smoothing on (mocapd --filter on, the default) it
// takes the smoothed poses (KalmanConfig::smoothing_lag), each a frame late.
#pragma once
#include <cstdint>
#include <cstdio>

#include "mocap/blob.h"
#include "mocap/estimator.h"
#include "mocap/runtime/trigger.h"

namespace mocap {

/// What the daemon loop hands every pose to, besides the JSON line.
class PoseRecorder {
 public:
  virtual ~PoseRecorder() = default;
  /// Appends the pose of `estimate` (status ok). False with error() when writing failed; the
  /// caller counts it and stops calling. Never allocates.
  [[nodiscard]] virtual bool record(const Estimate& estimate) = 0;
  [[nodiscard]] virtual const char* error() const = 0;
};

/// The rotation R = Rz(z)·Rx(x)·Ry(y) of the unit quaternion q = (w, x, y, z) as BVH's
/// "Zrotation Xrotation Yrotation" channel values in degrees.
void zxy_degrees_from_quaternion(const float* q_wxyz, double& z_deg, double& x_deg, double& y_deg);

/// Skeleton joints a BvhRecorder takes (a full body has ~100; more are refused at open()).
inline constexpr int32_t kMaxBvhJoints = 256;

class BvhRecorder final : public PoseRecorder {
 public:
  BvhRecorder() = default;
  ~BvhRecorder() override;  ///< closes (patching the frame count) if still open
  BvhRecorder(const BvhRecorder&) = delete;
  BvhRecorder& operator=(const BvhRecorder&) = delete;
  /// Start-up: creates `path` and writes the hierarchy of `blob` and the MOTION header.
  /// `frame_time_s` > 0 (the trigger period; 1/30 s when free-running). With `smoothing_lag`
  /// L > 0 (the filter's KalmanConfig::smoothing_lag, 0..kMaxSmoothingLag) each frame is the
  /// smoothed pose, written L triggers late; the last L frames of a track, which never get one,
  /// are written with their causal pose when the track ends or the file closes. So a recording
  /// has one frame per pose either way, in order. False with error().
  [[nodiscard]] bool open(const char* path, const BlobView& blob, double frame_time_s, int32_t smoothing_lag = 0);
  [[nodiscard]] bool record(const Estimate& estimate) override;
  /// Writes the pending frames, patches the frame count and closes. False with error() when
  /// that failed.
  [[nodiscard]] bool close();
  [[nodiscard]] const char* error() const override { return error_.text; }
  [[nodiscard]] uint64_t frames() const { return frames_; }

 private:
  std::FILE* file_ = nullptr;
  char path_[256] = "";
  ErrorLine error_;
  long frames_field_offset_ = 0;  ///< where the fixed-width frame count starts
  uint64_t frames_ = 0;
  int32_t joint_count_ = 0;
  /// Per joint in file order (depth-first from each root, the order of the MOTION channels):
  /// its blob index, whether it is a root (6 channels), and its index among the pose's active
  /// joints or -1 when inactive.
  int32_t order_[kMaxBvhJoints] = {};
  bool is_root_[kMaxBvhJoints] = {};
  int32_t active_index_[kMaxBvhJoints] = {};
  char line_[kMaxBvhJoints * 40 + 64] = {};
  /// The root of one frame (Estimate::root_valid and the root fields it was written from).
  struct Root {
    bool valid = false;
    float position_m[3] = {};
    float yaw_rad = 0;
  };
  static Root root_of(bool valid, const float* position_m, float yaw_rad);
  double root_offset_m_[3] = {};  ///< the first root's OFFSET (blob metres)
  /// Frames of the current track waiting for their smoothed pose, oldest first (a ring).
  struct Pending {
    uint64_t sequence = 0;
    float rotations[kMaxActiveJoints][4] = {};
    Root root;
  };
  int32_t smoothing_lag_ = 0;
  Pending pending_[kMaxSmoothingLag + 1];
  int32_t pending_first_ = 0, pending_count_ = 0;
  int32_t pose_joints_ = 0;  ///< active joints of the recorded estimates
  [[nodiscard]] bool write_frame(const float (*rotations)[4], int32_t joint_count, const Root& root);
  [[nodiscard]] bool flush_pending();
  /// Writes the oldest pending frame, with the smoothed pose of `smoothed` (its
  /// smoothed_joint_rotations) or, for nullptr, its own causal pose, and drops it.
  [[nodiscard]] bool write_oldest_pending(const Estimate* smoothed);
};

}  // namespace mocap
