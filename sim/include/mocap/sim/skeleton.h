// A joint hierarchy with world-aligned rest frames, a pose on it, and forward kinematics.
//
// Convention (the same as BVH offsets and the shipped glTF): at rest every joint frame is aligned
// with the world axes, so a pose is fully described by the root translation and one rotation per
// joint relative to its parent, with the rest pose = all identities.
#pragma once
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace mocap::sim {

struct Skeleton {
  std::vector<std::string> names;
  std::vector<int32_t> parent;                  ///< -1 for the root; parents come before children
  std::vector<Eigen::Vector3d> rest_offset_m;   ///< joint head − parent head at rest (m); root: its head

  int32_t joint_count() const { return static_cast<int32_t>(names.size()); }
  /// Index of the joint called `name`, or -1 if there is none.
  int32_t find(std::string_view name) const;
  /// Index of the joint called `name`; throws Error "context: unknown joint 'name'" if absent.
  int32_t require(std::string_view name, const std::string& context) const;
};

struct Pose {
  Eigen::Vector3d root_translation_m = Eigen::Vector3d::Zero();  ///< root head displacement from rest (m)
  std::vector<Eigen::Quaterniond> local_rotation;  ///< per joint, relative to the parent; rest = identity
};

/// The rest pose: zero translation, identity rotations.
Pose rest_pose(const Skeleton& skeleton);

/// Forward kinematics: for each joint, the transform from its (posed) frame to the world. The
/// translation is the joint head. Throws Error if the pose has the wrong joint count.
std::vector<Eigen::Isometry3d> world_from_joint(const Skeleton& skeleton, const Pose& pose);
/// The same into a caller-owned buffer: allocates nothing once `out` has the joint count.
void world_from_joint(const Skeleton& skeleton, const Pose& pose, std::vector<Eigen::Isometry3d>& out);

/// Rest head positions (m) of all joints: the sum of rest offsets along the chain.
std::vector<Eigen::Vector3d> rest_heads_m(const Skeleton& skeleton);

/// Signed angle (rad, [−π, π]) of q's twist about the unit axis `axis`, from the swing-twist
/// decomposition q = swing · twist (the swing takes `axis` to q·axis by the smallest turn).
double twist_about(const Eigen::Quaterniond& q, const Eigen::Vector3d& axis);

}  // namespace mocap::sim
