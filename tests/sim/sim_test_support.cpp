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
  return arm_obstacles(body, {body.skeleton.find("upperarm01.L"), body.skeleton.find("upperarm01.R")});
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
