#include <mocap/sim/skeleton.h>

#include <mocap/sim/error.h>

#include <cmath>

namespace mocap::sim {
namespace {
constexpr double kPi = 3.14159265358979323846;
}  // namespace

int32_t Skeleton::find(std::string_view name) const {
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int32_t>(i);
  }
  return -1;
}

int32_t Skeleton::require(std::string_view name, const std::string& context) const {
  const int32_t index = find(name);
  if (index < 0) throw Error(context + ": unknown joint '" + std::string(name) + "'");
  return index;
}

Pose rest_pose(const Skeleton& skeleton) {
  Pose pose;
  pose.local_rotation.assign(skeleton.names.size(), Eigen::Quaterniond::Identity());
  return pose;
}

void world_from_joint(const Skeleton& skeleton, const Pose& pose, std::vector<Eigen::Isometry3d>& out) {
  const size_t n = skeleton.names.size();
  if (pose.local_rotation.size() != n) {
    throw Error("pose: " + std::to_string(pose.local_rotation.size()) + " joint rotations for a skeleton of " +
                std::to_string(n) + " joints");
  }
  out.resize(n);
  for (size_t j = 0; j < n; ++j) {
    const int32_t p = skeleton.parent[j];
    Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
    local.linear() = pose.local_rotation[j].normalized().toRotationMatrix();
    local.translation() = skeleton.rest_offset_m[j];
    if (p < 0) {
      local.translation() += pose.root_translation_m;
      out[j] = local;
    } else {
      out[j] = out[static_cast<size_t>(p)] * local;
    }
  }
}

std::vector<Eigen::Isometry3d> world_from_joint(const Skeleton& skeleton, const Pose& pose) {
  std::vector<Eigen::Isometry3d> out;
  world_from_joint(skeleton, pose, out);
  return out;
}

std::vector<Eigen::Vector3d> rest_heads_m(const Skeleton& skeleton) {
  std::vector<Eigen::Vector3d> heads(skeleton.names.size());
  for (size_t j = 0; j < heads.size(); ++j) {
    const int32_t p = skeleton.parent[j];
    heads[j] = skeleton.rest_offset_m[j] + (p < 0 ? Eigen::Vector3d::Zero() : heads[static_cast<size_t>(p)]);
  }
  return heads;
}

double twist_about(const Eigen::Quaterniond& q, const Eigen::Vector3d& axis) {
  const Eigen::Quaterniond swing = Eigen::Quaterniond::FromTwoVectors(axis, q * axis);
  const Eigen::Quaterniond twist = swing.inverse() * q;
  double angle = 2.0 * std::atan2(Eigen::Vector3d(twist.x(), twist.y(), twist.z()).dot(axis), twist.w());
  if (angle > kPi) angle -= 2.0 * kPi;
  if (angle < -kPi) angle += 2.0 * kPi;
  return angle;
}

}  // namespace mocap::sim
