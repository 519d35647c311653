#include "sim_test_support.h"

#include <mocap/sim/error.h>
#include <mocap/sim/skeleton.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace mocap::sim::test {

const Body& default_body() {
  static const Body body = load_body(default_body_path());
  return body;
}

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

std::string error_message(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

ArmObstacles body_without_arms(const Body& body) {
  const Skeleton& sk = body.skeleton;
  std::vector<bool> on_arm(static_cast<size_t>(sk.joint_count()), false);
  for (int32_t j = 0; j < sk.joint_count(); ++j) {
    for (int32_t a = j; a >= 0; a = sk.parent[static_cast<size_t>(a)]) {
      if (sk.names[static_cast<size_t>(a)] == "upperarm01.L" || sk.names[static_cast<size_t>(a)] == "upperarm01.R") on_arm[static_cast<size_t>(j)] = true;
    }
  }
  const std::vector<Eigen::Vector3d> normals = body.rest_normals();
  ArmObstacles out;
  for (size_t v = 0; v < body.rest_positions_m.size(); ++v) {
    bool moves = false;
    for (size_t k = 0; k < 4; ++k) moves = moves || (body.skin_weights[v][k] > 0 && on_arm[body.skin_joints[v][k]]);
    if (moves) continue;
    out.points.push_back(body.rest_positions_m[v].cast<double>());
    out.normals.push_back(normals[v]);
  }
  return out;
}

std::vector<Eigen::Vector3d> arm_axis_points(const Body& body, const Pose& pose, const std::string& side, double start_m,
                                             double step_m) {
  const std::vector<Eigen::Isometry3d> world = world_from_joint(body.skeleton, pose);
  const auto head = [&](const std::string& joint) { return world[static_cast<size_t>(body.skeleton.find(joint))].translation(); };
  const Eigen::Vector3d s = head("upperarm01." + side), e = head("lowerarm01." + side);
  const Eigen::Vector3d fore = (head("wrist." + side) - e).normalized();
  const double upper_m = (e - s).norm();
  std::vector<Eigen::Vector3d> points;
  for (double t = start_m; t <= 0.64 + 1e-9; t += step_m)
    points.push_back(t <= upper_m ? Eigen::Vector3d(s + (e - s) * (t / upper_m)) : Eigen::Vector3d(e + fore * (t - upper_m)));
  return points;
}

double depth_below_skin_m(const ArmObstacles& obstacles, const Eigen::Vector3d& q, double near_m) {
  double best = near_m * near_m;
  size_t nearest = obstacles.points.size();
  for (size_t i = 0; i < obstacles.points.size(); ++i) {
    const double d = (obstacles.points[i] - q).squaredNorm();
    if (d < best) {
      best = d;
      nearest = i;
    }
  }
  if (nearest == obstacles.points.size()) return 0.0;
  return std::max(0.0, -(q - obstacles.points[nearest]).dot(obstacles.normals[nearest]));
}

}  // namespace mocap::sim::test
