// BVH motion files: reading (any channel order), writing, and forward kinematics of a clip.
#pragma once
#include <mocap/sim/skeleton.h>

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

namespace mocap::sim {

/// Metres per unit of the CMU database's BVH conversions.
constexpr double k_cmu_metres_per_unit = 0.056444;

enum class BvhChannel : uint8_t { x_position, y_position, z_position, x_rotation, y_rotation, z_rotation };

struct BvhJoint {
  std::string name;
  int32_t parent = -1;                             ///< -1 for the root; parents come before children
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  ///< file units
  std::vector<BvhChannel> channels;                ///< in file order; rotations compose left to right
  bool has_end_site = false;
  Eigen::Vector3d end_site_offset = Eigen::Vector3d::Zero();  ///< file units
};

struct BvhClip {
  std::string source_path;
  std::vector<BvhJoint> joints;                    ///< in file (depth-first) order
  std::vector<std::vector<double>> frames;         ///< per frame, all channels in joint order;
                                                   ///< positions in file units, rotations in degrees
  double frame_time_s = 0;

  int32_t joint_count() const { return static_cast<int32_t>(joints.size()); }
  int32_t frame_count() const { return static_cast<int32_t>(frames.size()); }
  int32_t channel_count() const;
  /// Index of the joint called `name`, or -1.
  int32_t find(std::string_view name) const;
  /// Offset of each joint's first channel within a frame.
  std::vector<int32_t> channel_offsets() const;
};

/// Reads a BVH file. Throws Error "FILE:LINE: what" on malformed input.
BvhClip read_bvh(const std::string& path);

/// Writes a BVH file via a temporary in the same directory renamed into place, so a failure leaves
/// no half-written file. Throws Error naming the file.
void write_bvh(const std::string& path, const BvhClip& clip);

/// Rotation of `joint` in `frame` relative to its parent (its rotation channels composed in order).
Eigen::Quaterniond bvh_local_rotation(const BvhClip& clip, int32_t frame, int32_t joint);

/// Forward kinematics of one frame: world_from_joint per joint, translations scaled to metres.
std::vector<Eigen::Isometry3d> bvh_world_from_joint(const BvhClip& clip, int32_t frame,
                                                    double metres_per_unit);

/// A clip for `skeleton` (metres: offsets and root position are written as they are): root channels
/// Xposition Yposition Zposition Zrotation Yrotation Xrotation, every other joint Zrotation Yrotation
/// Xrotation; leaf joints get a zero End Site. This is how the runtime records captured motion.
BvhClip bvh_from_poses(const Skeleton& skeleton, const std::vector<Pose>& poses, double frame_time_s);

}  // namespace mocap::sim
