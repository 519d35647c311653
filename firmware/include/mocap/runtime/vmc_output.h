// `mocapd --output vmc:HOST:PORT`: the live pose for avatar tools (VSeeFace, Unity with EVMC4U,
// Blender's VMC add-ons such as VMC4B) in the VMC protocol, OSC 1.0 over UDP. One bundle per
// pose (a dropped trigger sends none: the avatar holds its last pose and /VMC/Ext/T stops):
//   /VMC/Ext/OK 1 3 0                     loaded, calibrated, normal mode (protocol v2.5)
//   /VMC/Ext/T  seconds since the first pose
//   /VMC/Ext/Root/Pos "root" p.xyz q.xyzw  the actor's root: displacement from its rest place, yaw
//   /VMC/Ext/Bone/Pos NAME p.xyz q.xyzw    per bone of kVmcBones, local to the parent bone
// It sends the live (causal) pose, never the smoothed one: a stream wants the least lag.
//
// Conversion from the project's frame (DESIGN §3: right-handed, +Y up, the body faces +Z with its
// left side at +X) to Unity's (left-handed, +Y up, an avatar faces +Z with its left side at -X):
// mirror x. A position (x, y, z) becomes (-x, y, z); a rotation (w, x, y, z) becomes the
// quaternion x, -y, -z, w (VMC's order is x y z w).
//
// The bones. A Unity humanoid bone spans a run of the body's joints (the MakeHuman default rig,
// kVmcBones); its local rotation is the product of those joints' rotations (inactive joints rest).
// The rig rests in an A-pose, a VMC avatar (a normalised VRM) in a T-pose: each arm bone is
// turned at start-up by C_b, the least rotation from the T-pose's direction (out to its side)
// onto the rig's rest direction of the bone (from its head to its child bone's head), so that the
// rig's rest shows as the same A-pose on the avatar:
//   local_b = C_parent⁻¹ · (q_first ⋯ q_last) · C_b,   C = identity for the other bones.
// Bone positions are the rig's rest offsets between the bones' heads, in the parent bone's frame
// (Hips: above the soles, taken as the rig's lowest joint); a tool that drives an avatar of other
// proportions should take the rotations only (EVMC4U: BonePositionSynchronize off).
//
// Memory: the bundle is laid out once at start-up in a fixed buffer (names, type tags, positions);
// each pose only overwrites the floats of T, the root and each bone's rotation (big-endian) and
// sends the buffer, so record() never allocates and does a bounded amount of work.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>

#include "mocap/blob.h"
#include "mocap/runtime/bvh_recorder.h"
#include "mocap/runtime/udp_output.h"

namespace mocap {

/// One Unity humanoid bone (HumanBodyBones name) and the run of the rig's joints it spans, first
/// to last, each the parent of the next; the first joint's parent is the parent bone's last joint.
struct VmcBone {
  const char* name;
  int32_t parent;         ///< row of the parent bone in kVmcBones; -1 for Hips (the avatar's root)
  const char* joints[3];  ///< the rig's joints, null-terminated when fewer than 3
  const char* head;       ///< the joint whose rest head is the bone's head (its position)
  int32_t t_pose_side;    ///< +1: points out to the left in a T-pose, -1: to the right, 0: not turned
};

inline constexpr int32_t kVmcBoneCount = 20;
extern const VmcBone kVmcBones[kVmcBoneCount];

/// The largest UDP payload over IPv4 (65535 − 8 UDP − 20 IP header bytes).
inline constexpr size_t kUdpPayloadLimit = 65507;
/// The bundle buffer: kVmcBones' bundle needs under 2 kB.
inline constexpr size_t kVmcBundleCapacity = 4096;
static_assert(kVmcBundleCapacity <= kUdpPayloadLimit, "one bundle is one datagram");

/// The bundle of one pose, laid out at start-up.
class VmcBundle {
 public:
  /// Start-up: finds every joint of kVmcBones in `blob`'s skeleton and computes the rest offsets
  /// and A-pose turns. False with error() naming the missing joint, a joint whose run is broken,
  /// a blob of bone directions (no rotations) or a bundle too large for one datagram.
  [[nodiscard]] bool layout(const BlobView& blob);
  /// Writes the pose of `estimate` (status ok) into the bundle. Never allocates.
  void encode(const Estimate& estimate, float time_s);
  [[nodiscard]] const uint8_t* data() const { return buffer_; }
  [[nodiscard]] size_t size() const { return size_; }
  [[nodiscard]] const char* error() const { return error_.text; }

 private:
  struct Bone {
    int32_t joints[3] = {-1, -1, -1};  ///< active-joint index of each joint of the run, -1 inactive
    int32_t joint_count = 0;
    float turn[4] = {1, 0, 0, 0};       ///< C_b (w, x, y, z), the project's frame
    size_t rotation_at = 0;             ///< offset of its q.x in the buffer
  };
  Bone bones_[kVmcBoneCount];
  size_t time_at_ = 0, root_at_ = 0;   ///< offsets of T's float and of the root's p.x
  float root_rest_m_[3] = {};          ///< the rig's root joint at rest
  uint8_t buffer_[kVmcBundleCapacity] = {};
  size_t size_ = 0;
  ErrorLine error_;
};

/// The pose recorder of `--output vmc:`: the bundle, sent through a connected UDP socket. Bundles
/// sent while nobody listens are lost and counted (bundles_refused), not an error.
class VmcOutput final : public PoseRecorder {
 public:
  /// Start-up: lays out the bundle for `blob` and connects to HOST:PORT. False with error().
  [[nodiscard]] bool open(const BlobView& blob, const std::string& host, uint16_t port);
  [[nodiscard]] bool record(const Estimate& estimate) override;
  [[nodiscard]] const char* error() const override { return error_.text; }
  [[nodiscard]] size_t bundle_size() const { return bundle_.size(); }
  [[nodiscard]] uint64_t bundles_refused() const { return socket_.lines_refused(); }

 private:
  VmcBundle bundle_;
  UdpPoseOutput socket_;
  ErrorLine error_;
  bool has_first_ = false;
  uint64_t first_ns_ = 0;
};

}  // namespace mocap
