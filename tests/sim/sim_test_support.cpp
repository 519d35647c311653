#include "sim_test_support.h"

#include <mocap/sim/error.h>

#include <Eigen/Geometry>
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

}  // namespace mocap::sim::test
